//! Coriolis terms from the inertia matrix: Christoffel symbols of the first kind.
//!
//! `Gamma_ijk = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k)`, `C_kj = sum_i Gamma_ijk q'_i`,
//! which makes `M' - 2C` skew-symmetric. The partial derivatives of `M` come from
//! forward-mode duals over the already built inertia graph.

use crate::ir::{map, Ctx, Sym, SymDual, Var};
use crane_math::rules::RuleScalar;

/// `dm[k][i][j] = dM_ij / dq_k`.
pub type MassDerivatives<'g> = Vec<Vec<Vec<Sym<'g>>>>;

/// The partial derivatives of the (full, symmetric) `mass` with respect to each coordinate.
pub fn mass_derivatives<'g>(ctx: &'g Ctx, mass: &[Vec<Sym<'g>>]) -> MassDerivatives<'g> {
    let n = mass.len();
    let roots: Vec<_> = mass.iter().flatten().map(|s| s.id(ctx)).collect();
    let duals = map(ctx, &roots, |v| match v {
        Var::Coord(i) => SymDual::seed(Sym::var(ctx, v), i),
        _ => SymDual::constant_sym(Sym::var(ctx, v)),
    });
    (0..n)
        .map(|k| {
            (0..n)
                .map(|i| (0..n).map(|j| duals[i * n + j].tangent(k)).collect())
                .collect()
        })
        .collect()
}

/// `M'_ij = sum_k dM_ij/dq_k q'_k`.
pub fn mass_dot<'g>(dm: &MassDerivatives<'g>, qd: &[Sym<'g>]) -> Vec<Vec<Sym<'g>>> {
    let n = qd.len();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| (0..n).fold(Sym::Const(0.0), |s, k| s.add(&dm[k][i][j].mul(&qd[k]))))
                .collect()
        })
        .collect()
}

/// The Christoffel Coriolis matrix `C_kj = sum_i Gamma_ijk q'_i`.
#[cfg(test)]
pub fn christoffel_matrix<'g>(dm: &MassDerivatives<'g>, qd: &[Sym<'g>]) -> Vec<Vec<Sym<'g>>> {
    let n = qd.len();
    let half = Sym::Const(0.5);
    (0..n)
        .map(|k| {
            (0..n)
                .map(|j| {
                    (0..n).fold(Sym::Const(0.0), |s, i| {
                        let g = dm[i][k][j].add(&dm[j][k][i]).sub(&dm[k][i][j]).mul(&half);
                        s.add(&g.mul(&qd[i]))
                    })
                })
                .collect()
        })
        .collect()
}

/// `C q'` of the Christoffel matrix, in the cheaper form
/// `(C q')_k = (M' q')_k - 1/2 q'^T (dM/dq_k) q'`.
pub fn christoffel_cqd<'g>(dm: &MassDerivatives<'g>, qd: &[Sym<'g>]) -> Vec<Sym<'g>> {
    let n = qd.len();
    let mdot = mass_dot(dm, qd);
    (0..n)
        .map(|k| {
            let first = (0..n).fold(Sym::Const(0.0), |s, j| s.add(&mdot[k][j].mul(&qd[j])));
            let mut quad = Sym::Const(0.0);
            for i in 0..n {
                quad = quad.add(&Sym::Const(0.5).mul(&dm[k][i][i]).mul(&qd[i].powi(2)));
                for j in i + 1..n {
                    quad = quad.add(&dm[k][i][j].mul(&qd[i]).mul(&qd[j]));
                }
            }
            first.sub(&quad)
        })
        .collect()
}
