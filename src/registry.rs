//! Every model the command line knows, behind one object-safe interface so that a model can be
//! picked by name. The models are found by the build script: each `model/NAME.ron` becomes a
//! generated type (see [`crate::models`]) registered under the key `NAME` (underscores as
//! hyphens), with `model/NAME.study.ron` as its study when that file exists. Nothing here is
//! edited to add a crane.

use crate::error::{clause, failed, input, Error};
use crate::report::{
    write_run_outputs_of, Metrics, MetricsParams, Progress, RunSummary, StudyReport,
};
use crate::study::{
    self, bryson, default_study, resolve_controller, resolve_disturbance_model, resolve_filter,
    run_test, ControllerSpec, ExtraDisturbances, FilterSpec, LawSettings, RunSettings, Study,
    UniqueMap,
};
use crane_runtime::control::{
    equilibrium_input, ControllerParams, DisturbanceChannel, LinearizationInput,
};
use crane_runtime::estimate::HinfFilterParams;
use crane_runtime::linalg::{rho_min, RhoMinParams};
use crane_runtime::model::{split_state, CraneModel, ModelInfo, Parameters};
use crane_runtime::simulate::Trajectory;
use crane_testkit::{self as testing, BatteryReport, CaseComparison};
use nalgebra::{SMatrix, SVector};
use serde_json::{json, Map, Value};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

/// An independent implementation to compare against: `(points, seed) -> worst errors`.
pub type ReferenceCheck = fn(usize, u64) -> Result<CaseComparison, String>;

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

/// The outcome of one run: its summary and the files written.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The run's summary.
    pub summary: RunSummary,
    /// The settings behind it, as text.
    pub header: String,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// Why and when the run was stopped as diverged, if it was (a sentence).
    pub divergence: Option<String>,
}

/// What a finished run came to, as Monte Carlo and the basin count it.
struct Verdict {
    /// Every coordinate settled and the run did not diverge.
    converged: bool,
    /// The run was stopped as diverged.
    diverged: bool,
    /// [`Metrics::convergence_time`].
    settle: Option<f64>,
    /// Why it did not converge (a sentence), empty when it did.
    reason: String,
}

