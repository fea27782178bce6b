//! The control laws a study can name (`controller.law`), and how each is built.
//!
//! A new law is one file implementing [`crane_runtime::control::Controller`] plus one variant
//! here: its name, and its construction in [`build_controller`].

use crane_runtime::control::shaping::ShaperKind;
use crane_runtime::control::{
    ControlError, Controller, ControllerParams, FixedGainLqr, NonlinearHinfController, ShapedLqr,
    ShaperParams,
};
use crane_runtime::CraneModel;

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
    Shaped(ShaperKind),
}

impl Law {
    /// Every law, in the order `crane compare` lists them.
    pub const ALL: [Law; 5] = [
        Law::Hinf,
        Law::Paper,
        Law::LqrStep,
        Law::LqrFixed,
        Law::Shaped(ShaperKind::Zvd),
    ];

    /// The name used in study files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Law::Hinf => "hinf",
            Law::Paper => "paper",
            Law::LqrStep => "lqr-step",
            Law::LqrFixed => "lqr",
            Law::Shaped(_) => "shaped",
        }
    }

    /// True for the LQR laws, which have no attenuation level.
    pub fn is_lqr(self) -> bool {
        matches!(self, Law::LqrStep | Law::LqrFixed | Law::Shaped(_))
    }

    /// One line for reports.
    pub fn description(self) -> &'static str {
        match self {
            Law::Hinf => "nonlinear H-infinity (per-step linearization and Riccati solve) with error bound, feedforward and input limits as configured",
            Law::Paper => "the paper's bare nonlinear H-infinity law (no error bound, no feedforward, no input limits)",
            Law::LqrStep => "per-step LQR (linearized every step, rho -> infinity) with the study's error bound, feedforward and input limits",
            Law::LqrFixed => "LQR with the gain of the setpoint's linearization, with the study's error bound, feedforward and input limits",
            Law::Shaped(ShaperKind::Zv) => "the fixed-gain LQR tracking the setpoint through a ZV input shaper for the pendulum modes at the setpoint",
            Law::Shaped(ShaperKind::Zvd) => "the fixed-gain LQR tracking the setpoint through a ZVD input shaper for the pendulum modes at the setpoint",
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

/// A law with its resolved settings.
#[derive(Clone, Debug)]
pub struct LawSettings<const NX: usize, const NU: usize> {
    /// Which law.
    pub law: Law,
    /// Its parameters (for [`Law::Paper`] already stripped of the options it does not have).
    pub params: ControllerParams<NX, NU>,
}

/// Builds the controller for model `M`.
pub fn build_controller<M, const NQ: usize, const NX: usize, const NU: usize>(
    settings: &LawSettings<NX, NU>,
) -> Result<Box<dyn Controller<M, NQ, NX, NU>>, ControlError>
where
    M: CraneModel<NQ, NX, NU>,
{
    match settings.law {
        Law::Hinf | Law::Paper | Law::LqrStep => {
            Ok(Box::new(NonlinearHinfController::<M, NQ, NX, NU>::new(
                settings.params.clone(),
            )?))
        }
        Law::LqrFixed => Ok(Box::new(FixedGainLqr::<M, NQ, NX, NU>::new(
            settings.params.clone(),
        )?)),
        Law::Shaped(kind) => Ok(Box::new(ShapedLqr::<M, NQ, NX, NU>::new(
            settings.params.clone(),
            ShaperParams {
                kind,
                ..ShaperParams::default()
            },
        )?)),
    }
}
