//! The record of one closed-loop run: what the simulator produces and the reports consume.

use crate::control::RiccatiStats;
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
    /// Attenuation level of the gain applied at each instant (infinite: the LQR limit; the
    /// configured `rho` unless the gamma-iteration raised it; empty for a law without one).
    pub rho: Vec<f64>,
    /// Riccati statistics.
    pub riccati: RiccatiStats,
    /// Measurements the estimator refused (its sensor-fault gate rejected them).
    pub rejected_measurements: usize,
    /// Set if the run was stopped because it diverged; the samples end there.
    pub divergence: Option<Divergence>,
}
