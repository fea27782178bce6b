//! State estimation: the [`Estimator`] interface and the H-infinity Kalman filter of paper
//! Section 5.2.

pub mod disturbance;
pub mod hinf_filter;
pub mod interface;
pub mod params;

pub use crate::linalg::{expm, ExpmError};
pub use disturbance::{DisturbanceState, InputDisturbanceModel};
pub use hinf_filter::{FilterError, FilterStats, HinfKalmanFilter, UpdateInfo};
pub use interface::{EstimateError, Estimator};
pub use params::{HinfFilterParams, InnovationGate};
