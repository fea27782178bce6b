//! The interface every state estimator implements, so that the closed loop runs any of them.
//!
//! Per sampling period the closed loop calls [`Estimator::update`] with the measurement
//! `y(t_k)`, reads [`Estimator::estimate`] for the controller, and after the plant has moved
//! calls [`Estimator::predict`] with the input that was held. An estimator owns its
//! workspaces; neither call allocates.

use super::hinf_filter::{FilterError, UpdateInfo};
use crate::model::CraneModel;
use nalgebra::{SMatrix, SVector};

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
    fn update(&mut self, y: &SVector<f64, NY>) -> Result<UpdateInfo<NY>, FilterError>;
    /// Time update over one period `ts` with the input `u` held.
    fn predict(
        &mut self,
        model: &M::Params,
        u: &SVector<f64, NU>,
        ts: f64,
    ) -> Result<(), FilterError>;
    /// The current estimate.
    fn estimate(&self) -> &SVector<f64, NX>;
    /// The estimate of a constant disturbance on the inputs, for an estimator that keeps one
    /// (the closed loop hands it to the controller to cancel).
    fn input_disturbance(&self) -> Option<&SVector<f64, NU>> {
        None
    }
    /// Measurements refused since the last reset (a sensor-fault gate); 0 for an estimator
    /// without one.
    fn rejected_measurements(&self) -> usize {
        0
    }
}
