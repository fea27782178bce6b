//! The law `shaped`: the fixed-gain LQR ([`FixedGainLqr`]) tracking an input-shaped setpoint.
//!
//! At each instant the setpoint enters the shaped reference ([`ShapedReference`]: its jumps
//! convolved with the shaper, its smooth motion passed through), and the LQR is given the
//! shaped setpoint of the driven coordinates in place of `x_d`; the swing coordinates keep the
//! setpoint's (quasi-static) values, zero at rest. The shaper ([`Shaper::for_modes`]) is
//! designed for the oscillatory modes at the setpoint `x_d` ([`super::modes`], from
//! [`ShaperParams::source`]) and redesigned when the setpoint changes.
//!
//! Before the first instant the crane is taken to rest at the setpoint with its driven
//! coordinates where the first estimate puts them: the move from the initial state to the
//! first setpoint is shaped like a later setpoint jump.

use super::modes::{closed_loop_modes, rest_linearization, setpoint_modes, ModeSource, Modes};
use super::reference::ShapedReference;
use super::shaper::{Shaper, ShaperKind};
use crate::control::feedback::check_step_inputs;
use crate::control::hinf::drives;
use crate::control::{ControlError, Controller, ControllerParams, FixedGainLqr, StepInfo};
use crate::linalg::{solve_care, RiccatiWorkspace};
use crate::model::CraneModel;
use crate::stats::LawStats;
use nalgebra::{SMatrix, SVector};

/// The most sampling periods a delay line keeps.
const MAX_LINE_SAMPLES: f64 = 1e6;

/// Settings of the shaping part of [`ShapedLqr`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShaperParams {
    /// ZV or ZVD for each mode.
    pub kind: ShaperKind,
    /// Which linearization the frequencies come from.
    pub source: ModeSource,
    /// Pairs damped more than this are not shaped (in `[0, 1)`).
    pub max_damping: f64,
    /// The longest shaper the delay line holds, seconds: the line keeps
    /// `max_duration / Ts` past values.
    pub max_duration: f64,
}

impl Default for ShaperParams {
    /// ZVD on the free linearization's modes damped at most 0.5, shapers up to 20 s.
    fn default() -> Self {
        ShaperParams {
            kind: ShaperKind::Zvd,
            source: ModeSource::Free,
            max_damping: 0.5,
            max_duration: 20.0,
        }
    }
}

impl ShaperParams {
    /// Checks the settings: `max_damping` in `[0, 1)`, `max_duration` finite and positive.
    pub fn validate(&self) -> Result<(), ControlError> {
        if !(0.0..1.0).contains(&self.max_damping) {
            return Err(ControlError::InvalidParams {
                what: "the shaper's damping bound must be in [0, 1)",
            });
        }
        if !(self.max_duration.is_finite() && self.max_duration > 0.0) {
            return Err(ControlError::InvalidParams {
                what: "the shaper's longest duration must be finite and > 0",
            });
        }
        Ok(())
    }
}

const TOO_LONG: ControlError = ControlError::InvalidParams {
    what: "the shaper is longer than the delay line (raise the longest duration)",
};

