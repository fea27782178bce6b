//! The hash-consed expression DAG and its simplifying constructors.
//!
//! Every constructor first folds constants and applies local algebraic identities
//! (`x*0 = 0`, `x*1 = x`, `x+0 = x`, `--x = x`, `x-x = 0`, `(x+y)-y = x`, `(x-y)+y = x`,
//! `x*x = x^2`, `(x^m)^n = x^(mn)`, ...),
//! then orders commutative operands by id and looks the node up, so structurally equal
//! expressions get the same id and are computed once in the emitted code.
//!
//! The identities assume finite values (`x*0 = 0` is false for `x = inf`); the generated code
//! rejects non-finite inputs before evaluating anything.

use super::node::{const_bits, Node, NodeId, Var};
use crate::parse::ast::Func;
use std::collections::HashMap;

/// A hash-consed expression graph.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    index: HashMap<Node, NodeId>,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    #[cfg(test)]
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// The node with id `id`.
    pub fn node(&self, id: NodeId) -> Node {
        self.nodes[id as usize]
    }

    /// The value of `id` if it is a constant.
    pub fn as_const(&self, id: NodeId) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    fn intern(&mut self, node: Node) -> NodeId {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let id = self.nodes.len() as NodeId;
        self.nodes.push(node);
        self.index.insert(node, id);
        id
    }

    /// The constant `c`.
    pub fn constant(&mut self, c: f64) -> NodeId {
        self.intern(Node::Const(const_bits(c)))
    }

    /// The leaf `v`.
    pub fn var(&mut self, v: Var) -> NodeId {
        self.intern(Node::Var(v))
    }

    /// `a + b`.
    pub fn add(&mut self, a: NodeId, b: NodeId) -> NodeId {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x + y),
            (Some(0.0), _) => return b,
            (_, Some(0.0)) => return a,
            _ => {}
        }
        if a == b {
            let two = self.constant(2.0);
            return self.mul(two, a);
        }
        if let Node::Neg(c) = self.node(b) {
            return self.sub(a, c);
        }
        if let Node::Neg(c) = self.node(a) {
            return self.sub(b, c);
        }
        // Cancellation: (x - y) + y = x.
        for (s, other) in [(a, b), (b, a)] {
            if let Node::Sub(x, y) = self.node(s) {
                if y == other {
                    return x;
                }
            }
        }
        let (a, b) = (a.min(b), a.max(b));
        self.intern(Node::Add(a, b))
    }

    /// `a - b`.
    pub fn sub(&mut self, a: NodeId, b: NodeId) -> NodeId {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x - y),
            (Some(0.0), _) => return self.neg(b),
            (_, Some(0.0)) => return a,
            _ => {}
        }
        if a == b {
            return self.constant(0.0);
        }
        if let Node::Neg(c) = self.node(b) {
            return self.add(a, c);
        }
        if let Node::Neg(c) = self.node(a) {
            // -c - b = -(c + b)
            let s = self.add(c, b);
            return self.neg(s);
        }
        // Cancellation: (x + y) - y = x, (x + y) - x = y, x - (x - y) = y.
        if let Node::Add(x, y) = self.node(a) {
            if y == b {
                return x;
            }
            if x == b {
                return y;
            }
        }
        if let Node::Sub(x, y) = self.node(b) {
            if x == a {
                return y;
            }
        }
        self.intern(Node::Sub(a, b))
    }

    /// `a * b`.
    pub fn mul(&mut self, a: NodeId, b: NodeId) -> NodeId {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x * y),
            (Some(0.0), _) | (_, Some(0.0)) => return self.constant(0.0),
            (Some(1.0), _) => return b,
            (_, Some(1.0)) => return a,
            (Some(-1.0), _) => return self.neg(b),
            (_, Some(-1.0)) => return self.neg(a),
            _ => {}
        }
        if let Node::Neg(c) = self.node(a) {
            let p = self.mul(c, b);
            return self.neg(p);
        }
        if let Node::Neg(c) = self.node(b) {
            let p = self.mul(a, c);
            return self.neg(p);
        }
        if a == b {
            return self.powi(a, 2);
        }
        // Constants move outwards: x (c y) = c (x y), so `2 x y` is one node however built.
        if self.as_const(a).is_none() && self.as_const(b).is_none() {
            for (x, other) in [(a, b), (b, a)] {
                if let Node::Mul(l, r) = self.node(other) {
                    let (k, y) = match (self.as_const(l), self.as_const(r)) {
                        (Some(_), _) => (l, r),
                        (_, Some(_)) => (r, l),
                        _ => continue,
                    };
                    let xy = self.mul(x, y);
                    return self.mul(k, xy);
                }
            }
        }
        // Powers of one base merge: x^m x^n = x^(m+n).
        let (base_a, exp_a) = self.base_exp(a);
        let (base_b, exp_b) = self.base_exp(b);
        if base_a == base_b && self.as_const(base_a).is_none() {
            return self.powi(base_a, exp_a + exp_b);
        }
        // Constants collect on the left: c1 (c2 x) = (c1 c2) x.
        let (c, x) = match (self.as_const(a), self.as_const(b)) {
            (Some(c), _) => (Some(c), b),
            (_, Some(c)) => (Some(c), a),
            _ => (None, a),
        };
        if let Some(c1) = c {
            if let Node::Mul(l, r) = self.node(x) {
                let inner = match (self.as_const(l), self.as_const(r)) {
                    (Some(c2), _) => Some((c2, r)),
                    (_, Some(c2)) => Some((c2, l)),
                    _ => None,
                };
                if let Some((c2, rest)) = inner {
                    let k = self.constant(c1 * c2);
                    return self.mul(k, rest);
                }
            }
        }
        let (a, b) = (a.min(b), a.max(b));
        self.intern(Node::Mul(a, b))
    }

    fn base_exp(&self, id: NodeId) -> (NodeId, i32) {
        match self.node(id) {
            Node::Powi(x, n) => (x, n),
            _ => (id, 1),
        }
    }

    /// `a / b`.
    pub fn div(&mut self, a: NodeId, b: NodeId) -> NodeId {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x / y),
            (Some(0.0), _) => return self.constant(0.0),
            (_, Some(1.0)) => return a,
            (_, Some(-1.0)) => return self.neg(a),
            // A multiplication is several times cheaper than a division.
            (_, Some(y)) if y != 0.0 => {
                let r = self.constant(1.0 / y);
                return self.mul(r, a);
            }
            _ => {}
        }
        if a == b {
            return self.constant(1.0);
        }
        if let Node::Neg(c) = self.node(a) {
            let q = self.div(c, b);
            return self.neg(q);
        }
        if let Node::Neg(c) = self.node(b) {
            let q = self.div(a, c);
            return self.neg(q);
        }
        self.intern(Node::Div(a, b))
    }

    /// `-a`.
    pub fn neg(&mut self, a: NodeId) -> NodeId {
        if let Some(x) = self.as_const(a) {
            return self.constant(-x);
        }
        match self.node(a) {
            Node::Neg(x) => x,
            Node::Sub(x, y) => self.sub(y, x),
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// `a^n` for an integer `n`.
    pub fn powi(&mut self, a: NodeId, n: i32) -> NodeId {
        if n == 0 {
            return self.constant(1.0);
        }
        if n == 1 {
            return a;
        }
        if let Some(x) = self.as_const(a) {
            return self.constant(x.powi(n));
        }
        match self.node(a) {
            Node::Powi(x, m) => self.powi(x, m * n),
            Node::Neg(x) => {
                let p = self.powi(x, n);
                if n % 2 == 0 {
                    p
                } else {
                    self.neg(p)
                }
            }
            _ => self.intern(Node::Powi(a, n)),
        }
    }

    /// `f(a)`.
    pub fn func(&mut self, f: Func, a: NodeId) -> NodeId {
        if let Some(x) = self.as_const(a) {
            return self.constant(f.eval(x));
        }
        // Parity moves signs out, so sin(-x) and sin(x) share one evaluation.
        if let Node::Neg(x) = self.node(a) {
            match f {
                Func::Sin | Func::Tan => {
                    let v = self.func(f, x);
                    return self.neg(v);
                }
                Func::Cos | Func::Abs => return self.func(f, x),
                _ => {}
            }
        }
        self.intern(Node::Func(f, a))
    }

    /// `signum(a)`, 0 at 0.
    pub fn signum(&mut self, a: NodeId) -> NodeId {
        if let Some(x) = self.as_const(a) {
            return self.constant(if x == 0.0 { 0.0 } else { x.signum() });
        }
        if let Node::Neg(x) = self.node(a) {
            let s = self.signum(x);
            return self.neg(s);
        }
        self.intern(Node::Signum(a))
    }

    /// Marks every node reachable from `roots`; `result[id]` is true when `id` is needed.
    pub fn reachable(&self, roots: &[NodeId]) -> Vec<bool> {
        let top = roots.iter().copied().max().map_or(0, |m| m as usize + 1);
        let mut needed = vec![false; top];
        for &r in roots {
            needed[r as usize] = true;
        }
        for id in (0..top).rev() {
            if needed[id] {
                for c in self.nodes[id].children() {
                    needed[c as usize] = true;
                }
            }
        }
        needed
    }

    /// Number of arithmetic nodes (not leaves or constants) needed for `roots`: the cost of
    /// the straight-line code computing them.
    pub fn operations(&self, roots: &[NodeId]) -> usize {
        self.reachable(roots)
            .iter()
            .enumerate()
            .filter(|&(id, &n)| n && !matches!(self.nodes[id], Node::Var(_) | Node::Const(_)))
            .count()
    }

    /// Whether any of `roots` depends on a leaf for which `pred` holds.
    pub fn depends_on(&self, roots: &[NodeId], pred: impl Fn(Var) -> bool) -> bool {
        self.reachable(roots)
            .iter()
            .enumerate()
            .any(|(id, &n)| n && matches!(self.nodes[id], Node::Var(v) if pred(v)))
    }
}
