//! The record of one closed-loop run: what the simulator produces and the reports consume.

/// Statistics of the Riccati solves of one run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RiccatiStats {
    /// Number of solves attempted (one per sampling instant).
    pub solves: usize,
    /// Solves that failed; the controller then kept its last valid gain.
    pub failures: usize,
    /// Solves that were warm-started from the previous P.
    pub warm_starts: usize,
    /// Mean wall-clock time of a solve, in seconds.
    pub mean_time: f64,
    /// Worst wall-clock time of a solve, in seconds.
    pub worst_time: f64,
    /// Mean number of iterations.
    pub mean_iterations: f64,
    /// Worst relative residual of an accepted solution.
    pub worst_residual: f64,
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
    /// Riccati statistics.
    pub riccati: RiccatiStats,
}
