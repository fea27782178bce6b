//! Closed-loop simulation on the full nonlinear plant.

pub mod closed_loop;
pub mod disturbance;
pub mod plant;
pub mod reference;
pub mod trajectory;

pub use crate::clock::{Clock, NoClock};
pub use crate::integrate::{rk4_period, rk4_step, xdot_disturbed};
pub use crate::random::{splitmix64, GaussianNoise, SplitMix64, Xoshiro256StarStar};
pub use crate::stats::{StatValue, StatsRecord};
pub use closed_loop::{
    consistent_reference, simulate_closed_loop, simulate_closed_loop_timed, ClosedLoopSetup,
    InitialEstimate, SimulationError,
};
pub use disturbance::{
    Disturbance, DisturbanceError, DisturbancePulse, Gust, InputLoad, MeasurementDelay, PlantLoad,
    SensorFault, SensorFaultKind, Turbulence, Wind,
};
pub use plant::{Plant, PlantError};
pub use reference::{Reference, Sinusoid};
pub use trajectory::{Divergence, DivergenceReason, Trajectory};
