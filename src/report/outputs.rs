//! One-call helpers for the CLI: all files of a run, and the study tables from trajectories.

use std::path::{Path, PathBuf};

use super::error::ReportError;
use super::figures::{compare_svg, FigureParams};
use super::metrics::{Metrics, MetricsParams};
use super::publish::Staging;
use super::replay::{replay_html, ReplayParams};
use super::tables::StudyReport;
use crane_runtime::model::CraneModel;
use crane_runtime::simulate::Trajectory;

/// Writes `<dir>/<stem>.csv` and the four figures `<dir>/<stem>_{states_a,states_b,inputs,errors}.svg`
/// (`dir` is checked and created if missing, see [`prepare_dir`](super::publish::prepare_dir));
/// returns the paths, CSV first. The files are staged and published together
/// ([`Staging`]): after a failure the old files are untouched.
pub fn write_run_outputs<const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
    dir: &Path,
    stem: &str,
    figures: &FigureParams,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut staging = Staging::new(dir)?;
    staging.run_outputs(traj, stem, figures)?;
    staging.publish()
}

/// Writes every file of a run of the model `M` into `dir`, published together
/// ([`Staging::run_outputs_of`]): `<stem>.csv`, the figures with the model's units, and the
/// replay `<stem>.html` with the named points at the plant parameters `params`.
pub fn write_run_outputs_of<M, const NQ: usize, const NX: usize, const NU: usize>(
    params: &M::Params,
    traj: &Trajectory<NX, NU>,
    dir: &Path,
    stem: &str,
) -> Result<Vec<PathBuf>, ReportError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut staging = Staging::new(dir)?;
    staging.run_outputs_of::<M, NQ, NX, NU>(params, traj, stem)?;
    staging.publish()
}

/// Stages the comparison of one test, `runs` (label and trajectory, one per control law) of the
/// model `M` with the plant parameters `params`: the figure `compare_<test>.svg`
/// ([`compare_svg`]) and, for a model with named points, the replay `compare_<test>.html`
/// with every run's crane and payload ([`replay_html`]).
pub fn stage_comparison<M, const NQ: usize, const NX: usize, const NU: usize>(
    staging: &mut Staging,
    params: &M::Params,
    test: &str,
    runs: &[(&str, &Trajectory<NX, NU>)],
) -> Result<(), ReportError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let model = runs.first().map_or("", |r| r.1.model.as_str());
    let title = format!("{model} {test}: control laws compared");
    let svg = compare_svg(M::info(), &title, runs, &FigureParams::for_model(M::info()))?;
    staging.write(&format!("compare_{test}.svg"), svg.as_bytes())?;
    if !M::info().points.is_empty() {
        let html = replay_html::<M, NQ, NX, NU>(params, &title, runs, &ReplayParams::default())?;
        staging.write(&format!("compare_{test}.html"), html.as_bytes())?;
    }
    Ok(())
}

impl<const NX: usize, const NU: usize> StudyReport<NX, NU> {
    /// Computes the metrics of every run and assembles the report; tests are labelled by
    /// their `Trajectory::test`, model and names come from the first test.
    ///
    /// `sweep` yields `(Delta a in %, run)`; `sweep_test` and `sweep_parameter` only label
    /// Table 2. Fails on the first run whose metrics fail, or on runs of different names.
    pub fn from_trajectories<'a>(
        tests: &[Trajectory<NX, NU>],
        sweep_test: &str,
        sweep_parameter: &str,
        sweep: impl IntoIterator<Item = (f64, &'a Trajectory<NX, NU>)>,
        params: &MetricsParams,
    ) -> Result<Self, ReportError> {
        let first = tests.first();
        let (model, state_names, input_names) = first.map_or_else(
            || (String::new(), Vec::new(), Vec::new()),
            |t| {
                (
                    t.model.clone(),
                    t.state_names.clone(),
                    t.input_names.clone(),
                )
            },
        );
        let same_names = |t: &Trajectory<NX, NU>| {
            if t.state_names == state_names && t.input_names == input_names {
                Ok(())
            } else {
                Err(ReportError::Inconsistent(format!(
                    "run {} names its states or inputs differently from the first run",
                    t.test
                )))
            }
        };
        let mut test_metrics = Vec::with_capacity(tests.len());
        for t in tests {
            same_names(t)?;
            test_metrics.push((t.test.clone(), Metrics::compute(t, params)?));
        }
        let mut sweep_metrics = Vec::new();
        for (delta, t) in sweep {
            same_names(t)?;
            sweep_metrics.push((delta, Metrics::compute(t, params)?));
        }
        Ok(Self {
            model,
            state_names,
            input_names,
            tests: test_metrics,
            sweep_test: sweep_test.into(),
            sweep_parameter: sweep_parameter.into(),
            sweep: sweep_metrics,
            settle: params.settle.clone(),
        })
    }
}
