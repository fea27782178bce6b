//! What the Riccati-based laws count about their run, as their own [`LawStats`] types.

use crate::stats::{LawStats, Stat, StatValue};
use core::any::Any;

/// Statistics of the nonlinear H-infinity controller's Riccati solves since its last reset
/// (one solve per sampling instant, plus the gamma-iteration's probes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HinfStats {
    /// Number of solves attempted (one per sampling instant).
    pub solves: usize,
    /// Steps whose first solve (at the level in force) failed; the back-off then raised the
    /// level, or the last valid gain was kept (see `stale_gain_steps`).
    pub failures: usize,
    /// Solves that were warm-started from the previous P.
    pub warm_starts: usize,
    /// Total iterations of the accepted solves.
    pub iterations: usize,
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

impl HinfStats {
    /// Mean number of iterations of the accepted solves (0 before the first).
    pub fn mean_iterations(&self) -> f64 {
        let ok = self.solves - self.failures;
        if ok > 0 {
            self.iterations as f64 / ok as f64
        } else {
            0.0
        }
    }
}

/// The values both Riccati-based laws report, in their table order.
#[allow(clippy::too_many_arguments)]
fn visit_riccati(
    f: &mut dyn FnMut(Stat),
    solves: usize,
    failures: usize,
    warm_starts: usize,
    rho_backoff_steps: usize,
    stale_gain_steps: usize,
    mean_iterations: f64,
    worst_residual: f64,
) {
    let stat = |key, label, value, headline| Stat {
        key,
        label,
        value,
        headline,
    };
    f(stat(
        "riccati_solves",
        "solves",
        StatValue::Count(solves),
        true,
    ));
    f(stat(
        "riccati_failures",
        "failures",
        StatValue::Count(failures),
        true,
    ));
    f(stat(
        "warm_starts",
        "warm starts",
        StatValue::Count(warm_starts),
        false,
    ));
    f(stat(
        "rho_backoff_steps",
        "rho backoff steps",
        StatValue::Count(rho_backoff_steps),
        true,
    ));
    f(stat(
        "stale_gain_steps",
        "stale gain steps",
        StatValue::Count(stale_gain_steps),
        true,
    ));
    f(stat(
        "mean_iterations",
        "mean iterations",
        StatValue::Real(mean_iterations),
        false,
    ));
    f(stat(
        "worst_residual",
        "worst residual",
        StatValue::Residual(worst_residual),
        false,
    ));
}

impl LawStats for HinfStats {
    fn title(&self) -> &'static str {
        "Riccati statistics (one solve per sampling instant)"
    }

    /// `riccati_solves`, `riccati_failures`, `rho_backoff_steps` and `stale_gain_steps` are
    /// the headline counts; `warm_starts`, `mean_iterations` and `worst_residual` complete
    /// the table. `max_rho` is not listed: the level of every step is the trajectory's trace.
    fn visit(&self, f: &mut dyn FnMut(Stat)) {
        visit_riccati(
            f,
            self.solves,
            self.failures,
            self.warm_starts,
            self.rho_backoff_steps,
            self.stale_gain_steps,
            self.mean_iterations(),
            self.worst_residual,
        );
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// Statistics of the fixed-gain LQR since its last reset: one Riccati solve per setpoint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FixedGainStats {
    /// Gain computations attempted (one per new setpoint).
    pub solves: usize,
    /// Gain computations that failed.
    pub failures: usize,
    /// Solves warm-started from the previous setpoint's P.
    pub warm_starts: usize,
    /// Running mean of the iterations of the successful solves.
    pub mean_iterations: f64,
    /// Worst relative residual of an accepted solution.
    pub worst_residual: f64,
    /// Steps that kept the previous setpoint's gain because the new one failed.
    pub stale_gain_steps: usize,
}

impl LawStats for FixedGainStats {
    fn title(&self) -> &'static str {
        "Riccati statistics (one solve per setpoint)"
    }

    /// The H-infinity law's values ([`HinfStats`]); `rho_backoff_steps` is always 0, as the
    /// gain is designed at `rho -> infinity`, which is never raised.
    fn visit(&self, f: &mut dyn FnMut(Stat)) {
        visit_riccati(
            f,
            self.solves,
            self.failures,
            self.warm_starts,
            0,
            self.stale_gain_steps,
            self.mean_iterations,
            self.worst_residual,
        );
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}
