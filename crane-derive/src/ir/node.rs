//! The vocabulary of the expression graph: leaves, node kinds and node handles.

use crate::parse::ast::Func;

/// Index of a node in its [`Graph`](super::Graph). Children always have smaller ids than
/// their parents, so id order is a topological order.
pub type NodeId = u32;

/// A leaf of the graph: a run-time input of the generated code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    /// Parameter `i` of the model.
    Param(usize),
    /// Coordinate `q_i`.
    Coord(usize),
    /// Velocity `q_i'`.
    Vel(usize),
    /// Input `u_i`.
    Input(usize),
}

/// One node of the graph. Commutative operands are stored in ascending id order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant, as the bits of a finite or non-finite `f64` (`-0.0` normalised to `0.0`).
    Const(u64),
    /// A leaf.
    Var(Var),
    /// `a + b`, `a <= b`.
    Add(NodeId, NodeId),
    /// `a - b`.
    Sub(NodeId, NodeId),
    /// `a * b`, `a <= b`.
    Mul(NodeId, NodeId),
    /// `a / b`.
    Div(NodeId, NodeId),
    /// `-a`.
    Neg(NodeId),
    /// `a^n`.
    Powi(NodeId, i32),
    /// `f(a)`.
    Func(Func, NodeId),
    /// `signum(a)` (0 at 0), the derivative of `abs`.
    Signum(NodeId),
}

impl Node {
    /// The node's children, in order.
    pub fn children(&self) -> impl Iterator<Item = NodeId> {
        let (a, b) = match *self {
            Node::Const(_) | Node::Var(_) => (None, None),
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) => {
                (Some(a), Some(b))
            }
            Node::Neg(a) | Node::Powi(a, _) | Node::Func(_, a) | Node::Signum(a) => (Some(a), None),
        };
        a.into_iter().chain(b)
    }
}

/// The bits stored for a constant.
pub fn const_bits(c: f64) -> u64 {
    if c == 0.0 {
        0.0f64.to_bits()
    } else {
        c.to_bits()
    }
}
