//! The built-in models with their simulation studies, behind one object-safe interface so the
//! command line can pick one by name. Registering a model is one line in [`models`].

use crate::report::{
    write_run_outputs, FigureParams, Metrics, MetricsParams, Progress, RunSummary, StudyReport,
};
use crate::study::{
    run_study_sweep, run_study_test, BoomStudy, OverheadStudy, Study, StudyOptions, TowerStudy,
};
use crane_runtime::control::equilibrium_input;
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

/// Options of one closed-loop run from the command line.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Parameter overrides (controller model and plant).
    pub params: Map<String, Value>,
    /// Change of the study's robustness parameter in the plant only, percent.
    pub delta_pct: f64,
    /// Seed of the measurement noise.
    pub seed: u64,
    /// Where CSV and figures go (`None`: write nothing).
    pub out_dir: Option<PathBuf>,
}

/// The outcome of one run: its summary and the files written.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    pub summary: RunSummary,
    pub files: Vec<PathBuf>,
}

/// The result of `crane tune`.
#[derive(Clone, Debug)]
pub struct Tuning {
    /// Smallest attenuation with a stabilizing positive definite solution.
    pub rho_min: f64,
    /// The study's rho.
    pub rho: f64,
    /// The study's r.
    pub r: f64,
    /// The operating point.
    pub x: Vec<f64>,
    pub u: Vec<f64>,
}

/// What the command line can do with any registered model.
pub trait AnyModel: Sync {
    /// The name used on the command line (`--model tower`) and for `results/<key>/`.
    fn key(&self) -> &'static str;
    /// The model's static description.
    fn info(&self) -> &'static ModelInfo;
    /// Evaluates everything at one point: the JSON object of `crane eval`.
    fn eval(&self, params: &Map<String, Value>, x: &[f64], u: &[f64]) -> Result<Value, String>;
    /// Runs the battery (finite differences, identities, energy) at `points` random states.
    fn battery(&self, points: usize) -> Result<BatteryReport, String>;
    /// Compares with an independent implementation of the same crane, if there is one.
    fn compare_with_reference(&self, points: usize) -> Option<Result<CaseComparison, String>>;
    /// The study's tests: `(name, description)`, test `n` being element `n - 1`.
    fn tests(&self) -> Vec<(&'static str, &'static str)>;
    /// Runs test `n` (1-based).
    fn simulate(&self, n: usize, options: &RunOptions) -> Result<RunOutcome, String>;
    /// Runs every test and the robustness sweep, writes `dir`, returns the tables as text.
    fn study(&self, dir: &Path, progress: &mut Progress) -> Result<String, String>;
    /// Number of runs of [`AnyModel::study`] (for the progress display).
    fn study_runs(&self) -> usize;
    /// `rho_min` at an operating point (default: the setpoint of test 1 and its equilibrium input).
    fn tune(&self, x: Option<&[f64]>, u: Option<&[f64]>) -> Result<Tuning, String>;
}

/// A registered study `S` (its model is `S::Model`) with its dimensions.
pub struct Registered<S, const NQ: usize, const NX: usize, const NU: usize, const NY: usize> {
    key: &'static str,
    reference: Option<ReferenceCheck>,
    _study: PhantomData<fn() -> S>,
}

impl<S, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    Registered<S, NQ, NX, NU, NY>
{
    /// Registers study `S` under `key`.
    pub const fn new(key: &'static str) -> Self {
        Registered {
            key,
            reference: None,
            _study: PhantomData,
        }
    }

    /// Registers study `S` with an independent implementation of its model to compare against.
    pub const fn with_reference(key: &'static str, reference: ReferenceCheck) -> Self {
        Registered {
            key,
            reference: Some(reference),
            _study: PhantomData,
        }
    }
}

/// Parameters from defaults overridden by a JSON object of name -> number.
pub fn params_from_json<P: Parameters>(overrides: &Map<String, Value>) -> Result<P, String> {
    let mut p = P::default();
    for (name, value) in overrides {
        let v = value
            .as_f64()
            .ok_or_else(|| format!("parameter `{name}` must be a number, got {value}"))?;
        p.set(name, v).map_err(|e| e.to_string())?;
    }
    Ok(p)
}

