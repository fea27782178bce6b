//! The nonlinear H-infinity state-feedback controller (paper Sections 4.2-4.3).
//!
//! At each sampling instant t_k:
//!
//! ```text
//! (A, B) = Jacobians at (x*, u*) = (x_hat(t_k), u(t_{k-1}))             (eqs. 94-95)
//! A'P + PA + Q - P ((2/r) B B' - (1/rho^2) L L') P = 0                    (eq. 99/107)
//! K = (1/r) B'P,   u = u_eq(x_d) - K (x_hat - x_d),  clipped to the limits (eq. 98/108)
//! ```
//!
//! Optionally the error is bounded componentwise before the gain
//! ([`ControllerParams::error_limits`]); off by default.
//!
//! The Riccati solve is warm-started from the previous P. When a solve fails (no stabilizing
//! solution at this operating point, or no convergence) the controller keeps the last valid
//! gain and counts the failure; only a failure before any valid gain is an error.

use super::feedback::{check_step_inputs, state_feedback, FeedbackState, IntegralState};
use super::interface::{ControlError, Controller, StepInfo};
use super::params::ControllerParams;
use super::stats::RiccatiStats;
use crate::linalg::{solve_care, RiccatiError, RiccatiWorkspace};
use crate::model::CraneModel;
use core::marker::PhantomData;
use nalgebra::{SMatrix, SVector};

