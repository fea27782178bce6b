//! One closed-loop test of a study: start, setpoint schedule, length, disturbances.

use crane_runtime::simulate::{DisturbancePulse, Gust, Reference, SensorFault, Turbulence};

/// Wind on a named point, resolved (every value checked; the point is one of the model's).
#[derive(Clone, Debug, PartialEq)]
pub struct WindSettings {
    /// The named point.
    pub point: String,
    /// Steady world-frame force, N.
    pub steady: [f64; 3],
    /// 1-cosine gusts.
    pub gusts: Vec<Gust>,
    /// Coloured turbulence.
    pub turbulence: Option<Turbulence>,
}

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
    /// A constant load on the inputs at the plant, `(input index, value)`.
    pub load: Vec<(usize, f64)>,
    /// A faulty sensor.
    pub sensor_fault: Option<SensorFault>,
    /// Wind on a named point.
    pub wind: Option<WindSettings>,
    /// Measurement delay, whole sampling periods.
    pub delay: usize,
    /// Plant parameters of this test, `(parameter index, value)`, on top of the run's.
    pub plant: Vec<(usize, f64)>,
}
