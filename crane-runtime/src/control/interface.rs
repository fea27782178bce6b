//! The interface every controller implements, so that the closed loop, the studies and the
//! comparisons run any of them on the same tests.
//!
//! A controller is called once per sampling instant `t_k` with the estimate `x_hat(t_k)`,
//! the setpoint `x_d(t_k)` and its derivative, and returns the input held over
//! `[t_k, t_k+1)`. It owns its settings, its workspaces (built once, in its constructor) and
//! its statistics (its own [`LawStats`] type); a step allocates nothing and reads no clock
//! (the closed loop times the call).
//!
//! A law that plans over the future setpoint (the NMPC) asks for [`Controller::preview`]: the
//! closed loop then hands it the schedule ([`SetpointPreview`]) before each step.
//!
//! The interface is law-neutral: a step reports the input and a [`StepStatus`], nothing of
//! how the law computed it. What is particular to a law (the H-infinity law's Riccati
//! report, its attenuation level) is in its statistics, its optional per-step
//! [`Controller::step_trace`], and its own inherent methods.

use crate::linalg::RiccatiError;
use crate::model::{CraneModel, DynamicsError};
use crate::stats::LawStats;
use core::fmt;
use nalgebra::SVector;

/// A state-feedback law for model `M`, stepped once per sampling instant.
pub trait Controller<M, const NQ: usize, const NX: usize, const NU: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// Forgets everything learned so far (gains, solver state, statistics); `u_prev` is the
    /// input assumed held before the first step.
    fn reset(&mut self, u_prev: &SVector<f64, NU>);

    /// One sampling instant: the input for `x_hat` tracking `x_d` (`xdot_d` is the setpoint's
    /// time derivative, zero for a constant setpoint).
    fn step(
        &mut self,
        model: &M::Params,
        x_hat: &SVector<f64, NX>,
        x_d: &SVector<f64, NX>,
        xdot_d: &SVector<f64, NX>,
    ) -> Result<StepInfo<NU>, ControlError>;

    /// Statistics since the last reset, as the law's own type.
    fn stats(&self) -> &dyn LawStats;

    /// One value per step worth recording along the trajectory, with its name, after
    /// [`Self::step`] (the H-infinity law's attenuation level `rho`); `None` for a law
    /// without one.
    fn step_trace(&self) -> Option<(&'static str, f64)> {
        None
    }

    /// True if the law adds a reference-following feedforward; the closed loop then also
    /// makes a moving setpoint consistent (the swing its motion sustains, see
    /// `simulate::consistent_reference`).
    fn uses_reference_feedforward(&self) -> bool {
        false
    }

    /// True if the law plans over the future setpoint; the closed loop then calls
    /// [`Self::preview`] before every [`Self::step`].
    fn uses_preview(&self) -> bool {
        false
    }

    /// Hands the law, at the sampling instant `t` and before [`Self::step`], the setpoint
    /// schedule as far as it is known at `t` (`reference.at(t + s)` for any `s >= 0`, made
    /// consistent as the `x_d` of [`Self::step`] is). Called only if [`Self::uses_preview`];
    /// the default ignores it.
    fn preview(
        &mut self,
        model: &M::Params,
        t: f64,
        reference: &mut dyn SetpointPreview<NX>,
    ) -> Result<(), ControlError> {
        let _ = (model, t, reference);
        Ok(())
    }

    /// Hands the controller the estimator's estimate `d` of a constant disturbance on the
    /// inputs (the plant sees `u + d`), before [`Self::step`]. A law that cancels it subtracts
    /// it from its input; the default ignores it.
    fn set_input_disturbance(&mut self, d: &SVector<f64, NU>) {
        let _ = d;
    }
}

/// The setpoint schedule as a law may preview it ([`Controller::preview`]).
pub trait SetpointPreview<const NX: usize> {
    /// `(x_d(t), x_d'(t))` as the closed loop would hand them to [`Controller::step`] at `t`
    /// (a future command not yet issued at the instant of the preview is not known: the
    /// schedule holds the one in force).
    fn at(&mut self, t: f64) -> Result<(SVector<f64, NX>, SVector<f64, NX>), ControlError>;
}

/// Why a control step failed.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlError {
    /// The state estimate is NaN or infinite.
    NonFiniteState,
    /// The setpoint or its derivative is NaN or infinite.
    NonFiniteSetpoint,
    /// A parameter is unusable (`what` says which).
    InvalidParams { what: &'static str },
    /// The model could not be evaluated at the linearization point.
    Dynamics(DynamicsError),
    /// The Riccati solve failed and there is no earlier gain to keep.
    NoValidGain(RiccatiError),
    /// The computed input is not finite.
    NonFiniteInput,
    /// The law's computation failed with no earlier solution to keep (`what` says how).
    Failed { what: &'static str },
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControlError::NonFiniteState => write!(f, "state estimate is not finite"),
            ControlError::NonFiniteSetpoint => write!(f, "setpoint is not finite"),
            ControlError::InvalidParams { what } => {
                write!(f, "invalid controller parameter: {what}")
            }
            ControlError::Dynamics(e) => write!(f, "linearization failed: {e}"),
            ControlError::NoValidGain(e) => {
                write!(
                    f,
                    "the Riccati solve failed with no earlier gain to keep: {e}"
                )
            }
            ControlError::NonFiniteInput => write!(f, "computed control input is not finite"),
            ControlError::Failed { what } => write!(f, "the control law failed: {what}"),
        }
    }
}

impl core::error::Error for ControlError {}

impl From<DynamicsError> for ControlError {
    fn from(e: DynamicsError) -> Self {
        ControlError::Dynamics(e)
    }
}

/// Whether a step computed its input or kept its last solution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepStatus {
    /// The law computed this step's solution (a gain, an optimal input sequence).
    Computed,
    /// The law could not compute this step's solution and applied its last one.
    Kept,
}

/// What one control step did.
#[derive(Clone, Debug, PartialEq)]
pub struct StepInfo<const NU: usize> {
    /// The applied (clipped) input.
    pub u: SVector<f64, NU>,
    /// The input before clipping.
    pub u_unclipped: SVector<f64, NU>,
    /// The reference part of the input (the feedforward `u_eq(x_d)` or `u_ref(x_d, x_d')`).
    pub u_ref: SVector<f64, NU>,
    /// True if any input was clipped.
    pub saturated: bool,
    /// Whether the law computed this step or kept its last solution.
    pub status: StepStatus,
}