fn vector<const N: usize>(name: &str, v: &[f64]) -> Result<SVector<f64, N>, String> {
    if v.len() != N {
        return Err(format!("`{name}` must have {N} entries, got {}", v.len()));
    }
    if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
        return Err(format!("`{name}` must be finite, got {bad}"));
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

impl<S, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    Registered<S, NQ, NX, NU, NY>
where
    S: Study<NQ, NX, NU, NY>,
{
    fn run(&self, n: usize, options: &RunOptions) -> Result<Trajectory<NX, NU>, String> {
        let opts = StudyOptions {
            seed: options.seed,
            params: Some(params_from_json(&options.params)?),
            delta_pct: options.delta_pct,
            ..StudyOptions::default()
        };
        let mut traj = run_study_test::<S, NQ, NX, NU, NY>(n, &opts).map_err(|e| e.to_string())?;
        traj.model = self.key.to_string();
        Ok(traj)
    }

    fn metrics(traj: &Trajectory<NX, NU>) -> Result<Metrics<NX, NU>, String> {
        Metrics::compute(traj, &MetricsParams::for_model(S::Model::info()))
            .map_err(|e| e.to_string())
    }
}

impl<S, const NQ: usize, const NX: usize, const NU: usize, const NY: usize> AnyModel
    for Registered<S, NQ, NX, NU, NY>
where
    S: Study<NQ, NX, NU, NY>,
    // The battery's dual-number path evaluates the model's generic M, C q', G and d.
    S::Model: crane_runtime::model::GenericLagrangian<NQ, NX, NU>,
{
    fn key(&self) -> &'static str {
        self.key
    }

    fn info(&self) -> &'static ModelInfo {
        S::Model::info()
    }

    fn eval(&self, params: &Map<String, Value>, x: &[f64], u: &[f64]) -> Result<Value, String> {
        type M<S, const NQ: usize, const NX: usize, const NU: usize, const NY: usize> =
            <S as Study<NQ, NX, NU, NY>>::Model;
        let p: <M<S, NQ, NX, NU, NY> as CraneModel<NQ, NX, NU>>::Params = params_from_json(params)?;
        let x = vector::<NX>("x", x)?;
        let u = vector::<NU>("u", u)?;
        let (q, qd) = split_state::<NQ, NX>(&x);
        let err = |e: crane_runtime::DynamicsError| e.to_string();
        let lin = S::Model::linearize(&p, &x, &u).map_err(err)?;
        let names = S::Model::info().params.iter().map(|i| i.name);
        let params: Map<String, Value> = names
            .enumerate()
            .map(|(i, n)| (n.to_string(), json!(p.value(i))))
            .collect();
        Ok(json!({
            "model": self.key,
            "params": params,
            "x": vector_json(&x),
            "u": vector_json(&u),
            "M": matrix_json(&S::Model::mass_matrix(&p, &q).map_err(err)?),
            "Cqd": vector_json(&S::Model::coriolis_qd(&p, &q, &qd).map_err(err)?),
            "G": vector_json(&S::Model::gravity(&p, &q).map_err(err)?),
            "f": vector_json(&S::Model::f(&p, &x).map_err(err)?),
            "g": matrix_json(&S::Model::g(&p, &x).map_err(err)?),
            "xdot": vector_json(&lin.xdot),
            "A": matrix_json(&lin.a),
            "B": matrix_json(&lin.b),
        }))
    }

    fn battery(&self, points: usize) -> Result<BatteryReport, String> {
        let info = S::Model::info();
        let p = frictionless(&Default::default(), info);
        // A swinging start with every coordinate moving, inside the declared ranges.
        let mut rng = testing::SplitMix64(7);
        let x0: SVector<f64, NX> = testing::random_state(info, &mut rng);
        testing::battery::<S::Model, NQ, NX, NU>(&p, points, &x0)
    }

    fn compare_with_reference(&self, points: usize) -> Option<Result<CaseComparison, String>> {
        self.reference.map(|f| f(points, 11))
    }

    fn tests(&self) -> Vec<(&'static str, &'static str)> {
        S::scenarios()
            .iter()
            .map(|s| (s.name, s.description))
            .collect()
    }

    fn simulate(&self, n: usize, options: &RunOptions) -> Result<RunOutcome, String> {
        let traj = self.run(n, options)?;
        let metrics = Self::metrics(&traj)?;
        let files = match &options.out_dir {
            Some(dir) => write_run_outputs(&traj, dir, &traj.test, &FigureParams::default())
                .map_err(|e| e.to_string())?,
            None => Vec::new(),
        };
        Ok(RunOutcome {
            summary: RunSummary::new(self.key, &n.to_string(), &metrics),
            files,
        })
    }

    fn study_runs(&self) -> usize {
        S::scenarios().len() + S::sweep_deltas().len()
    }

    fn study(&self, dir: &Path, progress: &mut Progress) -> Result<String, String> {
        let options = RunOptions {
            seed: 1,
            ..RunOptions::default()
        };
        let mut tests = Vec::new();
        for (n, scenario) in S::scenarios().iter().enumerate() {
            progress.start(&format!("{} {}", self.key, scenario.name));
            let traj = self.run(n + 1, &options)?;
            write_run_outputs(&traj, dir, &traj.test, &FigureParams::default())
                .map_err(|e| e.to_string())?;
            let m = Self::metrics(&traj)?;
            let worst = m
                .settle_time
                .iter()
                .try_fold(0.0f64, |w, t| t.map(|t| w.max(t)));
            progress
                .finish(&worst.map_or("did not settle".into(), |t| format!("settled in {t:.1} s")));
            tests.push(traj);
        }
        let study_opts = StudyOptions {
            params: Some(Default::default()),
            ..StudyOptions::default()
        };
        let deltas = S::sweep_deltas();
        progress.start(&format!(
            "{} robustness sweep ({} runs)",
            self.key,
            deltas.len()
        ));
        let mut sweep = run_study_sweep::<S, NQ, NX, NU, NY>(&deltas, &study_opts)
            .map_err(|e| e.to_string())?;
        progress.finish("done");
        for point in &mut sweep {
            point.trajectory.model = self.key.to_string();
        }
        let sweep_test = S::scenarios()
            .get(S::sweep_test().saturating_sub(1))
            .map_or("?", |s| s.name);
        let param = S::robustness_parameter();
        let label = S::Model::info()
            .params
            .iter()
            .find(|p| p.name == param)
            .map_or(param.to_string(), |p| format!("{} {param}", p.doc));
        let report = StudyReport::from_trajectories(
            &tests,
            sweep_test,
            &label,
            sweep.iter().map(|s| (s.delta_pct, &s.trajectory)),
            &MetricsParams::for_model(S::Model::info()),
        )
        .map_err(|e| e.to_string())?;
        report
            .write_markdown(&dir.join("tables.md"))
            .map_err(|e| e.to_string())?;
        report.text().map_err(|e| e.to_string())
    }

    fn tune(&self, x: Option<&[f64]>, u: Option<&[f64]>) -> Result<Tuning, String> {
        let scenarios = S::scenarios();
        let first = scenarios.first().ok_or("the study has no tests")?;
        let x = match x {
            Some(x) => vector::<NX>("x", x)?,
            None => first.reference.at(0.0).0,
        };
        let u = match u {
            Some(u) => vector::<NU>("u", u)?,
            // The input that holds x (for a gravity-loaded joint it is not zero).
            None => equilibrium_input::<S::Model, NQ, NX, NU>(&Default::default(), &x)
                .map_err(|e| e.to_string())?,
        };
        let c = S::controller_params();
        let lin = S::Model::linearize(&Default::default(), &x, &u).map_err(|e| e.to_string())?;
        let rho = rho_min(&lin.a, &lin.b, &c.q, c.r, &c.l, &RhoMinParams::default())
            .map_err(|e| e.to_string())?;
        Ok(Tuning {
            rho_min: rho,
            rho: c.rho,
            r: c.r,
            x: x.as_slice().to_vec(),
            u: u.as_slice().to_vec(),
        })
    }
}

