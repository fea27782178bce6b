//! The state Jacobian `A = d(f + g u)/dx` by forward-mode duals, through the solve.
//!
//! For the accelerations `q'' = M^-1 r` with `r = S u - h(q, q')`, the dual rule of a linear
//! solve is `dq''/dx_k = M^-1 (dr/dx_k - (dM/dx_k) q'')`: every tangent column reuses the one
//! LDL' factorization of the value (the same as propagating duals through the factorization,
//! see the tests, at a fraction of the cost). The tangents of `M` and `h` come from sparse
//! duals over their graphs, so the columns of coordinates they do not depend on are free.

use super::ldl::{solve, Ldl};
use crate::ir::{map, Ctx, Sym, SymDual, Var};
use crane_math::rules::RuleScalar;

/// Index of a leaf in the interleaved state, if it is a state.
pub fn state_index(v: Var) -> Option<usize> {
    match v {
        Var::Coord(i) => Some(2 * i),
        Var::Vel(i) => Some(2 * i + 1),
        _ => None,
    }
}

/// Seeds a dual per state variable (tangent index = position in the interleaved state).
pub fn state_dual(ctx: &Ctx, v: Var) -> SymDual<'_> {
    match state_index(v) {
        Some(k) => SymDual::seed(Sym::var(ctx, v), k),
        None => SymDual::constant_sym(Sym::var(ctx, v)),
    }
}

/// `A` (rows and columns in the interleaved state), given the full `mass`, `h = C q' + G + d`,
/// the factors of `mass` and the accelerations `qdd`.
pub fn state_jacobian<'g>(
    ctx: &'g Ctx,
    mass: &[Vec<Sym<'g>>],
    h: &[Sym<'g>],
    ldl: &Ldl<Sym<'g>>,
    qdd: &[Sym<'g>],
) -> Vec<Vec<Sym<'g>>> {
    let n = h.len();
    let nx = 2 * n;
    let mut roots: Vec<_> = mass.iter().flatten().map(|s| s.id(ctx)).collect();
    roots.extend(h.iter().map(|s| s.id(ctx)));
    let duals = map(ctx, &roots, |v| state_dual(ctx, v));
    let (dm, dh) = duals.split_at(n * n);
    let mut a = vec![vec![Sym::Const(0.0); nx]; nx];
    for i in 0..n {
        a[2 * i][2 * i + 1] = Sym::Const(1.0);
    }
    // Column k of A is filled from the solve of tangent k.
    #[allow(clippy::needless_range_loop)]
    for k in 0..nx {
        let rhs: Vec<Sym> = (0..n)
            .map(|i| {
                (0..n).fold(dh[i].tangent(k).neg(), |s, j| {
                    s.sub(&dm[i * n + j].tangent(k).mul(&qdd[j]))
                })
            })
            .collect();
        if rhs.iter().all(Sym::is_zero) {
            continue;
        }
        for (i, d) in solve(ldl, &rhs).into_iter().enumerate() {
            a[2 * i + 1][k] = d;
        }
    }
    a
}
