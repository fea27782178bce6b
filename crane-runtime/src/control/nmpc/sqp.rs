//! The multiple-shooting NLP and its Gauss-Newton SQP: [`OcpSolver`] owns the iterate
//! `(x_0..x_N, u_0..u_{N-1})`, the multipliers, the QP and the QP solver's workspace, all
//! sized once by the number of intervals; an iteration allocates nothing (with the Riccati
//! QP solver).
//!
//! One iteration linearizes at the iterate (the RK4 step and its sensitivities,
//! [`super::shooting`], on every interval; the cost's gradient), which gives the QP of the
//! step `(dx, du)`; its solution is taken in full (`w <- w + dw`), and its multipliers are
//! the new multiplier estimates. At the linearization point the QP's KKT residual at
//! `dw = 0` with the current multipliers is the NLP's (Gauss-Newton drops only the
//! constraints' curvature, which the first-order conditions do not contain), so the
//! convergence test is exact.

use super::constraints::{clip, input_step_bounds, soft_penalty, state_step_bounds};
use super::cost::{stage_cost, terminal_cost, terminal_weight};
use super::options::{NmpcMode, NmpcParams};
use super::qp::riccati::RiccatiIpm;
use super::qp::{KktResidual, OcpQp, QpError, QpInfo, QpSolution, QpSolver, QpSolverKind};
use super::shooting::rk4_with_sensitivities;
use crate::control::interface::ControlError;
use crate::linalg::{RiccatiError, RiccatiInfo, RiccatiWorkspace};
use crate::model::{CraneModel, DynamicsError};
use alloc::vec;
use alloc::vec::Vec;
use core::fmt;
use core::marker::PhantomData;
use nalgebra::{SMatrix, SVector};

/// The data of one optimal control problem.
///
/// `x_d` and `u_d` are the reference of every stage, unless the solver tracks stage
/// references ([`OcpSolver::track`]); they are then those of stage 0 only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OcpProblem<const NX: usize, const NU: usize> {
    /// The initial state `x_0` (the estimate).
    pub x0: SVector<f64, NX>,
    /// The setpoint `x_d`.
    pub x_d: SVector<f64, NX>,
    /// The reference input `u_d`.
    pub u_d: SVector<f64, NU>,
    /// A known disturbance `d` on the inputs: the model is driven by `u + d`.
    pub d: SVector<f64, NU>,
}

/// Why a solve failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OcpError {
    /// The model could not be evaluated along the iterate.
    Dynamics(DynamicsError),
    /// The QP failed.
    Qp(QpError),
    /// The terminal weight has no stabilizing solution.
    Terminal(RiccatiError),
    /// The problem data are not finite.
    NonFinite,
}

impl fmt::Display for OcpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OcpError::Dynamics(e) => write!(f, "the model failed along the prediction: {e}"),
            OcpError::Qp(e) => write!(f, "{e}"),
            OcpError::Terminal(e) => write!(
                f,
                "the terminal weight (the Riccati equation at the setpoint) failed: {e}"
            ),
            OcpError::NonFinite => {
                f.write_str("the initial state, setpoint or reference input is not finite")
            }
        }
    }
}

impl core::error::Error for OcpError {}

impl From<DynamicsError> for OcpError {
    fn from(e: DynamicsError) -> Self {
        OcpError::Dynamics(e)
    }
}

impl From<QpError> for OcpError {
    fn from(e: QpError) -> Self {
        OcpError::Qp(e)
    }
}

/// What a solve (or one real-time iteration) did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OcpInfo {
    /// SQP iterations (QPs solved).
    pub iterations: usize,
    /// Interior-point iterations over all QPs.
    pub qp_iterations: usize,
    /// The KKT residual at the last linearization (before the last step in a real-time
    /// iteration, at the returned iterate after full SQP).
    pub kkt: KktResidual,
    /// True if the KKT residual reached the tolerance.
    pub converged: bool,
    /// The objective at the returned iterate.
    pub cost: f64,
    /// The terminal weight's Riccati solve, if this call made one.
    pub terminal: Option<RiccatiInfo>,
}

