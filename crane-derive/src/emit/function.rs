//! One straight-line function body from a set of graph roots.
//!
//! The reachable nodes are emitted in id order (a topological order): a node used more than
//! once gets one `let`, a node used once is written inline into its user. `sin` and `cos` of
//! the same argument become one `sin_cos`. Pivots of the LDL' factorization are checked
//! right after they are computed.
//!
//! With [`Body::generic`] the same nodes are rendered over a scalar type parameter `T:
//! crane_runtime::dual::Real` instead of `f64` (constants `T::from(c)`, functions through
//! `Real`/`RuleScalar`, no `sin_cos` fusion), for the independent dual-number path.

use crate::ir::{Graph, Node, NodeId, Var};
use crate::parse::ast::Func;
use std::collections::HashMap;
use std::fmt::Write;

/// What to emit.
pub struct Body<'a> {
    /// The source expression of each leaf (e.g. `p.M`, `x[2]`).
    pub leaf: &'a dyn Fn(Var) -> String,
    /// The local name a leaf gets (e.g. `phi`).
    pub leaf_name: &'a dyn Fn(Var) -> String,
    /// `(statement, root)`: each statement has one `{}` replaced by the root's expression.
    pub outputs: Vec<(String, NodeId)>,
    /// Pivot nodes to check (`(index, node)`); the function then returns a `Result`.
    pub pivots: Vec<(usize, NodeId)>,
    /// Expressions (arrays' elements) that must be finite, checked first.
    pub finite: Vec<String>,
    /// The final statement (e.g. `Ok(())`), if any.
    pub tail: Option<String>,
    /// Render over the generic scalar `T: Real` instead of `f64` (leaves must already be `T`).
    pub generic: bool,
}

/// Operator precedence of a rendered expression: higher binds tighter.
const SUM: u8 = 1;
const PRODUCT: u8 = 2;
const PREFIX: u8 = 3;
const ATOM: u8 = 4;

struct Emitter<'a> {
    graph: &'a Graph,
    /// Local names of let-bound nodes.
    names: HashMap<NodeId, String>,
    /// Rendering over `T: Real` (see [`Body::generic`]).
    generic: bool,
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
            Node::Const(bits) if self.generic => {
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
            Node::Powi(a, n) => (format!("{}.powi({n})", self.wrap(a, ATOM)), ATOM),
            Node::Func(f, a) if self.generic => {
                let x = self.wrap(a, ATOM);
                match f {
                    Func::Sin | Func::Cos | Func::Sqrt => (format!("{x}.{}()", f.name()), ATOM),
                    _ => (format!("{x}.apply({FUNC_PATH}::{f:?})"), ATOM),
                }
            }
            Node::Func(f, a) => (format!("{}.{}()", self.wrap(a, ATOM), f.name()), ATOM),
            // `RuleScalar::signum` is already 0 at 0.
            Node::Signum(a) if self.generic => (format!("{}.signum()", self.wrap(a, ATOM)), ATOM),
            Node::Signum(a) => {
                let x = self.wrap(a, ATOM);
                (
                    format!("(if {x} == 0.0 {{ 0.0 }} else {{ {x}.signum() }})"),
                    ATOM,
                )
            }
        }
    }
}

/// Renders `body` as indented statements (without the surrounding `fn`), `indent` spaces deep.
pub fn render(graph: &Graph, body: &Body, indent: usize) -> String {
    let pad = " ".repeat(indent);
    let mut roots: Vec<NodeId> = body.outputs.iter().map(|o| o.1).collect();
    roots.extend(body.pivots.iter().map(|p| p.1));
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
        uses[o.1 as usize] += 1;
    }
    // sin and cos of one argument: computed together.
    let mut sin_of: HashMap<NodeId, NodeId> = HashMap::new();
    let mut cos_of: HashMap<NodeId, NodeId> = HashMap::new();
    for (id, &n) in needed.iter().enumerate() {
        match graph.node(id as NodeId) {
            // The generic scalar has no fused `sin_cos`.
            Node::Func(Func::Sin, a) if n && !body.generic => {
                sin_of.insert(a, id as NodeId);
            }
            Node::Func(Func::Cos, a) if n && !body.generic => {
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
    let pivot_index: HashMap<NodeId, usize> = body.pivots.iter().map(|&(i, n)| (n, i)).collect();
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
    if !body.finite.is_empty() {
        let all: Vec<String> = body
            .finite
            .iter()
            .map(|e| format!("{e}.is_finite()"))
            .collect();
        let _ = writeln!(out, "{pad}if !({}) {{", all.join(" & "));
        let _ = writeln!(
            out,
            "{pad}    return Err(::crane_runtime::DynamicsError::NonFinite);"
        );
        let _ = writeln!(out, "{pad}}}");
    }
    let mut em = Emitter {
        graph,
        names: HashMap::new(),
        generic: body.generic,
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
            let arg = em.wrap(a, ATOM);
            let _ = writeln!(out, "{pad}let (t{s}, t{c}) = {arg}.sin_cos();");
            em.names.insert(s, format!("t{s}"));
            em.names.insert(c, format!("t{c}"));
        } else {
            let (e, _) = em.expr(id);
            let _ = writeln!(out, "{pad}let t{id} = {e};");
            em.names.insert(id, format!("t{id}"));
        }
        if let Some(&j) = pivot_index.get(&id) {
            let name = &em.names[&id];
            let _ = writeln!(out, "{pad}if !({name} > 0.0) {{");
            let _ = writeln!(
                out,
                "{pad}    return Err(::crane_runtime::DynamicsError::SingularInertia {{ index: {j}, pivot: {name} }});"
            );
            let _ = writeln!(out, "{pad}}}");
        }
    }
    for (stmt, root) in &body.outputs {
        let (e, _) = em.expr(*root);
        let _ = writeln!(out, "{pad}{}", stmt.replacen("{}", &e, 1));
    }
    if let Some(t) = &body.tail {
        let _ = writeln!(out, "{pad}{t}");
    }
    out
}
