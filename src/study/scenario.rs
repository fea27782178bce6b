//! A test scenario of a study, as plain data.

use crane_runtime::simulate::{DisturbancePulse, Reference};

/// One closed-loop test: where the crane starts, what it must follow, for how long.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario<const NQ: usize, const NX: usize> {
    /// Short name, e.g. `test1` (used for file names).
    pub name: &'static str,
    /// One-line description.
    pub description: &'static str,
    /// Length of the run, seconds.
    pub duration: f64,
    /// Initial plant state.
    pub x0: [f64; NX],
    /// Setpoint schedule.
    pub reference: Reference<NX>,
    /// External disturbance forces on the plant (none in the paper's tests).
    pub disturbances: Vec<DisturbancePulse<NQ>>,
}
