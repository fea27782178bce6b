//! crane: dynamics and nonlinear H-infinity control of underactuated cranes.
//!
//! The models are generated at build time from `model/*.ron` by `crane-derive` ([`models`]);
//! [`registry`] makes them available by name to the command line, [`study`] reads their
//! studies (`model/*.study.ron`) and runs them, [`report`] writes tables, CSV and figures.

pub use crane_runtime as runtime;

pub mod compare;
pub mod error;
pub mod models;
pub mod montecarlo;
pub mod registry;
pub mod report;
pub mod study;
