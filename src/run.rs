//! A closed-loop run as the command line and the Python package set it up, in one place: the
//! options of a run ([`RunOptions`]), the study in force, the model and plant parameters, the
//! controller and filter sections overlaid by the options, the disturbances added to every
//! test ([`settings`]), one run ([`run`]) and what it came to ([`verdict`]). The operations
//! ([`mod@crate::simulate`], [`mod@crate::compare`], [`mod@crate::montecarlo`], [`mod@crate::tune`],
//! [`mod@crate::basin`], [`mod@crate::ocp`]) are built from these.

use crate::error::{failed, input, Error};
use crate::report::{Metrics, MetricsParams};
use crate::study::{
    self, default_study, resolve_controller, resolve_disturbance_model, resolve_filter, run_test,
    ControllerSpec, ExtraDisturbances, FilterSpec, LawSettings, RunSettings, Study, UniqueMap,
};
use crane_runtime::control::{ControllerParams, DisturbanceChannel, LinearizationInput};
use crane_runtime::estimate::HinfFilterParams;
use crane_runtime::model::{CraneModel, ModelInfo, Parameters};
use crane_runtime::simulate::Trajectory;
use nalgebra::{SMatrix, SVector};
use std::path::PathBuf;

pub use crate::study::file::SensorFaultSpec;

/// A model as the operations take it: its key (for messages, `results/<key>/` and the
/// summaries) and its own study file now (relative to the workspace), if it has one.
#[derive(Clone, Debug)]
pub struct ModelRef {
    /// The key (`tower`).
    pub key: &'static str,
    /// The model's own study file (`model/tower_crane.study.ron`), if any.
    pub study: Option<String>,
}

/// A study given on the command line (`--study FILE`): its path and text.
#[derive(Clone, Debug)]
pub struct StudySource {
    /// The path, as shown in messages.
    pub path: String,
    /// The file's text.
    pub text: String,
}

/// Options of closed-loop runs from the command line.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// A study replacing the model's own.
    pub study: Option<StudySource>,
    /// The default study (tuned by Bryson's rule) even if the model has a study file.
    pub default_study: bool,
    /// Controller settings laid over the study's.
    pub controller: ControllerSpec,
    /// Filter settings laid over the study's.
    pub filter: FilterSpec,
    /// Parameter overrides of the model (controller, filter and plant).
    pub params: UniqueMap<f64>,
    /// Parameter overrides of the plant only, on top of `params` (model mismatch).
    pub plant_params: UniqueMap<f64>,
    /// Change of the study's sweep parameter in the plant only, percent.
    pub delta_pct: f64,
    /// A constant disturbance on the plant's inputs, by input name.
    pub disturbance: UniqueMap<f64>,
    /// A sensor fault to inject.
    pub sensor_fault: Option<SensorFaultSpec>,
    /// Wind on a named point, added to every test's own.
    pub wind: Option<crate::study::file::WindSpec>,
    /// Measurement delay in whole periods, added to every test's own.
    pub delay: usize,
    /// Seed of the measurement noise.
    pub seed: u64,
    /// Where CSV and figures go (`None`: write nothing).
    pub out_dir: Option<PathBuf>,
}

/// What a finished run came to, as Monte Carlo and the basin count it.
pub struct Verdict {
    /// Every coordinate settled and the run did not diverge.
    pub converged: bool,
    /// The run was stopped as diverged.
    pub diverged: bool,
    /// [`Metrics::convergence_time`].
    pub settle: Option<f64>,
    /// Why it did not converge (a sentence), empty when it did.
    pub reason: String,
}

pub fn verdict<const NX: usize, const NU: usize>(
    info: &ModelInfo,
    traj: &Trajectory<NX, NU>,
    m: &Metrics<NX, NU>,
) -> Verdict {
    let settle = m.convergence_time();
    let diverged = traj
        .divergence
        .as_ref()
        .map(|d| divergence_message(info, d));
    let reason = diverged
        .clone()
        .or_else(|| unsettled_message(info, m))
        .unwrap_or_default();
    Verdict {
        converged: diverged.is_none() && settle.is_some(),
        diverged: diverged.is_some(),
        settle,
        reason,
    }
}