/// The fixed-gain LQR tracking the input-shaped setpoint.
#[derive(Clone, Debug)]
pub struct ShapedLqr<M, const NQ: usize, const NX: usize, const NU: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    lqr: FixedGainLqr<M, NQ, NX, NU>,
    /// The LQR's weights, for the closed-loop modes.
    lqr_params: ControllerParams<NX, NU>,
    params: ShaperParams,
    reference: ShapedReference<NX>,
    /// The states shaped: positions and rates of the driven coordinates.
    shaped_states: [bool; NX],
    /// The setpoint the shaper was designed at.
    designed_at: Option<SVector<f64, NX>>,
    modes: Modes,
    shaper: Shaper,
    /// Riccati workspace and solution of the design gain ([`ModeSource::ClosedLoop`]).
    workspace: RiccatiWorkspace<NX>,
    p: SMatrix<f64, NX, NX>,
    /// The last shaped setpoint and its derivative.
    shaped: (SVector<f64, NX>, SVector<f64, NX>),
    /// True once the reference holds the past of the first instant.
    started: bool,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> ShapedLqr<M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// A law with no gain and no shaper yet; checks both parameter sets and builds the delay
    /// line (its only allocation besides the LQR's workspace).
    pub fn new(lqr: ControllerParams<NX, NU>, shaping: ShaperParams) -> Result<Self, ControlError> {
        shaping.validate()?;
        let ts = lqr.ts;
        let lqr_params = lqr.clone();
        let lqr = FixedGainLqr::new(lqr)?;
        if shaping.max_duration / ts > MAX_LINE_SAMPLES {
            return Err(ControlError::InvalidParams {
                what: "the shaper's longest duration spans more than 1e6 sampling periods",
            });
        }
        let mut shaped_states = [false; NX];
        for c in drives::<M, NQ, NX, NU>() {
            if 2 * c + 1 < NX {
                shaped_states[2 * c] = true;
                shaped_states[2 * c + 1] = true;
            }
        }
        Ok(ShapedLqr {
            lqr,
            lqr_params,
            params: shaping,
            reference: ShapedReference::new(ts, shaping.max_duration),
            shaped_states,
            designed_at: None,
            modes: Modes::default(),
            shaper: Shaper::identity(),
            workspace: RiccatiWorkspace::new(),
            p: SMatrix::zeros(),
            shaped: (SVector::zeros(), SVector::zeros()),
            started: false,
        })
    }

    /// The shaper in force.
    pub fn shaper(&self) -> &Shaper {
        &self.shaper
    }

    /// The modes it was designed for.
    pub fn modes(&self) -> &Modes {
        &self.modes
    }

    /// The setpoint and derivative handed to the LQR at the last step.
    pub fn shaped_setpoint(&self) -> &(SVector<f64, NX>, SVector<f64, NX>) {
        &self.shaped
    }

    /// The wrapped LQR.
    pub fn lqr(&self) -> &FixedGainLqr<M, NQ, NX, NU> {
        &self.lqr
    }

    /// The modes at `x_d` from the configured source.
    fn modes_at(
        &mut self,
        model: &M::Params,
        x_d: &SVector<f64, NX>,
    ) -> Result<Modes, ControlError> {
        let source = self.params.source;
        if source != ModeSource::ClosedLoop {
            return setpoint_modes::<M, NQ, NX, NU>(model, x_d, source, self.params.max_damping);
        }
        // The gain the LQR applies at the setpoint (the same equation as FixedGainLqr).
        let (_, lin) = rest_linearization::<M, NQ, NX, NU>(model, x_d)?;
        let r = self.lqr_params.r;
        let s = lin.b * lin.b.transpose() * (2.0 / r);
        let mut p = self.p;
        solve_care::<NX>(
            &lin.a,
            &s,
            &self.lqr_params.q,
            &self.lqr_params.riccati,
            &mut self.workspace,
            &mut p,
        )
        .map_err(ControlError::NoValidGain)?;
        self.p = p;
        let k = lin.b.transpose() * p / r;
        Ok(closed_loop_modes(&lin, &k, self.params.max_damping)?)
    }

    /// Redesigns the shaper for the modes at `x_d`.
    fn design(&mut self, model: &M::Params, x_d: &SVector<f64, NX>) -> Result<(), ControlError> {
        let modes = self.modes_at(model, x_d)?;
        let shaper = Shaper::for_modes(self.params.kind, modes.as_slice())
            .map_err(|e| ControlError::InvalidParams { what: e.message() })?;
        if shaper.duration() > self.reference.max_delay() {
            return Err(TOO_LONG);
        }
        self.modes = modes;
        self.shaper = shaper;
        self.designed_at = Some(*x_d);
        Ok(())
    }
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> Controller<M, NQ, NX, NU>
    for ShapedLqr<M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn reset(&mut self, u_prev: &SVector<f64, NU>) {
        self.lqr.reset(u_prev);
        self.workspace.reset();
        self.designed_at = None;
        self.started = false;
    }

    fn step(
        &mut self,
        model: &M::Params,
        x_hat: &SVector<f64, NX>,
        x_d: &SVector<f64, NX>,
        xdot_d: &SVector<f64, NX>,
    ) -> Result<StepInfo<NU>, ControlError> {
        check_step_inputs(x_hat, x_d, xdot_d)?;
        if self.designed_at != Some(*x_d) {
            self.design(model, x_d)?;
        }
        if !self.started {
            let mut before = *x_d;
            for (i, shaped) in self.shaped_states.iter().enumerate() {
                if *shaped {
                    // Driven positions where the estimate is, at rest.
                    before[i] = if i % 2 == 0 { x_hat[i] } else { 0.0 };
                }
            }
            self.reference.restart(&before);
            self.started = true;
        }
        self.shaped = self
            .reference
            .update(x_d, xdot_d, &self.shaper, &self.shaped_states)
            .map_err(|_| TOO_LONG)?;
        let (x_s, xdot_s) = self.shaped;
        self.lqr.step(model, x_hat, &x_s, &xdot_s)
    }

    fn stats(&self) -> &dyn LawStats {
        self.lqr.stats()
    }

    fn uses_reference_feedforward(&self) -> bool {
        self.lqr.uses_reference_feedforward()
    }

    fn set_input_disturbance(&mut self, d: &SVector<f64, NU>) {
        self.lqr.set_input_disturbance(d);
    }
}
