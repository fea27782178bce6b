//! The NMPC behind the [`Controller`] interface: a thin adapter over [`OcpSolver`] that keeps
//! the law's own statistics ([`NmpcStats`]).
//!
//! Each step: the stage references are the previewed setpoint `x_d,k = x_d(t + k h)`
//! ([`Controller::preview`], `k = 0..N`) and its reference input
//! `u_d,k = u_ref(x_d,k, x_d'(t + k h))` ([`reference_input`]: the input whose actuated
//! accelerations are those of the reference), less the input disturbance estimate when that
//! is cancelled; without a preview every stage holds the step's `x_d` and its reference
//! input. The law asks the closed loop for both the preview and the consistent setpoint
//! ([`Controller::uses_reference_feedforward`]: the swing a moving reference requires), so its
//! stage references are a motion the crane can follow. `P_f` is recomputed when the last
//! stage's reference moves, and the problem from
//! `x_0 = x_hat` is solved by one real-time iteration (or by full SQP);
//! the first step after a reset iterates to convergence from a cold start. The applied input
//! is `u_0`.
//!
//! When a step fails (QP, model or terminal weight), the law degrades in three stages, each
//! counted in [`NmpcStats`] and reported as [`StepStatus::Kept`]:
//!
//! 1. while fewer steps in a row than the periods a plan covers
//!    ([`NmpcParams::plan_periods`]) have failed, the last solved step's plan is kept and its
//!    input at the present instant applied (the plan shifted by the failed periods);
//! 2. after that, or with no plan since the last reset, the terminal LQR
//!    `u = u_d - (1/r) B(x_d)' P_f (x - x_d)` ([`OcpSolver::terminal_lqr`]) is applied,
//!    clipped to the limits;
//! 3. at [`NmpcParams::max_consecutive_failures`] failures in a row (or with neither a plan
//!    nor a terminal weight) the step returns [`ControlError::Failed`].
//!
//! After a failure the next step starts cold (from the reference, not along the iterate the
//! failed QP was linearized at).

use super::constraints::clip;
use super::options::{NmpcMode, NmpcParams};
use super::rti::rti_step;
use super::sqp::{OcpError, OcpInfo, OcpProblem, OcpSolver};
use crate::control::equilibrium::reference_input;
use crate::control::feedback::check_step_inputs;
use crate::control::interface::{ControlError, Controller, SetpointPreview, StepInfo, StepStatus};
use crate::stats::{LawStats, Stat, StatValue};
use alloc::vec;
use alloc::vec::Vec;
use core::any::Any;
use nalgebra::SVector;

use crate::model::CraneModel;

/// What the NMPC did since its last reset.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NmpcStats {
    /// Control steps.
    pub steps: usize,
    /// SQP iterations (QPs) over all steps.
    pub sqp_iterations: usize,
    /// Interior-point iterations over all QPs.
    pub qp_iterations: usize,
    /// The most interior-point iterations of one QP step.
    pub max_qp_iterations: usize,
    /// Steps that failed (a kept plan or the terminal LQR was applied).
    pub failures: usize,
    /// Failed steps that applied the shifted previous plan.
    pub kept_plans: usize,
    /// Failed steps that applied the terminal LQR.
    pub lqr_fallbacks: usize,
    /// The most failed steps in a row.
    pub max_consecutive_failures: usize,
    /// Steps whose full SQP stopped at `max_iterations` above the tolerance.
    pub unconverged: usize,
    /// The KKT residual at the last step's last linearization.
    pub last_kkt: f64,
    /// The largest such residual.
    pub worst_kkt: f64,
    /// Riccati solves of the terminal weight.
    pub terminal_solves: usize,
    /// The last failure, if any.
    pub last_error: Option<OcpError>,
}

/// Nonlinear model predictive control of model `M` (module docs).
#[derive(Clone, Debug)]
pub struct NmpcController<M, const NQ: usize, const NX: usize, const NU: usize> {
    solver: OcpSolver<M, NQ, NX, NU>,
    disturbance: SVector<f64, NU>,
    warm: bool,
    /// Failed steps in a row.
    consecutive: usize,
    /// The inputs `u_0..u_{N-1}` of the last solved step (valid when `has_plan`).
    plan: Vec<SVector<f64, NU>>,
    has_plan: bool,
    stats: NmpcStats,
    last: OcpInfo,
    /// A preview was handed over for the next step.
    previewed: bool,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> NmpcController<M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// A controller for `params` (checked), its workspaces sized once.
    pub fn new(params: NmpcParams<NX, NU>) -> Result<Self, ControlError> {
        let solver = OcpSolver::new(params)?;
        let n = solver.params().intervals;
        Ok(NmpcController {
            disturbance: SVector::zeros(),
            warm: false,
            consecutive: 0,
            plan: vec![SVector::zeros(); n],
            has_plan: false,
            stats: NmpcStats::default(),
            last: OcpInfo::default(),
            previewed: false,
            solver,
        })
    }