/// A sentence naming the coordinates that never settled, if any did not (the verdict of
/// [`Metrics::convergence_time`]).
pub fn unsettled_message<const NX: usize, const NU: usize>(
    info: &ModelInfo,
    m: &Metrics<NX, NU>,
) -> Option<String> {
    let never: Vec<String> = m
        .settle_time
        .iter()
        .enumerate()
        .step_by(2)
        .filter(|(_, t)| t.is_none())
        .map(|(i, _)| {
            format!(
                "`{}` (final error {:.3e})",
                info.states.get(i).copied().unwrap_or("?"),
                m.final_error[i]
            )
        })
        .collect();
    (!never.is_empty()).then(|| {
        format!(
            "the run did not converge: {} never settled in its band.",
            never.join(", ")
        )
    })
}

/// A sentence saying when and why a run diverged.
pub fn divergence_message(info: &ModelInfo, d: &crane_runtime::simulate::Divergence) -> String {
    use crane_runtime::simulate::DivergenceReason;
    let what = match d.reason {
        DivergenceReason::LeftRange { coordinate, value } => {
            let c = info.coordinates.get(coordinate);
            format!(
                "the coordinate `{}` reached {value:.4} {}, beyond its declared range {:?} by more than the range's width",
                c.map_or("?", |c| c.name),
                c.map_or("", |c| c.unit),
                c.map_or((0.0, 0.0), |c| c.range),
            )
        }
        DivergenceReason::ErrorBound { state, error, bound } => format!(
            "the error of `{}` reached {error:.4}, beyond the bound {bound:.4} (twice the coordinate's range)",
            info.states.get(state).copied().unwrap_or("?")
        ),
    };
    format!("the run diverged at t = {:.2} s: {what}.", d.t)
}

/// Reads a study file given relative to the workspace (an input error if it cannot be read).
pub fn read_study(path: &str) -> Result<StudySource, Error> {
    std::fs::read_to_string(crate::registry::workspace_path(path))
        .map(|text| StudySource {
            path: path.to_string(),
            text,
        })
        .map_err(|e| {
            input(format!(
                "cannot read the study file {path}: {}.",
                crate::error::clause(e)
            ))
        })
}

/// Parameters `base` overridden by `overrides`; every name and value checked by the model.
pub fn params_from_map<P: Parameters>(base: &P, overrides: &UniqueMap<f64>) -> Result<P, Error> {
    let mut p = base.clone();
    for (name, value) in overrides.iter() {
        p.set(name, *value).map_err(|e| input(e.to_string()))?;
    }
    Ok(p)
}

/// Parses a JSON object of parameter values, rejecting duplicate keys and non-numbers.
pub fn params_from_json(name: &str, text: &str) -> Result<UniqueMap<f64>, Error> {
    serde_json::from_str(text).map_err(|e| {
        input(format!(
            "--{name} must be a JSON object of numbers: {}.",
            crate::error::clause(e)
        ))
    })
}

pub(crate) fn vector<const N: usize>(name: &str, v: &[f64]) -> Result<SVector<f64, N>, Error> {
    if v.len() != N {
        return Err(input(format!(
            "`{name}` must have {N} entries, got {}.",
            v.len()
        )));
    }
    if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
        return Err(input(format!("`{name}` must be finite, got {bad}.")));
    }
    Ok(SVector::from_column_slice(v))
}

/// `name = value` for every parameter of `p`.
fn param_list<P: Parameters>(info: &ModelInfo, p: &P) -> String {
    info.params
        .iter()
        .map(|d| format!("{} = {}", d.name, p.get(d.name).unwrap_or(f64::NAN)))
        .collect::<Vec<_>>()
        .join(", ")
}

