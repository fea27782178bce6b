//! What a controller reports about its run.

/// Statistics of a controller's Riccati solves since its last reset (all zero for a law that
/// solves none).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RiccatiStats {
    /// Number of solves attempted (one per sampling instant).
    pub solves: usize,
    /// Steps whose first solve (at the level in force) failed; the back-off then raised the
    /// level, or the last valid gain was kept (see `stale_gain_steps`).
    pub failures: usize,
    /// Solves that were warm-started from the previous P.
    pub warm_starts: usize,
    /// Mean wall-clock time of a solve, in seconds (zero without `std`, which has no clock).
    pub mean_time: f64,
    /// Worst wall-clock time of a solve, in seconds.
    pub worst_time: f64,
    /// Mean number of iterations.
    pub mean_iterations: f64,
    /// Worst relative residual of an accepted solution.
    pub worst_residual: f64,
    /// Steps whose Riccati equation was solved at an attenuation level raised above the
    /// configured `rho` because it had no stabilizing solution there (gamma-iteration).
    pub rho_backoff_steps: usize,
    /// Steps that applied a gain not computed at that step (the last valid one was kept).
    pub stale_gain_steps: usize,
    /// The largest attenuation level used in any step.
    pub max_rho: f64,
}
