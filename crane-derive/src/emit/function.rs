//! One straight-line function body from a set of graph roots.
//!
//! The reachable nodes are emitted in id order (a topological order): a node used more than
//! once gets one `let`, a node used once is written inline into its user. `sin` and `cos` of
//! the same argument become one `sin_cos`. Elementary functions are called through
//! `::crane_runtime::math`, so the code builds without `std`.
//!
//! [`Guard::Checked`] bodies return a `Result`: the input arrays are checked finite first,
//! each LDL' pivot of M is checked finite and positive right after it is computed, and the
//! outputs are checked before they are written, cheaply: one `is_finite` on a balanced sum of
//! all of them, and only if that fails (a non-finite output, or an overflow of the sum of
//! finite ones) the outputs are checked one quantity at a time.
//!
//! With [`Scalar::Generic`] the same nodes are rendered over a scalar type parameter `T:
//! crane_runtime::dual::Real` instead of `f64` (constants `T::from(c)`, functions through
//! `Real`/`RuleScalar`, no `sin_cos` fusion, never checked), for the independent dual-number
//! path.

use crate::ir::{Graph, Node, NodeId, Var};
use crate::parse::ast::Func;
use std::collections::HashMap;
use std::fmt::Write;

/// One output of a body.
pub struct Output {
    /// The statement writing it, with one `{}` replaced by the root's expression.
    pub stmt: String,
    /// The graph node.
    pub root: NodeId,
    /// The quantity it belongs to, as `DynamicsError::NonFiniteOutput` names it (`"A"`).
    pub what: &'static str,
}

/// What a body checks.
pub enum Guard {
    /// Nothing: the body is a plain expression list.
    Unchecked,
    /// Inputs, pivots and outputs; the body ends with `Ok(..)`.
    Checked {
        /// Expressions (array elements) that must be finite, checked first.
        finite: Vec<String>,
        /// Pivot nodes (`(index, node)`) checked finite and positive when computed.
        pivots: Vec<(usize, NodeId)>,
    },
}

/// The scalar type a body computes in.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    /// `f64`, with elementary functions through `::crane_runtime::math`.
    F64,
    /// The generic scalar `T: Real` (leaves must already be `T`).
    Generic,
}

/// What to emit.
pub struct Body<'a> {
    /// The source expression of each leaf (e.g. `p.M`, `x[2]`).
    pub leaf: &'a dyn Fn(Var) -> String,
    /// The local name a leaf gets (e.g. `phi`).
    pub leaf_name: &'a dyn Fn(Var) -> String,
    /// The outputs, written in order after every check passed.
    pub outputs: Vec<Output>,
    /// What is checked.
    pub guard: Guard,
    /// The final statement (e.g. `Ok(())`), if any.
    pub tail: Option<String>,
    /// The scalar type the body computes in.
    pub scalar: Scalar,
}

/// The path of the `f64` elementary functions as the generated code names them.
const MATH: &str = "::crane_runtime::math";

/// The error type as the generated code names it.
const ERR: &str = "::crane_runtime::DynamicsError";

/// Operator precedence of a rendered expression: higher binds tighter.
const SUM: u8 = 1;
const PRODUCT: u8 = 2;
const PREFIX: u8 = 3;
const ATOM: u8 = 4;

struct Emitter<'a> {
    graph: &'a Graph,
    /// Local names of let-bound nodes.
    names: HashMap<NodeId, String>,
    /// The scalar type rendered in.
    scalar: Scalar,
}

/// The path of the elementary-function enum as the generated code names it.
const FUNC_PATH: &str = "::crane_runtime::dual::rules::Func";

fn literal(c: f64) -> (String, u8) {
    if c.is_nan() {
        ("f64::NAN".into(), ATOM)
    } else if c.is_infinite() {
        (
            if c > 0.0 {
                "f64::INFINITY"
            } else {
                "f64::NEG_INFINITY"
            }
            .into(),
            ATOM,
        )
    } else if c < 0.0 {
        (format!("({c:?})"), ATOM)
    } else {
        (format!("{c:?}"), ATOM)
    }
}

