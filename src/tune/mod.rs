//! `crane tune`: the smallest attenuation `rho_min` at an operating point, with the study's
//! weights and with Bryson's rule ([`crate::study::bryson`]), and a controller section for a
//! study file with each; and the closed-loop search of `crane tune --retune` ([`retune()`]).

mod search;

pub use search::{
    retune, retune_among, LawRetuning, Retuning, ERROR_BOUND_SCALE, RETUNE_LAWS,
    SHAPER_MODES_TRIED, SHAPER_TRIED,
};

use crate::error::{failed, input, Error};
use crate::run::{load_study, params, settings, vector, ModelRef, RunOptions};
use crate::study::{bryson, retune, Law};
use crane_runtime::control::equilibrium_input;
use crane_runtime::linalg::{rho_min, RhoMinParams};
use crane_runtime::model::{CraneModel, ModelInfo};
use nalgebra::{SMatrix, SVector};

/// The result of `crane tune`.
#[derive(Clone, Debug)]
pub struct Tuning {
    /// The study in force (a path, or `default study`).
    pub study: String,
    /// Smallest attenuation with a stabilizing positive definite solution.
    pub rho_min: f64,
    /// The study's rho.
    pub rho: f64,
    /// The study's r.
    pub r: f64,
    /// The study's law (one of the H-infinity family), which the printed sections keep.
    pub law: Law,
    /// The study's reference feedforward, which the printed sections keep.
    pub feedforward: bool,
    /// The operating point.
    pub x: Vec<f64>,
    /// The input at the operating point.
    pub u: Vec<f64>,
    /// The diagonal of `Q` by state name.
    pub q: Vec<(String, f64)>,
    /// The input limits in force by input name.
    pub limits: Vec<(String, f64, f64)>,
    /// Bryson's rule at the same point, with the same limits.
    pub bryson: BrysonTuning,
    /// The study's weights refit to this crane ([`crate::study::retune`]).
    pub refit: RefitTuning,
}

/// The study's weights refit at the operating point of `crane tune` (see
/// [`crate::study::retune`]).
#[derive(Clone, Debug)]
pub struct RefitTuning {
    /// The diagonal of `Q` by state name.
    pub q: Vec<(String, f64)>,
    /// The input weight.
    pub r: f64,
    /// `rho_min` with these weights.
    pub rho_min: f64,
    /// The factor on the swing coordinates' weights.
    pub swing_scale: f64,
    /// The factor on `r`.
    pub input_scale: f64,
    /// The linearized closed loop with these weights.
    pub decay: retune::Decay,
    /// The linearized closed loop with the study's weights.
    pub study: retune::Decay,
    /// The decay rate the study's weights give with the model file's parameters, 1/s.
    pub target: f64,
}

/// Bryson's weights at the operating point of `crane tune` (see [`crate::study::bryson`]).
#[derive(Clone, Debug)]
pub struct BrysonTuning {
    /// The diagonal of `Q` by state name.
    pub q: Vec<(String, f64)>,
    /// The input weight.
    pub r: f64,
    /// `rho_min` with these weights.
    pub rho_min: f64,
    /// The scales behind the weights, as comment lines of a study file.
    pub notes: String,
}

impl Tuning {
    /// A controller section for a study file with the study's weights and
    /// `rho = factor * rho_min` at this point.
    pub fn controller_section(&self, factor: f64) -> String {
        self.section(&self.q, self.r, self.rho_min, factor, "")
    }

    /// A controller section for a study file with Bryson's weights and
    /// `rho = factor * rho_min` (with those weights) at this point; the scales are comments.
    pub fn bryson_section(&self, factor: f64) -> String {
        let b = &self.bryson;
        self.section(&b.q, b.r, b.rho_min, factor, &b.notes)
    }

