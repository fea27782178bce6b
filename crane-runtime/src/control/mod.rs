//! Nonlinear H-infinity control.
pub mod controller;
pub mod equilibrium;
pub mod params;
pub use controller::{ControlError, NonlinearHinfController, StepInfo};
pub use equilibrium::{consistent_setpoint, equilibrium_input, reference_input};
pub use params::ControllerParams;
