//! The record of one closed-loop run: what the simulator produces and the reports consume.

use crate::control::StepStatus;
use crate::stats::StatsRecord;
use alloc::string::String;
use alloc::vec::Vec;

/// Why a run was stopped before its end: the closed loop left what a working loop can do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DivergenceReason {
    /// A coordinate left the model's declared range (`coordinate` is its index).
    LeftRange { coordinate: usize, value: f64 },
    /// The tracking error grew past the bound (`state` is its index).
    ErrorBound {
        state: usize,
        error: f64,
        bound: f64,
    },
}

/// When and why a run was stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Divergence {
    /// Time of the stop, seconds.
    pub t: f64,
    /// Why.
    pub reason: DivergenceReason,
}

/// Samples of one run at the controller's sampling instants.
///
/// Row `k` of every field belongs to time `t[k]`; `e = x - x_d`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory<const NX: usize, const NU: usize> {
    /// Name of the model, e.g. `tower_crane`.
    pub model: String,
    /// Name of the test, e.g. `test1`.
    pub test: String,
    /// State names (for CSV headers and figures).
    pub state_names: Vec<String>,
    /// Input names.
    pub input_names: Vec<String>,
    /// Sampling times, seconds.
    pub t: Vec<f64>,
    /// True plant state.
    pub x: Vec<[f64; NX]>,
    /// Filter estimate.
    pub x_hat: Vec<[f64; NX]>,
    /// Setpoint.
    pub x_d: Vec<[f64; NX]>,
    /// Applied (clipped) input, held over `[t[k], t[k+1])`.
    pub u: Vec<[f64; NU]>,
    /// Whether the law computed each step or kept its last solution.
    pub status: Vec<StepStatus>,
    /// The name of the controller's per-step value ([`Controller::step_trace`], e.g. `rho`),
    /// `None` for a law without one.
    ///
    /// [`Controller::step_trace`]: crate::control::Controller::step_trace
    pub trace_name: Option<&'static str>,
    /// The controller's per-step value at each instant (empty without one): for the
    /// H-infinity law the attenuation level of the gain applied (infinite: the LQR limit; the
    /// configured `rho` unless the gamma-iteration raised it).
    pub trace: Vec<f64>,
    /// Computation time of each control step, seconds, read by the loop around the call
    /// from the clock it was given (zeros with [`NoClock`](crate::clock::NoClock)). Not
    /// reproducible, so no report that must be byte-identical between runs shows it.
    pub control_time: Vec<f64>,
    /// Computation time of the estimator at each instant (measurement update plus the time
    /// update after it), seconds, as `control_time`.
    pub estimate_time: Vec<f64>,
    /// The controller's statistics at the end of the run.
    pub controller_stats: StatsRecord,
    /// The estimator's statistics at the end of the run.
    pub estimator_stats: StatsRecord,
    /// Set if the run was stopped because it diverged; the samples end there.
    pub divergence: Option<Divergence>,
}

impl<const NX: usize, const NU: usize> Trajectory<NX, NU> {
    /// Steps at which the law kept its last solution ([`StepStatus::Kept`]).
    pub fn kept_steps(&self) -> usize {
        self.status
            .iter()
            .filter(|s| **s == StepStatus::Kept)
            .count()
    }
}
