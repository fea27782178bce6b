//! [`Sym`]: a handle to a graph node that behaves like a number.
//!
//! `Sym` implements [`RuleScalar`], so the derivative rules of `rules.rs` (and every generic
//! numeric routine of the back end, e.g. the LDL' solve) run unchanged on symbolic values.

use super::graph::Graph;
use super::node::{NodeId, Var};
use crate::parse::ast::Func;
use crane_math::rules::RuleScalar;
use std::cell::RefCell;

/// The graph under construction, shared by all handles into it.
pub type Ctx = RefCell<Graph>;

/// A symbolic scalar: either a constant not yet placed in any graph, or a node of `Ctx`.
#[derive(Clone, Copy, Debug)]
pub enum Sym<'g> {
    /// A constant (made by [`RuleScalar::constant`], which has no graph at hand).
    Const(f64),
    /// A node.
    Node(&'g Ctx, NodeId),
}

impl<'g> Sym<'g> {
    /// The leaf `v` of `ctx`.
    pub fn var(ctx: &'g Ctx, v: Var) -> Self {
        let id = ctx.borrow_mut().var(v);
        Sym::Node(ctx, id)
    }

    /// The node id of this value in `ctx` (placing a constant in the graph if needed).
    pub fn id(&self, ctx: &Ctx) -> NodeId {
        match *self {
            Sym::Const(c) => ctx.borrow_mut().constant(c),
            Sym::Node(_, id) => id,
        }
    }

    /// The value, if it is a constant.
    pub fn as_const(&self) -> Option<f64> {
        match *self {
            Sym::Const(c) => Some(c),
            Sym::Node(ctx, id) => ctx.borrow().as_const(id),
        }
    }

    /// Whether the value is the constant zero (structurally).
    pub fn is_zero(&self) -> bool {
        self.as_const() == Some(0.0)
    }

    #[cfg(test)]
    /// Whether two values are the same node (or equal constants).
    pub fn same(&self, other: &Self) -> bool {
        match (self.as_const(), other.as_const()) {
            (Some(a), Some(b)) => a == b,
            (None, None) => matches!((self, other), (Sym::Node(_, a), Sym::Node(_, b)) if a == b),
            _ => false,
        }
    }

    fn binary(
        &self,
        rhs: &Self,
        fold: impl Fn(f64, f64) -> f64,
        build: impl Fn(&mut Graph, NodeId, NodeId) -> NodeId,
    ) -> Self {
        let ctx = match (self, rhs) {
            (Sym::Const(a), Sym::Const(b)) => return Sym::Const(fold(*a, *b)),
            (Sym::Node(c, _), _) | (_, Sym::Node(c, _)) => *c,
        };
        let (a, b) = (self.id(ctx), rhs.id(ctx));
        let id = build(&mut ctx.borrow_mut(), a, b);
        Sym::Node(ctx, id)
    }

    fn unary(
        &self,
        fold: impl Fn(f64) -> f64,
        build: impl Fn(&mut Graph, NodeId) -> NodeId,
    ) -> Self {
        match *self {
            Sym::Const(a) => Sym::Const(fold(a)),
            Sym::Node(ctx, a) => {
                let id = build(&mut ctx.borrow_mut(), a);
                Sym::Node(ctx, id)
            }
        }
    }
}

impl RuleScalar for Sym<'_> {
    fn constant(c: f64) -> Self {
        Sym::Const(c)
    }
    fn add(&self, rhs: &Self) -> Self {
        self.binary(rhs, |a, b| a + b, Graph::add)
    }
    fn sub(&self, rhs: &Self) -> Self {
        self.binary(rhs, |a, b| a - b, Graph::sub)
    }
    fn mul(&self, rhs: &Self) -> Self {
        self.binary(rhs, |a, b| a * b, Graph::mul)
    }
    fn div(&self, rhs: &Self) -> Self {
        self.binary(rhs, |a, b| a / b, Graph::div)
    }
    fn neg(&self) -> Self {
        self.unary(|a| -a, Graph::neg)
    }
    fn apply(&self, f: Func) -> Self {
        self.unary(|a| f.eval(a), |g, a| g.func(f, a))
    }
    fn powi(&self, n: i32) -> Self {
        self.unary(|a| a.powi(n), |g, a| g.powi(a, n))
    }
    fn signum(&self) -> Self {
        self.unary(|a| a.signum_or_zero(), Graph::signum)
    }
}

trait SignumOrZero {
    fn signum_or_zero(self) -> f64;
}

impl SignumOrZero for f64 {
    fn signum_or_zero(self) -> f64 {
        if self == 0.0 {
            0.0
        } else {
            self.signum()
        }
    }
}