impl Emitter<'_> {
    /// The expression of `id` as a function argument: no outer parentheses (a negative
    /// literal is rendered `(-2.0)`, which rustc would flag as an argument).
    fn argument(&self, id: NodeId) -> String {
        match self.graph.node(id) {
            Node::Const(bits) if self.scalar == Scalar::F64 && !self.names.contains_key(&id) => {
                let (text, _) = literal(f64::from_bits(bits));
                match text.strip_prefix('(').and_then(|t| t.strip_suffix(')')) {
                    Some(inner) => inner.to_string(),
                    None => text,
                }
            }
            _ => self.expr(id).0,
        }
    }

    fn wrap(&self, id: NodeId, min: u8) -> String {
        let (s, p) = self.expr(id);
        if p < min {
            format!("({s})")
        } else {
            s
        }
    }

    /// The expression of `id` and its precedence.
    fn expr(&self, id: NodeId) -> (String, u8) {
        if let Some(n) = self.names.get(&id) {
            return (n.clone(), ATOM);
        }
        match self.graph.node(id) {
            Node::Const(bits) if self.scalar == Scalar::Generic => {
                let c = f64::from_bits(bits);
                let (text, _) = literal(c);
                // `T::from((-2.0))` would be flagged by rustc's `unused_parens`.
                let text = text.trim_start_matches('(').trim_end_matches(')');
                (format!("T::from({text})"), ATOM)
            }
            Node::Const(bits) => literal(f64::from_bits(bits)),
            Node::Var(_) => unreachable!("leaves are always named"),
            Node::Add(a, b) => (
                format!("{} + {}", self.wrap(a, SUM), self.wrap(b, SUM)),
                SUM,
            ),
            Node::Sub(a, b) => (
                format!("{} - {}", self.wrap(a, SUM), self.wrap(b, PRODUCT)),
                SUM,
            ),
            Node::Mul(a, b) => (
                format!("{} * {}", self.wrap(a, PRODUCT), self.wrap(b, PRODUCT)),
                PRODUCT,
            ),
            Node::Div(a, b) => (
                format!("{} / {}", self.wrap(a, PRODUCT), self.wrap(b, PREFIX)),
                PRODUCT,
            ),
            Node::Neg(a) => (format!("-{}", self.wrap(a, ATOM)), PREFIX),
            Node::Powi(a, n) if self.scalar == Scalar::Generic => {
                (format!("{}.powi({n})", self.wrap(a, ATOM)), ATOM)
            }
            Node::Powi(a, n) => (format!("{MATH}::powi({}, {n})", self.argument(a)), ATOM),
            Node::Func(f, a) if self.scalar == Scalar::Generic => {
                let x = self.wrap(a, ATOM);
                match f {
                    Func::Sin | Func::Cos | Func::Sqrt => (format!("{x}.{}()", f.name()), ATOM),
                    _ => (format!("{x}.apply({FUNC_PATH}::{f:?})"), ATOM),
                }
            }
            Node::Func(f, a) => (format!("{MATH}::{}({})", f.name(), self.argument(a)), ATOM),
            // `RuleScalar::signum` is already 0 at 0.
            Node::Signum(a) if self.scalar == Scalar::Generic => {
                (format!("{}.signum()", self.wrap(a, ATOM)), ATOM)
            }
            // 0 at 0, NaN at NaN (without `f64::signum`, which `core` may lack).
            Node::Signum(a) => {
                let x = self.wrap(a, ATOM);
                (
                    format!("(if {x} > 0.0 {{ 1.0 }} else if {x} < 0.0 {{ -1.0 }} else {{ {x} }})"),
                    ATOM,
                )
            }
        }
    }
}