/// The QP solver behind [`OcpSolver`].
#[derive(Clone, Debug)]
enum Backend<const NX: usize, const NU: usize> {
    // Boxed: the workspace is large next to the stateless clarabel backend.
    Riccati(alloc::boxed::Box<RiccatiIpm<NX, NU>>),
    #[cfg(feature = "clarabel")]
    Clarabel(super::qp::clarabel::ClarabelQp),
}

impl<const NX: usize, const NU: usize> Backend<NX, NU> {
    fn new(kind: QpSolverKind, n: usize) -> Result<Self, ControlError> {
        match kind {
            QpSolverKind::Riccati => {
                Ok(Backend::Riccati(alloc::boxed::Box::new(RiccatiIpm::new(n))))
            }
            #[cfg(feature = "clarabel")]
            QpSolverKind::Clarabel => Ok(Backend::Clarabel(super::qp::clarabel::ClarabelQp)),
            #[cfg(not(feature = "clarabel"))]
            QpSolverKind::Clarabel => Err(ControlError::InvalidParams {
                what: "the QP solver `clarabel` is not in this build (feature `clarabel`)",
            }),
        }
    }
}

/// The multiple-shooting Gauss-Newton SQP of model `M` (module docs).
#[derive(Clone, Debug)]
pub struct OcpSolver<M, const NQ: usize, const NX: usize, const NU: usize> {
    params: NmpcParams<NX, NU>,
    limits: [(f64, f64); NU],
    h: f64,
    /// The iterate.
    x: Vec<SVector<f64, NX>>,
    u: Vec<SVector<f64, NU>>,
    /// Multipliers and slacks (their `x`, `u` stay zero: a step of zero).
    mult: QpSolution<NX, NU>,
    /// The QP solution (the step).
    step: QpSolution<NX, NU>,
    qp: OcpQp<NX, NU>,
    backend: Backend<NX, NU>,
    /// The stage references `x_d,k` (`k = 0..N`) and the inputs that follow them as the model
    /// sees them (`u_d,k + d`), in force when `tracking`.
    x_ref: Vec<SVector<f64, NX>>,
    u_ref: Vec<SVector<f64, NU>>,
    tracking: bool,
    /// The terminal weight and where it was computed.
    p_f: SMatrix<f64, NX, NX>,
    terminal_at: Option<(SVector<f64, NX>, SVector<f64, NU>)>,
    riccati: RiccatiWorkspace<NX>,
    /// The point of the current linearization is the iterate.
    linearized: bool,
    _model: PhantomData<fn() -> M>,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> OcpSolver<M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// A solver for `params` (validated), with every workspace sized by `params.intervals`.
    pub fn new(params: NmpcParams<NX, NU>) -> Result<Self, ControlError> {
        let limits = params.validate::<M, NQ>()?;
        let n = params.intervals;
        let backend = Backend::new(params.qp_solver, n)?;
        let mut qp = OcpQp::new(n);
        let h = params.interval();
        for k in 0..=n {
            qp.q[k] = params.q * (2.0 * h);
        }
        for k in 0..n {
            qp.r[k] = SMatrix::identity() * (2.0 * h * params.r);
        }
        if let Some(s) = &params.soft {
            qp.soft_l1 = s.l1;
            qp.soft_l2 = 2.0 * s.l2;
        }
        Ok(OcpSolver {
            limits,
            h,
            x: vec![SVector::zeros(); n + 1],
            u: vec![SVector::zeros(); n],
            mult: QpSolution::new(n),
            x_ref: vec![SVector::zeros(); n + 1],
            u_ref: vec![SVector::zeros(); n + 1],
            tracking: false,
            step: QpSolution::new(n),
            qp,
            backend,
            p_f: SMatrix::zeros(),
            terminal_at: None,
            riccati: RiccatiWorkspace::new(),
            linearized: false,
            params,
            _model: PhantomData,
        })
    }

