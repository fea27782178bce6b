//! The shared context of the emitters: one model, one derivation, and how a function body's
//! leaves and checks are chosen.

use super::function::{render, Body, Guard, Output, Scalar, Write};
use super::{lit, names};
use crate::derive::Dynamics;
use crate::ir::{NodeId, Sym, Var};
use crate::parse::ast::Model;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// Where the leaves of a function come from.
#[derive(Clone, Copy)]
pub enum Leaves {
    /// `q` (and `qd`) arrays.
    Coordinates,
    /// The interleaved state `x` (and `u`).
    State,
    /// `q` (and `qd`) arrays of the generic scalar `T`; parameters converted by `T::from`.
    Generic,
}

/// An argument array of a generated function.
#[derive(Clone, Copy)]
pub enum Arg {
    /// `q: &[f64; NQ]`.
    Q,
    /// `qd: &[f64; NQ]`.
    Qd,
    /// `x: &[f64; NX]`.
    X,
    /// `u: &[f64; NU]`.
    U,
}

/// How a body is checked.
#[derive(Clone, Copy)]
pub enum Check {
    /// Not at all (the generic-scalar path).
    Nothing,
    /// These argument arrays finite, the outputs finite and, for the quantities that solve
    /// with M, the LDL' pivots they depend on finite and positive; the body returns
    /// `Result<(), DynamicsError>`.
    Finite {
        /// The argument arrays checked first.
        args: &'static [Arg],
        /// What the pivots of M mean to the body.
        pivots: Pivots,
    },
}

/// Whether a checked body tests the LDL' pivots of M.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Pivots {
    /// The Lagrangian terms: a pivot that happens to be an output (`d1 = m11`) is only an
    /// output here.
    Ignore,
    /// Quantities that solve `M q'' = r`: each pivot they depend on is tested.
    Check,
}

/// What a body ends with.
#[derive(Clone, Copy)]
pub enum Tail {
    /// `Ok(())`: the checked cores, which write through sinks.
    Ok,
    /// `out`: the generic functions, which return the array they filled.
    Out,
}

/// How to render one body.
#[derive(Clone, Copy)]
pub struct Spec {
    /// Where the leaves come from.
    pub leaves: Leaves,
    /// What is checked.
    pub check: Check,
    /// The final expression.
    pub tail: Tail,
}

/// One model and one of its derivations.
pub struct Ctx<'a> {
    pub model: &'a Model,
    pub dy: &'a Dynamics<'a>,
}

impl Ctx<'_> {
    pub fn id(&self, s: &Sym) -> NodeId {
        s.id(self.dy.ctx)
    }

    /// The statements computing `outputs` as `spec` says.
    pub fn body(&self, spec: Spec, outputs: Vec<Output>) -> TokenStream {
        let model = self.model;
        let leaves = spec.leaves;
        let field = |i: usize| format_ident!("{}", names::field(&model.params[i].name));
        let leaf = move |v: Var| match (v, leaves) {
            (Var::Param(i), Leaves::Generic) => {
                let f = field(i);
                quote!(T::from(p.#f))
            }
            (Var::Param(i), _) => {
                let f = field(i);
                quote!(p.#f)
            }
            (Var::Coord(i), Leaves::Coordinates | Leaves::Generic) => element("q", i),
            (Var::Vel(i), Leaves::Coordinates | Leaves::Generic) => element("qd", i),
            (Var::Coord(i), Leaves::State) => element("x", 2 * i),
            (Var::Vel(i), Leaves::State) => element("x", 2 * i + 1),
            (Var::Input(i), _) => element("u", i),
        };
        let leaf_name = move |v: Var| format_ident!("{}", names::leaf_name(model, v));
        let graph = self.dy.ctx.borrow();
        let guard = match spec.check {
            Check::Nothing => Guard::Unchecked,
            Check::Finite { args, pivots } => {
                // Only check the pivots this function actually depends on.
                let roots: Vec<NodeId> = outputs.iter().map(|o| o.root).collect();
                let needed = graph.reachable(&roots);
                let pivots = (self.dy.ldl.d.iter().enumerate())
                    .filter(|_| pivots == Pivots::Check)
                    .filter(|(_, d)| d.as_const().is_none())
                    .map(|(j, d)| (j, self.id(d)))
                    .filter(|&(_, id)| needed.get(id as usize).copied().unwrap_or(false))
                    .collect();
                let (nq, nu) = (self.dy.nq, self.dy.nu);
                let finite = args
                    .iter()
                    .flat_map(|a| {
                        let (name, n) = match a {
                            Arg::Q => ("q", nq),
                            Arg::Qd => ("qd", nq),
                            Arg::X => ("x", 2 * nq),
                            Arg::U => ("u", nu),
                        };
                        (0..n).map(move |i| element(name, i))
                    })
                    .collect();
                Guard::Checked { finite, pivots }
            }
        };
        render(
            &graph,
            &Body {
                leaf: &leaf,
                leaf_name: &leaf_name,
                outputs,
                guard,
                tail: Some(match spec.tail {
                    Tail::Ok => quote!(Ok(())),
                    Tail::Out => quote!(out),
                }),
                scalar: match spec.leaves {
                    Leaves::Generic => Scalar::Generic,
                    Leaves::Coordinates | Leaves::State => Scalar::F64,
                },
            },
        )
    }

    /// The non-zero entries of `v`, written as `sink(i, value);`.
    pub fn vector(&self, sink: &str, v: &[Sym], what: &'static str) -> Vec<Output> {
        self.entries(
            v.iter()
                .enumerate()
                .map(|(i, s)| (Write::call(sink, &[i]), s)),
            what,
        )
    }

    /// The non-zero entries of `m`, written as `sink(i, j, value);`.
    pub fn matrix(&self, sink: &str, m: &[Vec<Sym>], what: &'static str) -> Vec<Output> {
        let cells = m.iter().enumerate().flat_map(|(i, row)| {
            row.iter()
                .enumerate()
                .map(move |(j, s)| (Write::call(sink, &[i, j]), s))
        });
        self.entries(cells, what)
    }

    /// The non-zero entries of `m`, each written as given.
    pub fn entries<'s, 'g: 's>(
        &self,
        cells: impl Iterator<Item = (Write, &'s Sym<'g>)>,
        what: &'static str,
    ) -> Vec<Output> {
        cells
            .filter(|(_, s)| !s.is_zero())
            .map(|(write, s)| Output {
                write,
                root: self.id(s),
                what,
            })
            .collect()
    }
}

/// `name[i]`, an element of an argument array.
pub fn element(name: &str, i: usize) -> TokenStream {
    let (name, i) = (format_ident!("{}", name), lit::index(i));
    quote!(#name[#i])
}
