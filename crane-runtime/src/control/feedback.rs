//! The part every state-feedback law shares: `u = u_ref - K e`, with the error optionally
//! bounded and the input clipped to the limits (paper eq. 98/108), and optional integral
//! action on the coordinate each input drives.

use super::equilibrium::reference_input;
use super::interface::ControlError;
use super::params::ControllerParams;
use crate::linalg::kernels::all_finite;
use crate::model::{CraneModel, Parameters};
use nalgebra::{SMatrix, SVector};

/// Integral action: `z_j = int e_{q(j)} dt`, the integrated position error of the coordinate
/// `q(j)` that input `j` drives, and its term `-(K_{j,q(j)} / T_i) z_j` in `u_j`: a PI law on
/// each actuated coordinate whose proportional gain is the current state-feedback gain, so the
/// integral scales with the design. A constant load (or a model error in the gravity holding
/// input) then leaves no steady offset on the actuated coordinates. Anti-windup by conditional
/// integration: `z_j` does not integrate while input `j` is clipped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegralState<const NU: usize> {
    /// The coordinate each input drives.
    pub drives: [usize; NU],
    /// The integrals.
    pub z: [f64; NU],
}

impl<const NU: usize> IntegralState<NU> {
    /// Zero integrals for inputs driving `drives`.
    pub fn new(drives: [usize; NU]) -> Self {
        IntegralState {
            drives,
            z: [0.0; NU],
        }
    }
}

/// Rejects a non-finite estimate or setpoint before a step does any work.
pub(crate) fn check_step_inputs<const NX: usize>(
    x_hat: &SVector<f64, NX>,
    x_d: &SVector<f64, NX>,
    xdot_d: &SVector<f64, NX>,
) -> Result<(), ControlError> {
    if !all_finite(x_hat.as_slice()) {
        return Err(ControlError::NonFiniteState);
    }
    if !(all_finite(x_d.as_slice()) && all_finite(xdot_d.as_slice())) {
        return Err(ControlError::NonFiniteSetpoint);
    }
    Ok(())
}

/// What a state-feedback law keeps besides its gain: the input limits in force, the
/// integral state and the input-disturbance estimate it cancels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FeedbackState<const NU: usize> {
    pub(crate) limits: [Option<(f64, f64)>; NU],
    pub(crate) integral: IntegralState<NU>,
    /// The estimate `d` of the disturbance on the inputs (zero unless an estimator supplies
    /// one and `params.disturbance_feedforward` is set).
    pub(crate) disturbance: SVector<f64, NU>,
}

impl<const NU: usize> FeedbackState<NU> {
    pub(crate) fn new(limits: [Option<(f64, f64)>; NU], drives: [usize; NU]) -> Self {
        FeedbackState {
            limits,
            integral: IntegralState::new(drives),
            disturbance: SVector::zeros(),
        }
    }

    /// Forgets the integrals and the disturbance estimate.
    pub(crate) fn reset(&mut self) {
        self.integral.z = [0.0; NU];
        self.disturbance = SVector::zeros();
    }

    /// Takes the estimator's disturbance estimate if the law cancels it.
    pub(crate) fn set_disturbance<const NX: usize>(
        &mut self,
        params: &ControllerParams<NX, NU>,
        d: &SVector<f64, NU>,
    ) {
        if params.disturbance_feedforward {
            self.disturbance = *d;
        }
    }
}

/// The input the plant needs at the setpoint (the equilibrium input of `x_d`; with
/// `params.feedforward`, the input that follows the moving reference), kept with the model
/// parameters and setpoint it was computed from. A setpoint is usually held for many periods,
/// and its equilibrium input costs two model evaluations and a solve: while neither the
/// parameters nor the setpoint change (bit for bit), the stored input is returned.
#[derive(Clone, Debug)]
pub(crate) struct ReferenceMemo<P, const NX: usize, const NU: usize> {
    last: Option<Remembered<P, NX, NU>>,
}

