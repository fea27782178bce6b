//! Front end: model file (RON) -> resolved [`ast::Model`].
//!
//! `ron` checks the syntax and the layout ([`schema`]); [`locate`] finds where each value
//! stands; this module then resolves names, parses every expression ([`expr`]) and checks what
//! a schema cannot express (duplicates, unknown names, ranges, both triangles of M), reporting
//! every problem it can find with its line and column.

pub mod ast;
pub mod expr;
pub mod lexer;
pub mod locate;
pub mod resolve;
pub mod schema;

#[cfg(test)]
mod tests;

use ast::{
    Checks, Coordinate, Coriolis, Energy, Entry, Expr, Frame, Gravity, Input, Model, ModelError,
    Param, PointMass, Pos, Symbol,
};
use expr::{parse_expr, print};
use locate::Node;
use resolve::Scope;

/// Reads a model file; `path` is only used in messages, `source` is the file's text.
///
/// Returns every error found (a RON syntax error stops at the first one).
pub fn load_model(path: &str, source: &str) -> Result<Model, Vec<ModelError>> {
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let file: schema::Crane = match options.from_str(source) {
        Ok(f) => f,
        Err(e) => return Err(vec![ron_error(path, source, &e)]),
    };
    let root = locate::scan(source);
    let mut l = Loader {
        path,
        root: root.as_ref(),
        errors: Vec::new(),
        scope: Scope::new(),
    };
    let model = l.model(file, source);
    if l.errors.is_empty() {
        Ok(model)
    } else {
        l.errors.sort_by_key(|e| e.pos);
        Err(l.errors)
    }
}

