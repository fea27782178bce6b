//! The shooting map: one classical RK4 step of length `h` of `x' = f(x) + g(x) u` with `u`
//! held (the input the model sees: the caller adds any input disturbance), and its
//! sensitivities by the chain rule through the four stages.
//!
//! With `phi(x) = f(x) + g(x) u`, `A(x) = d phi / dx` and `B(x) = g(x)` from
//! [`CraneModel::linearize`]:
//!
//! ```text
//! k1 = phi(x),              dk1/dx = A1,                    dk1/du = B1
//! k2 = phi(x + h/2 k1),     dk2/dx = A2 (I + h/2 dk1/dx),   dk2/du = A2 h/2 dk1/du + B2
//! k3 = phi(x + h/2 k2),     dk3/dx = A3 (I + h/2 dk2/dx),   dk3/du = A3 h/2 dk2/du + B3
//! k4 = phi(x + h k3),       dk4/dx = A4 (I + h dk3/dx),     dk4/du = A4 h dk3/du + B4
//! F  = x + h/6 (k1 + 2 k2 + 2 k3 + k4),   dF/dx = I + h/6 (...),   dF/du = h/6 (...)
//! ```
//!
//! These are the exact derivatives of the discrete map (not of the flow), which is what the
//! multiple-shooting constraint `x_{k+1} = F(x_k, u_k)` needs.

use crate::linalg::kernels::mul;
use crate::model::{CraneModel, DynamicsError};
use nalgebra::{SMatrix, SVector};

/// `F(x, u)` and its Jacobians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShootingStep<const NX: usize, const NU: usize> {
    /// `F(x, u)`, the state after one RK4 step.
    pub next: SVector<f64, NX>,
    /// `dF/dx`.
    pub a: SMatrix<f64, NX, NX>,
    /// `dF/du`.
    pub b: SMatrix<f64, NX, NU>,
}

/// One RK4 step of length `h` from `x` with `u` held, and its Jacobians (module docs).
pub fn rk4_with_sensitivities<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    h: f64,
) -> Result<ShootingStep<NX, NU>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let eye = SMatrix::<f64, NX, NX>::identity();
    let l1 = M::linearize(p, x, u)?;
    let (k1, j1x, j1u) = (l1.xdot, l1.a, l1.b);
    let l2 = M::linearize(p, &(x + k1 * (0.5 * h)), u)?;
    let j2x = mul(&l2.a, &(eye + j1x * (0.5 * h)));
    let j2u = mul(&l2.a, &j1u) * (0.5 * h) + l2.b;
    let l3 = M::linearize(p, &(x + l2.xdot * (0.5 * h)), u)?;
    let j3x = mul(&l3.a, &(eye + j2x * (0.5 * h)));
    let j3u = mul(&l3.a, &j2u) * (0.5 * h) + l3.b;
    let l4 = M::linearize(p, &(x + l3.xdot * h), u)?;
    let j4x = mul(&l4.a, &(eye + j3x * h));
    let j4u = mul(&l4.a, &j3u) * h + l4.b;
    let w = h / 6.0;
    let next = finite(x + (k1 + (l2.xdot + l3.xdot) * 2.0 + l4.xdot) * w)?;
    let a = eye + (j1x + (j2x + j3x) * 2.0 + j4x) * w;
    let b = (j1u + (j2u + j3u) * 2.0 + j4u) * w;
    if !(a.iter().chain(b.iter()).all(|v| v.is_finite())) {
        return Err(DynamicsError::NonFiniteOutput { what: "A" });
    }
    Ok(ShootingStep { next, a, b })
}

fn finite<const NX: usize>(x: SVector<f64, NX>) -> Result<SVector<f64, NX>, DynamicsError> {
    if x.iter().all(|v| v.is_finite()) {
        Ok(x)
    } else {
        Err(DynamicsError::NonFiniteOutput { what: "x" })
    }
}
