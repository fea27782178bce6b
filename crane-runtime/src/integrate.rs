//! Classical fourth-order Runge-Kutta for `x' = f(x) + g(x) u + [0; M(q)^-1 tau_d]`.
//!
//! `u` and the external generalized force `tau_d` are held constant over the step (zero-order
//! hold), which is exactly what a sampled controller applies, so RK4 sees a smooth right-hand
//! side inside each step and keeps its fourth order.

use crate::linalg::kernels::all_finite;
use crate::model::{split_state, CraneModel, DynamicsError};
use nalgebra::SVector;

/// `x'` including an external generalized force `tau_d` (on the right-hand side, like `S u`).
///
/// `tau_d` is skipped when it is zero, which saves a factorization of `M(q)`.
pub fn xdot_disturbed<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    tau_d: &SVector<f64, NQ>,
) -> Result<SVector<f64, NX>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut xd = M::xdot(p, x, u)?;
    if tau_d.iter().any(|v| *v != 0.0) {
        if !all_finite(tau_d.as_slice()) {
            return Err(DynamicsError::NonFiniteInput);
        }
        let (q, _) = split_state::<NQ, NX>(x);
        let mass = M::mass_matrix(p, &q)?;
        let chol = mass.cholesky().ok_or(DynamicsError::SingularInertia {
            index: 0,
            pivot: f64::NAN,
        })?;
        let acc = chol.solve(tau_d);
        for i in 0..NQ {
            xd[2 * i + 1] += acc[i];
        }
    }
    Ok(xd)
}

/// One RK4 step of length `h` from `x`.
pub fn rk4_step<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    tau_d: &SVector<f64, NQ>,
    h: f64,
) -> Result<SVector<f64, NX>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let k1 = xdot_disturbed::<M, NQ, NX, NU>(p, x, u, tau_d)?;
    rk4_step_from_slope::<M, NQ, NX, NU>(p, x, &k1, u, tau_d, h)
}

/// [`rk4_step`] given its first slope `k1 = x'(x)` (from a linearization at `x`, which
/// computes it anyway).
fn rk4_step_from_slope<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x: &SVector<f64, NX>,
    k1: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    tau_d: &SVector<f64, NQ>,
    h: f64,
) -> Result<SVector<f64, NX>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let k2 = xdot_disturbed::<M, NQ, NX, NU>(p, &(x + k1 * (0.5 * h)), u, tau_d)?;
    let k3 = xdot_disturbed::<M, NQ, NX, NU>(p, &(x + k2 * (0.5 * h)), u, tau_d)?;
    let k4 = xdot_disturbed::<M, NQ, NX, NU>(p, &(x + k3 * h), u, tau_d)?;
    let next = x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
    if all_finite(next.as_slice()) {
        Ok(next)
    } else {
        Err(DynamicsError::NonFiniteOutput { what: "x" })
    }
}

/// `substeps` RK4 steps covering one period `ts` with `u` and `tau_d` held.
pub fn rk4_period<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    tau_d: &SVector<f64, NQ>,
    ts: f64,
    substeps: usize,
) -> Result<SVector<f64, NX>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let k1 = xdot_disturbed::<M, NQ, NX, NU>(p, x, u, tau_d)?;
    rk4_period_from_slope::<M, NQ, NX, NU>(p, x, &k1, u, tau_d, ts, substeps)
}

/// [`rk4_period`] given the slope `x'(x)` at the start (the first stage of the first step).
pub fn rk4_period_from_slope<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x: &SVector<f64, NX>,
    slope: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    tau_d: &SVector<f64, NQ>,
    ts: f64,
    substeps: usize,
) -> Result<SVector<f64, NX>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let n = substeps.max(1);
    let h = ts / n as f64;
    let mut x = rk4_step_from_slope::<M, NQ, NX, NU>(p, x, slope, u, tau_d, h)?;
    for _ in 1..n {
        x = rk4_step::<M, NQ, NX, NU>(p, &x, u, tau_d, h)?;
    }
    Ok(x)
}
