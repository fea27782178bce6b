//! Front end: model file (RON) -> resolved [`ast::Model`].
//!
//! `ron` checks the syntax and the layout ([`schema`]); [`locate`] finds where each value
//! stands; this module then resolves names, parses every expression ([`expr`]) and checks what
//! a schema cannot express (duplicates, unknown names, ranges, both triangles of M), reporting
//! every problem it can find with its line and column.

pub mod ast;
mod declarations;
mod energy;
mod entries;
pub mod expr;
pub mod lexer;
pub mod locate;
pub mod resolve;
pub mod schema;

#[cfg(test)]
mod tests;

use ast::{Checks, Coriolis, Expr, Gravity, Model, ModelError, Pos, Symbol};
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
            if f.points.is_some() {
                let p = self.pos(&[Field("points")]);
                self.error(p, "points: the named points of a model declared by its geometry are its `energy` bodies (a point without a mass is a body without `mass`); remove the `points` section".into());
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
        let (points, point_section) = match (&energy, &f.points) {
            (Some(e), _) => (e.bodies.clone(), None),
            (None, Some(d)) if f.energy.is_none() => match self.point_section(d, &coordinates) {
                Some((points, section)) => (points, Some(section)),
                None => (Vec::new(), None),
            },
            (None, _) => (Vec::new(), None),
        };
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
            point_inertia: f.checks.point_inertia,
            undriven_held: f.checks.undriven_held,
            samples: f.checks.samples,
        };
        if let Some(key) = &f.key {
            if !valid_key(key) {
                let p = self.pos(&[Field("key")]);
                self.error(p, format!("key: `{key}` is not a valid command-line key (lower-case letters, digits and single hyphens, starting with a letter)"));
            }
        }
        let study = f.study.as_ref().and_then(|file| {
            let p = self.pos(&[Field("study")]);
            let plain = !file.contains(['/', '\\']) && file.ends_with(".study.ron");
            if plain {
                Some((file.clone(), p))
            } else {
                self.error(p, format!("study: `{file}` must be the name of a study file beside the model file, ending in `.study.ron`"));
                None
            }
        });
        Model {
            path: self.path.to_string(),
            source: source.to_string(),
            name: f.name,
            study,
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
            points,
            point_section,
            checks,
        }
    }
}

/// A command-line key: lower-case letters, digits and single hyphens, starting with a letter.
fn valid_key(key: &str) -> bool {
    key.starts_with(|c: char| c.is_ascii_lowercase())
        && key
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
        && !key.ends_with('-')
        && !key.contains("--")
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