fn tower_vs_handwritten(points: usize, seed: u64) -> Result<CaseComparison, String> {
    testing::compare_models::<
        crate::models::TowerCrane,
        crane_testkit::handwritten::TowerCrane,
        4,
        8,
        2,
    >(&Default::default(), points, seed)
}

/// Every built-in model. Add yours here (one line).
pub fn models() -> &'static [&'static dyn AnyModel] {
    use crate::models;
    static MODELS: &[&dyn AnyModel] = &[
        &Registered::<TowerStudy<models::TowerCrane>, 4, 8, 2, 4>::with_reference(
            "tower",
            tower_vs_handwritten,
        ),
        &Registered::<TowerStudy, 4, 8, 2, 4>::new("tower-handwritten"),
        &Registered::<TowerStudy<models::TowerCraneGeometry>, 4, 8, 2, 4>::new("tower-geometry"),
        &Registered::<OverheadStudy<models::OverheadCrane>, 4, 8, 2, 4>::new("overhead"),
        &Registered::<BoomStudy<models::BoomCrane>, 4, 8, 2, 4>::new("boom"),
        // A new model without a tuned study of its own:
        // &Registered::<crate::default_study::DefaultStudy<models::MyCrane>, 4, 8, 2, 4>::new("my-crane"),
    ];
    MODELS
}

/// Looks a model up by its command-line name.
pub fn find(key: &str) -> Result<&'static dyn AnyModel, String> {
    models()
        .iter()
        .copied()
        .find(|m| m.key() == key)
        .ok_or_else(|| {
            let known: Vec<_> = models().iter().map(|m| m.key()).collect();
            format!("unknown model `{key}` (built-in: {})", known.join(", "))
        })
}
