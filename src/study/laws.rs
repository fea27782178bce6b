//! The control laws a study can name (`controller.law`), and how each is built: the one
//! place where a law is named.
//!
//! Each law owns its settings: a variant of [`LawSettings`] carries the law's own parameter
//! type. A new law is one folder or file in
//! `crane-runtime/src/control/` implementing [`crane_runtime::control::Controller`], plus, here:
//! a [`Law`] variant with its name and description (and its place in [`Law::ALL`]), a
//! [`LawSettings`] variant carrying its params type, its arm in [`LawSettings::law`],
//! [`LawSettings::ts`] and [`LawSettings::limits`], and its construction in
//! [`build_controller`]; `resolve_controller` (in `resolve.rs`) reads its params from the
//! study's controller section.

use crane_runtime::control::{
    ControlError, Controller, ControllerParams, FixedGainLqr, NonlinearHinfController, ShapedLqr,
    ShaperParams,
};
use crane_runtime::control::{NmpcController, NmpcParams};
use crane_runtime::CraneModel;
use nalgebra::SMatrix;

/// A control law by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// The nonlinear H-infinity law with the study's options (error bound, feedforward, input
    /// limits): `hinf`.
    Hinf,
    /// The bare law of the paper (eqs. 94-99): `u = -(1/r) B'P (x_hat - x_d)` plus the
    /// equilibrium input, no error bound, no reference feedforward, no input limits: `paper`.
    Paper,
    /// Per-step LQR: the same relinearization every step, at the `rho -> infinity` limit (no
    /// disturbance term), with the study's options: `lqr-step`.
    LqrStep,
    /// LQR with the gain of the setpoint's linearization, kept while the setpoint stays, with
    /// the study's options: `lqr`.
    LqrFixed,
    /// The fixed-gain LQR tracking the setpoint through a ZV or ZVD input shaper designed for
    /// the pendulum modes at the setpoint (the study's `shaper`): `shaped`.
    Shaped,
    /// Nonlinear model predictive control: multiple shooting, Gauss-Newton SQP, one
    /// real-time iteration per period by default (the study's `horizon`, `intervals`, `mode`):
    /// `nmpc`.
    Nmpc,
}

impl Law {
    /// Every law, in the order `crane compare` lists them.
    pub const ALL: [Law; 6] = [
        Law::Hinf,
        Law::Paper,
        Law::LqrStep,
        Law::LqrFixed,
        Law::Shaped,
        Law::Nmpc,
    ];

    /// The name used in study files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Law::Hinf => "hinf",
            Law::Paper => "paper",
            Law::LqrStep => "lqr-step",
            Law::LqrFixed => "lqr",
            Law::Shaped => "shaped",
            Law::Nmpc => "nmpc",
        }
    }

    /// True for the LQR laws, which have no attenuation level.
    pub fn is_lqr(self) -> bool {
        matches!(self, Law::LqrStep | Law::LqrFixed | Law::Shaped)
    }

    /// One line for reports.
    pub fn description(self) -> &'static str {
        match self {
            Law::Hinf => "nonlinear H-infinity (per-step linearization and Riccati solve) with error bound, feedforward and input limits as configured",
            Law::Paper => "the paper's bare nonlinear H-infinity law (no error bound, no feedforward, no input limits)",
            Law::LqrStep => "per-step LQR (linearized every step, rho -> infinity) with the study's error bound, feedforward and input limits",
            Law::LqrFixed => "LQR with the gain of the setpoint's linearization, with the study's error bound, feedforward and input limits",
            Law::Shaped => "the fixed-gain LQR tracking the setpoint through a ZV or ZVD input shaper for the pendulum modes at the setpoint",
            Law::Nmpc => "nonlinear model predictive control (multiple shooting, Gauss-Newton SQP, real-time iteration) with the study's weights and input limits as hard bounds",
        }
    }

    /// Looks a law up by name.
    pub fn from_name(name: &str) -> Option<Law> {
        Law::ALL.into_iter().find(|l| l.name() == name)
    }

    /// The names, for messages.
    pub fn names() -> String {
        Law::ALL.map(|l| l.name()).join(", ")
    }
}

/// A law with its resolved settings, each law with its own parameter type.
///
/// The four laws of the paper's family share [`ControllerParams`] (for [`Law::Paper`] already
/// stripped of the options it does not have).
#[derive(Clone, Debug)]
pub enum LawSettings<const NX: usize, const NU: usize> {
    /// `hinf`.
    Hinf(ControllerParams<NX, NU>),
    /// `paper`.
    Paper(ControllerParams<NX, NU>),
    /// `lqr-step`: the H-infinity law at `rho = inf`.
    LqrStep(ControllerParams<NX, NU>),
    /// `lqr`: the fixed-gain LQR.
    LqrFixed(ControllerParams<NX, NU>),
    /// `shaped`: the fixed-gain LQR's settings and the shaper's.
    Shaped(ControllerParams<NX, NU>, ShaperParams),
    /// `nmpc`: its own settings.
    Nmpc(NmpcParams<NX, NU>),
}

