//! The part every state-feedback law shares: `u = u_ref - K e`, with the error optionally
//! bounded and the input clipped to the limits (paper eq. 98/108).

use super::equilibrium::reference_input;
use super::interface::ControlError;
use super::params::ControllerParams;
use crate::model::CraneModel;
use nalgebra::{SMatrix, SVector};

/// `(u_ref, u before clipping, u, saturated)` for gain `k` at `(x_hat, x_d)`.
///
/// `u_ref` is the equilibrium input of `x_d` (with `params.feedforward`, the input that follows
/// the moving reference); the error `x_hat - x_d` is clamped to `params.error_limits` if set.
#[allow(clippy::type_complexity)]
pub(crate) fn state_feedback<M, const NQ: usize, const NX: usize, const NU: usize>(
    params: &ControllerParams<NX, NU>,
    limits: &[Option<(f64, f64)>; NU],
    k: &SMatrix<f64, NU, NX>,
    model: &M::Params,
    x_hat: &SVector<f64, NX>,
    x_d: &SVector<f64, NX>,
    xdot_d: &SVector<f64, NX>,
) -> Result<(SVector<f64, NU>, SVector<f64, NU>, SVector<f64, NU>, bool), ControlError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let u_ref = if params.feedforward {
        reference_input::<M, NQ, NX, NU>(model, x_d, xdot_d)?
    } else {
        reference_input::<M, NQ, NX, NU>(model, x_d, &SVector::zeros())?
    };
    let mut e = x_hat - x_d;
    if let Some(bound) = &params.error_limits {
        for (ei, lim) in e.iter_mut().zip(bound) {
            *ei = ei.clamp(-lim, *lim);
        }
    }
    let u_unclipped = u_ref - k * e;
    if !u_unclipped.iter().all(|v| v.is_finite()) {
        return Err(ControlError::NonFiniteInput);
    }
    let mut u = u_unclipped;
    let mut saturated = false;
    for (i, lim) in limits.iter().enumerate() {
        if let Some((lo, hi)) = lim {
            let c = u[i].clamp(*lo, *hi);
            saturated |= c != u[i];
            u[i] = c;
        }
    }
    Ok((u_ref, u_unclipped, u, saturated))
}
