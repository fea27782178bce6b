//! Re-evaluating a graph over any [`RuleScalar`]: `f64` (the numeric interpreter used by the
//! checks and tests), [`Sym`](super::Sym) (copying), or [`SymDual`](super::SymDual)
//! (forward-mode differentiation of already built expressions).

use super::node::{Node, NodeId, Var};
use super::sym::Ctx;
use crane_math::rules::RuleScalar;

/// Evaluates `roots` of the graph in `ctx` with leaves given by `leaf`; the scalar's own
/// operations (and so, for duals, the rules of `rules.rs`) are applied node by node.
///
/// `ctx` is only borrowed while a node is read, so `T`'s operations may add nodes to it.
pub fn map<T: RuleScalar>(ctx: &Ctx, roots: &[NodeId], mut leaf: impl FnMut(Var) -> T) -> Vec<T> {
    let needed = ctx.borrow().reachable(roots);
    let mut vals: Vec<Option<T>> = vec![None; needed.len()];
    for id in 0..needed.len() {
        if !needed[id] {
            continue;
        }
        let node = ctx.borrow().node(id as NodeId);
        let get = |i: NodeId| vals[i as usize].clone().expect("children precede parents");
        let v = match node {
            Node::Const(bits) => T::constant(f64::from_bits(bits)),
            Node::Var(v) => leaf(v),
            Node::Add(a, b) => get(a).add(&get(b)),
            Node::Sub(a, b) => get(a).sub(&get(b)),
            Node::Mul(a, b) => get(a).mul(&get(b)),
            Node::Div(a, b) => get(a).div(&get(b)),
            Node::Neg(a) => get(a).neg(),
            Node::Powi(a, n) => get(a).powi(n),
            Node::Func(f, a) => get(a).apply(f),
            Node::Signum(a) => get(a).signum(),
        };
        vals[id] = Some(v);
    }
    roots
        .iter()
        .map(|&r| vals[r as usize].clone().expect("root evaluated"))
        .collect()
}

/// Numeric values of the leaves, for the interpreter.
#[derive(Clone, Debug, Default)]
pub struct Point {
    /// Parameter values, in declaration order.
    pub params: Vec<f64>,
    /// Coordinates `q`.
    pub q: Vec<f64>,
    /// Velocities `q'`.
    pub qd: Vec<f64>,
    /// Inputs `u`.
    pub u: Vec<f64>,
}

impl Point {
    /// The value of leaf `v`.
    pub fn get(&self, v: Var) -> f64 {
        match v {
            Var::Param(i) => self.params[i],
            Var::Coord(i) => self.q[i],
            Var::Vel(i) => self.qd[i],
            Var::Input(i) => self.u[i],
        }
    }
}

/// Evaluates `roots` numerically at `point`.
pub fn eval(ctx: &Ctx, roots: &[NodeId], point: &Point) -> Vec<f64> {
    map::<f64>(ctx, roots, |v| point.get(v))
}
