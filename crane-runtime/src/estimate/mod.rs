//! State estimation: the [`Estimator`] interface and the H-infinity Kalman filter of paper
//! Section 5.2.

pub mod expm;
pub mod hinf_filter;
pub mod interface;
pub mod params;

pub use expm::{expm, ExpmError};
pub use hinf_filter::{FilterError, FilterStats, HinfKalmanFilter, UpdateInfo};
pub use interface::Estimator;
pub use params::HinfFilterParams;
