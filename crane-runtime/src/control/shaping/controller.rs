//! The law `shaped`: the fixed-gain LQR ([`FixedGainLqr`]) tracking an input-shaped setpoint.
//!
//! At each instant the setpoint `x_d` enters a delay line, and the LQR is given the shaped
//! setpoint `x_s = sum_i A_i x_d(t - t_i)` and its derivative in place of `x_d` (see
//! [`super::reference`]). The shaper ([`Shaper::for_modes`]) is designed for the oscillatory
//! modes of the linearization at the setpoint `x_d` (see [`super::modes`]), and redesigned when
//! the setpoint changes. Every state of the setpoint is shaped, so the driven coordinates move
//! in the shaper's staircase (or its smoothed ramp); the swing coordinates of a setpoint at
//! rest are zero, and those of a moving reference (the quasi-static swing the loop makes
//! consistent, `~ -a/g`, linear in the acceleration) become, to first order, the quasi-static
//! swing of the shaped motion.
//!
//! Before the first instant the crane is taken to rest at the setpoint with its driven
//! coordinates where the first estimate puts them: a move from the initial state to the first
//! setpoint is shaped like a later setpoint jump.

use super::modes::{setpoint_modes, ModeSource, Modes};
use super::reference::DelayLine;
use super::shaper::{Shaper, ShaperKind};
use crate::control::feedback::check_step_inputs;
use crate::control::hinf::drives;
use crate::control::{
    ControlError, Controller, ControllerParams, FixedGainLqr, RiccatiStats, StepInfo,
};
use crate::model::CraneModel;
use nalgebra::SVector;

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
    /// `max_duration / Ts` past setpoints.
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
        if !(self.max_damping >= 0.0 && self.max_damping < 1.0) {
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

/// The fixed-gain LQR tracking the input-shaped setpoint.
#[derive(Clone, Debug)]
pub struct ShapedLqr<M, const NQ: usize, const NX: usize, const NU: usize> {
    lqr: FixedGainLqr<M, NQ, NX, NU>,
    params: ShaperParams,
    line: DelayLine<NX>,
    /// The setpoint the shaper was designed at.
    designed_at: Option<SVector<f64, NX>>,
    modes: Modes,
    shaper: Shaper,
    /// The last shaped setpoint and its derivative.
    shaped: (SVector<f64, NX>, SVector<f64, NX>),
    /// True once the delay line holds the past of the first instant.
    started: bool,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> ShapedLqr<M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// A law with no gain and no shaper yet; checks both parameter sets and builds the delay
    /// line (the only allocation).
    pub fn new(lqr: ControllerParams<NX, NU>, shaping: ShaperParams) -> Result<Self, ControlError> {
        shaping.validate()?;
        let ts = lqr.ts;
        let lqr = FixedGainLqr::new(lqr)?;
        if shaping.max_duration / ts > MAX_LINE_SAMPLES {
            return Err(ControlError::InvalidParams {
                what: "the shaper's longest duration spans more than 1e6 sampling periods",
            });
        }
        let line = DelayLine::new(ts, shaping.max_duration);
        Ok(ShapedLqr {
            lqr,
            params: shaping,
            line,
            designed_at: None,
            modes: Modes::default(),
            shaper: Shaper::identity(),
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

    /// Redesigns the shaper for the modes at `x_d`.
    fn design(&mut self, model: &M::Params, x_d: &SVector<f64, NX>) -> Result<(), ControlError> {
        let modes = setpoint_modes::<M, NQ, NX, NU>(
            model,
            x_d,
            self.params.source,
            self.params.max_damping,
        )?;
        let shaper = Shaper::for_modes(self.params.kind, modes.as_slice())
            .map_err(|e| ControlError::InvalidParams { what: e.message() })?;
        if shaper.duration() > self.line.max_delay() {
            return Err(ControlError::InvalidParams {
                what: "the shaper is longer than the delay line (raise the longest duration)",
            });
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
            for c in drives::<M, NQ, NX, NU>() {
                if 2 * c + 1 < NX {
                    before[2 * c] = x_hat[2 * c];
                    before[2 * c + 1] = 0.0;
                }
            }
            self.line.fill(&before, &SVector::zeros());
            self.started = true;
        }
        self.line.push(x_d, xdot_d);
        self.shaped = self
            .line
            .shaped(&self.shaper)
            .map_err(|_| ControlError::InvalidParams {
                what: "the shaper is longer than the delay line (raise the longest duration)",
            })?;
        let (x_s, xdot_s) = self.shaped;
        self.lqr.step(model, x_hat, &x_s, &xdot_s)
    }

    fn stats(&self) -> RiccatiStats {
        self.lqr.stats()
    }

    fn uses_reference_feedforward(&self) -> bool {
        self.lqr.uses_reference_feedforward()
    }

    fn set_input_disturbance(&mut self, d: &SVector<f64, NU>) {
        self.lqr.set_input_disturbance(d);
    }
}
