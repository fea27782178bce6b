//! Runtime of crane: the model contract, dual numbers, Riccati solvers, the nonlinear
//! H-infinity controller, the H-infinity Kalman filter, the closed-loop simulator and reports.
//!
//! Pipeline at run time (paper Sections 3-6): linearize -> Riccati -> control -> estimate ->
//! simulate -> report.

pub mod control;
pub mod dual;
pub mod estimate;
pub mod handwritten;
pub mod linalg;
pub mod model;
pub mod report;
pub mod simulate;
pub mod study;
pub mod testing;

pub use model::{
    CoordinateInfo, CraneModel, DynamicsError, InputInfo, Linearization, ModelInfo, ParamInfo,
    Parameters, UnknownParameter,
};
