//! The summary JSON of one run (`crane simulate --summary-json PATH`).
//!
//! Keys, in order: `model`, `test`, `final_error`, `rmse`, `estimation_rmse`, `settle_time`
//! (seconds, or the string `"never"` for a state that never settled), `max_abs_input`,
//! `max_abs_swing`, then the headline statistics of the control law and of the estimator
//! (each part's own, by their keys, in their order: for the laws of the H-infinity family
//! `riccati_solves`, `riccati_failures`, `rho_backoff_steps`, `stale_gain_steps`; for the
//! H-infinity Kalman filter `rejected_measurements`, refused by the sensor-fault gate:
//! spikes), `diverged` (bool) and, only when `diverged` is true, `reason` (a sentence with the
//! time) and `diverged_at` (seconds). Every number is finite: a summary holding NaN or an
//! infinity is refused, never written as `null`.

use std::fmt;
use std::path::Path;

use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};

use super::error::ReportError;
use super::metrics::Metrics;
use super::publish::write_atomic;
use crane_runtime::simulate::{Divergence, DivergenceReason, StatValue};

/// The JSON spelling of a settle time that never happened.
pub const NEVER: &str = "never";

/// Summary of one run; serialized with exactly the keys listed in the module docs.
#[derive(Clone, Debug, PartialEq)]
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
    pub settle_time: Vec<Option<f64>>,
    /// Peak `|u_j|` per input.
    pub max_abs_input: Vec<f64>,
    /// Peak `|x_i|` per swing coordinate.
    pub max_abs_swing: Vec<f64>,
    /// The headline statistics of the control law, then of the estimator, by key, in their
    /// order ([`crane_runtime::stats::Stat::headline`]).
    pub stats: Vec<(String, StatValue)>,
    /// Whether the run was stopped early because it diverged.
    pub diverged: bool,
    /// Why the run diverged, as a sentence with the time; only when `diverged`.
    pub reason: Option<String>,
    /// Time of the divergence, s; only when `diverged`.
    pub diverged_at: Option<f64>,
}

/// The keys of a summary that are not statistics.
const FIXED_KEYS: [&str; 11] = [
    "model",
    "test",
    "final_error",
    "rmse",
    "estimation_rmse",
    "settle_time",
    "max_abs_input",
    "max_abs_swing",
    "diverged",
    "reason",
    "diverged_at",
];

/// A statistic as JSON: a count as an integer, a real as a number.
struct StatJson(StatValue);

impl Serialize for StatJson {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.0 {
            StatValue::Count(n) => s.serialize_u64(n as u64),
            StatValue::Real(v) | StatValue::Residual(v) => s.serialize_f64(v),
        }
    }
}

/// Settle times, serialized through [`settle_times`].
struct SettleJson<'a>(&'a [Option<f64>]);

impl Serialize for SettleJson<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        settle_times::serialize(self.0, s)
    }
}

/// Settle times, deserialized through [`settle_times`].
struct SettleBack(Vec<Option<f64>>);

impl<'de> Deserialize<'de> for SettleBack {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        settle_times::deserialize(d).map(SettleBack)
    }
}