/// A ron error, with a suggestion for a misspelt field or variant, placed on the word itself.
fn ron_error(path: &str, source: &str, e: &ron::error::SpannedError) -> ModelError {
    let mut pos = locate::char_column(source, e.position.line, e.position.col);
    let message = match &e.code {
        ron::Error::NoSuchStructField {
            expected,
            found,
            outer,
        }
        | ron::Error::NoSuchEnumVariant {
            expected,
            found,
            outer,
        } => {
            // ron stops just after the word.
            pos.col = pos.col.saturating_sub(found.chars().count()).max(1);
            let what = if matches!(e.code, ron::Error::NoSuchStructField { .. }) {
                "field"
            } else {
                "variant"
            };
            let within = outer
                .as_ref()
                .map_or(String::new(), |o| format!(" in `{o}`"));
            let hint = match resolve::closest(found, expected.iter().copied()) {
                Some(s) => format!("did you mean `{s}`?"),
                None => format!(
                    "expected one of {}",
                    expected
                        .iter()
                        .map(|x| format!("`{x}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            };
            format!("unknown {what} `{found}`{within}; {hint}")
        }
        code => format!("invalid model file: {code}"),
    };
    ModelError {
        path: path.to_string(),
        pos,
        message,
    }
}

/// One step of a path from the top of the file to a value.
#[derive(Clone, Copy)]
enum Step<'s> {
    Field(&'s str),
    Item(usize),
    Key(usize),
    Value(usize),
}

use Step::{Field, Item, Key, Value};

struct Loader<'a> {
    path: &'a str,
    root: Option<&'a Node>,
    errors: Vec<ModelError>,
    scope: Scope,
}

/// Names that cannot be declared: the constant, the functions, and Rust words the generated
/// code could not use as identifiers.
const RESERVED: [&str; 8] = ["pi", "self", "Self", "super", "crate", "_", "true", "false"];

impl<'a> Loader<'a> {
    /// The value at `path`, or the deepest value on the way to it (for a coarser position).
    fn node(&self, path: &[Step]) -> (Option<&'a Node>, bool) {
        let Some(mut n) = self.root else {
            return (None, false);
        };
        for s in path {
            let next = match *s {
                Field(f) => n.field(f),
                Item(i) => n.item(i),
                Key(i) => n.entry(i).map(|(k, _)| k),
                Value(i) => n.entry(i).map(|(_, v)| v),
            };
            match next {
                Some(x) => n = x,
                None => return (Some(n), false),
            }
        }
        (Some(n), true)
    }

    /// Where the value at `path` starts (its first character, for a string).
    fn pos(&self, path: &[Step]) -> Pos {
        match self.node(path) {
            (Some(n @ Node::Str { .. }), true) => n.char_pos(0),
            (Some(n), _) => n.at(),
            (None, _) => Pos { line: 1, col: 1 },
        }
    }

    fn error(&mut self, pos: Pos, message: String) {
        self.errors.push(ModelError {
            path: self.path.to_string(),
            pos,
            message,
        });
    }

    /// Parses the expression string at `path`; errors are recorded as `what: message`.
    fn expr(&mut self, what: &str, src: &str, path: &[Step]) -> Option<Expr> {
        let (node, exact) = self.node(path);
        let fallback = self.pos(path);
        let at = |k: usize| match node {
            Some(n) if exact => n.char_pos(k),
            _ => fallback,
        };
        match parse_expr(src, &self.scope, &at) {
            Ok(e) => Some(e),
            Err(errs) => {
                for e in errs {
                    self.error(at(e.at), format!("{what}: {}", e.message));
                }
                None
            }
        }
    }

    /// Like [`Self::expr`], for an expression that must not depend on velocities.
    fn static_expr(&mut self, what: &str, src: &str, path: &[Step]) -> Option<Expr> {
        let e = self.expr(what, src, path)?;
        if let Some((sym, p)) = first_velocity(&e) {
            let name = self.scope.name(sym).to_string();
            self.error(
                p,
                format!("{what}: depends on the velocity `{name}`, but may only depend on parameters and coordinates"),
            );
            return None;
        }
        Some(e)
    }

    /// Checks that `name` can be declared (identifier syntax, not reserved).
    fn check_name(&mut self, what: &str, name: &str, path: &[Step]) -> bool {
        let mut chars = name.chars();
        let ok = chars
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
        let msg = if !ok {
            format!("{what}: `{name}` is not a valid name (letters, digits and `_`, not starting with a digit)")
        } else if RESERVED.contains(&name) || ast::Func::from_name(name).is_some() {
            format!("{what}: `{name}` is reserved and cannot be declared")
        } else {
            return true;
        };
        let p = self.pos(path);
        self.error(p, msg);
        false
    }

    /// Declares `name`, reporting a clash with what already has that name.
    fn declare(&mut self, what: &str, name: &str, sym: Symbol, path: &[Step]) -> bool {
        let Err(old) = self.scope.declare(name, sym) else {
            return true;
        };
        let p = self.pos(path);
        let kind = expr::kind(old);
        self.error(
            p,
            format!("{what}: `{name}` is already declared as a {kind}"),
        );
        false
    }

    fn range(&mut self, what: &str, r: (f64, f64), path: &[Step]) -> bool {
        let msg = if !(r.0.is_finite() && r.1.is_finite()) {
            format!(
                "{what}: bounds must be finite numbers, got ({}, {})",
                r.0, r.1
            )
        } else if r.0 >= r.1 {
            format!(
                "{what}: lower bound {} must be below upper bound {}",
                r.0, r.1
            )
        } else {
            return true;
        };
        let p = self.pos(path);
        self.error(p, msg);
        false
    }

    fn model(&mut self, f: schema::Crane, source: &str) -> Model {
        let params = self.params(&f.parameters);
        let coordinates = self.coordinates(&f.coordinates);
        let n = coordinates.len();
        let inputs = self.inputs(&f.inputs, &coordinates);
        let outputs = self.outputs(&f.outputs, &coordinates);

        let mut inertia = Vec::new();
        let mut coriolis = Coriolis::Derive;
        let gravity;
        let mut energy = None;
        if let Some(e) = &f.energy {
            let at = self.pos(&[Field("energy")]);
            if f.inertia.is_some() {
                let p = self.pos(&[Field("inertia")]);
                self.error(p, format!("inertia: give either `inertia` entries or an `energy` block (at {}:{}), not both", at.line, at.col));
            }
            if let Some(schema::CoriolisDecl::Explicit(_)) = f.coriolis {
                let p = self.pos(&[Field("coriolis")]);
                self.error(p, "coriolis: explicit entries cannot be combined with an `energy` block, which derives C (remove them or write `coriolis: Derive`)".into());
            }
            if let Some(schema::GravityDecl::Explicit(_)) = f.gravity {
                let p = self.pos(&[Field("gravity")]);
                self.error(p, "gravity: explicit entries cannot be combined with an `energy` block, which derives G (remove them or write `gravity: FromPotential`)".into());
            }
            energy = self.energy(e, &coordinates);
            gravity = Gravity::FromPotential;
        } else {
            match &f.inertia {
                Some(es) => inertia = self.inertia(es, n),
                None => {
                    let p = self.pos(&[]);
                    self.error(
                        p,
                        "inertia: the model has neither `inertia` entries nor an `energy` block"
                            .into(),
                    );
                }
            }
            if let Some(schema::CoriolisDecl::Explicit(es)) = &f.coriolis {
                coriolis = Coriolis::Explicit(self.matrix(
                    es,
                    n,
                    'c',
                    "coriolis",
                    &[Field("coriolis"), Item(0)],
                ));
            }
            gravity = match &f.gravity {
                Some(schema::GravityDecl::Explicit(es)) => Gravity::Explicit(self.vector(es, n)),
                Some(schema::GravityDecl::FromPotential) => {
                    if f.potential.is_none() {
                        let p = self.pos(&[Field("gravity")]);
                        self.error(p, "gravity: `FromPotential` needs a `potential` (e.g. `potential: \"-m*g*L*cos(delta1)\"`)".into());
                    }
                    Gravity::FromPotential
                }
                None if f.potential.is_some() => Gravity::FromPotential,
                None => Gravity::Explicit(Vec::new()),
            };
        }
        let potential = f
            .potential
            .as_ref()
            .and_then(|v| self.static_expr("potential", v, &[Field("potential")]));
        let dissipation = self.dissipation(&f.dissipation, &coordinates);
        if f.checks.samples == 0 {
            let p = self.pos(&[Field("checks"), Field("samples")]);
            self.error(
                p,
                "checks: `samples` must be at least 1 (switch a check off with `false` instead)"
                    .into(),
            );
        }
        let checks = Checks {
            positive_definite: f.checks.positive_definite,
            christoffel: f.checks.christoffel,
            skew_symmetry: f.checks.skew_symmetry,
            potential_gradient: f.checks.potential_gradient,
            samples: f.checks.samples,
        };
        Model {
            path: self.path.to_string(),
            source: source.to_string(),
            name: f.name,
            doc: f.doc,
            params,
            coordinates,
            inputs,
            outputs,
            energy,
            inertia,
            coriolis,
            gravity,
            potential,
            dissipation,
            checks,
        }
    }

    fn params(&mut self, decls: &[schema::ParamDecl]) -> Vec<Param> {
        let mut out = Vec::new();
        for (i, d) in decls.iter().enumerate() {
            let what = format!("parameter {}", d.name);
            let name_path = [Field("parameters"), Item(i), Field("name")];
            if self.check_name(&what, &d.name, &name_path) {
                self.declare(&what, &d.name, Symbol::Param(out.len()), &name_path);
            }
            if !d.default.is_finite() {
                let p = self.pos(&[Field("parameters"), Item(i), Field("default")]);
                self.error(
                    p,
                    format!("{what}: default must be a finite number, got {}", d.default),
                );
            }
            out.push(Param {
                name: d.name.clone(),
                default: d.default,
                unit: d.unit.clone(),
                doc: d.doc.clone(),
                pos: self.pos(&name_path),
            });
        }
        out
    }

    fn coordinates(&mut self, decls: &[schema::CoordDecl]) -> Vec<Coordinate> {
        if decls.is_empty() {
            let p = self.pos(&[Field("coordinates")]);
            self.error(
                p,
                "coordinates: declare at least one generalized coordinate".into(),
            );
        }
        let mut out = Vec::new();
        for (i, d) in decls.iter().enumerate() {
            let what = format!("coordinate {}", d.name);
            let name_path = [Field("coordinates"), Item(i), Field("name")];
            let velocity = format!("d{}", d.name);
            if self.check_name(&what, &d.name, &name_path) {
                let declared = self.declare(&what, &d.name, Symbol::Coord(i), &name_path);
                // A clashing coordinate would report its velocity as a second clash.
                let velocity_clash = match declared {
                    true => self.scope.declare(&velocity, Symbol::Velocity(i)).err(),
                    false => None,
                };
                if let Some(old) = velocity_clash {
                    let p = self.pos(&name_path);
                    let old_name = self.scope.name(old).to_string();
                    self.error(p, format!("{what}: its velocity is named `{velocity}`, which is already the {} `{old_name}`; rename one of them", expr::kind(old)));
                }
            }
            let range = d.range.unwrap_or((-1.0, 1.0));
            if d.range.is_some() {
                self.range(
                    &format!("{what} range"),
                    range,
                    &[Field("coordinates"), Item(i), Field("range")],
                );
            }
            out.push(Coordinate {
                name: d.name.clone(),
                velocity,
                unit: d.unit.clone(),
                doc: d.doc.clone(),
                range,
                pos: self.pos(&name_path),
            });
        }
        out
    }

    /// The index of coordinate `name`, or an error with a suggestion.
    fn coordinate(
        &mut self,
        what: &str,
        name: &str,
        coords: &[Coordinate],
        path: &[Step],
    ) -> Option<usize> {
        if let Some(i) = coords.iter().position(|c| c.name == name) {
            return Some(i);
        }
        let hint = match resolve::closest(name, coords.iter().map(|c| c.name.as_str())) {
            Some(s) => format!("; did you mean `{s}`?"),
            None => {
                let all: Vec<&str> = coords.iter().map(|c| c.name.as_str()).collect();
                format!(" (coordinates: {})", all.join(", "))
            }
        };
        let p = self.pos(path);
        self.error(p, format!("{what}: unknown coordinate `{name}`{hint}"));
        None
    }

    fn inputs(&mut self, decls: &[schema::InputDecl], coords: &[Coordinate]) -> Vec<Input> {
        let mut out: Vec<Input> = Vec::new();
        for (i, d) in decls.iter().enumerate() {
            let what = format!("input {}", d.name);
            let name_path = [Field("inputs"), Item(i), Field("name")];
            if self.check_name(&what, &d.name, &name_path) {
                if let Some(sym) = self.scope.lookup(&d.name) {
                    let p = self.pos(&name_path);
                    self.error(
                        p,
                        format!(
                            "{what}: `{}` is already declared as a {}",
                            d.name,
                            expr::kind(sym)
                        ),
                    );
                } else if out.iter().any(|o| o.name == d.name) {
                    let p = self.pos(&name_path);
                    self.error(p, format!("{what}: input `{}` is declared twice", d.name));
                }
            }
            let drives_path = [Field("inputs"), Item(i), Field("drives")];
            let drives = self.coordinate(&what, &d.drives, coords, &drives_path);
            if let Some(k) = drives {
                if let Some(o) = out.iter().find(|o| o.drives == k) {
                    let (other, p) = (o.name.clone(), self.pos(&drives_path));
                    self.error(
                        p,
                        format!(
                            "{what}: coordinate `{}` is already driven by input `{other}`",
                            d.drives
                        ),
                    );
                }
            }
            if let Some(lim) = d.limits {
                self.range(
                    &format!("{what} limits"),
                    lim,
                    &[Field("inputs"), Item(i), Field("limits")],
                );
            }
            out.push(Input {
                name: d.name.clone(),
                drives: drives.unwrap_or(0),
                unit: d.unit.clone(),
                doc: d.doc.clone(),
                limits: d.limits,
                pos: self.pos(&name_path),
            });
        }
        out
    }

    fn outputs(&mut self, names: &[String], coords: &[Coordinate]) -> Vec<usize> {
        let mut out = Vec::new();
        for (i, name) in names.iter().enumerate() {
            let path = [Field("outputs"), Item(i)];
            let state = coords.iter().enumerate().find_map(|(k, c)| {
                if c.name == *name {
                    Some(2 * k)
                } else if c.velocity == *name {
                    Some(2 * k + 1)
                } else {
                    None
                }
            });
            let p = self.pos(&path);
            match state {
                Some(s) if out.contains(&s) => {
                    self.error(p, format!("output {name}: measured twice"))
                }
                Some(s) => out.push(s),
                None => {
                    let states = coords
                        .iter()
                        .flat_map(|c| [c.name.as_str(), c.velocity.as_str()]);
                    let hint = resolve::closest(name, states)
                        .map_or(String::new(), |s| format!("; did you mean `{s}`?"));
                    self.error(p, format!("output {name}: unknown state `{name}` (an output is a coordinate or a velocity){hint}"));
                }
            }
        }
        out
    }

    /// Matrix entries `m23` / `m(2,3)`; duplicates are errors.
    fn matrix(
        &mut self,
        es: &schema::Entries,
        n: usize,
        prefix: char,
        block: &str,
        base: &[Step],
    ) -> Vec<Entry> {
        let mut out: Vec<Entry> = Vec::new();
        for (i, (key, src)) in es.0.iter().enumerate() {
            let kpath = [base, &[Key(i)]].concat();
            let vpath = [base, &[Value(i)]].concat();
            let Some(((r, c), _)) = self.key(block, key, prefix, n, 2, &kpath) else {
                continue;
            };
            let what = format!("{block} {key}");
            if let Some(o) = out.iter().find(|o| (o.row, o.col) == (r, c)) {
                let (first, p) = (o.pos, self.pos(&kpath));
                self.error(
                    p,
                    format!(
                        "{what}: given twice (first at {}:{})",
                        first.line, first.col
                    ),
                );
                continue;
            }
            if let Some(expr) = self.expr(&what, src, &vpath) {
                out.push(Entry {
                    row: r,
                    col: c,
                    label: key.trim().to_string(),
                    expr,
                    pos: self.pos(&vpath),
                });
            }
        }
        out.sort_by_key(|e| (e.row, e.col));
        out
    }

    /// Parses an entry key: `prefix` then two digits (`m23`), `(i,j)` or, for vectors, digits.
    /// Returns 0-based ((row, col), col) for matrices; for vectors the column is 0.
    fn key(
        &mut self,
        block: &str,
        key: &str,
        prefix: char,
        n: usize,
        dims: usize,
        path: &[Step],
    ) -> Option<((usize, usize), usize)> {
        let k = key.trim();
        let idx = k.strip_prefix(prefix).and_then(|rest| {
            let nums: Option<Vec<usize>> = if let Some(inner) =
                rest.strip_prefix('(').and_then(|r| r.strip_suffix(')'))
            {
                inner
                    .split(',')
                    .map(|s| s.trim().parse::<usize>().ok())
                    .collect()
            } else if dims == 2 && rest.len() == 2 && rest.chars().all(|c| c.is_ascii_digit()) {
                rest.chars()
                    .map(|c| c.to_digit(10).map(|d| d as usize))
                    .collect()
            } else if dims == 1 && !rest.is_empty() && rest.chars().all(|c| c.is_ascii_digit()) {
                rest.parse::<usize>().ok().map(|v| vec![v])
            } else {
                None
            };
            nums.filter(|v| v.len() == dims)
        });
        let p = self.pos(path);
        let Some(v) = idx else {
            let form = if dims == 2 {
                format!("`{prefix}23` or `{prefix}(2,3)`")
            } else {
                format!("`{prefix}3`")
            };
            self.error(p, format!("{block}: key `{key}` is not of the form {form}"));
            return None;
        };
        if v.iter().any(|&i| i == 0 || i > n) {
            self.error(
                p,
                format!(
                    "{block} {k}: indices are 1-based and at most {n} (the number of coordinates)"
                ),
            );
            return None;
        }
        let r = v.first().copied().unwrap_or(1) - 1;
        let c = v.get(1).copied().unwrap_or(1) - 1;
        Some(((r, c), c))
    }

    fn vector(&mut self, es: &schema::Entries, n: usize) -> Vec<Entry> {
        let base = [Field("gravity"), Item(0)];
        let mut out: Vec<Entry> = Vec::new();
        for (i, (key, src)) in es.0.iter().enumerate() {
            let kpath = [base[0], base[1], Key(i)];
            let vpath = [base[0], base[1], Value(i)];
            let Some(((r, _), _)) = self.key("gravity", key, 'G', n, 1, &kpath) else {
                continue;
            };
            let what = format!("gravity {}", key.trim());
            if let Some(o) = out.iter().find(|o| o.row == r) {
                let (first, p) = (o.pos, self.pos(&kpath));
                self.error(
                    p,
                    format!(
                        "{what}: given twice (first at {}:{})",
                        first.line, first.col
                    ),
                );
                continue;
            }
            if let Some(expr) = self.static_expr(&what, src, &vpath) {
                out.push(Entry {
                    row: r,
                    col: 0,
                    label: key.trim().to_string(),
                    expr,
                    pos: self.pos(&vpath),
                });
            }
        }
        out.sort_by_key(|e| e.row);
        out
    }

    /// Inertia entries from either triangle, merged into the upper one.
    fn inertia(&mut self, es: &schema::Entries, n: usize) -> Vec<Entry> {
        let mut out: Vec<Entry> = Vec::new();
        for (i, (key, src)) in es.0.iter().enumerate() {
            let kpath = [Field("inertia"), Key(i)];
            let vpath = [Field("inertia"), Value(i)];
            let Some(((r, c), _)) = self.key("inertia", key, 'm', n, 2, &kpath) else {
                continue;
            };
            let what = format!("inertia {}", key.trim());
            let Some(expr) = self.static_expr(&what, src, &vpath) else {
                continue;
            };
            let (lo, hi) = (r.min(c), r.max(c));
            let entry = Entry {
                row: lo,
                col: hi,
                label: key.trim().to_string(),
                expr,
                pos: self.pos(&vpath),
            };
            let Some(o) = out.iter().find(|o| (o.row, o.col) == (lo, hi)) else {
                out.push(entry);
                continue;
            };
            let p = self.pos(&kpath);
            if o.label == entry.label || r == c {
                self.error(
                    p,
                    format!(
                        "{what}: given twice (first at {}:{})",
                        o.pos.line, o.pos.col
                    ),
                );
            } else if expr::strip(&o.expr) != expr::strip(&entry.expr) {
                let a = print(&o.expr, &self.scope);
                let b = print(&entry.expr, &self.scope);
                self.error(p, format!("{what}: M is symmetric, but {} (at {}:{}) is `{a}` and {} is `{b}`; give one of them, or the same expression", o.label, o.pos.line, o.pos.col, entry.label));
            }
        }
        out.sort_by_key(|e| (e.row, e.col));
        out
    }

    fn dissipation(&mut self, es: &schema::Entries, coords: &[Coordinate]) -> Vec<Option<Expr>> {
        let mut out: Vec<Option<Expr>> = vec![None; coords.len()];
        let mut seen = vec![false; coords.len()];
        for (i, (key, src)) in es.0.iter().enumerate() {
            let what = format!("dissipation {key}");
            let kpath = [Field("dissipation"), Key(i)];
            let Some(k) = self.coordinate(&what, key, coords, &kpath) else {
                continue;
            };
            if seen.get(k).copied().unwrap_or(false) {
                let p = self.pos(&kpath);
                self.error(p, format!("{what}: given twice"));
                continue;
            }
            if let Some(s) = seen.get_mut(k) {
                *s = true;
            }
            let e = self.expr(&what, src, &[Field("dissipation"), Value(i)]);
            if let Some(slot) = out.get_mut(k) {
                *slot = e;
            }
        }
        out
    }

    fn energy(&mut self, e: &schema::EnergyDecl, coords: &[Coordinate]) -> Option<Energy> {
        let at = self.pos(&[Field("energy")]);
        if e.bodies.is_empty() && e.kinetic.is_none() {
            self.error(
                at,
                "energy: give at least one body or a `kinetic` energy term".into(),
            );
        }
        let mut bodies = Vec::new();
        let before = self.errors.len();
        for (i, b) in e.bodies.iter().enumerate() {
            let what = format!("energy body {}", b.name);
            let bp = |f: &'static str| [Field("energy"), Field("bodies"), Item(i), Field(f)];
            if bodies.iter().any(|o: &PointMass| o.name == b.name) {
                let p = self.pos(&bp("name"));
                self.error(p, format!("{what}: two bodies have this name"));
            }
            let mass = self.static_expr(&format!("{what} mass"), &b.mass, &bp("mass"));
            let comps = [&b.position.0, &b.position.1, &b.position.2];
            let mut position = Vec::new();
            for (k, (src, axis)) in comps.iter().zip(["x", "y", "z"]).enumerate() {
                let path = [
                    Field("energy"),
                    Field("bodies"),
                    Item(i),
                    Field("position"),
                    Item(k),
                ];
                position.push(self.static_expr(&format!("{what} position {axis}"), src, &path));
            }
            let frame = match &b.frame {
                schema::FrameDecl::Inertial => Some(Frame::Inertial),
                schema::FrameDecl::RotatingZ(c) => {
                    let path = [
                        Field("energy"),
                        Field("bodies"),
                        Item(i),
                        Field("frame"),
                        Item(0),
                    ];
                    self.coordinate(&format!("{what} frame"), c, coords, &path)
                        .map(Frame::RotatingZ)
                }
            };
            let [Some(x), Some(y), Some(z)]: [Option<Expr>; 3] = [
                position.first().cloned().flatten(),
                position.get(1).cloned().flatten(),
                position.get(2).cloned().flatten(),
            ] else {
                continue;
            };
            if let (Some(mass), Some(frame)) = (mass, frame) {
                bodies.push(PointMass {
                    name: b.name.clone(),
                    mass,
                    position: [x, y, z],
                    frame,
                    pos: self.pos(&bp("name")),
                });
            }
        }
        let kinetic = e
            .kinetic
            .as_ref()
            .and_then(|k| self.expr("energy kinetic", k, &[Field("energy"), Field("kinetic")]));
        let gravity = e.gravity.as_ref().and_then(|g| {
            self.static_expr("energy gravity", g, &[Field("energy"), Field("gravity")])
        });
        (self.errors.len() == before).then_some(Energy {
            bodies,
            kinetic,
            gravity,
            pos: at,
        })
    }
}

/// The first velocity an expression refers to, with its position.
fn first_velocity(e: &Expr) -> Option<(Symbol, Pos)> {
    match e {
        Expr::Sym(s @ Symbol::Velocity(_), p) => Some((*s, *p)),
        Expr::Num(..) | Expr::Sym(..) => None,
        Expr::Neg(a, _) | Expr::Call(_, a, _) => first_velocity(a),
        Expr::Bin(_, a, b, _) => first_velocity(a).or_else(|| first_velocity(b)),
    }
}