    /// The settings.
    pub fn params(&self) -> &NmpcParams<NX, NU> {
        &self.params
    }

    /// The input limits in force.
    pub fn limits(&self) -> &[(f64, f64); NU] {
        &self.limits
    }

    /// The predicted states `x_0..x_N`.
    pub fn states(&self) -> &[SVector<f64, NX>] {
        &self.x
    }

    /// The planned inputs `u_0..u_{N-1}`.
    pub fn inputs(&self) -> &[SVector<f64, NU>] {
        &self.u
    }

    /// The multipliers of the dynamics `pi_0..pi_{N-1}` (Lagrangian
    /// `J + sum pi_k' (F(x_k, u_k) - x_{k+1}) - ...`).
    pub fn multipliers(&self) -> &[SVector<f64, NX>] {
        &self.mult.pi
    }

    /// The terminal weight `P_f` in force.
    pub fn terminal_weight(&self) -> &SMatrix<f64, NX, NX> {
        &self.p_f
    }

    /// The last QP (at the last linearization).
    pub fn qp(&self) -> &OcpQp<NX, NU> {
        &self.qp
    }

    /// Tracks stage references from now on: the returned `x_d,0..x_d,N` and the inputs that
    /// follow them as the model sees them, `u_d,0 + d .. u_d,N + d` (`d` the problem's input
    /// disturbance; `u_d,N` only places the terminal weight), for the caller to fill. Stage
    /// `k` then costs `h [ (x_k - x_d,k)' Q (x_k - x_d,k) + r |u_k - u_d,k|^2 ]`, and `P_f` is
    /// taken at `(x_d,N, u_d,N + d)`. The problem's `x_d`, `u_d` are not read.
    pub fn track(&mut self) -> (&mut [SVector<f64, NX>], &mut [SVector<f64, NU>]) {
        self.tracking = true;
        self.linearized = false;
        (&mut self.x_ref, &mut self.u_ref)
    }

    /// Holds the problem's `x_d`, `u_d` at every stage from now on (the default).
    pub fn hold(&mut self) {
        if self.tracking {
            self.tracking = false;
            self.linearized = false;
        }
    }

    /// True while stage references are tracked ([`Self::track`]).
    pub fn tracking(&self) -> bool {
        self.tracking
    }

    /// The reference `(x_d,k, u_d,k)` of stage `k` (`0..=N`) for `prob`.
    pub fn stage_reference(
        &self,
        prob: &OcpProblem<NX, NU>,
        k: usize,
    ) -> (SVector<f64, NX>, SVector<f64, NU>) {
        if self.tracking {
            (self.x_ref[k], self.u_ref[k] - prob.d)
        } else {
            (prob.x_d, prob.u_d)
        }
    }

    /// Forgets the iterate, the multipliers, the terminal weight and the stage references.
    pub fn reset(&mut self) {
        self.tracking = false;
        self.terminal_at = None;
        self.riccati.reset();
        self.linearized = false;
        for v in self.mult.pi.iter_mut() {
            *v = SVector::zeros();
        }
        self.clear_bound_multipliers();
    }

    fn clear_bound_multipliers(&mut self) {
        let m = &mut self.mult;
        for v in m.lam_u_lo.iter_mut().chain(m.lam_u_hi.iter_mut()) {
            *v = SVector::zeros();
        }
        for v in m
            .lam_x_lo
            .iter_mut()
            .chain(m.lam_x_hi.iter_mut())
            .chain(m.s_lo.iter_mut())
            .chain(m.s_hi.iter_mut())
            .chain(m.lam_s_lo.iter_mut())
            .chain(m.lam_s_hi.iter_mut())
        {
            *v = SVector::zeros();
        }
    }

