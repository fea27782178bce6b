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
//! `L` is the fixed [`ControllerParams::l`] (the paper's `I`) or, with
//! [`DisturbanceChannel::PointForce`], the generalized-force directions of a force on a named
//! point at the estimate, rebuilt at each step ([`point_force_channel`]): `rho` is then the
//! attenuation of that force (wind on the payload).
//!
//! Optionally the error is bounded componentwise before the gain
//! ([`ControllerParams::error_limits`]); off by default. The linearization input may be the
//! setpoint's reference input instead of `u(t_{k-1})` ([`ControllerParams::linearize_at`]).
//!
//! The Riccati solve is warm-started from the previous P. When the equation has no
//! stabilizing solution at the level in force, the controller raises `rho` within the same
//! instant and tracks `max(rho, margin * rho_min)` along the trajectory ([`RhoBackoff`], state
//! in [`RhoLevel`]); only when every level fails (`(A, B)` not stabilizable, or back-off
//! disabled) is the last valid gain kept (a stale gain, counted), and a failure before any
//! valid gain is an error.
//!
//! [`RhoBackoff`]: super::RhoBackoff

use super::channel::point_force_channel;
use super::feedback::{check_step_inputs, state_feedback, FeedbackState, ReferenceMemo};
use super::interface::{ControlError, Controller, StepInfo, StepStatus};
use super::params::{ControllerParams, DisturbanceChannel, LinearizationInput};
use super::stats::HinfStats;
use crate::linalg::kernels::{mul, mul_tr};
use crate::linalg::{solve_care, RiccatiError, RiccatiInfo, RiccatiParams, RiccatiWorkspace};
use crate::model::CraneModel;
use crate::stats::LawStats;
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
    /// The plant's reference input of the last setpoint.
    reference: ReferenceMemo<M::Params, NX, NU>,
    workspace: RiccatiWorkspace<NX>,
    p: SMatrix<f64, NX, NX>,
    p_trial: SMatrix<f64, NX, NX>,
    k: SMatrix<f64, NU, NX>,
    has_gain: bool,
    u_prev: SVector<f64, NU>,
    stats: HinfStats,
    /// This step's solver report (`None`: the solve failed and the last gain was kept).
    last_solve: Option<RiccatiInfo>,
    /// The attenuation level of the gain in force.
    rho_used: f64,
    level: RhoLevel,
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
            stats: HinfStats::default(),
            last_solve: None,
            rho_used: rho,
            level: RhoLevel::new(rho),
            feedback: FeedbackState::new(limits, drives::<M, NQ, NX, NU>()),
            reference: ReferenceMemo::new(),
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

    /// The attenuation level the next step tries first.
    pub fn rho_level(&self) -> &RhoLevel {
        &self.level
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
        self.stats = HinfStats::default();
        self.last_solve = None;
        self.rho_used = self.params.rho;
        self.level = RhoLevel::new(self.params.rho);
        self.feedback.reset();
    }

    /// Statistics of the solves so far.
    pub fn riccati_stats(&self) -> &HinfStats {
        &self.stats
    }

    /// The last step's solver report (`None` before the first step, or if its solve failed
    /// and the last valid gain was kept).
    pub fn last_solve(&self) -> Option<&RiccatiInfo> {
        self.last_solve.as_ref()
    }

    /// The attenuation level of the gain applied at the last step (raised above the
    /// configured `rho` by the gamma-iteration, `inf` for the LQR limit; for a kept gain, the
    /// level it was computed at).
    pub fn rho_applied(&self) -> f64 {
        self.rho_used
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
        let plant_ref =
            self.reference
                .plant_reference_input::<M, NQ>(&self.params, model, x_d, xdot_d)?;
        let u_lin = match self.params.linearize_at {
            // The input the plant saw: the last one plus the estimated input disturbance (zero
            // unless cancelled).
            LinearizationInput::LastInput => self.u_prev + self.feedback.disturbance,
            LinearizationInput::Reference => plant_ref,
        };
        // Borrowed where the model wrote it: moving it out of the `Result` copies it.
        let linearized = M::linearize(model, x_hat, &u_lin);
        let lin = match &linearized {
            Ok(lin) => lin,
            Err(e) => return Err((*e).into()),
        };
        if let DisturbanceChannel::PointForce { point } = self.params.disturbance_channel {
            // L at the estimate; the same expression as in `new` for the fixed L.
            let l = point_force_channel::<M, NQ, NX, NU>(model, x_hat, point)?;
            self.disturbance_term = l * l.transpose() * (1.0 / (self.params.rho * self.params.rho));
        }
        // The same expression as `hinf_quadratic_term` (bit for bit: B B' and L L' are exactly
        // symmetric), with the constant L L' / rho^2 formed once.
        let bbt = mul_tr(&lin.b, &lin.b) * (2.0 / self.params.r);
        let outcome = self.solve_step(&lin.a, &bbt);
        self.stats.solves += 1;
        let status = match outcome {
            Ok((info, rho)) => {
                self.k = mul(&lin.b.transpose(), &self.p) / self.params.r;
                self.has_gain = true;
                if info.warm_started {
                    self.stats.warm_starts += 1;
                }
                if rho != self.params.rho {
                    self.stats.rho_backoff_steps += 1;
                }
                self.rho_used = rho;
                self.stats.max_rho = self.stats.max_rho.max(rho);
                self.stats.iterations += info.iterations;
                self.stats.worst_residual = self.stats.worst_residual.max(info.residual);
                self.last_solve = Some(info);
                StepStatus::Computed
            }
            Err(e) => {
                self.last_solve = None;
                if !self.has_gain {
                    return Err(ControlError::NoValidGain(e));
                }
                self.stats.stale_gain_steps += 1;
                StepStatus::Kept
            }
        };
        let (u_ref, u_unclipped, u, saturated) = state_feedback(
            &self.params,
            &self.k,
            &plant_ref,
            x_hat,
            x_d,
            &mut self.feedback,
        )?;
        self.u_prev = u;
        Ok(StepInfo {
            u,
            u_unclipped,
            u_ref,
            saturated,
            status,
        })
    }

    /// The solve of one instant at the level in force, raised or lowered per
    /// [`RhoBackoff`](super::RhoBackoff); on success `self.p` holds the solution applied and
    /// the level it was solved at is returned. `bbt = (2/r) B B'`.
    fn solve_step(
        &mut self,
        a: &SMatrix<f64, NX, NX>,
        bbt: &SMatrix<f64, NX, NX>,
    ) -> Result<(RiccatiInfo, f64), RiccatiError> {
        let nominal = self.params.rho;
        let backoff = self.params.rho_backoff;
        let level = self.level.current;
        let can_raise = nominal.is_finite() && (backoff.max_raises > 0 || backoff.lqr_limit);
        if level > nominal && backoff.recheck > 0 {
            self.level.since_check += 1;
            if self.level.since_check >= backoff.recheck {
                self.level.since_check = 0;
                if let Some(found) = self.recheck(a, bbt, level) {
                    return Ok(found);
                }
            }
        }
        match self.solve_at(a, bbt, level) {
            Ok(info) => {
                self.p = self.p_trial;
                Ok((info, level))
            }
            Err(e) => {
                self.stats.failures += 1;
                if !can_raise || is_fatal(&e) {
                    return Err(e);
                }
                self.raise(a, bbt, level).ok_or(e)
            }
        }
    }

    /// Solves at `rho` into `self.p_trial` (warm-started from the workspace).
    fn solve_at(
        &mut self,
        a: &SMatrix<f64, NX, NX>,
        bbt: &SMatrix<f64, NX, NX>,
        rho: f64,
    ) -> Result<RiccatiInfo, RiccatiError> {
        let riccati = self.params.riccati;
        self.solve_at_with(a, bbt, rho, &riccati)
    }

    /// [`Self::solve_at`] with other solver settings.
    fn solve_at_with(
        &mut self,
        a: &SMatrix<f64, NX, NX>,
        bbt: &SMatrix<f64, NX, NX>,
        rho: f64,
        riccati: &RiccatiParams,
    ) -> Result<RiccatiInfo, RiccatiError> {
        // At the configured rho this is `hinf_quadratic_term` (bit for bit: B B' and L L' are
        // exactly symmetric), with the constant L L' / rho^2 formed once.
        let s = if rho == self.params.rho {
            bbt - self.disturbance_term
        } else if rho.is_infinite() {
            *bbt
        } else {
            let scale = self.params.rho / rho;
            bbt - self.disturbance_term * (scale * scale)
        };
        // `solve_care` writes `p_trial` only on success, and it is read only then.
        solve_care::<NX>(
            a,
            &s,
            &self.params.q,
            riccati,
            &mut self.workspace,
            &mut self.p_trial,
        )
    }

    /// Whether the equation is solvable at `rho` (a probe; leaves `self.p` alone).
    fn feasible(&mut self, a: &SMatrix<f64, NX, NX>, bbt: &SMatrix<f64, NX, NX>, rho: f64) -> bool {
        self.solve_at(a, bbt, rho).is_ok()
    }

    /// Gamma-iteration from an infeasible level `from`: raise by `factor` (then the LQR
    /// limit) to the first feasible `hi`, bisect `(lo, hi]`, and solve at
    /// `max(rho, margin * hi)`. Sets `self.p` and the level in force.
    fn raise(
        &mut self,
        a: &SMatrix<f64, NX, NX>,
        bbt: &SMatrix<f64, NX, NX>,
        from: f64,
    ) -> Option<(RiccatiInfo, f64)> {
        let b = self.params.rho_backoff;
        let mut lo = from;
        let mut found = None;
        // From the LQR limit itself only its last resort is left.
        let raises = if from.is_finite() { b.max_raises } else { 0 };
        for k in 1..=raises + usize::from(b.lqr_limit) {
            let rho = if k <= raises {
                from * crane_math::powi(b.factor, k as i32)
            } else {
                f64::INFINITY
            };
            match self.solve_at(a, bbt, rho) {
                Ok(info) => {
                    found = Some((info, rho, self.p_trial));
                    break;
                }
                Err(e) if is_fatal(&e) => return None,
                Err(RiccatiError::NotConverged { residual, .. })
                    if rho.is_infinite() && residual <= LAST_RESORT_TOLERANCE =>
                {
                    // The LQR limit stalled at the rounding floor just above the tolerance
                    // (a badly scaled plant): accept it at the looser tolerance rather than
                    // apply a stale gain.
                    let loose = RiccatiParams {
                        tolerance: LAST_RESORT_TOLERANCE,
                        ..self.params.riccati
                    };
                    if let Ok(info) = self.solve_at_with(a, bbt, rho, &loose) {
                        found = Some((info, rho, self.p_trial));
                        break;
                    }
                }
                Err(_) => lo = rho,
            }
        }
        let (mut info, mut hi, mut p_hi) = found?;
        if hi.is_finite() {
            for _ in 0..b.bisections {
                let mid = crane_math::sqrt(lo * hi);
                match self.solve_at(a, bbt, mid) {
                    Ok(i) => {
                        (info, hi, p_hi) = (i, mid, self.p_trial);
                    }
                    Err(_) => lo = mid,
                }
            }
            let target = (b.margin * hi).max(self.params.rho);
            if target > hi {
                if let Ok(i) = self.solve_at(a, bbt, target) {
                    (info, hi, p_hi) = (i, target, self.p_trial);
                }
            }
        }
        self.p = p_hi;
        self.level = RhoLevel {
            current: hi,
            since_check: 0,
        };
        Some((info, hi))
    }

    /// The periodic check of a raised `level`: lower it by `relax` if the lower level keeps
    /// the margin over `rho_min`, raise it if the margin is lost, else keep it. `None` if no
    /// level could be solved (the caller then tries `level` itself).
    fn recheck(
        &mut self,
        a: &SMatrix<f64, NX, NX>,
        bbt: &SMatrix<f64, NX, NX>,
        level: f64,
    ) -> Option<(RiccatiInfo, f64)> {
        let b = self.params.rho_backoff;
        let nominal = self.params.rho;
        let lower = if level.is_infinite() {
            nominal * crane_math::powi(b.factor, b.max_raises as i32)
        } else {
            (level / b.relax).max(nominal)
        };
        // Feasibility is monotone in rho, so a feasible `lower / margin` also vouches for
        // `level / margin`.
        let chosen = if self.feasible(a, bbt, lower / b.margin) {
            lower
        } else if level.is_finite() && !self.feasible(a, bbt, level / b.margin) {
            return self.raise(a, bbt, level / b.margin);
        } else {
            level
        };
        let info = self.solve_at(a, bbt, chosen).ok()?;
        self.p = self.p_trial;
        self.level.current = chosen;
        Some((info, chosen))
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

    fn stats(&self) -> &dyn LawStats {
        &self.stats
    }

    /// `("rho", level)`: the attenuation level of the gain applied ([`Self::rho_applied`]).
    fn step_trace(&self) -> Option<(&'static str, f64)> {
        Some(("rho", self.rho_used))
    }

    fn uses_reference_feedforward(&self) -> bool {
        self.params.feedforward
    }

    fn set_input_disturbance(&mut self, d: &SVector<f64, NU>) {
        self.feedback.set_disturbance(&self.params, d);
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

/// Relative residual accepted at the LQR limit when it is the last level left.
const LAST_RESORT_TOLERANCE: f64 = 1e-6;

/// Errors that no attenuation level can cure (bad data or settings).
fn is_fatal(e: &RiccatiError) -> bool {
    matches!(
        e,
        RiccatiError::NonFinite
            | RiccatiError::InvalidArgument(_)
            | RiccatiError::InvalidParams { .. }
    )
}

/// The attenuation level a [`NonlinearHinfController`] tries first at its next step, kept
/// between steps (see [`RhoBackoff`](super::RhoBackoff)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RhoLevel {
    /// The level (at least the configured `rho`; infinite: the LQR limit).
    pub current: f64,
    /// Steps since a raised level was last checked.
    pub since_check: usize,
}

impl RhoLevel {
    /// The configured level, unchecked.
    pub fn new(rho: f64) -> Self {
        RhoLevel {
            current: rho,
            since_check: 0,
        }
    }
}
