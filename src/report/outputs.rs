//! One-call helpers for the CLI: all files of a run, and the study tables from trajectories.

use std::path::{Path, PathBuf};

use super::error::ReportError;
use super::figures::FigureParams;
use super::metrics::{Metrics, MetricsParams};
use super::publish::Staging;
use super::tables::StudyReport;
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
