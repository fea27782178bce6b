//! Closed-loop simulation on the full nonlinear plant.

pub mod closed_loop;
pub mod integrate;
pub mod noise;
pub mod plant;
pub mod reference;
pub mod trajectory;

pub use closed_loop::{
    consistent_reference, disturbance_at, simulate_closed_loop, ClosedLoopSetup, DisturbancePulse,
    InitialEstimate, SimulationError,
};
pub use integrate::{rk4_period, rk4_step, xdot_disturbed};
pub use noise::{splitmix64, GaussianNoise, Xoshiro256StarStar};
pub use plant::{Plant, PlantError};
pub use reference::{Reference, Sinusoid};
pub use trajectory::{RiccatiStats, Trajectory};