    /// A controller section for a study file with the refit weights and
    /// `rho = factor * rho_min` (with those weights) at this point.
    pub fn refit_section(&self, factor: f64) -> String {
        let f = &self.refit;
        let notes = format!(
            "        // The study's weights with the swing coordinates' times {} and r times {}: the\n        // linearized closed loop decays at {:.3} 1/s (the study's weights: {:.3} 1/s here,\n        // {:.3} 1/s with the model file's parameters).\n",
            f.swing_scale, f.input_scale, f.decay.rate, f.study.rate, f.target
        );
        self.section(&f.q, f.r, f.rho_min, factor, &notes)
    }

    /// A controller section for a study file with the weights of the closed-loop search and
    /// `rho_factor: factor` (rho_min is found at the setpoint of test 1 when the study runs).
    pub fn retuned_section(&self, t: &Retuning, factor: f64) -> String {
        let rho = format!("        rho_factor: {factor:?},\n{}", t.by_law_field());
        self.section_with(&t.q, t.r, &rho, "")
    }

    fn section(
        &self,
        q: &[(String, f64)],
        r: f64,
        rho_min: f64,
        factor: f64,
        notes: &str,
    ) -> String {
        let rho = format!(
            "        // {factor} rho_min ({rho_min:.4}) at x = {:?}\n        rho: {:.4},\n",
            self.x,
            factor * rho_min
        );
        self.section_with(q, r, &rho, notes)
    }

    fn section_with(&self, q: &[(String, f64)], r: f64, rho: &str, notes: &str) -> String {
        let q: Vec<String> = q.iter().map(|(k, v)| format!("\"{k}\": {v:?}")).collect();
        let limits: Vec<String> = self
            .limits
            .iter()
            .filter(|(_, lo, hi)| lo.is_finite() && hi.is_finite())
            .map(|(k, lo, hi)| format!("\"{k}\": ({lo:?}, {hi:?})"))
            .collect();
        let mut s = format!(
            "    controller: (\n{notes}        law: \"{}\",\n        q: {{{}}},\n        r: {r:?},\n{rho}",
            self.law.name(),
            q.join(", "),
        );
        if !limits.is_empty() {
            s.push_str(&format!("        limits: {{{}}},\n", limits.join(", ")));
        }
        s.push_str(&format!(
            "        feedforward: {},\n    ),\n",
            self.feedforward
        ));
        s
    }
}