    /// The law's statistics since the last reset.
    pub fn nmpc_stats(&self) -> &NmpcStats {
        &self.stats
    }

    /// What the last step's solve did.
    pub fn last_info(&self) -> &OcpInfo {
        &self.last
    }

    /// The solver (its plan: predicted states and inputs).
    pub fn solver(&self) -> &OcpSolver<M, NQ, NX, NU> {
        &self.solver
    }

    /// The input of a failed step (module docs: a kept plan, the terminal LQR, or an error).
    fn fallback(
        &mut self,
        model: &M::Params,
        prob: &OcpProblem<NX, NU>,
        e: OcpError,
    ) -> Result<SVector<f64, NU>, ControlError> {
        self.stats.failures += 1;
        self.stats.last_error = Some(e);
        self.consecutive += 1;
        self.stats.max_consecutive_failures =
            self.stats.max_consecutive_failures.max(self.consecutive);
        let params = self.solver.params();
        if self.consecutive >= params.max_consecutive_failures {
            self.warm = false;
            return Err(ControlError::Failed {
                what: "the NMPC failed max_consecutive_failures steps in a row",
            });
        }
        // The next step starts cold: an iterate the failed QP was linearized along (often a
        // prediction through the model's singular swing angles) rarely yields a better one.
        self.warm = false;
        if self.has_plan && self.consecutive <= params.plan_periods() {
            // The plan of the last solved step, `consecutive` periods on.
            let age = self.consecutive as f64 * params.ts / params.interval();
            let k = (age as usize).min(self.plan.len() - 1);
            self.stats.kept_plans += 1;
            return Ok(self.plan[k]);
        }
        match self.solver.terminal_lqr(model, prob) {
            Some(u) => {
                self.stats.lqr_fallbacks += 1;
                Ok(u)
            }
            None => Err(ControlError::Failed {
                what: "the NMPC failed with neither a plan nor a terminal weight to fall back on",
            }),
        }
    }

    fn solve(&mut self, model: &M::Params, prob: &OcpProblem<NX, NU>) -> Result<OcpInfo, OcpError> {
        let params = self.solver.params();
        let (mode, max_it, ts) = (params.mode, params.max_iterations, params.ts);
        if !self.warm {
            let terminal = self.solver.update_terminal(model, prob)?;
            self.solver.initialize(model, prob)?;
            let info = self.solver.solve(model, prob, max_it)?;
            return Ok(OcpInfo { terminal, ..info });
        }
        match mode {
            NmpcMode::Rti => rti_step(&mut self.solver, model, prob, ts),
            NmpcMode::Sqp => {
                self.solver.shift(ts);
                let terminal = self.solver.update_terminal(model, prob)?;
                let info = self.solver.solve(model, prob, max_it)?;
                Ok(OcpInfo { terminal, ..info })
            }
        }
    }
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> Controller<M, NQ, NX, NU>
    for NmpcController<M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn reset(&mut self, _u_prev: &SVector<f64, NU>) {
        self.solver.reset();
        self.disturbance = SVector::zeros();
        self.warm = false;
        self.consecutive = 0;
        self.has_plan = false;
        self.stats = NmpcStats::default();
        self.last = OcpInfo::default();
        self.previewed = false;
    }

    fn uses_reference_feedforward(&self) -> bool {
        true
    }

    fn uses_preview(&self) -> bool {
        true
    }

    /// Fills the stage references `x_d(t + k h)` and `u_ref(x_d(t + k h), x_d'(t + k h))`,
    /// `k = 0..N`, for the next step.
    fn preview(
        &mut self,
        model: &M::Params,
        t: f64,
        reference: &mut dyn SetpointPreview<NX>,
    ) -> Result<(), ControlError> {
        self.previewed = false;
        let h = self.solver.params().interval();
        let (xs, us) = self.solver.track();
        for (k, (x, u)) in xs.iter_mut().zip(us.iter_mut()).enumerate() {
            let (x_d, xdot_d) = reference.at(t + k as f64 * h)?;
            if !(x_d.iter().chain(xdot_d.iter()).all(|v| v.is_finite())) {
                return Err(ControlError::NonFiniteSetpoint);
            }
            *u = reference_input::<M, NQ, NX, NU>(model, &x_d, &xdot_d)?;
            *x = x_d;
        }
        self.previewed = true;
        Ok(())
    }