pub(crate) fn diag<const N: usize>(m: &SMatrix<f64, N, N>) -> String {
    (0..N)
        .map(|i| format!("{}", m[(i, i)]))
        .collect::<Vec<_>>()
        .join(", ")
}

pub fn sensor_fault<M, const NQ: usize, const NX: usize, const NU: usize>(
    spec: &SensorFaultSpec,
) -> Result<crane_runtime::simulate::SensorFault, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    use crane_runtime::simulate::{SensorFault, SensorFaultKind};
    let info = M::info();
    let names: Vec<&str> = info
        .outputs
        .iter()
        .filter_map(|&s| info.states.get(s).copied())
        .collect();
    let output = names
        .iter()
        .position(|n| *n == spec.output)
        .ok_or_else(|| {
            input(format!(
            "--sensor-fault names `{}`, which is not a measured output (the model measures: {}).",
            spec.output,
            names.join(", ")
        ))
        })?;
    let kind = match spec.kind.as_str() {
        "stuck" => SensorFaultKind::Stuck,
        "dead" => SensorFaultKind::Dead,
        "spike" if spec.size.is_finite() => SensorFaultKind::Spike { size: spec.size },
        other => {
            return Err(input(format!(
                "--sensor-fault: `kind` must be `stuck`, `dead` or `spike` (with a finite `size`), got `{other}`."
            )))
        }
    };
    if !(spec.start.is_finite() && spec.start >= 0.0) {
        return Err(input(format!(
            "--sensor-fault: `start` must be a time >= 0, got {}.",
            spec.start
        )));
    }
    Ok(SensorFault::new(output, spec.start, kind))
}

/// The input disturbance of `--disturbance`, by input name.
pub fn input_disturbance<M, const NQ: usize, const NX: usize, const NU: usize>(
    map: &UniqueMap<f64>,
) -> Result<[f64; NU], Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let inputs = M::info().inputs;
    let mut d = [0.0; NU];
    for (name, v) in map.iter() {
        let i = inputs.iter().position(|u| u.name == *name).ok_or_else(|| {
            let known: Vec<_> = inputs.iter().map(|u| u.name).collect();
            input(format!(
                "--disturbance names an unknown input `{name}` (the model's inputs: {}).",
                known.join(", ")
            ))
        })?;
        if !v.is_finite() {
            return Err(input(format!(
                "--disturbance: `{name}` must be finite, got {v}."
            )));
        }
        d[i] = *v;
    }
    Ok(d)
}

/// The lines of [`describe`] for a law of the H-infinity family ([`ControllerParams`]).
fn hinf_family_text<const NX: usize, const NU: usize>(
    info: &ModelInfo,
    c: &ControllerParams<NX, NU>,
) -> String {
    let limits = c.limits.map_or("the model's".to_string(), |l| {
        info.inputs
            .iter()
            .zip(l.iter())
            .map(|(i, (lo, hi))| format!("{} [{lo}, {hi}]", i.name))
            .collect::<Vec<_>>()
            .join(", ")
    });
    format!(
        "- Q = diag({}), r = {}, rho = {}, L = {}, Ts = {} s\n\
         - input limits: {limits}; error bound: {}; reference feedforward: {}; integral action: {}; linearized at: {}\n",
        diag(&c.q),
        c.r,
        c.rho,
        match c.disturbance_channel {
            DisturbanceChannel::Fixed => "I".to_string(),
            DisturbanceChannel::PointForce { point } => format!(
                "[0; M(q)^-1 J_p(q)'] of a force on `{}` (wind), at the estimate",
                info.points.get(point).copied().unwrap_or("?")
            ),
        },
        c.ts,
        c.error_limits.map_or("none".to_string(), |e| format!("{e:?}")),
        if c.feedforward { "on" } else { "off" },
        c.integral_time.map_or("off".to_string(), |t| format!("T_i = {t} s")),
        match c.linearize_at {
            LinearizationInput::LastInput => "the last input u(t_{k-1})",
            LinearizationInput::Reference => "the setpoint's reference input",
        },
    )
}

