//! A baseline: LQR with a gain fixed at the setpoint.
//!
//! The gain is computed once per setpoint, from the linearization at the setpoint and its
//! equilibrium input `(x_d, u_eq(x_d))`, as the `rho -> infinity` limit of the paper's design
//! (the same `Q`, `r` and gain formula, eq. 99 without the disturbance term):
//!
//! ```text
//! A'P + PA + Q - (2/r) P B B' P = 0,   K = (1/r) B'P,   u = u_eq(x_d) - K (x_hat - x_d)
//! ```
//!
//! and kept while the setpoint stays; a new setpoint (a jump, or every step of a moving
//! reference) recomputes it. It is what a designer who linearizes once around the operating
//! point would build, so comparing it with the per-step laws shows what relinearizing buys.

use super::equilibrium::equilibrium_input;
use super::feedback::{check_step_inputs, state_feedback, FeedbackState, ReferenceMemo};
use super::interface::{ControlError, Controller, StepInfo, StepStatus};
use super::params::ControllerParams;
use super::stats::FixedGainStats;
use crate::linalg::{solve_care, RiccatiWorkspace};
use crate::model::CraneModel;
use crate::stats::LawStats;
use core::marker::PhantomData;
use nalgebra::{SMatrix, SVector};

/// LQR with the gain of the setpoint's linearization.
#[derive(Clone, Debug)]
pub struct FixedGainLqr<M, const NQ: usize, const NX: usize, const NU: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    params: ControllerParams<NX, NU>,
    feedback: FeedbackState<NU>,
    /// The plant's reference input of the last setpoint.
    reference: ReferenceMemo<M::Params, NX, NU>,
    workspace: RiccatiWorkspace<NX>,
    p: SMatrix<f64, NX, NX>,
    k: SMatrix<f64, NU, NX>,
    /// The setpoint the gain belongs to.
    gain_at: Option<SVector<f64, NX>>,
    stats: FixedGainStats,
    _model: PhantomData<fn() -> M>,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> FixedGainLqr<M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// A controller with no gain yet; checks the parameters (`rho` is not used).
    pub fn new(params: ControllerParams<NX, NU>) -> Result<Self, ControlError> {
        let limits = params.validate::<M, NQ>()?;
        Ok(FixedGainLqr {
            params,
            workspace: RiccatiWorkspace::new(),
            p: SMatrix::zeros(),
            k: SMatrix::zeros(),
            gain_at: None,
            stats: FixedGainStats::default(),
            feedback: FeedbackState::new(limits, super::hinf::drives::<M, NQ, NX, NU>()),
            reference: ReferenceMemo::new(),
            _model: PhantomData,
        })
    }

    /// The gain in force.
    pub fn gain(&self) -> &SMatrix<f64, NU, NX> {
        &self.k
    }
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> Controller<M, NQ, NX, NU>
    for FixedGainLqr<M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn reset(&mut self, _u_prev: &SVector<f64, NU>) {
        self.workspace.reset();
        self.gain_at = None;
        self.stats = FixedGainStats::default();
        self.feedback.reset();
    }

    fn step(
        &mut self,
        model: &M::Params,
        x_hat: &SVector<f64, NX>,
        x_d: &SVector<f64, NX>,
        xdot_d: &SVector<f64, NX>,
    ) -> Result<StepInfo<NU>, ControlError> {
        check_step_inputs(x_hat, x_d, xdot_d)?;
        let mut status = StepStatus::Computed;
        if self.gain_at != Some(*x_d) {
            let u_eq = equilibrium_input::<M, NQ, NX, NU>(model, x_d)?;
            let lin = M::linearize(model, x_d, &u_eq)?;
            let s = lin.b * lin.b.transpose() * (2.0 / self.params.r);
            let mut p = self.p;
            self.stats.solves += 1;
            match solve_care::<NX>(
                &lin.a,
                &s,
                &self.params.q,
                &self.params.riccati,
                &mut self.workspace,
                &mut p,
            ) {
                Ok(info) => {
                    self.p = p;
                    self.k = lin.b.transpose() * self.p / self.params.r;
                    self.gain_at = Some(*x_d);
                    // Running mean over the successful solves.
                    let ok = (self.stats.solves - self.stats.failures) as f64;
                    self.stats.mean_iterations +=
                        (info.iterations as f64 - self.stats.mean_iterations) / ok;
                    self.stats.worst_residual = self.stats.worst_residual.max(info.residual);
                    if info.warm_started {
                        self.stats.warm_starts += 1;
                    }
                }
                Err(e) => {
                    self.stats.failures += 1;
                    if self.gain_at.is_none() {
                        return Err(ControlError::NoValidGain(e));
                    }
                    self.stats.stale_gain_steps += 1;
                    status = StepStatus::Kept;
                }
            }
        }
        let plant_ref =
            self.reference
                .plant_reference_input::<M, NQ>(&self.params, model, x_d, xdot_d)?;
        let (u_ref, u_unclipped, u, saturated) = state_feedback(
            &self.params,
            &self.k,
            &plant_ref,
            x_hat,
            x_d,
            &mut self.feedback,
        )?;
        Ok(StepInfo {
            u,
            u_unclipped,
            u_ref,
            saturated,
            status,
        })
    }

    fn stats(&self) -> &dyn LawStats {
        &self.stats
    }

    fn uses_reference_feedforward(&self) -> bool {
        self.params.feedforward
    }

    fn set_input_disturbance(&mut self, d: &SVector<f64, NU>) {
        self.feedback.set_disturbance(&self.params, d);
    }
}
