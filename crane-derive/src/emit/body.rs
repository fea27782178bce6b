//! The shared context of the emitters: one model, one derivation, and how a function body's
//! leaves and checks are chosen.

use super::function::{render, Body, Guard, Output, Scalar};
use super::names;
use crate::derive::Dynamics;
use crate::ir::{NodeId, Sym, Var};
use crate::parse::ast::Model;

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

/// How to render one body.
#[derive(Clone, Copy)]
pub struct Spec<'a> {
    /// Where the leaves come from.
    pub leaves: Leaves,
    /// What is checked.
    pub check: Check,
    /// The final statement, if any.
    pub tail: Option<&'a str>,
}

/// Indentation of a body inside `impl X { fn ... { } }`.
const INDENT: usize = 8;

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
    pub fn body(&self, spec: Spec, outputs: Vec<Output>) -> String {
        let model = self.model;
        let leaves = spec.leaves;
        let leaf = move |v: Var| match (v, leaves) {
            (Var::Param(i), Leaves::Generic) => {
                format!("T::from(p.{})", names::field(&model.params[i].name))
            }
            (Var::Param(i), _) => format!("p.{}", names::field(&model.params[i].name)),
            (Var::Coord(i), Leaves::Coordinates | Leaves::Generic) => format!("q[{i}]"),
            (Var::Vel(i), Leaves::Coordinates | Leaves::Generic) => format!("qd[{i}]"),
            (Var::Coord(i), Leaves::State) => format!("x[{}]", 2 * i),
            (Var::Vel(i), Leaves::State) => format!("x[{}]", 2 * i + 1),
            (Var::Input(i), _) => format!("u[{i}]"),
        };
        let leaf_name = move |v: Var| names::leaf_name(model, v);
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
                        (0..n).map(move |i| format!("{name}[{i}]"))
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
                tail: spec.tail.map(str::to_string),
                scalar: match spec.leaves {
                    Leaves::Generic => Scalar::Generic,
                    Leaves::Coordinates | Leaves::State => Scalar::F64,
                },
            },
            INDENT,
        )
    }

    /// The non-zero entries of `v`, written as `sink(i, value);`.
    pub fn vector(&self, sink: &str, v: &[Sym], what: &'static str) -> Vec<Output> {
        self.entries(
            v.iter()
                .enumerate()
                .map(|(i, s)| (format!("{sink}({i}, {{}});"), s)),
            what,
        )
    }

    /// The non-zero entries of `m`, written as `sink(i, j, value);`.
    pub fn matrix(&self, sink: &str, m: &[Vec<Sym>], what: &'static str) -> Vec<Output> {
        let cells = m.iter().enumerate().flat_map(|(i, row)| {
            row.iter()
                .enumerate()
                .map(move |(j, s)| (format!("{sink}({i}, {j}, {{}});"), s))
        });
        self.entries(cells, what)
    }

    /// The non-zero entries of `m`, written with the statement templates given.
    pub fn entries<'s, 'g: 's>(
        &self,
        cells: impl Iterator<Item = (String, &'s Sym<'g>)>,
        what: &'static str,
    ) -> Vec<Output> {
        cells
            .filter(|(_, s)| !s.is_zero())
            .map(|(stmt, s)| Output {
                stmt,
                root: self.id(s),
                what,
            })
            .collect()
    }
}
