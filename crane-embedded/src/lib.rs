//! The control core as firmware links it: `#![no_std]`, no allocator, the model generated from
//! `model/tower_crane.ron`, and one control period (filter update, linearization, Riccati solve,
//! gain, filter prediction) on caller-owned state. CI checks this crate on its own, so that
//! neither the generated code nor the library can pick up `std` or `alloc` unnoticed.

#![no_std]

use crane_runtime::control::{ControlError, ControllerParams, NonlinearHinfController};
use crane_runtime::estimate::{FilterError, HinfFilterParams, HinfKalmanFilter};
use crane_runtime::nalgebra::SVector;

/// The tower crane of `model/tower_crane.ron`.
#[derive(crane_derive::CraneModel)]
#[crane(model = "model/tower_crane.ron")]
pub struct Tower;

type Params = <Tower as crane_runtime::CraneModel<4, 8, 2>>::Params;

/// Everything one control loop keeps between periods, built once.
pub struct Loop {
    params: Params,
    controller: NonlinearHinfController<Tower, 4, 8, 2>,
    filter: HinfKalmanFilter<Tower, 4, 8, 2, 4>,
}

/// Why a period failed.
#[derive(Debug)]
pub enum LoopError {
    /// The controller failed.
    Control(ControlError),
    /// The filter failed.
    Filter(FilterError),
}

impl Loop {
    /// A loop at the model's default parameters, starting from the estimate `x0`.
    pub fn new(
        controller: ControllerParams<8, 2>,
        filter: HinfFilterParams<8, 4>,
        x0: [f64; 8],
    ) -> Result<Self, LoopError> {
        Ok(Loop {
            params: Params::default(),
            controller: NonlinearHinfController::new(controller).map_err(LoopError::Control)?,
            filter: HinfKalmanFilter::new(filter, SVector::from(x0)).map_err(LoopError::Filter)?,
        })
    }

    /// One sampling period: measurement `y` in, input `u` out (held until the next call).
    pub fn period(&mut self, y: [f64; 4], x_d: [f64; 8], ts: f64) -> Result<[f64; 2], LoopError> {
        self.filter
            .update(&SVector::from(y))
            .map_err(LoopError::Filter)?;
        let x_hat = *self.filter.estimate();
        let step = self
            .controller
            .step(&self.params, &x_hat, &SVector::from(x_d), &SVector::zeros())
            .map_err(LoopError::Control)?;
        self.filter
            .predict(&self.params, &step.u, ts)
            .map_err(LoopError::Filter)?;
        Ok(step.u.into())
    }
}
