//! The interface every state estimator implements, so that the closed loop runs any of them.
//!
//! Per sampling period the closed loop calls [`Estimator::update`] with the measurement
//! `y(t_k)`, reads [`Estimator::estimate`] for the controller, and after the plant has moved
//! calls [`Estimator::predict`] with the input that was held. An estimator owns its
//! settings, workspaces and statistics (its own [`LawStats`] type); neither call allocates
//! or reads a clock. Failures are law-neutral [`EstimateError`]s; an estimator's own error
//! type maps into them (the H-infinity filter's [`FilterError`](super::FilterError)).

use crate::model::{CraneModel, DynamicsError};
use crate::stats::LawStats;
use core::fmt;
use nalgebra::{SMatrix, SVector};

/// Why an estimator's update or prediction failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EstimateError {
    /// Measurement `index` is NaN or infinite.
    NonFiniteMeasurement { index: usize },
    /// The input, period or prior given to the estimator is not finite.
    NonFiniteInput,
    /// The estimate left every sensible range or became non-finite (`what` says how).
    NonFiniteEstimate { what: &'static str },
    /// Measured output `output` was refused `periods` updates in a row (last normalized
    /// innovation `nis`): a stuck, dead or disconnected sensor.
    SensorFault {
        output: usize,
        periods: usize,
        nis: f64,
    },
    /// The model could not be evaluated at the estimate.
    Dynamics(DynamicsError),
    /// A numerical step failed (`what` is the sentence saying which).
    Numerical { what: &'static str },
}

impl fmt::Display for EstimateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EstimateError::NonFiniteMeasurement { index } => {
                write!(f, "measurement {index} is not finite")
            }
            EstimateError::NonFiniteInput => write!(f, "filter input is not finite"),
            EstimateError::NonFiniteEstimate { what } => write!(f, "{what}"),
            EstimateError::SensorFault {
                output,
                periods,
                nis,
            } => write!(
                f,
                "measured output {output} failed its innovation check {periods} times in a row \
                 (normalized innovation {nis:.3e}): the sensor is stuck, dead or disconnected"
            ),
            EstimateError::Dynamics(e) => write!(f, "filter model evaluation failed: {e}"),
            EstimateError::Numerical { what } => write!(f, "{what}"),
        }
    }
}

impl core::error::Error for EstimateError {}

/// A state estimator for model `M` from `NY` measured outputs `y = C x + v`.
pub trait Estimator<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// The output matrix `C` the estimator assumes.
    fn output_matrix(&self) -> &SMatrix<f64, NY, NX>;
    /// Restarts from the prior estimate `x0`.
    fn reset(&mut self, x0: &SVector<f64, NX>);
    /// Measurement update with `y`.
    fn update(&mut self, y: &SVector<f64, NY>) -> Result<(), EstimateError>;
    /// Time update over one period `ts` with the input `u` held.
    fn predict(
        &mut self,
        model: &M::Params,
        u: &SVector<f64, NU>,
        ts: f64,
    ) -> Result<(), EstimateError>;
    /// The current estimate.
    fn estimate(&self) -> &SVector<f64, NX>;
    /// The estimate of a constant disturbance on the inputs, for an estimator that keeps one
    /// (the closed loop hands it to the controller to cancel).
    fn input_disturbance(&self) -> Option<&SVector<f64, NU>> {
        None
    }
    /// Statistics since the last reset, as the estimator's own type.
    fn stats(&self) -> &dyn LawStats;
}