    /// Computes `P_f` at `(x_d,N, u_d,N + d)` unless it is already in force there.
    pub fn update_terminal(
        &mut self,
        model: &M::Params,
        prob: &OcpProblem<NX, NU>,
    ) -> Result<Option<RiccatiInfo>, OcpError> {
        let (x_n, u_n) = self.stage_reference(prob, self.params.intervals);
        let at = (x_n, u_n + prob.d);
        if self.terminal_at == Some(at) {
            return Ok(None);
        }
        let mut p = self.p_f;
        let info = terminal_weight::<M, NQ, NX, NU>(
            model,
            &at.0,
            &at.1,
            &self.params.q,
            self.params.r,
            &self.params.riccati,
            &mut self.riccati,
            &mut p,
        )
        .map_err(OcpError::Terminal)?;
        self.p_f = p;
        self.terminal_at = Some(at);
        self.linearized = false;
        Ok(Some(info))
    }

    /// A cold start: `x_0` the initial state, `x_k = x_d,k` for `k >= 1` (multiple shooting
    /// lets the iterate start off the dynamics; the gaps close as it converges, and every
    /// linearization of the first QP is at the reference, where the model is well
    /// conditioned, rather than along a simulation that an unstable crane runs away on), `u_k`
    /// the stage's reference input clipped to the limits, multipliers zero.
    pub fn initialize(
        &mut self,
        _model: &M::Params,
        prob: &OcpProblem<NX, NU>,
    ) -> Result<(), OcpError> {
        self.x[0] = prob.x0;
        for k in 0..self.params.intervals {
            let (u, _) = clip(&self.limits, &self.stage_reference(prob, k).1);
            self.u[k] = u;
            self.x[k + 1] = self.stage_reference(prob, k + 1).0;
        }
        for v in self.mult.pi.iter_mut() {
            *v = SVector::zeros();
        }
        self.clear_bound_multipliers();
        self.linearized = false;
        Ok(())
    }

    /// Shifts the iterate by `dt` seconds (the RTI warm start): `x(t + dt)` by linear
    /// interpolation between the nodes, `u(t + dt)` piecewise constant, the last node and
    /// input held beyond the horizon; the multipliers by the nearest node. With `dt = h`
    /// this is the usual shift by one interval.
    pub fn shift(&mut self, dt: f64) {
        let n = self.params.intervals;
        let a = (dt / self.h).max(0.0);
        // New value k reads old values j >= k, so the forward sweep works in place.
        for k in 0..=n {
            let pos = k as f64 + a;
            // `pos >= 0`: the cast is the floor.
            let j = pos as usize;
            let frac = pos - j as f64;
            self.x[k] = if j >= n {
                self.x[n]
            } else {
                self.x[j] * (1.0 - frac) + self.x[j + 1] * frac
            };
            if k < n {
                self.u[k] = self.u[j.min(n - 1)];
            }
        }
        let j0 = (a + 0.5) as usize;
        let m = &mut self.mult;
        for k in 0..n {
            let j = (k + j0).min(n - 1);
            m.pi[k] = m.pi[j];
            m.lam_u_lo[k] = m.lam_u_lo[j];
            m.lam_u_hi[k] = m.lam_u_hi[j];
        }
        for k in 1..=n {
            let j = (k + j0).min(n);
            m.lam_x_lo[k] = m.lam_x_lo[j];
            m.lam_x_hi[k] = m.lam_x_hi[j];
            m.s_lo[k] = m.s_lo[j];
            m.s_hi[k] = m.s_hi[j];
            m.lam_s_lo[k] = m.lam_s_lo[j];
            m.lam_s_hi[k] = m.lam_s_hi[j];
        }
        self.linearized = false;
    }

    /// Sets `x_0` (the initial-value embedding: the next QP starts from it).
    pub fn set_initial_state(&mut self, x0: &SVector<f64, NX>) {
        self.x[0] = *x0;
        self.linearized = false;
    }

