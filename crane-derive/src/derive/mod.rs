//! From the resolved model to symbolic dynamics: `M`, `C q'`, `G`, `d`, `S`, the unrolled
//! LDL' solve of `M q'' = S u - h` (`h = C q' + G + d`, paper eq. 1), `f`, `g`, `x'`, and
//! the Jacobians `A = d(f + g u)/dx`, `B = g` (paper eqs. 18-19).
//!
//! Everything is a node of one hash-consed graph, so the functions emitted from it share
//! every common subexpression. `M` is never inverted symbolically.

pub mod christoffel;
pub mod energy;
pub mod jacobian;
pub mod ldl;
pub mod lower;
pub mod points;

#[cfg(test)]
mod tests;

use crate::ir::{map, Ctx, Sym, SymDual, Var};
use crate::parse::ast::{Coriolis, Entry, Gravity, Model};
use christoffel::MassDerivatives;
use crane_math::rules::RuleScalar;
use ldl::Ldl;
use lower::lower;

/// The symbolic dynamics of a model.
pub struct Dynamics<'g> {
    /// The graph every expression lives in.
    pub ctx: &'g Ctx,
    /// Number of coordinates.
    pub nq: usize,
    /// Number of inputs.
    pub nu: usize,
    /// The velocities `q'` (leaves).
    pub qd: Vec<Sym<'g>>,
    /// `M(q)`, full and symmetric.
    pub mass: Vec<Vec<Sym<'g>>>,
    /// `dM/dq_k`.
    pub dm: MassDerivatives<'g>,
    /// The explicit Coriolis matrix, when the model gives one.
    pub coriolis: Option<Vec<Vec<Sym<'g>>>>,
    /// The Christoffel `C q'` of `M` (used when Coriolis is derived; checked otherwise).
    pub christoffel_cqd: Vec<Sym<'g>>,
    /// `C q'` as the model defines it.
    pub cqd: Vec<Sym<'g>>,
    /// `G(q)` as the model defines it.
    pub gravity: Vec<Sym<'g>>,
    /// `dV/dq`, when a potential is declared.
    pub potential_gradient: Option<Vec<Sym<'g>>>,
    /// `V(q)`, when declared (or derived from the bodies).
    pub potential: Option<Sym<'g>>,
    /// `d(q, q')`.
    pub dissipation: Vec<Sym<'g>>,
    /// `S` (`nq x nu`, entries 0 or 1).
    pub input_map: Vec<Vec<f64>>,
    /// `M = L D L'`.
    pub ldl: Ldl<Sym<'g>>,
    /// `f(x)` (interleaved).
    pub f: Vec<Sym<'g>>,
    /// `g(x)` (`nx x nu`), also `B`.
    pub g: Vec<Vec<Sym<'g>>>,
    /// `x' = f + g u`, computed with one solve of `S u - h`.
    pub xdot: Vec<Sym<'g>>,
    /// `A = d(f + g u)/dx`.
    pub a: Vec<Vec<Sym<'g>>>,
    /// The named points `r_i(q)` ([`Model::points`]), world frame.
    pub points: Vec<[Sym<'g>; 3]>,
    /// Their Jacobians: `point_jacobian[i][a][j] = d r_{i,a} / d q_j`.
    pub point_jacobian: Vec<[Vec<Sym<'g>>; 3]>,
}

fn interleave<'g>(qd: &[Sym<'g>], qdd: &[Sym<'g>]) -> Vec<Sym<'g>> {
    qd.iter().zip(qdd).flat_map(|(v, a)| [*v, *a]).collect()
}

/// Which of two equal forms of `C q'` the dynamics use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CoriolisForm {
    /// As the model declares it (explicit entries, or Christoffel when derived).
    Declared,
    /// The Christoffel `C q'` of the inertia, even when explicit entries are given (they
    /// must have been checked equal to it).
    Christoffel,
}

/// Builds the symbolic dynamics of `model` in `ctx`, with `C q'` as declared.
pub fn derive<'g>(ctx: &'g Ctx, model: &Model) -> Dynamics<'g> {
    derive_with(ctx, model, CoriolisForm::Declared)
}

impl Dynamics<'_> {
    /// Number of operations of the linearization (`x'`, `A`, `B`): what the emitted
    /// `linearize` computes.
    pub fn linearize_cost(&self) -> usize {
        let roots: Vec<_> = self
            .xdot
            .iter()
            .chain(self.a.iter().flatten())
            .chain(self.g.iter().flatten())
            .map(|s| s.id(self.ctx))
            .collect();
        self.ctx.borrow().operations(&roots)
    }

    /// Number of operations of `x'` alone.
    pub fn xdot_cost(&self) -> usize {
        let roots: Vec<_> = self.xdot.iter().map(|s| s.id(self.ctx)).collect();
        self.ctx.borrow().operations(&roots)
    }
}