impl Serialize for RunSummary {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("model", &self.model)?;
        m.serialize_entry("test", &self.test)?;
        m.serialize_entry("final_error", &self.final_error)?;
        m.serialize_entry("rmse", &self.rmse)?;
        m.serialize_entry("estimation_rmse", &self.estimation_rmse)?;
        m.serialize_entry("settle_time", &SettleJson(&self.settle_time))?;
        m.serialize_entry("max_abs_input", &self.max_abs_input)?;
        m.serialize_entry("max_abs_swing", &self.max_abs_swing)?;
        for (key, value) in &self.stats {
            m.serialize_entry(key, &StatJson(*value))?;
        }
        m.serialize_entry("diverged", &self.diverged)?;
        if let Some(reason) = &self.reason {
            m.serialize_entry("reason", reason)?;
        }
        if let Some(at) = &self.diverged_at {
            m.serialize_entry("diverged_at", at)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for RunSummary {
    /// The keys of the module docs; any other key must hold a number (a statistic: an
    /// integer is a count), kept in the order read.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RunSummary;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "a run summary object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RunSummary, A::Error> {
                let mut model = None;
                let mut test = None;
                let mut final_error = None;
                let mut rmse = None;
                let mut estimation_rmse = None;
                let mut settle_time = None;
                let mut max_abs_input = None;
                let mut max_abs_swing = None;
                let mut diverged = None;
                let mut reason = None;
                let mut diverged_at = None;
                let mut stats = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "model" => model = Some(map.next_value()?),
                        "test" => test = Some(map.next_value()?),
                        "final_error" => final_error = Some(map.next_value()?),
                        "rmse" => rmse = Some(map.next_value()?),
                        "estimation_rmse" => estimation_rmse = Some(map.next_value()?),
                        "settle_time" => settle_time = Some(map.next_value::<SettleBack>()?.0),
                        "max_abs_input" => max_abs_input = Some(map.next_value()?),
                        "max_abs_swing" => max_abs_swing = Some(map.next_value()?),
                        "diverged" => diverged = Some(map.next_value()?),
                        "reason" => reason = Some(map.next_value()?),
                        "diverged_at" => diverged_at = Some(map.next_value()?),
                        _ => {
                            let v: serde_json::Number = map.next_value()?;
                            let value = match (v.as_u64(), v.as_f64()) {
                                (Some(n), _) => StatValue::Count(n as usize),
                                (None, Some(x)) => StatValue::Real(x),
                                _ => {
                                    return Err(de::Error::custom(format!(
                                        "statistic `{key}` is not a number"
                                    )))
                                }
                            };
                            if stats.iter().any(|(k, _)| *k == key) {
                                return Err(de::Error::duplicate_field("statistic"));
                            }
                            stats.push((key, value));
                        }
                    }
                }
                let need = |name: &'static str| de::Error::missing_field(name);
                Ok(RunSummary {
                    model: model.ok_or_else(|| need("model"))?,
                    test: test.ok_or_else(|| need("test"))?,
                    final_error: final_error.ok_or_else(|| need("final_error"))?,
                    rmse: rmse.ok_or_else(|| need("rmse"))?,
                    estimation_rmse: estimation_rmse.ok_or_else(|| need("estimation_rmse"))?,
                    settle_time: settle_time.ok_or_else(|| need("settle_time"))?,
                    max_abs_input: max_abs_input.ok_or_else(|| need("max_abs_input"))?,
                    max_abs_swing: max_abs_swing.ok_or_else(|| need("max_abs_swing"))?,
                    stats,
                    diverged: diverged.ok_or_else(|| need("diverged"))?,
                    reason,
                    diverged_at,
                })
            }
        }
        d.deserialize_map(V)
    }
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
            stats: m
                .law_stats
                .values
                .iter()
                .chain(&m.estimator_stats.values)
                .filter(|s| s.headline && !FIXED_KEYS.contains(&s.key))
                .map(|s| (s.key.to_string(), s.value))
                .collect(),
            diverged: m.divergence.is_some(),
            reason: m
                .divergence
                .as_ref()
                .map(|d| divergence_sentence(d, state_names)),
            diverged_at: m.divergence.map(|d| super::metrics::on_grid(d.t)),
        }
    }

    /// The statistic named `key`, if the run's law or estimator reports one.
    pub fn stat(&self, key: &str) -> Option<StatValue> {
        self.stats.iter().find(|(k, _)| k == key).map(|(_, v)| *v)
    }

    /// The count named `key`, if the run's law or estimator reports one.
    pub fn count(&self, key: &str) -> Option<usize> {
        self.stat(key).and_then(StatValue::as_count)
    }

    /// The first key holding a non-finite number, if any.
    fn non_finite(&self) -> Option<&str> {
        if let Some((key, _)) = self.stats.iter().find(|(_, v)| !v.as_f64().is_finite()) {
            return Some(key);
        }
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