    /// Builds the QP at the iterate: shooting steps, sensitivities, cost gradients, bounds.
    fn linearize(&mut self, model: &M::Params, prob: &OcpProblem<NX, NU>) -> Result<(), OcpError> {
        let n = self.params.intervals;
        let h = self.h;
        let q2 = self.params.q * (2.0 * h);
        let r2 = 2.0 * h * self.params.r;
        let soft = self.params.soft.as_ref();
        self.qp.x0 = SVector::zeros();
        for k in 0..n {
            let st = rk4_with_sensitivities::<M, NQ, NX, NU>(
                model,
                &self.x[k],
                &(self.u[k] + prob.d),
                h,
            )?;
            self.qp.a[k] = st.a;
            self.qp.b[k] = st.b;
            self.qp.c[k] = st.next - self.x[k + 1];
            let (x_d, u_d) = self.stage_reference(prob, k);
            self.qp.qv[k] = q2 * (self.x[k] - x_d);
            self.qp.rv[k] = (self.u[k] - u_d) * r2;
            let (lo, hi) = (&mut self.qp.u_lo[k], &mut self.qp.u_hi[k]);
            input_step_bounds(&self.limits, &self.u[k], lo, hi);
        }
        self.qp.q[n] = self.p_f * 2.0;
        self.qp.qv[n] = self.p_f * (self.x[n] - self.stage_reference(prob, n).0) * 2.0;
        for k in 1..=n {
            let (lo, hi) = (&mut self.qp.x_lo[k], &mut self.qp.x_hi[k]);
            state_step_bounds(soft, &self.x[k], lo, hi);
        }
        self.linearized = true;
        Ok(())
    }

    /// The objective at the iterate (the soft bounds' penalty at their optimal slacks).
    pub fn cost(&self, prob: &OcpProblem<NX, NU>) -> f64 {
        let n = self.params.intervals;
        let soft = self.params.soft.as_ref();
        let mut j = terminal_cost(&self.p_f, &self.x[n], &self.stage_reference(prob, n).0);
        for k in 0..n {
            let (x_d, u_d) = self.stage_reference(prob, k);
            j += stage_cost(
                self.h,
                &self.params.q,
                self.params.r,
                &self.x[k],
                &x_d,
                &self.u[k],
                &u_d,
            );
            j += soft_penalty(soft, &self.x[k + 1]);
        }
        j
    }

    /// The NLP's KKT residual at the iterate with the current multipliers (linearizes first
    /// if needed).
    pub fn kkt_residual(
        &mut self,
        model: &M::Params,
        prob: &OcpProblem<NX, NU>,
    ) -> Result<KktResidual, OcpError> {
        if !self.linearized {
            self.linearize(model, prob)?;
        }
        Ok(self.qp.kkt_residual(&self.mult))
    }

    /// One Gauss-Newton step from the current linearization (linearizes first if needed):
    /// solves the QP and takes its solution in full.
    pub fn iterate(
        &mut self,
        model: &M::Params,
        prob: &OcpProblem<NX, NU>,
    ) -> Result<QpInfo, OcpError> {
        if !self.linearized {
            self.linearize(model, prob)?;
        }
        let info = match &mut self.backend {
            Backend::Riccati(s) => s.solve(&self.qp, &self.params.qp, &mut self.step),
            #[cfg(feature = "clarabel")]
            Backend::Clarabel(s) => s.solve(&self.qp, &self.params.qp, &mut self.step),
        }?;
        let n = self.params.intervals;
        for k in 0..n {
            self.u[k] += self.step.u[k];
            self.x[k + 1] += self.step.x[k + 1];
        }
        let (m, s) = (&mut self.mult, &self.step);
        m.pi.copy_from_slice(&s.pi);
        m.lam_u_lo.copy_from_slice(&s.lam_u_lo);
        m.lam_u_hi.copy_from_slice(&s.lam_u_hi);
        m.lam_x_lo.copy_from_slice(&s.lam_x_lo);
        m.lam_x_hi.copy_from_slice(&s.lam_x_hi);
        m.s_lo.copy_from_slice(&s.s_lo);
        m.s_hi.copy_from_slice(&s.s_hi);
        m.lam_s_lo.copy_from_slice(&s.lam_s_lo);
        m.lam_s_hi.copy_from_slice(&s.lam_s_hi);
        self.linearized = false;
        Ok(info)
    }