/// The settings behind a run, as lines of text (for the terminal and `tables.md`).
pub fn describe<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    study: &Study<NQ, NX, NU, NY>,
    settings: &RunSettings<M::Params, NX, NU, NY>,
) -> String
where
    M: CraneModel<NQ, NX, NU>,
{
    let info = M::info();
    let law = settings.controller.law();
    let (law_text, cancels) = match settings.controller.params() {
        Some(c) => (hinf_family_text(info, c), c.disturbance_feedforward),
        // A law with a parameter type of its own describes itself on the controller line.
        None => (String::new(), false),
    };
    let f = &settings.filter;
    let plant = if info
        .params
        .iter()
        .all(|d| settings.plant.get(d.name) == settings.model.get(d.name))
    {
        "the model's".to_string()
    } else {
        param_list(info, &settings.plant)
    };
    format!(
        "- study: {} ({})\n\
         - controller: `{}`, {}\n\
         {law_text}\
         - filter: H-infinity Kalman filter, theta = {}, W = I, existence margin {}, Q_f = diag({}), R = diag({}), P0 = diag({})\n\
         - input-disturbance estimate: {}; cancelled by the controller: {}; sensor-fault gate: {}\n\
         - model parameters (controller and filter): {}\n\
         - plant parameters: {plant}\n\
         - noise seed: {}, noise {}\n",
        study.path,
        study.file.doc,
        law.name(),
        law.description(),
        f.theta,
        f.existence_margin,
        diag(&f.q_f),
        diag(&f.r),
        diag(&f.p0),
        settings.disturbance_model.map_or("off".to_string(), |d| format!(
            "random walk with Q_d = diag({}) per period, P0_d = diag({})",
            d.q_d.map(|v| format!("{v:e}")).join(", "),
            d.p0_d.map(|v| format!("{v:e}")).join(", ")
        )),
        if cancels { "yes" } else { "no" },
        f.innovation_gate.map_or("off".to_string(), |g| format!(
            "normalized innovation above {} for {} periods",
            g.threshold, g.periods
        )),
        param_list(info, &settings.model),
        settings.seed,
        if settings.noise { "on" } else { "off" },
    )
}

/// The study in force: `--study`, else the model's file, else the default study (also
/// with `--default-study`).
pub fn load_study<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    model: &ModelRef,
    options: &RunOptions,
) -> Result<Study<NQ, NX, NU, NY>, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let own = if options.default_study {
        None
    } else {
        model.study.as_deref().map(read_study).transpose()?
    };
    let (path, text) = match (&options.study, own) {
        (Some(_), _) if options.default_study => {
            return Err(input(
                "give a study file or ask for the default study, not both.",
            ))
        }
        (Some(s), _) => (s.path.clone(), s.text.clone()),
        (None, Some(s)) => (s.path, s.text),
        (None, None) => {
            let (p, _) = params::<M, NQ, NX, NU>(options)?;
            let file = default_study::<M, NQ, NX, NU>(&p).map_err(|m| {
                failed(format!(
                    "the default study of `{}` has no tuning: {m}.",
                    model.key
                ))
            })?;
            return Ok(study::resolve::<M, NQ, NX, NU, NY>(
                "default study",
                "",
                file,
            )?);
        }
    };
    let file = study::parse(&path, &text)?;
    Ok(study::resolve::<M, NQ, NX, NU, NY>(&path, &text, file)?)
}

/// The model and plant parameters of `options`.
pub fn params<M, const NQ: usize, const NX: usize, const NU: usize>(
    options: &RunOptions,
) -> Result<(M::Params, M::Params), Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let model = params_from_map(&M::Params::default(), &options.params)?;
    let plant = params_from_map(&model, &options.plant_params)?;
    Ok((model, plant))
}

