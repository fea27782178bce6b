//! Symbolic IR: a hash-consed expression DAG ([`Graph`]), number-like handles into it
//! ([`Sym`]), forward-mode duals over them ([`SymDual`]) and re-evaluation ([`map`], [`eval()`]).

mod dual;
mod eval;
mod graph;
mod node;
mod sym;

pub use dual::SymDual;
pub use eval::{eval, map, Point};
pub use graph::Graph;
pub use node::{Node, NodeId, Var};
pub use sym::{Ctx, Sym};

#[cfg(test)]
mod tests;