    /// Gauss-Newton SQP from the current iterate until the KKT residual is below the
    /// tolerance or `max_iterations` QPs were solved (`x_0` is set to `prob.x0` first).
    pub fn solve(
        &mut self,
        model: &M::Params,
        prob: &OcpProblem<NX, NU>,
        max_iterations: usize,
    ) -> Result<OcpInfo, OcpError> {
        self.check(prob)?;
        let terminal = self.update_terminal(model, prob)?;
        if self.x[0] != prob.x0 {
            self.set_initial_state(&prob.x0);
        }
        let mut info = OcpInfo {
            terminal,
            ..OcpInfo::default()
        };
        loop {
            info.kkt = self.kkt_residual(model, prob)?;
            info.converged = info.kkt.max() <= self.params.tolerance;
            if info.converged || info.iterations >= max_iterations {
                break;
            }
            let qp = self.iterate(model, prob)?;
            info.iterations += 1;
            info.qp_iterations += qp.iterations;
        }
        info.cost = self.cost(prob);
        Ok(info)
    }

    /// Solves the problem from a cold start ([`Self::initialize`]) with full SQP
    /// (`max_iterations` of the settings).
    pub fn solve_cold(
        &mut self,
        model: &M::Params,
        prob: &OcpProblem<NX, NU>,
    ) -> Result<OcpInfo, OcpError> {
        self.check(prob)?;
        self.initialize(model, prob)?;
        self.solve(model, prob, self.params.max_iterations)
    }

    /// `prob` and the stage references in force are finite.
    fn check(&self, prob: &OcpProblem<NX, NU>) -> Result<(), OcpError> {
        check_problem(prob)?;
        let fin = |v: &f64| v.is_finite();
        if !self.tracking
            || (self.x_ref.iter().all(|x| x.iter().all(fin))
                && self.u_ref.iter().all(|u| u.iter().all(fin)))
        {
            Ok(())
        } else {
            Err(OcpError::NonFinite)
        }
    }

    /// The terminal LQR at stage 0, the law's fallback when no plan is left:
    /// `u = u_d,0 - (1/r) B(x_d,0)' P_f (x_0 - x_d,0)` (`B` of the linearization at
    /// `(x_d,0, u_d,0 + d)`, `P_f` the terminal weight in force), unclipped. `None` if no
    /// terminal weight has been computed since the last reset or the result is not finite.
    pub fn terminal_lqr(
        &self,
        model: &M::Params,
        prob: &OcpProblem<NX, NU>,
    ) -> Option<SVector<f64, NU>> {
        self.terminal_at?;
        check_problem(prob).ok()?;
        let (x_d, u_d) = self.stage_reference(prob, 0);
        let lin = M::linearize(model, &x_d, &(u_d + prob.d)).ok()?;
        let u = u_d - lin.b.transpose() * (self.p_f * (prob.x0 - x_d)) * (1.0 / self.params.r);
        u.iter().all(|v| v.is_finite()).then_some(u)
    }

    /// True in full-SQP mode.
    pub fn full_sqp(&self) -> bool {
        self.params.mode == NmpcMode::Sqp
    }
}

fn check_problem<const NX: usize, const NU: usize>(
    prob: &OcpProblem<NX, NU>,
) -> Result<(), OcpError> {
    let fin = |v: &f64| v.is_finite();
    if prob.x0.iter().all(fin)
        && prob.x_d.iter().all(fin)
        && prob.u_d.iter().all(fin)
        && prob.d.iter().all(fin)
    {
        Ok(())
    } else {
        Err(OcpError::NonFinite)
    }
}
