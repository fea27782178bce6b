//! crane: dynamics and nonlinear H-infinity control of underactuated cranes.
//!
//! The models are generated at build time from `model/*.ron` by `crane-derive` ([`models`]);
//! [`registry`] is the table of them by key, [`study`] reads their studies
//! (`model/*.study.ron`), [`run`] sets a closed-loop run up as the command line does, and the
//! operations live each in its module, generic over the model: [`eval()`], [`simulate()`],
//! [`compare()`], [`montecarlo()`], [`basin()`], [`tune()`], [`ocp()`], [`control_loop`]; the
//! same operations for a model picked by key are [`registry::AnyModel`]'s. [`report`] writes
//! tables, CSV, figures and replays. The command line (`crane`) and the Python package
//! (`crane-py`) are front ends over these.

pub use crane_runtime as runtime;

// First: the build script's `with_model!` is in scope for the modules below.
#[macro_use]
pub mod models;

pub mod any_model;
pub mod basin;
pub mod compare;
pub mod control_loop;
pub mod error;
pub mod eval;
pub mod montecarlo;
pub mod ocp;
pub mod registry;
pub mod report;
pub mod run;
pub mod simulate;
pub mod study;
pub mod tune;

pub use basin::basin;
pub use compare::compare;
pub use eval::eval;
pub use montecarlo::montecarlo;
pub use ocp::ocp;
pub use simulate::simulate;
pub use tune::tune;
