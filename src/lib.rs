//! crane: dynamics and nonlinear H-infinity control of underactuated cranes.
//!
//! The models are generated at build time from `model/*.ron` by `crane-derive` ([`models`]);
//! [`registry`] makes them available by name to the command line, [`study`] reads their
//! studies (`model/*.study.ron`) and runs them, [`report`] writes tables, CSV and figures.

pub use crane_runtime as runtime;

// First: the build script's `with_model!` is in scope for the modules below.
#[macro_use]
pub mod models;

pub mod basin;
pub mod compare;
pub mod error;
pub mod montecarlo;
pub mod ocp;
pub mod registry;
pub mod report;
pub mod study;
