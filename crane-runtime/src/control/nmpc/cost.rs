//! The objective: the stage and terminal costs, the terminal weight `P_f`, and their
//! Gauss-Newton (here exact: the cost is quadratic) QP terms.
//!
//! ```text
//! J = sum_{k<N} h [ (x_k - x_d,k)' Q (x_k - x_d,k) + r |u_k - u_d,k|^2 ] + (x_N - x_d,N)' P_f (x_N - x_d,N)
//! ```
//!
//! (`x_d,k`, `u_d,k` the stage references; one setpoint at every stage without a preview).
//! `P_f` solves `A'P + PA + Q - P B (1/r) B' P = 0` (`A`, `B` at the last stage's reference): the
//! `rho -> infinity` form of [`crate::linalg::solve_care`]'s equation with `S = (1/r) B B'`
//! (the H-infinity law's `S` has `2/r`: its cost weighs the input by `r/2`).

use crate::linalg::{solve_care, RiccatiError, RiccatiInfo, RiccatiParams, RiccatiWorkspace};
use crate::model::CraneModel;
use nalgebra::{SMatrix, SVector};

/// `h [ (x - x_d)' Q (x - x_d) + r |u - u_d|^2 ]`.
pub fn stage_cost<const NX: usize, const NU: usize>(
    h: f64,
    q: &SMatrix<f64, NX, NX>,
    r: f64,
    x: &SVector<f64, NX>,
    x_d: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    u_d: &SVector<f64, NU>,
) -> f64 {
    let e = x - x_d;
    h * ((e.transpose() * q * e)[0] + r * (u - u_d).norm_squared())
}

/// `(x_N - x_d)' P_f (x_N - x_d)`.
pub fn terminal_cost<const NX: usize>(
    p_f: &SMatrix<f64, NX, NX>,
    x: &SVector<f64, NX>,
    x_d: &SVector<f64, NX>,
) -> f64 {
    let e = x - x_d;
    (e.transpose() * p_f * e)[0]
}

/// The terminal weight: the stabilizing solution of `A'P + PA + Q - P B (1/r) B' P = 0` at
/// `(x_d, u)` (`u` the input the plant sees there).
#[allow(clippy::too_many_arguments)]
pub fn terminal_weight<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M::Params,
    x_d: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    q: &SMatrix<f64, NX, NX>,
    r: f64,
    params: &RiccatiParams,
    ws: &mut RiccatiWorkspace<NX>,
    p: &mut SMatrix<f64, NX, NX>,
) -> Result<RiccatiInfo, RiccatiError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let lin = M::linearize(model, x_d, u).map_err(|_| RiccatiError::NonFinite)?;
    let s = lin.b * lin.b.transpose() * (1.0 / r);
    solve_care::<NX>(&lin.a, &s, q, params, ws, p)
}