/// Builds the symbolic dynamics of `model` in `ctx`, with `C q'` in the given form.
///
/// The derivation never refuses a model: what it shows to be wrong (an inertia that depends
/// on the velocities, a singular constant pivot, ...) is for [`crate::check::exact`] to
/// report; gravity to be derived from a potential that is not declared is taken as zero.
pub fn derive_with<'g>(ctx: &'g Ctx, model: &Model, form: CoriolisForm) -> Dynamics<'g> {
    let nq = model.coordinates.len();
    let nu = model.inputs.len();
    let leaf = &mut |v: Var| Sym::var(ctx, v);
    let qd: Vec<Sym> = (0..nq).map(|i| Sym::var(ctx, Var::Vel(i))).collect();

    // Inertia: explicit entries or d2T/dq'dq' of the bodies' kinetic energy.
    let mut body_potential = None;
    let mass = if let Some(energy) = &model.energy {
        let (t, v) = energy::energies(ctx, energy, nq);
        body_potential = Some(v);
        energy::hessian_in_velocities(ctx, t, nq)
    } else {
        let mut m = vec![vec![Sym::Const(0.0); nq]; nq];
        for e in &model.inertia {
            let s = lower(&e.expr, leaf);
            m[e.row][e.col] = s;
            m[e.col][e.row] = s;
        }
        m
    };
    let dm = christoffel::mass_derivatives(ctx, &mass);
    let christoffel_cqd = christoffel::christoffel_cqd(&dm, &qd);

    let matrix = |entries: &[Entry], cols: usize, leaf: &mut dyn FnMut(Var) -> Sym<'g>| {
        let mut c = vec![vec![Sym::Const(0.0); cols]; nq];
        for e in entries {
            c[e.row][e.col] = lower(&e.expr, &mut |v| leaf(v));
        }
        c
    };
    let coriolis = match &model.coriolis {
        Coriolis::Derive => None,
        Coriolis::Explicit(entries) => Some(matrix(entries, nq, leaf)),
    };
    let cqd = match &coriolis {
        _ if form == CoriolisForm::Christoffel => christoffel_cqd.clone(),
        None => christoffel_cqd.clone(),
        Some(c) => c
            .iter()
            .map(|row| {
                row.iter()
                    .zip(&qd)
                    .fold(Sym::Const(0.0), |s, (c, v)| s.add(&c.mul(v)))
            })
            .collect(),
    };

    let potential = match (&model.potential, body_potential) {
        (Some(p), Some(b)) => Some(lower(p, leaf).add(&b)),
        (Some(p), None) => Some(lower(p, leaf)),
        (None, b) => b,
    };
    let potential_gradient = potential.map(|v| {
        let d = map(ctx, &[v.id(ctx)], |x| match x {
            Var::Coord(i) => SymDual::seed(Sym::var(ctx, x), i),
            _ => SymDual::constant_sym(Sym::var(ctx, x)),
        });
        (0..nq).map(|i| d[0].tangent(i)).collect::<Vec<_>>()
    });
    let gravity = match (&model.gravity, &potential_gradient) {
        (Gravity::Explicit(entries), _) => {
            matrix(entries, 1, leaf).into_iter().map(|r| r[0]).collect()
        }
        (Gravity::FromPotential, Some(g)) => g.clone(),
        (Gravity::FromPotential, None) => vec![Sym::Const(0.0); nq],
    };
    let dissipation: Vec<Sym> = model
        .dissipation
        .iter()
        .map(|d| d.as_ref().map_or(Sym::Const(0.0), |e| lower(e, leaf)))
        .collect();

    let mut input_map = vec![vec![0.0; nu]; nq];
    for (j, input) in model.inputs.iter().enumerate() {
        input_map[input.drives][j] = 1.0;
    }
    let h: Vec<Sym> = (0..nq)
        .map(|i| cqd[i].add(&gravity[i]).add(&dissipation[i]))
        .collect();

    let ldl = ldl::factor(&mass);
    let u: Vec<Sym> = (0..nu).map(|j| Sym::var(ctx, Var::Input(j))).collect();
    let su = |i: usize| {
        (0..nu).fold(Sym::Const(0.0), |s, j| {
            s.add(&Sym::Const(input_map[i][j]).mul(&u[j]))
        })
    };
    let rhs: Vec<Sym> = (0..nq).map(|i| su(i).sub(&h[i])).collect();
    let qdd = ldl::solve(&ldl, &rhs);
    let xdot = interleave(&qd, &qdd);
    let neg_h: Vec<Sym> = h.iter().map(Sym::neg).collect();
    let f = interleave(&qd, &ldl::solve(&ldl, &neg_h));
    let mut g = vec![vec![Sym::Const(0.0); nu]; 2 * nq];
    for j in 0..nu {
        let col: Vec<Sym> = (0..nq).map(|i| Sym::Const(input_map[i][j])).collect();
        for (i, v) in ldl::solve(&ldl, &col).into_iter().enumerate() {
            g[2 * i + 1][j] = v;
        }
    }
    let a = jacobian::state_jacobian(ctx, &mass, &h, &ldl, &qdd);
    let points: Vec<[Sym; 3]> = model
        .points
        .iter()
        .map(|p| points::world_position(ctx, p))
        .collect();
    let point_jacobian = points
        .iter()
        .map(|r| points::position_jacobian(ctx, r, nq))
        .collect();

    Dynamics {
        ctx,
        nq,
        nu,
        qd,
        mass,
        dm,
        coriolis,
        christoffel_cqd,
        cqd,
        gravity,
        potential_gradient,
        potential,
        dissipation,
        input_map,
        ldl,
        f,
        g,
        xdot,
        a,
        points,
        point_jacobian,
    }
}