/// Everything one run of `study` needs under `options`.
pub fn settings<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    study: &Study<NQ, NX, NU, NY>,
    options: &RunOptions,
) -> Result<RunSettings<M::Params, NX, NU, NY>, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let (model, mut plant) = params::<M, NQ, NX, NU>(options)?;
    if options.delta_pct != 0.0 {
        let sweep = study.file.sweep.as_ref().ok_or_else(|| {
            input(format!(
                "{} has no robustness sweep, so there is no parameter to change.",
                study.path
            ))
        })?;
        let nominal = plant.get(&sweep.parameter).unwrap_or(f64::NAN);
        let changed = nominal * (1.0 + options.delta_pct / 100.0);
        plant
            .set(&sweep.parameter, changed)
            .map_err(|e| input(e.to_string()))?;
    }
    let spec = study.file.controller.overlay(&options.controller);
    let controller: LawSettings<NX, NU> =
        resolve_controller::<M, NQ, NX, NU, NY>(study, &spec, &model)?;
    let filter_spec = study.file.filter.overlay(&options.filter);
    let filter: HinfFilterParams<NX, NY> =
        resolve_filter::<M, NQ, NX, NU, NY>(study, &filter_spec)?;
    let disturbance_model = resolve_disturbance_model::<M, NQ, NX, NU, NY>(study, &filter_spec)?;
    Ok(RunSettings {
        model,
        plant,
        controller,
        filter,
        disturbance_model,
        seed: options.seed,
        noise: true,
        extra: ExtraDisturbances {
            load: input_disturbance::<M, NQ, NX, NU>(&options.disturbance)?,
            sensor_fault: options
                .sensor_fault
                .as_ref()
                .map(sensor_fault::<M, NQ, NX, NU>)
                .transpose()?,
            wind: options
                .wind
                .as_ref()
                .map(|w| {
                    study::resolve::resolve_wind(M::info(), w, &|_, message| {
                        study::StudyError::Invalid {
                            at: "--wind".into(),
                            message,
                        }
                    })
                })
                .transpose()?,
            delay: match options.delay {
                d if d > study::resolve::MAX_DELAY => {
                    return Err(input(format!(
                        "--delay: the measurement delay must be at most {} periods, got {d}.",
                        study::resolve::MAX_DELAY
                    )))
                }
                d => d,
            },
        },
    })
}

pub fn run<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    key: &str,
    study: &Study<NQ, NX, NU, NY>,
    n: usize,
    settings: &RunSettings<M::Params, NX, NU, NY>,
) -> Result<Trajectory<NX, NU>, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut traj = run_test::<M, NQ, NX, NU, NY>(study, n, settings)?;
    traj.model = key.to_string();
    Ok(traj)
}

/// The metrics of a run, with the model's settle bands.
pub fn metrics<M, const NQ: usize, const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
) -> Result<Metrics<NX, NU>, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    Metrics::compute(traj, &MetricsParams::for_model(M::info())).map_err(|e| failed(e.to_string()))
}

/// Test `n` (1-based) of the study, or the command line's sentence naming the range.
pub fn check_test<const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    key: &str,
    study: &Study<NQ, NX, NU, NY>,
    n: usize,
) -> Result<(), Error> {
    let count = study.scenarios.len();
    if n == 0 || n > count {
        return Err(input(format!(
            "--test must be 1 to {count} for model `{key}`."
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::params_from_json;

    /// A number given with 17 significant digits (as results are written) is read as the
    /// nearest double, as Rust's own parser reads it, over many binades.
    #[test]
    fn json_numbers_are_read_as_the_nearest_double() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            state >> 11
        };
        for _ in 0..50_000 {
            let digits = 10_000_000_000_000_000 + next() % 90_000_000_000_000_000;
            let exponent = (next() % 61) as i32 - 40;
            let number = format!("{digits}e{exponent}");
            let read = params_from_json("params", &format!("{{\"m\": {number}}}")).unwrap();
            let value = *read.iter().next().unwrap().1;
            let nearest: f64 = number.parse().unwrap();
            assert_eq!(value.to_bits(), nearest.to_bits(), "{number}");
        }
    }
}
