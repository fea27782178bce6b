//! The physical disturbance channel of the H-infinity design: `L` from the generalized-force
//! directions of a force on a named point.
//!
//! A world-frame force `F` on point `p` acts through the generalized force `tau = J_p(q)' F`
//! (virtual work), so `x' = f(x) + g(x) u + L(x) F` with
//!
//! ```text
//! L(x) = [0; M(q)^-1 J_p(q)']      (the rows of q' zero, the rows of q'' = M^-1 J_p' ),
//! ```
//!
//! interleaved like the state (`x = [q1, q1', q2, q2', ...]`). `L` is `NX x 3`; the Riccati
//! solver takes a square `L` and only forms `L L'`, so the three columns are padded with zero
//! columns to `NX x NX` (same `L L'`).

use crate::model::{CraneModel, DynamicsError};
use nalgebra::{SMatrix, SVector};

/// The most named points a model may have for [`point_force_channel`] (its Jacobian buffer
/// lives on the stack).
pub const MAX_POINTS: usize = 16;

/// `L(x)` of the module docs for named point `point` of model `M` at `x`, padded to
/// `NX x NX` (columns 3.. zero); `NX >= 3`.
pub fn point_force_channel<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x: &SVector<f64, NX>,
    point: usize,
) -> Result<SMatrix<f64, NX, NX>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let points = M::info().points.len();
    if points > MAX_POINTS || point >= points || NX < 3 {
        return Err(DynamicsError::OutputLength {
            expected: point + 1,
            got: points.min(MAX_POINTS),
        });
    }
    let q = SVector::<f64, NQ>::from_fn(|c, _| x[2 * c]);
    let mut jac = [[[0.0; NQ]; 3]; MAX_POINTS];
    M::point_jacobian(p, &q, &mut jac[..points])?;
    let m = M::mass_matrix(p, &q)?;
    let chol = m.cholesky().ok_or(DynamicsError::SingularInertia {
        index: 0,
        pivot: 0.0,
    })?;
    let mut l = SMatrix::<f64, NX, NX>::zeros();
    for a in 0..3 {
        let row = SVector::<f64, NQ>::from(jac[point][a]);
        let col = chol.solve(&row);
        for c in 0..NQ {
            if 2 * c + 1 < NX {
                l[(2 * c + 1, a)] = col[c];
            }
        }
    }
    Ok(l)
}
