//! The summary JSON of one run (`crane simulate --summary-json PATH`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::{io_error, ReportError};
use super::metrics::Metrics;

/// Summary of one run; serialized with exactly these keys (settle times `null` if never).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSummary {
    /// Model name, e.g. `tower`.
    pub model: String,
    /// Test number or name as given on the command line.
    pub test: String,
    /// `|e_i|` at the last sample, one per state.
    pub final_error: Vec<f64>,
    /// Tracking RMSE per state.
    pub rmse: Vec<f64>,
    /// Estimation RMSE per state.
    pub estimation_rmse: Vec<f64>,
    /// Convergence time per state, s; `None` (JSON `null`) if never.
    pub settle_time: Vec<Option<f64>>,
    /// Peak `|u_j|` per input.
    pub max_abs_input: Vec<f64>,
    /// Peak `|x_i|` per swing coordinate.
    pub max_abs_swing: Vec<f64>,
    /// Riccati solves attempted.
    pub riccati_solves: usize,
    /// Riccati solves that failed (last valid gain kept).
    pub riccati_failures: usize,
}

impl RunSummary {
    /// Builds the summary from a run's metrics.
    pub fn new<const NX: usize, const NU: usize>(
        model: &str,
        test: &str,
        m: &Metrics<NX, NU>,
    ) -> Self {
        Self {
            model: model.into(),
            test: test.into(),
            final_error: m.final_error.to_vec(),
            rmse: m.rmse.to_vec(),
            estimation_rmse: m.estimation_rmse.to_vec(),
            settle_time: m.settle_time.to_vec(),
            max_abs_input: m.max_abs_input.to_vec(),
            max_abs_swing: m.max_abs_swing.clone(),
            riccati_solves: m.riccati.solves,
            riccati_failures: m.riccati.failures,
        }
    }

    /// Pretty-printed JSON; a non-finite number gives an error (JSON has no NaN).
    pub fn to_json(&self) -> Result<String, ReportError> {
        let finite = self
            .final_error
            .iter()
            .chain(&self.rmse)
            .chain(&self.estimation_rmse)
            .chain(self.settle_time.iter().flatten())
            .chain(&self.max_abs_input)
            .chain(&self.max_abs_swing)
            .all(|v| v.is_finite());
        if !finite {
            // serde_json would silently write NaN as null, indistinguishable from "never".
            return Err(ReportError::Json(
                "summary holds a non-finite number".into(),
            ));
        }
        serde_json::to_string_pretty(self).map_err(|e| ReportError::Json(e.to_string()))
    }

    /// Writes [`to_json`](Self::to_json) (plus a newline) to `path`.
    pub fn write_json(&self, path: &Path) -> Result<(), ReportError> {
        let mut text = self.to_json()?;
        text.push('\n');
        std::fs::write(path, text).map_err(|e| io_error(path, e))
    }
}