    fn step(
        &mut self,
        model: &M::Params,
        x_hat: &SVector<f64, NX>,
        x_d: &SVector<f64, NX>,
        xdot_d: &SVector<f64, NX>,
    ) -> Result<StepInfo<NU>, ControlError> {
        check_step_inputs(x_hat, x_d, xdot_d)?;
        let u_ref = reference_input::<M, NQ, NX, NU>(model, x_d, xdot_d)?;
        if core::mem::take(&mut self.previewed) {
            // Stage 0 is this instant: the step's own setpoint.
            let (xs, us) = self.solver.track();
            xs[0] = *x_d;
            us[0] = u_ref;
        } else {
            self.solver.hold();
        }
        let d = self.disturbance;
        let prob = OcpProblem {
            x0: *x_hat,
            x_d: *x_d,
            u_d: u_ref - d,
            d,
        };
        self.stats.steps += 1;
        let mut status = StepStatus::Computed;
        let planned = match self.solve(model, &prob) {
            Ok(info) => {
                self.warm = true;
                self.stats.sqp_iterations += info.iterations;
                self.stats.qp_iterations += info.qp_iterations;
                let per_qp = info.qp_iterations / info.iterations.max(1);
                self.stats.max_qp_iterations = self.stats.max_qp_iterations.max(per_qp);
                self.stats.last_kkt = info.kkt.max();
                self.stats.worst_kkt = self.stats.worst_kkt.max(info.kkt.max());
                self.stats.terminal_solves += usize::from(info.terminal.is_some());
                if self.solver.full_sqp() && !info.converged {
                    self.stats.unconverged += 1;
                }
                self.last = info;
                self.consecutive = 0;
                self.plan.copy_from_slice(self.solver.inputs());
                self.has_plan = true;
                self.solver.inputs()[0]
            }
            Err(e) => {
                status = StepStatus::Kept;
                self.fallback(model, &prob, e)?
            }
        };
        if !planned.iter().all(|v| v.is_finite()) {
            return Err(ControlError::NonFiniteInput);
        }
        let (u, saturated) = clip(self.solver.limits(), &planned);
        Ok(StepInfo {
            u,
            u_unclipped: planned,
            u_ref: prob.u_d,
            saturated,
            status,
        })
    }

    fn stats(&self) -> &dyn LawStats {
        &self.stats
    }

    fn set_input_disturbance(&mut self, d: &SVector<f64, NU>) {
        if self.solver.params().disturbance_feedforward {
            self.disturbance = *d;
        }
    }
}

impl LawStats for NmpcStats {
    fn title(&self) -> &'static str {
        "NMPC statistics (one real-time iteration or SQP solve per sampling instant)"
    }

    fn visit(&self, f: &mut dyn FnMut(Stat)) {
        let stat = |key, label, value, headline| Stat {
            key,
            label,
            value,
            headline,
        };
        f(stat(
            "nmpc_steps",
            "steps",
            StatValue::Count(self.steps),
            false,
        ));
        f(stat(
            "sqp_iterations",
            "SQP iterations",
            StatValue::Count(self.sqp_iterations),
            true,
        ));
        f(stat(
            "qp_iterations",
            "QP iterations",
            StatValue::Count(self.qp_iterations),
            true,
        ));
        f(stat(
            "max_qp_iterations",
            "most QP iterations of a step",
            StatValue::Count(self.max_qp_iterations),
            false,
        ));
        f(stat(
            "nmpc_failures",
            "failed steps",
            StatValue::Count(self.failures),
            true,
        ));
        f(stat(
            "kept_plans",
            "failed steps that kept the plan",
            StatValue::Count(self.kept_plans),
            false,
        ));
        f(stat(
            "lqr_fallbacks",
            "failed steps on the terminal LQR",
            StatValue::Count(self.lqr_fallbacks),
            true,
        ));
        f(stat(
            "max_consecutive_failures",
            "most failed steps in a row",
            StatValue::Count(self.max_consecutive_failures),
            false,
        ));
        f(stat(
            "unconverged_steps",
            "SQP steps above tolerance",
            StatValue::Count(self.unconverged),
            false,
        ));
        f(stat(
            "worst_kkt_residual",
            "worst KKT residual",
            StatValue::Residual(self.worst_kkt),
            true,
        ));
        f(stat(
            "terminal_solves",
            "terminal Riccati solves",
            StatValue::Count(self.terminal_solves),
            false,
        ));
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}