/// Nonlinear H-infinity controller for model `M`, with its Riccati workspace and last gain.
#[derive(Clone, Debug)]
pub struct NonlinearHinfController<M, const NQ: usize, const NX: usize, const NU: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    params: ControllerParams<NX, NU>,
    /// `(1/rho^2) L L'`, the constant part of `S` (eq. 99), formed once.
    disturbance_term: SMatrix<f64, NX, NX>,
    feedback: FeedbackState<NU>,
    workspace: RiccatiWorkspace<NX>,
    p: SMatrix<f64, NX, NX>,
    p_trial: SMatrix<f64, NX, NX>,
    k: SMatrix<f64, NU, NX>,
    has_gain: bool,
    u_prev: SVector<f64, NU>,
    solves: usize,
    failures: usize,
    warm_starts: usize,
    time_sum: f64,
    time_worst: f64,
    iterations_sum: usize,
    worst_residual: f64,
    rho_backoff_steps: usize,
    stale_gain_steps: usize,
    max_rho: f64,
    /// The attenuation level of the gain in force.
    rho_used: f64,
    _model: PhantomData<fn() -> M>,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> NonlinearHinfController<M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// A controller with no gain yet and `u(t_{-1}) = 0`; checks the parameters.
    pub fn new(params: ControllerParams<NX, NU>) -> Result<Self, ControlError> {
        let limits = params.validate::<M, NQ>()?;
        let rho = params.rho;
        let disturbance_term = params.l * params.l.transpose() * (1.0 / (params.rho * params.rho));
        Ok(NonlinearHinfController {
            disturbance_term,
            params,
            workspace: RiccatiWorkspace::new(),
            p: SMatrix::zeros(),
            p_trial: SMatrix::zeros(),
            k: SMatrix::zeros(),
            has_gain: false,
            u_prev: SVector::zeros(),
            solves: 0,
            failures: 0,
            warm_starts: 0,
            time_sum: 0.0,
            time_worst: 0.0,
            iterations_sum: 0,
            worst_residual: 0.0,
            rho_backoff_steps: 0,
            stale_gain_steps: 0,
            max_rho: 0.0,
            rho_used: rho,
            feedback: FeedbackState {
                limits,
                integral: IntegralState::new(drives::<M, NQ, NX, NU>()),
            },
            _model: PhantomData,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ControllerParams<NX, NU> {
        &self.params
    }

    /// The input limits in force (the controller's own, else the model's).
    pub fn limits(&self) -> &[Option<(f64, f64)>; NU] {
        &self.feedback.limits
    }

    /// The current gain `K = (1/r) B'P` (zero before the first valid solve).
    pub fn gain(&self) -> &SMatrix<f64, NU, NX> {
        &self.k
    }

    /// The last valid Riccati solution.
    pub fn riccati_solution(&self) -> &SMatrix<f64, NX, NX> {
        &self.p
    }

    /// The last applied input `u(t_{k-1})`, the next linearization input.
    pub fn last_input(&self) -> &SVector<f64, NU> {
        &self.u_prev
    }

    /// Forgets gain, P and statistics; the next linearization uses `u_prev`.
    pub fn reset(&mut self, u_prev: SVector<f64, NU>) {
        self.workspace.reset();
        self.p = SMatrix::zeros();
        self.k = SMatrix::zeros();
        self.has_gain = false;
        self.u_prev = u_prev;
        self.solves = 0;
        self.failures = 0;
        self.warm_starts = 0;
        self.time_sum = 0.0;
        self.time_worst = 0.0;
        self.iterations_sum = 0;
        self.worst_residual = 0.0;
        self.rho_backoff_steps = 0;
        self.stale_gain_steps = 0;
        self.max_rho = 0.0;
        self.rho_used = self.params.rho;
        self.feedback.integral.z = [0.0; NU];
    }

    /// Statistics of the solves so far (in the run record's format).
    pub fn riccati_stats(&self) -> RiccatiStats {
        let ok = self.solves - self.failures;
        RiccatiStats {
            solves: self.solves,
            failures: self.failures,
            warm_starts: self.warm_starts,
            mean_time: if self.solves > 0 {
                self.time_sum / self.solves as f64
            } else {
                0.0
            },
            worst_time: self.time_worst,
            mean_iterations: if ok > 0 {
                self.iterations_sum as f64 / ok as f64
            } else {
                0.0
            },
            worst_residual: self.worst_residual,
            rho_backoff_steps: self.rho_backoff_steps,
            stale_gain_steps: self.stale_gain_steps,
            max_rho: self.max_rho,
        }
    }

    /// One sampling instant: linearize at `(x_hat, u(t_{k-1}))`, solve, and return the input.
    ///
    /// `xdot_d` is the setpoint's time derivative; it is used only with
    /// `params.feedforward` (pass zeros for a constant setpoint).
    pub fn step(
        &mut self,
        model: &M::Params,
        x_hat: &SVector<f64, NX>,
        x_d: &SVector<f64, NX>,
        xdot_d: &SVector<f64, NX>,
    ) -> Result<StepInfo<NU>, ControlError> {
        check_step_inputs(x_hat, x_d, xdot_d)?;
        let lin = M::linearize(model, x_hat, &self.u_prev)?;
        // The same expression as `hinf_quadratic_term` (bit for bit: B B' and L L' are exactly
        // symmetric), with the constant L L' / rho^2 formed once.
        let bbt = lin.b * lin.b.transpose() * (2.0 / self.params.r);
        #[cfg(feature = "std")]
        let start = std::time::Instant::now();
        // Attempt 0 at rho, then the gamma-iteration (see `RhoBackoff`).
        let backoff = self.params.rho_backoff;
        let attempts = if self.params.rho.is_infinite() {
            1
        } else {
            1 + backoff.max_raises + usize::from(backoff.lqr_limit)
        };
        let mut outcome = None;
        let mut first_error = None;
        for attempt in 0..attempts {
            let lqr = backoff.lqr_limit && attempt == attempts - 1 && attempt > 0;
            let rho = if lqr {
                f64::INFINITY
            } else {
                self.params.rho * crane_math::powi(backoff.factor, attempt as i32)
            };
            // The same expression as `hinf_quadratic_term` (bit for bit at attempt 0: B B' and
            // L L' are exactly symmetric), with the constant L L' / rho^2 formed once.
            let s = if attempt == 0 {
                bbt - self.disturbance_term
            } else if lqr {
                bbt
            } else {
                let scale = self.params.rho / rho;
                bbt - self.disturbance_term * (scale * scale)
            };
            self.p_trial = self.p;
            let result = solve_care::<NX>(
                &lin.a,
                &s,
                &self.params.q,
                &self.params.riccati,
                &mut self.workspace,
                &mut self.p_trial,
            );
            match result {
                Ok(info) => {
                    outcome = Some((info, rho));
                    break;
                }
                Err(e) => {
                    if attempt == 0 {
                        self.failures += 1;
                        first_error = Some(e);
                    }
                    if !matches!(e, RiccatiError::NoStabilizingSolution { .. }) {
                        // Raising rho only helps when the solution was lost to the attenuation
                        // level, not when the solver itself failed.
                        break;
                    }
                }
            }
        }
        #[cfg(feature = "std")]
        let solve_time = start.elapsed().as_secs_f64();
        #[cfg(not(feature = "std"))]
        let solve_time = 0.0;
        self.solves += 1;
        self.time_sum += solve_time;
        self.time_worst = self.time_worst.max(solve_time);
        let riccati = match outcome {
            Some((info, rho)) => {
                self.p = self.p_trial;
                self.k = lin.b.transpose() * self.p / self.params.r;
                self.has_gain = true;
                if info.warm_started {
                    self.warm_starts += 1;
                }
                if rho != self.params.rho {
                    self.rho_backoff_steps += 1;
                }
                self.rho_used = rho;
                self.max_rho = self.max_rho.max(rho);
                self.iterations_sum += info.iterations;
                self.worst_residual = self.worst_residual.max(info.residual);
                Some(info)
            }
            None => {
                if !self.has_gain {
                    let e = first_error.unwrap_or(RiccatiError::InvalidParams {
                        what: "no attempt was made",
                    });
                    return Err(ControlError::NoValidGain(e));
                }
                self.stale_gain_steps += 1;
                None
            }
        };
        let (u_ref, u_unclipped, u, saturated) = state_feedback::<M, NQ, NX, NU>(
            &self.params,
            &self.k,
            model,
            x_hat,
            x_d,
            xdot_d,
            &mut self.feedback,
        )?;
        self.u_prev = u;
        Ok(StepInfo {
            u,
            u_unclipped,
            u_ref,
            saturated,
            riccati,
            rho: self.rho_used,
            solve_time,
        })
    }
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> Controller<M, NQ, NX, NU>
    for NonlinearHinfController<M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn reset(&mut self, u_prev: &SVector<f64, NU>) {
        NonlinearHinfController::reset(self, *u_prev);
    }

    fn step(
        &mut self,
        model: &M::Params,
        x_hat: &SVector<f64, NX>,
        x_d: &SVector<f64, NX>,
        xdot_d: &SVector<f64, NX>,
    ) -> Result<StepInfo<NU>, ControlError> {
        NonlinearHinfController::step(self, model, x_hat, x_d, xdot_d)
    }

    fn stats(&self) -> RiccatiStats {
        self.riccati_stats()
    }

    fn uses_reference_feedforward(&self) -> bool {
        self.params.feedforward
    }
}

/// The coordinate each input drives.
pub(crate) fn drives<M, const NQ: usize, const NX: usize, const NU: usize>() -> [usize; NU]
where
    M: CraneModel<NQ, NX, NU>,
{
    let inputs = M::info().inputs;
    core::array::from_fn(|j| inputs.get(j).map_or(usize::MAX / 4, |i| i.drives))
}