impl<const NX: usize, const NU: usize> LawSettings<NX, NU> {
    /// The settings of one of the laws built on [`ControllerParams`] (`shaped` with the
    /// default shaper).
    ///
    /// # Panics
    ///
    /// For `nmpc`, whose settings are of its own type (built by the study's resolver).
    pub fn with_params(law: Law, params: ControllerParams<NX, NU>) -> Self {
        match law {
            Law::Hinf => LawSettings::Hinf(params),
            Law::Paper => LawSettings::Paper(params),
            Law::LqrStep => LawSettings::LqrStep(params),
            Law::LqrFixed => LawSettings::LqrFixed(params),
            Law::Shaped => LawSettings::Shaped(params, ShaperParams::default()),
            Law::Nmpc => panic!("the settings of `nmpc` are NmpcParams"),
        }
    }

    /// Which law.
    pub fn law(&self) -> Law {
        match self {
            LawSettings::Hinf(_) => Law::Hinf,
            LawSettings::Paper(_) => Law::Paper,
            LawSettings::LqrStep(_) => Law::LqrStep,
            LawSettings::LqrFixed(_) => Law::LqrFixed,
            LawSettings::Shaped(..) => Law::Shaped,
            LawSettings::Nmpc(_) => Law::Nmpc,
        }
    }

    /// The [`ControllerParams`] of a law built on them (for `shaped`, its LQR's), `None` for a
    /// law with a parameter type of its own.
    pub fn params(&self) -> Option<&ControllerParams<NX, NU>> {
        match self {
            LawSettings::Hinf(p)
            | LawSettings::Paper(p)
            | LawSettings::LqrStep(p)
            | LawSettings::LqrFixed(p)
            | LawSettings::Shaped(p, _) => Some(p),
            LawSettings::Nmpc(_) => None,
        }
    }

    /// The weights `Q`, `r` of the law's cost, whichever law.
    pub fn weights(&self) -> (&SMatrix<f64, NX, NX>, f64) {
        match self {
            LawSettings::Nmpc(p) => (&p.q, p.r),
            LawSettings::Hinf(p)
            | LawSettings::Paper(p)
            | LawSettings::LqrStep(p)
            | LawSettings::LqrFixed(p)
            | LawSettings::Shaped(p, _) => (&p.q, p.r),
        }
    }

    /// [`Self::params`], mutably.
    pub fn params_mut(&mut self) -> Option<&mut ControllerParams<NX, NU>> {
        match self {
            LawSettings::Hinf(p)
            | LawSettings::Paper(p)
            | LawSettings::LqrStep(p)
            | LawSettings::LqrFixed(p)
            | LawSettings::Shaped(p, _) => Some(p),
            LawSettings::Nmpc(_) => None,
        }
    }

    /// The sampling period, seconds.
    pub fn ts(&self) -> f64 {
        match self {
            LawSettings::Hinf(p)
            | LawSettings::Paper(p)
            | LawSettings::LqrStep(p)
            | LawSettings::LqrFixed(p)
            | LawSettings::Shaped(p, _) => p.ts,
            LawSettings::Nmpc(p) => p.ts,
        }
    }

    /// The input limits the law enforces on model `M` (its own, else the model's), or why its
    /// settings are unusable.
    pub fn limits<M, const NQ: usize>(&self) -> Result<[Option<(f64, f64)>; NU], ControlError>
    where
        M: CraneModel<NQ, NX, NU>,
    {
        match self {
            LawSettings::Hinf(p)
            | LawSettings::Paper(p)
            | LawSettings::LqrStep(p)
            | LawSettings::LqrFixed(p)
            | LawSettings::Shaped(p, _) => p.validate::<M, NQ>(),
            LawSettings::Nmpc(p) => p.validate::<M, NQ>().map(|limits| {
                limits.map(|(lo, hi)| (lo.is_finite() || hi.is_finite()).then_some((lo, hi)))
            }),
        }
    }
}

/// Builds the controller for model `M`.
pub fn build_controller<M, const NQ: usize, const NX: usize, const NU: usize>(
    settings: &LawSettings<NX, NU>,
) -> Result<Box<dyn Controller<M, NQ, NX, NU>>, ControlError>
where
    M: CraneModel<NQ, NX, NU>,
{
    match settings {
        LawSettings::Hinf(p) | LawSettings::Paper(p) | LawSettings::LqrStep(p) => Ok(Box::new(
            NonlinearHinfController::<M, NQ, NX, NU>::new(p.clone())?,
        )),
        LawSettings::LqrFixed(p) => Ok(Box::new(FixedGainLqr::<M, NQ, NX, NU>::new(p.clone())?)),
        LawSettings::Shaped(p, shaper) => Ok(Box::new(ShapedLqr::<M, NQ, NX, NU>::new(
            p.clone(),
            *shaper,
        )?)),
        LawSettings::Nmpc(p) => Ok(Box::new(NmpcController::<M, NQ, NX, NU>::new(p.clone())?)),
    }
}
