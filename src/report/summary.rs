//! The summary JSON of one run (`crane simulate --summary-json PATH`).
//!
//! Keys, in order: `model`, `test`, `final_error`, `rmse`, `estimation_rmse`, `settle_time`
//! (seconds, or the string `"never"` for a state that never settled), `max_abs_input`,
//! `max_abs_swing`, `riccati_solves`, `riccati_failures`, `rho_backoff_steps`,
//! `stale_gain_steps`, `rejected_measurements` (refused by the sensor-fault gate: spikes),
//! `diverged` (bool) and, only when `diverged` is true, `reason` (a
//! sentence with the time) and `diverged_at` (seconds). Every number is finite: a summary
//! holding NaN or an infinity is refused, never written as `null`.

use std::fmt;
use std::path::Path;

use serde::de::{self, Deserializer, Visitor};
use serde::ser::Serializer;
use serde::{Deserialize, Serialize};

use super::error::ReportError;
use super::metrics::Metrics;
use super::publish::write_atomic;
use crane_runtime::simulate::{Divergence, DivergenceReason};

/// The JSON spelling of a settle time that never happened.
pub const NEVER: &str = "never";

/// Summary of one run; serialized with exactly the keys listed in the module docs.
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
    /// Convergence time per state, s; `None` (JSON `"never"`) if it never settled.
    #[serde(with = "settle_times")]
    pub settle_time: Vec<Option<f64>>,
    /// Peak `|u_j|` per input.
    pub max_abs_input: Vec<f64>,
    /// Peak `|x_i|` per swing coordinate.
    pub max_abs_swing: Vec<f64>,
    /// Riccati solves attempted.
    pub riccati_solves: usize,
    /// Riccati solves that failed (last valid gain kept).
    pub riccati_failures: usize,
    /// Steps solved at an attenuation level raised above the configured `rho`.
    pub rho_backoff_steps: usize,
    /// Steps that applied a gain not computed at that step.
    pub stale_gain_steps: usize,
    /// Measurements the sensor-fault gate refused (a spike, the start of a sensor fault).
    pub rejected_measurements: usize,
    /// Whether the run was stopped early because it diverged.
    pub diverged: bool,
    /// Why the run diverged, as a sentence with the time; only when `diverged`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Time of the divergence, s; only when `diverged`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diverged_at: Option<f64>,
}

/// Settle times as JSON: a number of seconds, or `"never"`.
mod settle_times {
    use super::*;

    pub fn serialize<S: Serializer>(v: &[Option<f64>], s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        #[serde(untagged)]
        enum Item<'a> {
            Seconds(f64),
            Never(&'a str),
        }
        s.collect_seq(v.iter().map(|t| match t {
            Some(t) => Item::Seconds(*t),
            None => Item::Never(NEVER),
        }))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Option<f64>>, D::Error> {
        struct Time(Option<f64>);
        impl<'de> Deserialize<'de> for Time {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                struct V;
                impl Visitor<'_> for V {
                    type Value = Time;
                    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                        write!(f, "a time in seconds or the string \"{NEVER}\"")
                    }
                    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Time, E> {
                        Ok(Time(Some(v)))
                    }
                    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Time, E> {
                        Ok(Time(Some(v as f64)))
                    }
                    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Time, E> {
                        Ok(Time(Some(v as f64)))
                    }
                    fn visit_str<E: de::Error>(self, v: &str) -> Result<Time, E> {
                        if v == NEVER {
                            Ok(Time(None))
                        } else {
                            Err(E::invalid_value(de::Unexpected::Str(v), &self))
                        }
                    }
                }
                d.deserialize_any(V)
            }
        }
        Ok(Vec::<Time>::deserialize(d)?
            .into_iter()
            .map(|t| t.0)
            .collect())
    }
}

/// The sentence describing a divergence, e.g. "the run diverged at t = 3.20 s: ...".
pub fn divergence_sentence(d: &Divergence, state_names: &[String]) -> String {
    let cause = match d.reason {
        DivergenceReason::LeftRange { coordinate, value } => format!(
            "coordinate {} left the model's declared range (value {value:.6e})",
            coordinate + 1
        ),
        DivergenceReason::ErrorBound {
            state,
            error,
            bound,
        } => {
            let name = state_names
                .get(state)
                .map_or_else(|| format!("x{}", state + 1), Clone::clone);
            format!(
                "the tracking error of state {name} reached {error:.6e}, beyond the bound {bound:.6e}"
            )
        }
    };
    format!("the run diverged at t = {:.2} s: {cause}.", d.t)
}

impl RunSummary {
    /// Builds the summary from a run's metrics (`state_names` only name states in `reason`).
    pub fn new<const NX: usize, const NU: usize>(
        model: &str,
        test: &str,
        m: &Metrics<NX, NU>,
    ) -> Self {
        Self::with_names(model, test, m, &[])
    }

    /// As [`new`](Self::new), naming the states of a divergence's `reason` by `state_names`.
    pub fn with_names<const NX: usize, const NU: usize>(
        model: &str,
        test: &str,
        m: &Metrics<NX, NU>,
        state_names: &[String],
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
            rho_backoff_steps: m.riccati.rho_backoff_steps,
            stale_gain_steps: m.riccati.stale_gain_steps,
            rejected_measurements: m.rejected_measurements,
            diverged: m.divergence.is_some(),
            reason: m
                .divergence
                .as_ref()
                .map(|d| divergence_sentence(d, state_names)),
            diverged_at: m.divergence.map(|d| super::metrics::on_grid(d.t)),
        }
    }

    /// The first key holding a non-finite number, if any.
    fn non_finite(&self) -> Option<&'static str> {
        let settle: Vec<f64> = self.settle_time.iter().flatten().copied().collect();
        let at: Vec<f64> = self.diverged_at.iter().copied().collect();
        let lists = [
            ("final_error", &self.final_error[..]),
            ("rmse", &self.rmse[..]),
            ("estimation_rmse", &self.estimation_rmse[..]),
            ("settle_time", &settle[..]),
            ("max_abs_input", &self.max_abs_input[..]),
            ("max_abs_swing", &self.max_abs_swing[..]),
            ("diverged_at", &at[..]),
        ];
        let found = lists
            .into_iter()
            .find(|(_, values)| values.iter().any(|v| !v.is_finite()));
        found.map(|(key, _)| key)
    }

    /// Pretty-printed JSON; a non-finite number gives an error (JSON has no NaN), and so does
    /// a `reason` or `diverged_at` that disagrees with `diverged`.
    pub fn to_json(&self) -> Result<String, ReportError> {
        if let Some(key) = self.non_finite() {
            // serde_json would silently write NaN as null.
            return Err(ReportError::Json(format!(
                "the summary's `{key}` holds a non-finite number, which JSON cannot represent"
            )));
        }
        if self.diverged != self.reason.is_some() || self.diverged != self.diverged_at.is_some() {
            return Err(ReportError::Json(
                "the summary's `reason` and `diverged_at` must be present exactly when `diverged` is true".into(),
            ));
        }
        serde_json::to_string_pretty(self).map_err(|e| ReportError::Json(e.to_string()))
    }

    /// Writes [`to_json`](Self::to_json) (plus a newline) to `path`, through a temporary file
    /// in the same folder renamed into place (see [`write_atomic`]).
    pub fn write_json(&self, path: &Path) -> Result<(), ReportError> {
        let mut text = self.to_json()?;
        text.push('\n');
        write_atomic(path, text.as_bytes())
    }
}
