//! The control loop of a study's test driven from outside, as on a crane's own computer: at
//! each sampling instant a measurement comes in and the input goes out. The steps are those
//! of [`crane_runtime::simulate::simulate_closed_loop`] less the plant, the noise and the
//! disturbances: the filter's measurement update, the setpoint (made consistent for a law
//! with reference feedforward), the law, the filter's time update with the applied input.

use crate::error::{clause, failed, Error};
use crate::run::{load_study, settings, vector, ModelRef, RunOptions};
use crate::study::build_controller;
use crane_runtime::control::{consistent_setpoint, reference_input, Controller};
use crane_runtime::estimate::{Estimator, HinfKalmanFilter};
use crane_runtime::model::CraneModel;
use crane_runtime::simulate::{consistent_reference, InitialEstimate, Reference};
use nalgebra::SVector;

/// One step of a [`DrivenLoop`].
#[derive(Clone, Debug, PartialEq)]
pub struct LoopStep {
    /// The input to apply until the next sampling instant.
    pub u: Vec<f64>,
    /// The estimate after the measurement update.
    pub x_hat: Vec<f64>,
    /// The setpoint the law tracked.
    pub x_d: Vec<f64>,
    /// The law's per-step value with its name (the H-infinity law's `rho`), if it has one.
    pub trace: Option<(&'static str, f64)>,
}

/// A control loop driven from outside, for any model (object-safe).
pub trait DrivenLoop {
    /// One sampling instant with the measurement `y` (the model's outputs), and optionally a
    /// setpoint (a full state) in place of the test's reference.
    fn step(&mut self, y: &[f64], setpoint: Option<&[f64]>) -> Result<LoopStep, Error>;
    /// Back to `t = 0`: the next step starts the filter and the law again.
    fn reset(&mut self);
    /// The time of the next step, seconds.
    fn time(&self) -> f64;
    /// The sampling period, seconds.
    fn ts(&self) -> f64;
}

/// The control loop of test `n` of the study in force under `options`.
pub struct ControlLoop<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    model: M::Params,
    controller: Box<dyn Controller<M, NQ, NX, NU>>,
    filter: HinfKalmanFilter<M, NQ, NX, NU, NY>,
    reference: Reference<NX>,
    initial: InitialEstimate<NX>,
    ts: f64,
    k: usize,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    ControlLoop<M, NQ, NX, NU, NY>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// The loop of test `n` (1-based): the study's law and filter under `options`.
    pub fn new(model: &ModelRef, n: usize, options: &RunOptions) -> Result<Self, Error> {
        let study = load_study::<M, NQ, NX, NU, NY>(model, options)?;
        let scenario = study.scenario(n)?.clone();
        let s = settings::<M, NQ, NX, NU, NY>(&study, options)?;
        let controller = build_controller::<M, NQ, NX, NU>(&s.controller)
            .map_err(|e| failed(format!("the controller cannot be built: {}.", clause(e))))?;
        let filter_error = |e| failed(format!("the filter cannot be built: {}.", clause(e)));
        let mut filter = HinfKalmanFilter::<M, NQ, NX, NU, NY>::new(s.filter, SVector::zeros())
            .map_err(filter_error)?;
        if let Some(d) = s.disturbance_model {
            filter = filter.with_input_disturbance(d).map_err(filter_error)?;
        }
        Ok(ControlLoop {
            model: s.model,
            controller,
            filter,
            reference: scenario.reference,
            initial: study.initial_estimate,
            ts: s.controller.ts(),
            k: 0,
        })
    }
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize> DrivenLoop
    for ControlLoop<M, NQ, NX, NU, NY>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn step(&mut self, y: &[f64], setpoint: Option<&[f64]>) -> Result<LoopStep, Error> {
        let t = self.k as f64 * self.ts;
        let y = vector::<NY>("y", y)?;
        let setpoint = setpoint.map(|s| vector::<NX>("setpoint", s)).transpose()?;
        let at = |what: String| failed(format!("at t = {t:.3} s: {what}"));
        if self.k == 0 {
            let x_hat0 = match self.initial {
                InitialEstimate::Given(x) => SVector::from(x),
                // Outside a simulation the true state is not known: start from the measurement.
                InitialEstimate::TrueState | InitialEstimate::FirstMeasurement => {
                    self.filter.output_matrix().transpose() * y
                }
            };
            self.filter.reset(x_hat0);
            let (xd0, xdd0) = self.reference.at(0.0);
            let u0 = reference_input::<M, NQ, NX, NU>(&self.model, &xd0, &xdd0)
                .map_err(|e| at(format!("linearization failed: {e}.")))?;
            self.controller.reset(&u0);
        }
        self.filter.update(&y).map_err(|e| at(format!("{e}.")))?;
        let x_hat = *self.filter.estimate();
        if let Some(d) = self.filter.input_disturbance() {
            self.controller.set_input_disturbance(d);
        }
        let feedforward = self.controller.uses_reference_feedforward();
        let zero = SVector::<f64, NX>::zeros();
        let (x_d, xdot_d) = match setpoint {
            Some(s) if feedforward => {
                let (c, _) = consistent_setpoint::<M, NQ, NX, NU>(&self.model, &s, &zero)
                    .map_err(|e| at(format!("linearization failed: {e}.")))?;
                (c, zero)
            }
            Some(s) => (s, zero),
            None => {
                let (x_d, xdot_d) = self.reference.at(t);
                if feedforward {
                    let c = consistent_reference::<M, NQ, NX, NU>(&self.model, &self.reference, t)
                        .map_err(|e| at(format!("linearization failed: {e}.")))?;
                    (c, xdot_d)
                } else {
                    (x_d, xdot_d)
                }
            }
        };
        let step = self
            .controller
            .step(&self.model, &x_hat, &x_d, &xdot_d)
            .map_err(|e| at(format!("{e}.")))?;
        self.filter
            .predict(&self.model, &step.u, self.ts)
            .map_err(|e| at(format!("{e}.")))?;
        self.k += 1;
        Ok(LoopStep {
            u: step.u.as_slice().to_vec(),
            x_hat: x_hat.as_slice().to_vec(),
            x_d: x_d.as_slice().to_vec(),
            trace: self.controller.step_trace(),
        })
    }

    fn reset(&mut self) {
        self.k = 0;
    }

    fn time(&self) -> f64 {
        self.k as f64 * self.ts
    }

    fn ts(&self) -> f64 {
        self.ts
    }
}