fn verdict<const NX: usize, const NU: usize>(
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
fn unsettled_message<const NX: usize, const NU: usize>(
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

    fn section(
        &self,
        q: &[(String, f64)],
        r: f64,
        rho_min: f64,
        factor: f64,
        notes: &str,
    ) -> String {
        let q: Vec<String> = q.iter().map(|(k, v)| format!("\"{k}\": {v:?}")).collect();
        let limits: Vec<String> = self
            .limits
            .iter()
            .filter(|(_, lo, hi)| lo.is_finite() && hi.is_finite())
            .map(|(k, lo, hi)| format!("\"{k}\": ({lo:?}, {hi:?})"))
            .collect();
        let mut s = format!(
            "    controller: (\n{notes}        law: \"hinf\",\n        q: {{{}}},\n        r: {r:?},\n        // {factor} rho_min ({rho_min:.4}) at x = {:?}\n        rho: {:.4},\n",
            q.join(", "),
            self.x,
            factor * rho_min
        );
        if !limits.is_empty() {
            s.push_str(&format!("        limits: {{{}}},\n", limits.join(", ")));
        }
        s.push_str("        feedforward: true,\n    ),\n");
        s
    }
}

/// What the command line can do with any registered model.
pub trait AnyModel: Sync {
    /// The name used on the command line (`--model tower`) and for `results/<key>/`.
    fn key(&self) -> &'static str;
    /// The model's static description.
    fn info(&self) -> &'static ModelInfo;
    /// The model file, relative to the workspace (`model/NAME.ron`; for a hand-written
    /// model, the file whose crane it implements).
    fn file(&self) -> &'static str;
    /// The path of the model's own study file (relative to the workspace), if it has one now.
    fn study_path(&self) -> Option<String>;
    /// Evaluates everything at one point: the JSON object of `crane eval`.
    fn eval(&self, params: &UniqueMap<f64>, x: &[f64], u: &[f64]) -> Result<Value, Error>;
    /// Runs the battery (finite differences, identities, energy) at `points` random states.
    fn battery(&self, points: usize) -> Result<BatteryReport, String>;
    /// Compares with an independent implementation of the same crane, if there is one.
    fn compare_with_reference(&self, points: usize) -> Option<Result<CaseComparison, String>>;
    /// The study's tests: `(name, description)`, test `n` being element `n - 1`.
    fn tests(&self, options: &RunOptions) -> Result<Vec<(String, String)>, Error>;
    /// Runs test `n` (1-based).
    fn simulate(&self, n: usize, options: &RunOptions) -> Result<RunOutcome, Error>;
    /// Runs every test and the robustness sweep, writes `dir`, returns the tables as text.
    fn study(
        &self,
        dir: &Path,
        options: &RunOptions,
        progress: &mut Progress,
    ) -> Result<String, Error>;
    /// Number of runs of [`AnyModel::study`] (for the progress display).
    fn study_runs(&self, options: &RunOptions) -> Result<usize, Error>;
    /// Runs every law on every test (`crane compare`); writes `compare.md`,
    /// `compare_timing.md`, and per test a figure, a replay page and (with `sweep`, every law
    /// again with its `r` scaled by [`crate::compare::EFFORT_FACTORS`]) the effort figure into
    /// `dir`; returns the report.
    fn compare(
        &self,
        dir: &Path,
        options: &RunOptions,
        sweep: bool,
        progress: &mut Progress,
    ) -> Result<String, Error>;
    /// `runs` Monte Carlo runs of test `n` with the plant's parameters drawn within
    /// `spread_pct` % of nominal (see [`crate::montecarlo`]), on `threads` threads.
    fn montecarlo(
        &self,
        n: usize,
        runs: usize,
        spread_pct: f64,
        threads: usize,
        options: &RunOptions,
    ) -> Result<crate::montecarlo::McOutcome, Error>;
    /// `rho_min` at an operating point (default: the setpoint of test 1 and its equilibrium
    /// input), with the study's `Q`, `r` and the model parameters of `options`, and Bryson's
    /// weights at the same point with their `rho_min`.
    /// `crane basin`: every law in `laws` from `samples` starts drawn over the declared
    /// ranges (scaled by `scale`), towards the setpoint of test `n` (see [`crate::basin`]).
    fn basin(
        &self,
        n: usize,
        laws: &[crate::study::Law],
        samples: usize,
        scale: f64,
        threads: usize,
        options: &RunOptions,
    ) -> Result<crate::basin::BasinOutcome, Error>;

    fn tune(
        &self,
        options: &RunOptions,
        x: Option<&[f64]>,
        u: Option<&[f64]>,
    ) -> Result<Tuning, Error>;
    /// Solves the NMPC's optimal control problem once from `x0` to `setpoint` (by state
    /// name) with the study's weights and limits under `spec` (`crane ocp`, [`crate::ocp`]):
    /// the JSON it prints, and whether the SQP converged.
    fn ocp(
        &self,
        options: &RunOptions,
        x0: &UniqueMap<f64>,
        setpoint: &UniqueMap<f64>,
        spec: &crate::ocp::OcpSpec,
    ) -> Result<(Value, bool), Error>;
}

/// Model `M` with its dimensions, key, file and study.
pub struct Registered<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize> {
    key: &'static str,
    origin: Origin,
    _model: PhantomData<fn() -> M>,
}

/// Where a registered model comes from, and so where its study is.
#[derive(Clone, Copy, Debug)]
enum Origin {
    /// Generated from `file`, whose `study:` field names `study`, if it does.
    File {
        file: &'static str,
        study: Option<&'static str>,
    },
    /// Hand-written, implementing the crane of the model with this key (whose study it uses).
    Implements(&'static str),
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    Registered<M, NQ, NX, NU, NY>
{
    /// Registers model `M` of `file` (relative to the workspace, `model/NAME.ron`) under
    /// `key`, with the study file its `study:` field names, if any (else its study is
    /// `model/NAME.study.ron` when that exists when a command runs).
    pub const fn new(key: &'static str, file: &'static str, study: Option<&'static str>) -> Self {
        Registered {
            key,
            origin: Origin::File { file, study },
            _model: PhantomData,
        }
    }

    /// The model's own study file now (relative to the workspace), if it has one.
    fn own_study(&self) -> Option<String> {
        match self.origin {
            Origin::File { file, study } => study_of(file, study),
            Origin::Implements(key) => find(key).ok()?.study_path(),
        }
    }

    /// Registers the hand-written model `M` under `key`, implementing the crane of the model
    /// with key `model` (found when a command runs).
    pub const fn implementing(key: &'static str, model: &'static str) -> Self {
        Registered {
            key,
            origin: Origin::Implements(model),
            _model: PhantomData,
        }
    }
}

/// Where the workspace's files are read at run time: the `model/` folder of this checkout.
pub fn workspace_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// The study of a model file `file` (`model/NAME.ron`): `declared` if its `study:` names one,
/// else `model/NAME.study.ron` if that exists now, else none (the default study).
fn study_of(file: &str, declared: Option<&'static str>) -> Option<String> {
    if let Some(d) = declared {
        return Some(d.to_string());
    }
    let own = format!("{}.study.ron", file.strip_suffix(".ron").unwrap_or(file));
    workspace_path(&own).is_file().then_some(own)
}

/// Reads a study file given relative to the workspace (an input error if it cannot be read).
pub fn read_study(path: &str) -> Result<StudySource, Error> {
    std::fs::read_to_string(workspace_path(path))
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

fn vector<const N: usize>(name: &str, v: &[f64]) -> Result<SVector<f64, N>, Error> {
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

fn matrix_json<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Value {
    Value::from(
        (0..R)
            .map(|i| (0..C).map(|j| m[(i, j)]).collect::<Vec<_>>())
            .collect::<Vec<_>>(),
    )
}

fn vector_json<const N: usize>(v: &SVector<f64, N>) -> Value {
    Value::from(v.as_slice().to_vec())
}

/// The parameters with friction switched off, for the energy test. Friction parameters are
/// named `w1`, `w2`, ... by convention in the built-in models.
fn frictionless<P: Parameters>(p: &P, info: &ModelInfo) -> P {
    let mut p = p.clone();
    for param in info.params {
        let digits = param.name.strip_prefix('w').unwrap_or_default();
        if !digits.is_empty() && digits.bytes().all(|c| c.is_ascii_digit()) {
            let _ = p.set(param.name, 0.0);
        }
    }
    p
}

/// `name = value` for every parameter of `p`.
fn param_list<P: Parameters>(info: &ModelInfo, p: &P) -> String {
    info.params
        .iter()
        .map(|d| format!("{} = {}", d.name, p.get(d.name).unwrap_or(f64::NAN)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn diag<const N: usize>(m: &SMatrix<f64, N, N>) -> String {
    (0..N)
        .map(|i| format!("{}", m[(i, i)]))
        .collect::<Vec<_>>()
        .join(", ")
}

pub use crate::study::file::SensorFaultSpec;

fn sensor_fault<M, const NQ: usize, const NX: usize, const NU: usize>(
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
fn input_disturbance<M, const NQ: usize, const NX: usize, const NU: usize>(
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
fn describe<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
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

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    Registered<M, NQ, NX, NU, NY>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// The study in force: `--study`, else the model's file, else the default study (also
    /// with `--default-study`).
    fn load_study(&self, options: &RunOptions) -> Result<Study<NQ, NX, NU, NY>, Error> {
        let own = if options.default_study {
            None
        } else {
            self.own_study().map(|p| read_study(&p)).transpose()?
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
                let (model, _) = self.params(options)?;
                let file = default_study::<M, NQ, NX, NU>(&model).map_err(|m| {
                    failed(format!(
                        "the default study of `{}` has no tuning: {m}.",
                        self.key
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
    fn params(&self, options: &RunOptions) -> Result<(M::Params, M::Params), Error> {
        let model = params_from_map(&M::Params::default(), &options.params)?;
        let plant = params_from_map(&model, &options.plant_params)?;
        Ok((model, plant))
    }

    /// Everything one run of `study` needs under `options`.
    fn settings(
        &self,
        study: &Study<NQ, NX, NU, NY>,
        options: &RunOptions,
    ) -> Result<RunSettings<M::Params, NX, NU, NY>, Error> {
        let (model, mut plant) = self.params(options)?;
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
        let disturbance_model =
            resolve_disturbance_model::<M, NQ, NX, NU, NY>(study, &filter_spec)?;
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

    fn run(
        &self,
        study: &Study<NQ, NX, NU, NY>,
        n: usize,
        settings: &RunSettings<M::Params, NX, NU, NY>,
    ) -> Result<Trajectory<NX, NU>, Error> {
        let mut traj = run_test::<M, NQ, NX, NU, NY>(study, n, settings)?;
        traj.model = self.key.to_string();
        Ok(traj)
    }

    /// The effort of a run beyond holding the setpoint, and its samples beyond `limits`.
    fn effort(
        &self,
        settings: &RunSettings<M::Params, NX, NU, NY>,
        traj: &Trajectory<NX, NU>,
        limits: &[Option<(f64, f64)>; NU],
    ) -> Result<crate::compare::RunEffort, Error> {
        let mut energy = 0.0;
        let mut violations = 0;
        let mut held: Option<([f64; NX], SVector<f64, NU>)> = None;
        for k in 0..traj.t.len() {
            let x_d = traj.x_d[k];
            let u_eq = match held {
                Some((at, u)) if at == x_d => u,
                _ => {
                    let u = crane_runtime::control::equilibrium_input::<M, NQ, NX, NU>(
                        &settings.model,
                        &SVector::from(x_d),
                    )
                    .map_err(|e| {
                        failed(format!(
                            "no input holds the setpoint at t = {:.2} s: {}.",
                            traj.t[k],
                            clause(e)
                        ))
                    })?;
                    held = Some((x_d, u));
                    u
                }
            };
            let u = SVector::<f64, NU>::from(traj.u[k]);
            if k + 1 < traj.t.len() {
                energy += (u - u_eq).norm_squared() * (traj.t[k + 1] - traj.t[k]);
            }
            let beyond = u.iter().zip(limits).any(|(v, l)| match l {
                Some((lo, hi)) => {
                    *v < lo - 1e-9 * lo.abs().max(1.0) || *v > hi + 1e-9 * hi.abs().max(1.0)
                }
                None => false,
            });
            violations += usize::from(beyond);
        }
        let unlimited = settings
            .controller
            .limits::<M, NQ>()
            .map(|l| {
                l.iter()
                    .all(|b| b.is_none_or(|(lo, hi)| lo.is_infinite() && hi.is_infinite()))
            })
            .unwrap_or(false);
        Ok(crate::compare::RunEffort {
            excess_energy: energy,
            limit_violations: violations,
            unlimited,
            control_time: traj.control_time.clone(),
        })
    }

    fn metrics(traj: &Trajectory<NX, NU>) -> Result<Metrics<NX, NU>, Error> {
        Metrics::compute(traj, &MetricsParams::for_model(M::info()))
            .map_err(|e| failed(e.to_string()))
    }
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize> AnyModel
    for Registered<M, NQ, NX, NU, NY>
where
    // The battery's dual-number path evaluates the model's generic M, C q', G and d.
    M: CraneModel<NQ, NX, NU> + crane_runtime::model::GenericLagrangian<NQ, NX, NU>,
{
    fn key(&self) -> &'static str {
        self.key
    }

    fn info(&self) -> &'static ModelInfo {
        M::info()
    }

    fn file(&self) -> &'static str {
        match self.origin {
            Origin::File { file, .. } => file,
            Origin::Implements(key) => find(key).map_or("", |m| m.file()),
        }
    }

    fn study_path(&self) -> Option<String> {
        self.own_study()
    }

    fn eval(&self, params: &UniqueMap<f64>, x: &[f64], u: &[f64]) -> Result<Value, Error> {
        let p = params_from_map(&M::Params::default(), params)?;
        let x = vector::<NX>("x", x)?;
        let u = vector::<NU>("u", u)?;
        let (q, qd) = split_state::<NQ, NX>(&x);
        let err = |e: crane_runtime::DynamicsError| failed(e.to_string());
        let lin = M::linearize(&p, &x, &u).map_err(err)?;
        let params: Map<String, Value> = M::info()
            .params
            .iter()
            .map(|d| (d.name.to_string(), json!(p.get(d.name))))
            .collect();
        // The named points by name, world frame (an object keeps the names with the values).
        let names = M::info().points;
        let mut at = vec![[0.0; 3]; names.len()];
        M::points(&p, &q, &mut at).map_err(err)?;
        let points: Map<String, Value> = names
            .iter()
            .zip(&at)
            .map(|(name, r)| (name.to_string(), json!(r)))
            .collect();
        Ok(json!({
            "model": self.key,
            "params": params,
            "x": vector_json(&x),
            "u": vector_json(&u),
            "M": matrix_json(&M::mass_matrix(&p, &q).map_err(err)?),
            "Cqd": vector_json(&M::coriolis_qd(&p, &q, &qd).map_err(err)?),
            "G": vector_json(&M::gravity(&p, &q).map_err(err)?),
            "f": vector_json(&M::f(&p, &x).map_err(err)?),
            "g": matrix_json(&M::g(&p, &x).map_err(err)?),
            "xdot": vector_json(&lin.xdot),
            "A": matrix_json(&lin.a),
            "B": matrix_json(&lin.b),
            "points": points,
        }))
    }

    fn battery(&self, points: usize) -> Result<BatteryReport, String> {
        let info = M::info();
        let p = frictionless(&Default::default(), info);
        // A swinging start with every coordinate moving, inside the declared ranges.
        let mut rng = testing::SplitMix64(7);
        let x0: SVector<f64, NX> = testing::random_state(info, &mut rng);
        testing::battery::<M, NQ, NX, NU>(&p, points, &x0)
    }

    fn compare_with_reference(&self, points: usize) -> Option<Result<CaseComparison, String>> {
        match self.origin {
            Origin::File { .. } => reference_check(self.key).map(|f| f(points, 11)),
            Origin::Implements(_) => None,
        }
    }

    fn tests(&self, options: &RunOptions) -> Result<Vec<(String, String)>, Error> {
        let study = self.load_study(options)?;
        // Every section must resolve, so that a bad study is reported before any run.
        self.settings(&study, options)?;
        Ok(study
            .scenarios
            .iter()
            .map(|s| (s.name.clone(), s.description.clone()))
            .collect())
    }

    fn simulate(&self, n: usize, options: &RunOptions) -> Result<RunOutcome, Error> {
        let study = self.load_study(options)?;
        study.scenario(n)?;
        let settings = self.settings(&study, options)?;
        let header = describe::<M, NQ, NX, NU, NY>(&study, &settings);
        let traj = self.run(&study, n, &settings)?;
        let metrics = Self::metrics(&traj)?;
        let files = match &options.out_dir {
            Some(dir) => {
                write_run_outputs_of::<M, NQ, NX, NU>(&settings.plant, &traj, dir, &traj.test)?
            }
            None => Vec::new(),
        };
        Ok(RunOutcome {
            summary: RunSummary::new(self.key, &n.to_string(), &metrics),
            header,
            files,
            divergence: traj
                .divergence
                .as_ref()
                .map(|d| divergence_message(M::info(), d))
                .or_else(|| unsettled_message(M::info(), &metrics)),
        })
    }

    fn study_runs(&self, options: &RunOptions) -> Result<usize, Error> {
        let study = self.load_study(options)?;
        // One progress step per test and one for the whole sweep.
        Ok(study.scenarios.len() + usize::from(study.file.sweep.is_some()))
    }

    fn study(
        &self,
        dir: &Path,
        options: &RunOptions,
        progress: &mut Progress,
    ) -> Result<String, Error> {
        let study = self.load_study(options)?;
        let settings = self.settings(&study, options)?;
        let header = describe::<M, NQ, NX, NU, NY>(&study, &settings);
        // Every file of the study is staged, and published together after the last one.
        let mut staging = crate::report::publish::Staging::new(dir)?;
        let mut tests = Vec::new();
        for (n, scenario) in study.scenarios.iter().enumerate() {
            progress.start(&format!("{} {}", self.key, scenario.name));
            let traj = self.run(&study, n + 1, &settings)?;
            if let Some(d) = &traj.divergence {
                return Err(failed(format!(
                    "{} {}: {}",
                    self.key,
                    scenario.name,
                    divergence_message(M::info(), d)
                )));
            }
            staging.run_outputs_of::<M, NQ, NX, NU>(&settings.plant, &traj, &traj.test)?;
            let m = Self::metrics(&traj)?;
            let worst = m.convergence_time();
            progress
                .finish(&worst.map_or("did not settle".into(), |t| format!("settled in {t:.1} s")));
            tests.push(traj);
        }
        let mut sweep = Vec::new();
        let mut sweep_test = "-".to_string();
        let mut label = "-".to_string();
        if let Some(spec) = &study.file.sweep {
            progress.start(&format!(
                "{} robustness sweep ({} runs)",
                self.key,
                spec.deltas.len()
            ));
            for &delta_pct in &spec.deltas {
                let opts = RunOptions {
                    delta_pct,
                    ..options.clone()
                };
                let s = self.settings(&study, &opts)?;
                let mut traj = self.run(&study, spec.test, &s)?;
                traj.test = format!("{}_delta{}", traj.test, delta_pct);
                sweep.push((delta_pct, traj));
            }
            progress.finish("done");
            sweep_test = study.scenarios[spec.test - 1].name.clone();
            label = M::info()
                .params
                .iter()
                .find(|p| p.name == spec.parameter)
                .map_or(spec.parameter.clone(), |p| format!("{} {}", p.doc, p.name));
        }
        let report = StudyReport::from_trajectories(
            &tests,
            &sweep_test,
            &label,
            sweep.iter().map(|(d, t)| (*d, t)),
            &MetricsParams::for_model(M::info()),
        )
        .map_err(|e| failed(e.to_string()))?;
        let markdown = report.markdown().map_err(|e| failed(e.to_string()))?;
        let text = format!(
            "# {} study\n\nThe tests are of this project's design; the paper prints no setpoints.\n\n## Settings\n\n{header}\n{markdown}",
            self.key
        );
        staging.write("tables.md", text.as_bytes())?;
        staging.publish()?;
        let tables = report.text().map_err(|e| failed(e.to_string()))?;
        Ok(format!("{header}\n{tables}"))
    }

    fn montecarlo(
        &self,
        n: usize,
        runs: usize,
        spread_pct: f64,
        threads: usize,
        options: &RunOptions,
    ) -> Result<crate::montecarlo::McOutcome, Error> {
        use crate::montecarlo::{draw, run_parallel, summarize, McOutcome, McRun};
        let study = self.load_study(options)?;
        let scenario = study.scenario(n)?;
        let base = self.settings(&study, options)?;
        let header = describe::<M, NQ, NX, NU, NY>(&study, &base);
        let info = M::info();
        let nominal: Vec<f64> = info
            .params
            .iter()
            .map(|d| base.plant.get(d.name).unwrap_or(f64::NAN))
            .collect();
        let units: Vec<&str> = info.params.iter().map(|d| d.unit).collect();
        let one = |run: usize| -> McRun {
            let values = draw(&nominal, &units, spread_pct, options.seed, run);
            let mut settings = base.clone();
            settings.seed = options.seed.wrapping_add(run as u64);
            let mut bad = None;
            for (d, v) in info.params.iter().zip(&values) {
                if let Err(e) = settings.plant.set(d.name, *v) {
                    bad = Some(e.to_string());
                }
            }
            let outcome = match bad {
                Some(e) => Err(e),
                None => self
                    .run(&study, n, &settings)
                    .map_err(|e| e.to_string())
                    .and_then(|traj| {
                        Self::metrics(&traj)
                            .map(|m| (traj, m))
                            .map_err(|e| e.to_string())
                    }),
            };
            match outcome {
                Ok((traj, m)) => {
                    let v = verdict(info, &traj, &m);
                    McRun {
                        run,
                        params: values,
                        converged: v.converged,
                        diverged: v.diverged,
                        settle_time: v.settle,
                        reason: v.reason,
                    }
                }
                Err(e) => McRun {
                    run,
                    params: values,
                    converged: false,
                    diverged: false,
                    settle_time: None,
                    reason: e,
                },
            }
        };
        let all = run_parallel(runs, threads, one)?;
        let summary = summarize(self.key, &scenario.name, spread_pct, options.seed, &all);
        Ok(McOutcome {
            summary,
            runs: all,
            header,
        })
    }

    fn compare(
        &self,
        dir: &Path,
        options: &RunOptions,
        sweep: bool,
        progress: &mut Progress,
    ) -> Result<String, Error> {
        use crate::compare::{
            effort_svg, markdown, timing_markdown, EffortPoint, LawResult, LawRun, TestComparison,
            EFFORT_FACTORS,
        };
        let study = self.load_study(options)?;
        let own = self.settings(&study, options)?;
        let header = describe::<M, NQ, NX, NU, NY>(&study, &own);
        // Every law is held to the study's limits (the section's, as the study's own law reads
        // them); `paper` has none and is marked.
        let mut common = options.clone();
        common.controller.law = Some(crate::study::Law::LqrStep.name().to_string());
        let limits = self
            .settings(&study, &common)?
            .controller
            .limits::<M, NQ>()
            .map_err(|e| input(format!("the study's controller section: {}.", clause(e))))?;
        let base_r = self
            .settings(&study, &common)?
            .controller
            .params()
            .map(|p| p.r)
            .unwrap_or(1.0);
        let mut tests = Vec::new();
        let mut kept = Vec::new();
        let laws = crate::study::Law::ALL;
        for (i, scenario) in study.scenarios.iter().enumerate() {
            let mut runs = Vec::new();
            for law in laws {
                progress.start(&format!("{} {} {}", self.key, scenario.name, law.name()));
                let mut opts = options.clone();
                opts.controller.law = Some(law.name().to_string());
                let outcome = self.settings(&study, &opts).and_then(|settings| {
                    let traj = self.run(&study, i + 1, &settings)?;
                    let effort = self.effort(&settings, &traj, &limits)?;
                    kept.push((i, settings.plant.clone(), law, traj.clone()));
                    let m = Self::metrics(&traj)?;
                    let diverged = traj
                        .divergence
                        .as_ref()
                        .map(|d| divergence_message(M::info(), d));
                    Ok(LawResult::new(&m, diverged).with_effort(effort))
                });
                let note = match &outcome {
                    Ok(r) if r.diverged.is_some() => "diverged".to_string(),
                    Ok(r) => r
                        .settle
                        .map_or("did not settle".into(), |t| format!("settled in {t:.1} s")),
                    Err(_) => "failed".into(),
                };
                progress.finish(&note);
                runs.push(LawRun {
                    law,
                    outcome: outcome.map_err(|e| e.to_string()),
                });
            }
            tests.push(TestComparison {
                test: scenario.name.clone(),
                description: scenario.description.clone(),
                runs,
            });
        }
        if sweep {
            // Every (test, law, factor) but the factor 1, in parallel; each run is a pure
            // function of its index, so the order of the threads does not matter.
            let others: Vec<f64> = EFFORT_FACTORS.into_iter().filter(|f| *f != 1.0).collect();
            let per_test = laws.len() * others.len();
            let jobs = study.scenarios.len() * per_test;
            progress.start(&format!(
                "{}: {jobs} runs of the effort sweep (r x 0.25 ... 4)",
                self.key
            ));
            let one = |job: usize| -> Option<EffortPoint> {
                let (i, rest) = (job / per_test, job % per_test);
                let (law, factor) = (laws[rest / others.len()], others[rest % others.len()]);
                let mut opts = options.clone();
                opts.controller.law = Some(law.name().to_string());
                opts.controller.r = Some(base_r * factor);
                let settings = self.settings(&study, &opts).ok()?;
                let traj = self.run(&study, i + 1, &settings).ok()?;
                let effort = self.effort(&settings, &traj, &limits).ok()?;
                let m = Self::metrics(&traj).ok()?;
                Some(EffortPoint {
                    factor,
                    excess_energy: effort.excess_energy,
                    settle: if traj.divergence.is_none() {
                        m.convergence_time()
                    } else {
                        None
                    },
                })
            };
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
            let points = crate::montecarlo::run_parallel(jobs, threads, one)?;
            progress.finish("done");
            for (i, t) in tests.iter_mut().enumerate() {
                for (l, run) in t.runs.iter_mut().enumerate() {
                    if let Ok(m) = &mut run.outcome {
                        let at = i * per_test + l * others.len();
                        let mut sweep: Vec<EffortPoint> = points[at..at + others.len()]
                            .iter()
                            .flatten()
                            .copied()
                            .collect();
                        sweep.push(EffortPoint {
                            factor: 1.0,
                            excess_energy: m.excess_energy,
                            settle: if m.diverged.is_none() { m.settle } else { None },
                        });
                        sweep.sort_by(|a, b| a.factor.total_cmp(&b.factor));
                        m.sweep = sweep;
                    }
                }
            }
        }
        let mut staging = crate::report::publish::Staging::new(dir)?;
        let text = markdown(self.key, &header, &tests);
        for (i, t) in tests.iter().enumerate() {
            let runs: Vec<_> = kept.iter().filter(|r| r.0 == i).collect();
            let trajs: Vec<_> = runs.iter().map(|r| (r.2.name(), &r.3)).collect();
            if let Some(plant) = runs.first().map(|r| &r.1) {
                crate::report::stage_comparison::<M, NQ, NX, NU>(
                    &mut staging,
                    plant,
                    &t.test,
                    &trajs,
                )?;
            }
            if sweep {
                let svg = effort_svg(t).map_err(|e| {
                    failed(format!("cannot draw the effort figure of {}: {e}.", t.test))
                })?;
                staging.write(&format!("compare_effort_{}.svg", t.test), svg.as_bytes())?;
            }
        }
        staging.write("compare.md", text.as_bytes())?;
        staging.write(
            "compare_timing.md",
            timing_markdown(self.key, &tests).as_bytes(),
        )?;
        staging.publish()?;
        Ok(text)
    }

    fn ocp(
        &self,
        options: &RunOptions,
        x0: &UniqueMap<f64>,
        setpoint: &UniqueMap<f64>,
        spec: &crate::ocp::OcpSpec,
    ) -> Result<(Value, bool), Error> {
        let study = self.load_study(options)?;
        // The study's weights and limits, as every law of the section reads them; the NMPC
        // settings of the section under those of `spec`.
        let mut common = options.clone();
        common.controller.law = Some(crate::study::Law::LqrStep.name().to_string());
        let settings = self.settings(&study, &common)?;
        let base = settings
            .controller
            .params()
            .ok_or_else(|| failed("the study's controller section has no weights.".to_string()))?;
        let section = study.file.controller.overlay(&options.controller);
        let spec = spec.under(&section);
        crate::ocp::run::<M, NQ, NX, NU>(&settings.model, base, x0, setpoint, &spec)
    }

    fn basin(
        &self,
        n: usize,
        laws: &[crate::study::Law],
        samples: usize,
        scale: f64,
        threads: usize,
        options: &RunOptions,
    ) -> Result<crate::basin::BasinOutcome, Error> {
        use crate::basin::{draw_start, summarize, BasinBox, BasinOutcome, BasinRun};
        let study = self.load_study(options)?;
        let scenario = study.scenario(n)?.clone();
        let (model, _) = self.params(options)?;
        let (x_d, _) = scenario.reference.at(scenario.duration);
        let omega = crate::study::bryson::at_operating_point::<M, NQ, NX, NU>(&model, &x_d, None)
            .map_err(|e| {
                failed(format!(
                    "the pendulum frequency at the setpoint of {} is unknown: {e}.",
                    scenario.name
                ))
            })?
            .omega;
        let bbox = BasinBox {
            scale,
            omega,
            seed: options.seed,
        };
        let info = M::info();
        let starts: Vec<Vec<f64>> = (0..samples)
            .map(|i| draw_start(info, NX, &bbox, i))
            .collect();
        let mut per_law = Vec::with_capacity(laws.len());
        for law in laws {
            let mut opts = options.clone();
            opts.controller.law = Some(law.name().to_string());
            per_law.push(self.settings(&study, &opts)?);
        }
        let names: Vec<String> = laws.iter().map(|l| l.name().to_string()).collect();
        let one = |job: usize| -> BasinRun {
            let (sample, l) = (job / laws.len(), job % laws.len());
            let mut st = study.clone();
            st.scenarios[n - 1].x0 = core::array::from_fn(|i| starts[sample][i]);
            let mut settings = per_law[l].clone();
            settings.seed = options.seed.wrapping_add(sample as u64);
            let outcome = self.run(&st, n, &settings).and_then(|traj| {
                let m = Self::metrics(&traj)?;
                Ok((traj, m))
            });
            let law = names[l].clone();
            match outcome {
                Ok((traj, m)) => {
                    let v = verdict(info, &traj, &m);
                    BasinRun {
                        sample,
                        law,
                        converged: v.converged,
                        diverged: v.diverged,
                        settle_time: if v.diverged { None } else { v.settle },
                        reason: v.reason,
                    }
                }
                Err(e) => BasinRun {
                    sample,
                    law,
                    converged: false,
                    diverged: false,
                    settle_time: None,
                    reason: e.to_string(),
                },
            }
        };
        let runs = crate::montecarlo::run_parallel(samples * laws.len(), threads, one)?;
        let summary = summarize(self.key, &scenario.name, &bbox, samples, &names, &runs);
        Ok(BasinOutcome {
            summary,
            starts,
            runs,
            laws: names,
        })
    }

    fn tune(
        &self,
        options: &RunOptions,
        x: Option<&[f64]>,
        u: Option<&[f64]>,
    ) -> Result<Tuning, Error> {
        let study = self.load_study(options)?;
        let (model, _) = self.params(options)?;
        let settings = self.settings(&study, options)?;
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
            None => equilibrium_input::<M, NQ, NX, NU>(&model, &x).map_err(|e| {
                failed(format!(
                    "no input holds the operating point: {}.",
                    crate::error::clause(e)
                ))
            })?,
        };
        let lin = M::linearize(&model, &x, &u).map_err(|e| {
            failed(format!(
                "the model cannot be linearized there: {}.",
                crate::error::clause(e)
            ))
        })?;
        let l = c.channel_at::<M, NQ>(&model, &x).map_err(|e| {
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
        let named = |q: &SMatrix<f64, NX, NX>| -> Vec<(String, f64)> {
            (0..NX)
                .map(|i| {
                    (
                        info.states.get(i).copied().unwrap_or("?").to_string(),
                        q[(i, i)],
                    )
                })
                .collect()
        };
        let bryson = BrysonTuning {
            q: named(&bryson_q)
                .into_iter()
                .map(|(k, v)| (k, bryson::significant(v)))
                .collect(),
            r: bryson::significant(weights.r),
            rho_min: rho_min_with(&bryson_q, weights.r, "Bryson's weights")?,
            notes: weights.describe(info, "        "),
        };
        Ok(Tuning {
            study: study.path.clone(),
            rho_min: rho,
            rho: c.rho,
            r: c.r,
            x: x.as_slice().to_vec(),
            u: u.as_slice().to_vec(),
            q: named(&c.q),
            limits: c.limits.map_or(Vec::new(), |l| {
                info.inputs
                    .iter()
                    .zip(l.iter())
                    .map(|(u, (lo, hi))| (u.name.to_string(), *lo, *hi))
                    .collect()
            }),
            bryson,
        })
    }
}

/// The generated model of key `model` against the hand-written crane `H` at the same
/// parameters (copied by name).
#[cfg_attr(test, allow(dead_code))] // the library's unit tests build without the models
fn against_handwritten<M, H>(points: usize, seed: u64) -> Result<CaseComparison, String>
where
    M: CraneModel<4, 8, 2>,
    H: CraneModel<4, 8, 2>,
{
    testing::compare_models::<M, H, 4, 8, 2>(&Default::default(), points, seed)
}

/// The independent implementation of the crane with command-line key `key`, if there is one:
/// the hand-written tower crane implements the model `tower`.
fn reference_check(key: &str) -> Option<ReferenceCheck> {
    match key {
        "tower" => {
            with_generated_model!("tower", M => Some(against_handwritten::<M, crane_testkit::handwritten::TowerCrane> as ReferenceCheck), else None)
        }
        _ => None,
    }
}

/// The hand-written tower crane: the benchmarks' baseline, with the study of the model `tower`.
static TOWER_HANDWRITTEN: Registered<crane_testkit::handwritten::TowerCrane, 4, 8, 2, 4> =
    Registered::implementing("tower-handwritten", "tower");

/// Every model: one per file in `model/` (found by the build script), then the hand-written
/// tower crane.
pub fn models() -> &'static [&'static dyn AnyModel] {
    static MODELS: std::sync::OnceLock<Vec<&'static dyn AnyModel>> = std::sync::OnceLock::new();
    MODELS.get_or_init(|| {
        let mut all: Vec<&'static dyn AnyModel> = crate::models::REGISTERED
            .iter()
            .flatten()
            .copied()
            .collect();
        all.push(&TOWER_HANDWRITTEN);
        all
    })
}

/// Looks a model up by its command-line name.
pub fn find(key: &str) -> Result<&'static dyn AnyModel, Error> {
    models()
        .iter()
        .copied()
        .find(|m| m.key() == key)
        .ok_or_else(|| {
            let known: Vec<_> = models().iter().map(|m| m.key()).collect();
            input(format!(
                "unknown model `{key}` (known: {}).",
                known.join(", ")
            ))
        })
}