/// `rho_min` at an operating point (default: the setpoint of test 1 and its equilibrium
/// input), with the study's `Q`, `r` and the model parameters of `options`, and Bryson's
/// weights at the same point with their `rho_min`.
pub fn tune<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    model: &ModelRef,
    options: &RunOptions,
    x: Option<&[f64]>,
    u: Option<&[f64]>,
) -> Result<Tuning, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let study = load_study::<M, NQ, NX, NU, NY>(model, options)?;
    let (p, _) = params::<M, NQ, NX, NU>(options)?;
    let settings = settings::<M, NQ, NX, NU, NY>(&study, options)?;
    let c = settings.controller.params().ok_or_else(|| {
        input(format!(
            "`crane tune` tunes the laws of the H-infinity family (hinf, paper, lqr-step, lqr), not `{}`.",
            settings.controller.law().name()
        ))
    })?;
    let first = study.scenario(1)?;
    let x = match x {
        Some(x) => vector::<NX>("x", x)?,
        None => first.reference.at(0.0).0,
    };
    let u = match u {
        Some(u) => vector::<NU>("u", u)?,
        // The input that holds x (for a gravity-loaded joint it is not zero).
        None => equilibrium_input::<M, NQ, NX, NU>(&p, &x).map_err(|e| {
            failed(format!(
                "no input holds the operating point: {}.",
                crate::error::clause(e)
            ))
        })?,
    };
    let lin = M::linearize(&p, &x, &u).map_err(|e| {
        failed(format!(
            "the model cannot be linearized there: {}.",
            crate::error::clause(e)
        ))
    })?;
    let l = c.channel_at::<M, NQ>(&p, &x).map_err(|e| {
        failed(format!(
            "the disturbance channel cannot be formed there: {}.",
            crate::error::clause(e)
        ))
    })?;
    let rho_min_with = |q: &SMatrix<f64, NX, NX>, r: f64, what: &str| {
        rho_min(&lin.a, &lin.b, q, r, &l, &RhoMinParams::default()).map_err(|e| {
            failed(format!(
                "rho_min could not be found with {what}: {}.",
                crate::error::clause(e)
            ))
        })
    };
    let rho = rho_min_with(&c.q, c.r, "the study's weights")?;
    let info = M::info();
    // Bryson's rule with the limits in force (the study's, else the model file's).
    let limits: [Option<(f64, f64)>; NU] = match c.limits {
        Some(l) => l.map(Some),
        None => bryson::declared_limits(info),
    };
    let weights = bryson::from_linearization(info, &lin.a, &lin.b, &u, &limits)
        .map_err(|m| failed(format!("Bryson's rule has no weights here: {m}.")))?;
    let bryson_q = SMatrix::from_diagonal(&SVector::<f64, NX>::from(weights.q));
    // The diagonal of `q` by state name.
    let by_name = |q: &SMatrix<f64, NX, NX>| named(info, q.diagonal().as_slice());
    let bryson = BrysonTuning {
        q: by_name(&bryson_q)
            .into_iter()
            .map(|(k, v)| (k, bryson::significant(v)))
            .collect(),
        r: bryson::significant(weights.r),
        rho_min: rho_min_with(&bryson_q, weights.r, "Bryson's weights")?,
        notes: weights.describe(info, "        "),
    };
    // The decay the study's weights give on the crane they were tuned for: the model file's
    // parameters, at the same operating point.
    let nominal = M::Params::default();
    let target = equilibrium_input::<M, NQ, NX, NU>(&nominal, &x)
        .and_then(|u0| M::linearize(&nominal, &x, &u0))
        .map_err(|e| {
            failed(format!(
                "the model with its file's parameters cannot be linearized there: {}.",
                crate::error::clause(e)
            ))
        })
        .and_then(|lin0| {
            retune::decay(&lin0.a, &lin0.b, &c.q, c.r).map_err(|m| {
                failed(format!(
                    "the study's weights do not stabilize the model with its file's parameters: {m}."
                ))
            })
        })?;
    let fit = retune::refit(
        &retune::swing_coordinates(info),
        &lin.a,
        &lin.b,
        &c.q,
        c.r,
        target.rate,
    )
    .map_err(|m| failed(format!("the study's weights cannot be refit here: {m}.")))?;
    let fit_q = SMatrix::from_diagonal(&SVector::<f64, NX>::from(fit.q));
    let refit = RefitTuning {
        q: by_name(&fit_q),
        r: fit.r,
        rho_min: rho_min_with(&fit_q, fit.r, "the refit weights")?,
        swing_scale: fit.swing_scale,
        input_scale: fit.input_scale,
        decay: fit.decay,
        study: fit.study,
        target: target.rate,
    };
    Ok(Tuning {
        study: study.path.clone(),
        rho_min: rho,
        rho: c.rho,
        r: c.r,
        law: settings.controller.law(),
        feedforward: c.feedforward,
        x: x.as_slice().to_vec(),
        u: u.as_slice().to_vec(),
        q: by_name(&c.q),
        limits: c.limits.map_or(Vec::new(), |l| {
            info.inputs
                .iter()
                .zip(l.iter())
                .map(|(u, (lo, hi))| (u.name.to_string(), *lo, *hi))
                .collect()
        }),
        bryson,
        refit,
    })
}

/// The weights `q` (the diagonal of `Q`, in state order) by state name.
fn named(info: &ModelInfo, q: &[f64]) -> Vec<(String, f64)> {
    q.iter()
        .enumerate()
        .map(|(i, &w)| (info.states.get(i).copied().unwrap_or("?").to_string(), w))
        .collect()
}