/// Renders `body` as indented statements (without the surrounding `fn`), `indent` spaces deep.
pub fn render(graph: &Graph, body: &Body, indent: usize) -> String {
    let pad = " ".repeat(indent);
    let no_pivots = Vec::new();
    let (finite, pivots, checked) = match &body.guard {
        Guard::Unchecked => (&[][..], &no_pivots, false),
        Guard::Checked { finite, pivots } => (&finite[..], pivots, true),
    };
    let mut roots: Vec<NodeId> = body.outputs.iter().map(|o| o.root).collect();
    roots.extend(pivots.iter().map(|p| p.1));
    let needed = graph.reachable(&roots);
    let mut uses = vec![0usize; needed.len()];
    for (id, &n) in needed.iter().enumerate() {
        if n {
            for c in graph.node(id as NodeId).children() {
                uses[c as usize] += 1;
            }
        }
    }
    for o in &body.outputs {
        uses[o.root as usize] += 1;
    }
    // sin and cos of one argument: computed together.
    let mut sin_of: HashMap<NodeId, NodeId> = HashMap::new();
    let mut cos_of: HashMap<NodeId, NodeId> = HashMap::new();
    for (id, &n) in needed.iter().enumerate() {
        match graph.node(id as NodeId) {
            // The generic scalar has no fused `sin_cos`.
            Node::Func(Func::Sin, a) if n && body.scalar == Scalar::F64 => {
                sin_of.insert(a, id as NodeId);
            }
            Node::Func(Func::Cos, a) if n && body.scalar == Scalar::F64 => {
                cos_of.insert(a, id as NodeId);
            }
            _ => {}
        }
    }
    let mut paired: HashMap<NodeId, (NodeId, NodeId)> = HashMap::new();
    for (a, &s) in &sin_of {
        if let Some(&c) = cos_of.get(a) {
            paired.insert(s.min(c), (s, c));
            paired.insert(s.max(c), (s, c));
        }
    }
    let signum_args: std::collections::HashSet<NodeId> = (0..needed.len() as NodeId)
        .filter(|&id| needed[id as usize])
        .filter_map(|id| match graph.node(id) {
            Node::Signum(a) => Some(a),
            _ => None,
        })
        .collect();
    let pivot_index: HashMap<NodeId, usize> = pivots.iter().map(|&(i, n)| (n, i)).collect();
    let must_bind = |id: NodeId| {
        let node = graph.node(id);
        match node {
            Node::Const(_) => false,
            Node::Var(_) => true,
            _ => {
                uses[id as usize] > 1
                    || paired.contains_key(&id)
                    || pivot_index.contains_key(&id)
                    || signum_args.contains(&id)
            }
        }
    };

    let mut out = String::new();
    if !finite.is_empty() {
        let all: Vec<String> = finite.iter().map(|e| format!("{e}.is_finite()")).collect();
        let _ = writeln!(out, "{pad}if !({}) {{", all.join(" & "));
        let _ = writeln!(out, "{pad}    return Err({ERR}::NonFiniteInput);");
        let _ = writeln!(out, "{pad}}}");
    }
    let mut em = Emitter {
        graph,
        names: HashMap::new(),
        scalar: body.scalar,
    };
    for id in 0..needed.len() as NodeId {
        if !needed[id as usize] || !must_bind(id) || em.names.contains_key(&id) {
            continue;
        }
        if let Node::Var(v) = graph.node(id) {
            let name = (body.leaf_name)(v);
            let _ = writeln!(out, "{pad}let {name} = {};", (body.leaf)(v));
            em.names.insert(id, name);
        } else if let Some(&(s, c)) = paired.get(&id) {
            let Node::Func(_, a) = graph.node(s) else {
                unreachable!("paired nodes are sin/cos")
            };
            let arg = em.argument(a);
            let _ = writeln!(out, "{pad}let (t{s}, t{c}) = {MATH}::sin_cos({arg});");
            em.names.insert(s, format!("t{s}"));
            em.names.insert(c, format!("t{c}"));
        } else {
            let (e, _) = em.expr(id);
            let _ = writeln!(out, "{pad}let t{id} = {e};");
            em.names.insert(id, format!("t{id}"));
        }
        if let Some(&j) = pivot_index.get(&id) {
            let name = &em.names[&id];
            let _ = writeln!(out, "{pad}if !({name} > 0.0 && {name}.is_finite()) {{");
            let _ = writeln!(
                out,
                "{pad}    return Err({ERR}::SingularInertia {{ index: {j}, pivot: {name} }});"
            );
            let _ = writeln!(out, "{pad}}}");
        }
    }
    // The outputs, as names (checked) or expressions (unchecked).
    let mut values = Vec::with_capacity(body.outputs.len());
    for (k, o) in body.outputs.iter().enumerate() {
        let constant = matches!(graph.node(o.root), Node::Const(_));
        if checked && !constant && !em.names.contains_key(&o.root) {
            let (e, _) = em.expr(o.root);
            let _ = writeln!(out, "{pad}let o{k} = {e};");
            values.push(format!("o{k}"));
        } else {
            values.push(em.expr(o.root).0);
        }
    }
    // Constants and the checked inputs are finite already; a node output twice is tested once.
    let mut tested = std::collections::HashSet::new();
    let mut groups: Vec<(&'static str, Vec<&str>)> = Vec::new();
    for (o, v) in body.outputs.iter().zip(&values) {
        let known_finite = match graph.node(o.root) {
            Node::Const(_) => true,
            Node::Var(v) => !matches!(v, Var::Param(_)),
            _ => false,
        };
        if !checked || known_finite || !tested.insert(o.root) {
            continue;
        }
        match groups.iter_mut().find(|g| g.0 == o.what) {
            Some(g) => g.1.push(v),
            None => groups.push((o.what, vec![v])),
        }
    }
    if !groups.is_empty() {
        let all: Vec<String> = groups
            .iter()
            .flat_map(|g| g.1.iter().map(|v| v.to_string()))
            .collect();
        let _ = writeln!(out, "{pad}if !({}).is_finite() {{", balanced_sum(&all));
        for (what, vs) in groups {
            let all: Vec<String> = vs.iter().map(|v| format!("{v}.is_finite()")).collect();
            let _ = writeln!(out, "{pad}    if !({}) {{", all.join(" & "));
            let _ = writeln!(
                out,
                "{pad}        return Err({ERR}::NonFiniteOutput {{ what: {what:?} }});"
            );
            let _ = writeln!(out, "{pad}    }}");
        }
        let _ = writeln!(out, "{pad}}}");
    }
    for (o, v) in body.outputs.iter().zip(&values) {
        let _ = writeln!(out, "{pad}{}", o.stmt.replacen("{}", v, 1));
    }
    if let Some(t) = &body.tail {
        let _ = writeln!(out, "{pad}{t}");
    }
    out
}

/// `a + b + ...` as a balanced tree: depth `log2 n` instead of a chain of `n - 1` additions.
fn balanced_sum(terms: &[String]) -> String {
    match terms {
        [] => "0.0".into(),
        [one] => one.clone(),
        _ => {
            let (l, r) = terms.split_at(terms.len() / 2);
            let wrap = |t: &[String]| {
                let s = balanced_sum(t);
                if t.len() > 1 {
                    format!("({s})")
                } else {
                    s
                }
            };
            format!("{} + {}", wrap(l), wrap(r))
        }
    }
}
