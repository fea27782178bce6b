//! The reference input `u_ref`: the input that makes the model follow `x_d` where it can.
//!
//! Solves the rows of `f(x_d) + g(x_d) u = x_d'` that belong to the accelerations of the
//! actuated coordinates (`InputInfo::drives`) in the least-squares sense. For a constant
//! setpoint (`x_d' = 0`) this is the equilibrium input `u_eq(x_d)` of issue 3: zero for the
//! tower crane at rest, the gravity-holding torque for cranes whose actuated joints carry
//! weight. For a moving reference it adds the friction, Coriolis and inertia feedforward of the
//! actuated joints, so tracking does not need a steady error to push the motors.

use crate::model::{CraneModel, DynamicsError};
use nalgebra::{SMatrix, SVector};

/// `u` minimizing `sum over actuated acceleration rows of (f + g u - x_d')^2`.
///
/// Rows are those of `2 drives + 1` for each input. The normal equations
/// `(G'G + eps I) u = G' r` are solved by Cholesky with `eps = 1e-13 trace(G'G)`: negligible
/// for a well-posed actuated block, and it picks the small-norm solution (instead of a
/// blow-up) when an input does not reach its row.
pub fn reference_input<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x_d: &SVector<f64, NX>,
    xdot_d: &SVector<f64, NX>,
) -> Result<SVector<f64, NU>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let f = M::f(p, x_d)?;
    let g = M::g(p, x_d)?;
    let inputs = M::info().inputs;
    let mut ga = SMatrix::<f64, NU, NU>::zeros();
    let mut rhs = SVector::<f64, NU>::zeros();
    for (row, info) in inputs.iter().take(NU).enumerate() {
        let i = 2 * info.drives + 1;
        if i >= NX {
            continue;
        }
        for j in 0..NU {
            ga[(row, j)] = g[(i, j)];
        }
        rhs[row] = xdot_d[i] - f[i];
    }
    let normal = ga.transpose() * ga;
    let trace = normal.trace();
    if !trace.is_finite() {
        return Err(DynamicsError::NonFinite);
    }
    if trace == 0.0 {
        return Ok(SVector::zeros());
    }
    let regularized = normal + SMatrix::<f64, NU, NU>::identity() * (1e-13 * trace);
    let u = match regularized.cholesky() {
        Some(ch) => ch.solve(&(ga.transpose() * rhs)),
        None => return Err(DynamicsError::NonFinite),
    };
    if u.iter().all(|v| v.is_finite()) {
        Ok(u)
    } else {
        Err(DynamicsError::NonFinite)
    }
}

/// The equilibrium input `u_eq(x_d)`: [`reference_input`] with `x_d' = 0`.
pub fn equilibrium_input<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x_d: &SVector<f64, NX>,
) -> Result<SVector<f64, NU>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    reference_input::<M, NQ, NX, NU>(p, x_d, &SVector::zeros())
}