/// One call of [`ReferenceMemo::plant_reference_input`]: its arguments and its result.
#[derive(Clone, Debug)]
struct Remembered<P, const NX: usize, const NU: usize> {
    model: P,
    x_d: SVector<f64, NX>,
    xdot_d: SVector<f64, NX>,
    u: SVector<f64, NU>,
}

impl<P: Parameters, const NX: usize, const NU: usize> ReferenceMemo<P, NX, NU> {
    pub(crate) fn new() -> Self {
        ReferenceMemo { last: None }
    }

    /// The plant's reference input at `(x_d, xdot_d)` for `model`, from the memo when the
    /// arguments are those of the last call.
    pub(crate) fn plant_reference_input<M, const NQ: usize>(
        &mut self,
        params: &ControllerParams<NX, NU>,
        model: &P,
        x_d: &SVector<f64, NX>,
        xdot_d: &SVector<f64, NX>,
    ) -> Result<SVector<f64, NU>, ControlError>
    where
        M: CraneModel<NQ, NX, NU, Params = P>,
    {
        // Without feedforward the reference does not depend on `xdot_d`.
        let xdot_d = if params.feedforward {
            *xdot_d
        } else {
            SVector::zeros()
        };
        if let Some(last) = &self.last {
            if same_bits(last.x_d.as_slice(), x_d.as_slice())
                && same_bits(last.xdot_d.as_slice(), xdot_d.as_slice())
                && same_parameters(&last.model, model)
            {
                return Ok(last.u);
            }
        }
        let u = reference_input::<M, NQ, NX, NU>(model, x_d, &xdot_d)?;
        self.last = Some(Remembered {
            model: model.clone(),
            x_d: *x_d,
            xdot_d,
            u,
        });
        Ok(u)
    }
}

#[inline]
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn same_parameters<P: Parameters>(a: &P, b: &P) -> bool {
    (0..P::declared().len()).all(|i| match (a.value(i), b.value(i)) {
        (Some(x), Some(y)) => x.to_bits() == y.to_bits(),
        _ => false,
    })
}

/// `(u_ref, u before clipping, u, saturated)` for gain `k` at `(x_hat, x_d)`.
///
/// `u_ref` is `plant_ref` (from [`ReferenceMemo::plant_reference_input`]) less the
/// disturbance estimate in `state`; the error `x_hat - x_d` is clamped to
/// `params.error_limits` if set.
#[allow(clippy::type_complexity)]
pub(crate) fn state_feedback<const NX: usize, const NU: usize>(
    params: &ControllerParams<NX, NU>,
    k: &SMatrix<f64, NU, NX>,
    plant_ref: &SVector<f64, NU>,
    x_hat: &SVector<f64, NX>,
    x_d: &SVector<f64, NX>,
    state: &mut FeedbackState<NU>,
) -> Result<(SVector<f64, NU>, SVector<f64, NU>, SVector<f64, NU>, bool), ControlError> {
    let u_ref = plant_ref - state.disturbance;
    let mut e = x_hat - x_d;
    if let Some(bound) = &params.error_limits {
        for (ei, lim) in e.iter_mut().zip(bound) {
            *ei = ei.clamp(-lim, *lim);
        }
    }
    let FeedbackState {
        limits, integral, ..
    } = state;
    let mut u_unclipped = u_ref - k * e;
    if let Some(ti) = params.integral_time {
        for j in 0..NU {
            let i = 2 * integral.drives[j];
            if i < NX {
                u_unclipped[j] -= k[(j, i)] / ti * integral.z[j];
            }
        }
    }
    if !all_finite(u_unclipped.as_slice()) {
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
    if params.integral_time.is_some() {
        for j in 0..NU {
            let i = 2 * integral.drives[j];
            if i < NX && u[j] == u_unclipped[j] {
                integral.z[j] += params.ts * e[i];
            }
        }
    }
    Ok((u_ref, u_unclipped, u, saturated))
}
