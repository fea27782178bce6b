//! Closed-loop simulation on the full nonlinear plant.
pub mod trajectory;

pub use trajectory::{RiccatiStats, Trajectory};
