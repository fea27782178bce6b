//! Control laws: the [`Controller`] interface, the nonlinear H-infinity controller of the paper
//! (Sections 4.2-4.3) and the equilibrium/feedforward inputs they share.

pub mod equilibrium;
pub mod hinf;
pub mod interface;
pub mod params;
pub mod stats;

pub use equilibrium::{consistent_setpoint, equilibrium_input, reference_input};
pub use hinf::NonlinearHinfController;
pub use interface::{ControlError, Controller, StepInfo};
pub use params::{ControllerParams, RhoBackoff};
pub use stats::RiccatiStats;
