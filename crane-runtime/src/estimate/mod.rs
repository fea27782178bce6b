//! State estimation: the H-infinity Kalman filter of paper Section 5.2 and the matrix
//! exponential it discretizes with.

pub mod hinf_filter;
pub mod params;

pub use crate::linalg::{expm, ExpmError};
pub use hinf_filter::{FilterError, FilterStats, HinfKalmanFilter, UpdateInfo};
pub use params::HinfFilterParams;
