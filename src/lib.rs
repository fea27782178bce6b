//! crane: dynamics and nonlinear H-infinity control of underactuated cranes.
//!
//! The built-in models are generated at build time from `model/*.ron` by `crane-derive`;
//! [`registry`] makes them available by name to the command line.

pub use crane_runtime as runtime;

pub mod default_study;
pub mod models;
pub mod registry;
pub mod report;
pub mod study;
