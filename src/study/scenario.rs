//! One closed-loop test of a study: start, setpoint schedule, length, disturbances.

use crane_runtime::simulate::{DisturbancePulse, Reference};

/// One closed-loop test.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario<const NQ: usize, const NX: usize> {
    /// Short name, used for output files (`test1`).
    pub name: String,
    /// One line describing the test.
    pub description: String,
    /// Length, seconds.
    pub duration: f64,
    /// Initial plant state.
    pub x0: [f64; NX],
    /// Setpoint schedule.
    pub reference: Reference<NX>,
    /// External force pulses on the plant.
    pub disturbances: Vec<DisturbancePulse<NQ>>,
}
