//! One closed-loop test of a model's study (`crane simulate`) and the whole study, every test
//! and the robustness sweep (`crane run`): the runs and their typed results. The files are
//! written by [`crate::report`].

use crate::error::{failed, Error};
use crate::report::{Metrics, MetricsParams, Progress, RunSummary, StudyReport};
use crate::run::{
    self, describe, divergence_message, load_study, unsettled_message, ModelRef, RunOptions,
};
use crane_runtime::model::CraneModel;
use crane_runtime::simulate::Trajectory;

/// One test, run: what `crane simulate` prints and writes.
#[derive(Clone, Debug)]
pub struct Simulation<P, const NX: usize, const NU: usize> {
    /// The settings behind the run, as text (for the terminal and `tables.md`).
    pub header: String,
    /// The plant's parameters (the replay draws the crane with them).
    pub plant: P,
    /// The recorded run.
    pub trajectory: Trajectory<NX, NU>,
    /// Its metrics.
    pub metrics: Metrics<NX, NU>,
    /// The run summary (`crane simulate`'s JSON).
    pub summary: RunSummary,
    /// Why the run failed, if it did: when and why it diverged, or which coordinates never
    /// settled (a sentence).
    pub failure: Option<String>,
}

/// Runs test `n` (1-based) of the study in force under `options`.
pub fn simulate<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    model: &ModelRef,
    n: usize,
    options: &RunOptions,
) -> Result<Simulation<M::Params, NX, NU>, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let study = load_study::<M, NQ, NX, NU, NY>(model, options)?;
    run::check_test(model.key, &study, n)?;
    let settings = run::settings::<M, NQ, NX, NU, NY>(&study, options)?;
    let header = describe::<M, NQ, NX, NU, NY>(&study, &settings);
    let trajectory = run::run::<M, NQ, NX, NU, NY>(model.key, &study, n, &settings)?;
    let metrics = run::metrics::<M, NQ, NX, NU>(&trajectory)?;
    let failure = trajectory
        .divergence
        .as_ref()
        .map(|d| divergence_message(M::info(), d))
        .or_else(|| unsettled_message(M::info(), &metrics));
    Ok(Simulation {
        header,
        plant: settings.plant,
        summary: RunSummary::new(model.key, &n.to_string(), &metrics),
        trajectory,
        metrics,
        failure,
    })
}

/// A model's whole study, run: every test and the robustness sweep.
#[derive(Clone, Debug)]
pub struct StudyRun<P, const NX: usize, const NU: usize> {
    /// The settings behind the runs, as text.
    pub header: String,
    /// The plant's parameters.
    pub plant: P,
    /// Every test, in order.
    pub tests: Vec<Trajectory<NX, NU>>,
    /// The sweep: the change of the sweep parameter in percent and its run.
    pub sweep: Vec<(f64, Trajectory<NX, NU>)>,
    /// The report of paper Tables 1-4.
    pub report: StudyReport<NX, NU>,
}

/// Number of progress steps of [`study`]: one per test and one for the whole sweep.
pub fn study_runs<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    model: &ModelRef,
    options: &RunOptions,
) -> Result<usize, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let study = load_study::<M, NQ, NX, NU, NY>(model, options)?;
    Ok(study.scenarios.len() + usize::from(study.file.sweep.is_some()))
}

/// Runs every test and the robustness sweep of the study in force; a test that diverges
/// ends the study with the reason.
pub fn study<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    model: &ModelRef,
    options: &RunOptions,
    progress: &mut Progress,
) -> Result<StudyRun<M::Params, NX, NU>, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let key = model.key;
    let study = load_study::<M, NQ, NX, NU, NY>(model, options)?;
    let settings = run::settings::<M, NQ, NX, NU, NY>(&study, options)?;
    let header = describe::<M, NQ, NX, NU, NY>(&study, &settings);
    let mut tests = Vec::new();
    for (n, scenario) in study.scenarios.iter().enumerate() {
        progress.start(&format!("{key} {}", scenario.name));
        let traj = run::run::<M, NQ, NX, NU, NY>(key, &study, n + 1, &settings)?;
        if let Some(d) = &traj.divergence {
            return Err(failed(format!(
                "{key} {}: {}",
                scenario.name,
                divergence_message(M::info(), d)
            )));
        }
        let m = run::metrics::<M, NQ, NX, NU>(&traj)?;
        let worst = m.convergence_time();
        progress.finish(&worst.map_or("did not settle".into(), |t| format!("settled in {t:.1} s")));
        tests.push(traj);
    }
    let mut sweep = Vec::new();
    let mut sweep_test = "-".to_string();
    let mut label = "-".to_string();
    if let Some(spec) = &study.file.sweep {
        progress.start(&format!(
            "{key} robustness sweep ({} runs)",
            spec.deltas.len()
        ));
        for &delta_pct in &spec.deltas {
            let opts = RunOptions {
                delta_pct,
                ..options.clone()
            };
            let s = run::settings::<M, NQ, NX, NU, NY>(&study, &opts)?;
            let mut traj = run::run::<M, NQ, NX, NU, NY>(key, &study, spec.test, &s)?;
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
    Ok(StudyRun {
        header,
        plant: settings.plant,
        tests,
        sweep,
        report,
    })
}

/// A recorded run in plain vectors, one row per sampling instant (for callers that do not
/// know the model's dimensions, such as the Python package).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    /// The test's name.
    pub test: String,
    /// Sampling instants, seconds.
    pub t: Vec<f64>,
    /// Plant state.
    pub x: Vec<Vec<f64>>,
    /// The filter's estimate.
    pub x_hat: Vec<Vec<f64>>,
    /// Setpoint.
    pub x_d: Vec<Vec<f64>>,
    /// Applied input.
    pub u: Vec<Vec<f64>>,
    /// The law's per-step value (the H-infinity law's `rho`) with its name, if it has one.
    pub trace: Option<(String, Vec<f64>)>,
}

impl Record {
    /// The rows of a trajectory.
    pub fn of<const NX: usize, const NU: usize>(traj: &Trajectory<NX, NU>) -> Self {
        let rows = |v: &[[f64; NX]]| v.iter().map(|r| r.to_vec()).collect();
        Record {
            test: traj.test.clone(),
            t: traj.t.clone(),
            x: rows(&traj.x),
            x_hat: rows(&traj.x_hat),
            x_d: rows(&traj.x_d),
            u: traj.u.iter().map(|r| r.to_vec()).collect(),
            trace: traj
                .trace_name
                .map(|name| (name.to_string(), traj.trace.clone())),
        }
    }
}

/// The outcome of one run for a caller that picked the model by key: its summary, the
/// settings, the files written and the run itself.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The run's summary.
    pub summary: RunSummary,
    /// The settings behind it, as text.
    pub header: String,
    /// The files written.
    pub files: Vec<std::path::PathBuf>,
    /// Why and when the run was stopped as diverged, or which coordinates never settled, if
    /// the run failed (a sentence).
    pub divergence: Option<String>,
    /// The run.
    pub record: Record,
}
