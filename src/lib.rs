//! crane: dynamics and nonlinear H-infinity control of underactuated cranes.
pub use crane_runtime as runtime;
