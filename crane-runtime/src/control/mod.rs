//! Control laws: the [`Controller`] interface, the nonlinear H-infinity controller of the paper
//! (Sections 4.2-4.3, and its LQR limit), the fixed-gain LQR baseline, and the
//! equilibrium/feedforward inputs they share.

pub mod channel;
pub mod equilibrium;
mod feedback;
pub mod hinf;
pub mod interface;
pub mod lqr;
#[cfg(feature = "alloc")]
pub mod nmpc;
pub mod params;
pub mod shaping;
pub mod stats;

pub use channel::point_force_channel;
pub use equilibrium::{consistent_setpoint, equilibrium_input, reference_input};
pub use feedback::IntegralState;
pub use hinf::{NonlinearHinfController, RhoLevel};
pub use interface::{ControlError, Controller, SetpointPreview, StepInfo, StepStatus};
pub use lqr::FixedGainLqr;
#[cfg(feature = "alloc")]
pub use nmpc::{NmpcController, NmpcParams};
pub use params::{ControllerParams, DisturbanceChannel, LinearizationInput, RhoBackoff};
#[cfg(feature = "alloc")]
pub use shaping::{ShapedLqr, ShaperParams};
pub use stats::{FixedGainStats, HinfStats};
