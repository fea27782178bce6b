//! Self-contained HTML replays of closed-loop runs: the crane drawn from its named points
//! ([`CraneModel::points`], world frame, z up) in a rotatable 3-D view and in top (x-y) and
//! side (x-z) views, the payload's path, the setpoint's crane and target, play / pause /
//! speed (0.25x-4x) / scrub controls, and the time plots of the coordinates and inputs with a
//! cursor in step. A URL fragment `#t=2.5` opens the page paused at that time (`&az=..&el=..`
//! in degrees turn the 3-D view).
//!
//! The page fetches nothing: the script, the style and the data are inline, and the data are
//! one JSON document in `<script type="application/json" id="replay-data">`:
//!
//! ```text
//! { "format": 1, "model", "test", "title",
//!   "points": [names], "payload": index of the payload among them,
//!   "coordinates": [{"name", "unit", "doc", "state"}], "states": [names],
//!   "inputs": [{"name", "unit", "doc"}], "t_fit": end of the time plots' first window,
//!   "setpoint": {"t": [..], "x_d": [[..NX]], "points": [[[x, y, z] per point] per frame]},
//!   "runs": [{"label", "t", "x", "u", "points", "settle": s | null, "divergence": text | null}] }
//! ```
//!
//! Frames are the recorded samples thinned to at most [`ReplayParams::max_fps`] per second of
//! run (the first and last kept), every number rounded to [`ReplayParams::digits`]
//! significant digits. `points` of a run are evaluated at its true state `x`, those of the
//! setpoint at `x_d`, with the plant's parameters. The same run gives the same bytes.

use nalgebra::SVector;
use serde_json::{json, Value};

use super::error::ReportError;
use super::figures::{divergence_note, fitted_end, motion_end};
use super::metrics::{Metrics, MetricsParams};
use super::validate::{input_label, state_label, validate};
use crane_runtime::model::{CraneModel, DynamicsError, ModelInfo};
use crane_runtime::simulate::Trajectory;

const PAGE: &str = include_str!("replay/page.html");
const SCRIPT: &str = include_str!("replay/replay.js");
const STYLE: &str = include_str!("replay/replay.css");

/// Size of a replay page.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayParams {
    /// At most this many frames per second of run (default 50).
    pub max_fps: f64,
    /// Significant digits of every number (default 6).
    pub digits: usize,
}

impl Default for ReplayParams {
    fn default() -> Self {
        Self {
            max_fps: 50.0,
            digits: 6,
        }
    }
}

/// `v` rounded to `digits` significant digits (`-0` as `0`).
pub fn round_sig(v: f64, digits: usize) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return 0.0;
    }
    let s = format!("{:.*e}", digits.clamp(1, 17) - 1, v);
    s.parse::<f64>().unwrap_or(v)
}

/// Indices of the frames kept: the first sample, then each sample at least `1 / max_fps`
/// after the last kept one, and the last sample.
pub fn frames(t: &[f64], max_fps: f64) -> Vec<usize> {
    let dt = if max_fps > 0.0 && max_fps.is_finite() {
        1.0 / max_fps
    } else {
        0.0
    };
    let mut keep = Vec::with_capacity(t.len());
    for (k, &tk) in t.iter().enumerate() {
        match keep.last() {
            None => keep.push(k),
            Some(&j) if tk - t[j] >= dt - 1e-9 => keep.push(k),
            _ => {}
        }
    }
    if let (Some(&j), Some(last)) = (keep.last(), t.len().checked_sub(1)) {
        if j != last {
            keep.push(last);
        }
    }
    keep
}

/// The index of the payload among the named points: the point called `payload`, else the
/// last one.
pub fn payload_index(info: &ModelInfo) -> usize {
    info.points
        .iter()
        .position(|&p| p == "payload")
        .unwrap_or(info.points.len().saturating_sub(1))
}

fn numbers(v: impl IntoIterator<Item = f64>, digits: usize) -> Value {
    Value::Array(v.into_iter().map(|x| json!(round_sig(x, digits))).collect())
}

/// The named points `points` evaluates at the coordinates of each kept state, rounded.
fn points_of<const NQ: usize, const NX: usize>(
    info: &ModelInfo,
    points: &NamedPoints<'_, NQ>,
    states: &[[f64; NX]],
    t: &[f64],
    keep: &[usize],
    digits: usize,
) -> Result<Value, ReportError> {
    let mut out = vec![[0.0; 3]; info.points.len()];
    let mut frames = Vec::with_capacity(keep.len());
    for &k in keep {
        let q = SVector::<f64, NQ>::from_fn(|i, _| states[k][2 * i]);
        points(&q, &mut out).map_err(|e| {
            ReportError::Inconsistent(format!(
                "the named points of {} at t = {} s cannot be evaluated: {e}",
                info.name, t[k]
            ))
        })?;
        frames.push(Value::Array(
            out.iter()
                .map(|p| numbers(p.iter().copied(), digits))
                .collect(),
        ));
    }
    Ok(Value::Array(frames))
}

/// The named points of a model at `q`, with its parameters bound ([`CraneModel::points`]).
type NamedPoints<'a, const NQ: usize> =
    dyn Fn(&SVector<f64, NQ>, &mut [[f64; 3]]) -> Result<(), DynamicsError> + 'a;

/// The JSON document of a replay of `runs` (label and trajectory; runs of one test of the
/// model `M`, e.g. one per control law) with the plant parameters `params`; the setpoint is
/// that of the longest run. Fails on an empty or malformed run, runs of another size than
/// `M`'s, or points that cannot be evaluated.
pub fn replay_json<M, const NQ: usize, const NX: usize, const NU: usize>(
    params: &M::Params,
    title: &str,
    runs: &[(&str, &Trajectory<NX, NU>)],
    p: &ReplayParams,
) -> Result<Value, ReportError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let points = |q: &SVector<f64, NQ>, out: &mut [[f64; 3]]| M::points(params, q, out);
    replay_json_described::<NQ, NX, NU>(M::info(), &points, title, runs, p)
}

/// [`replay_json`] for the model `info` describes, its named points evaluated by `points`:
/// compiled once per set of dimensions, not once per model.
fn replay_json_described<const NQ: usize, const NX: usize, const NU: usize>(
    info: &ModelInfo,
    points: &NamedPoints<'_, NQ>,
    title: &str,
    runs: &[(&str, &Trajectory<NX, NU>)],
    p: &ReplayParams,
) -> Result<Value, ReportError> {
    if NX != 2 * NQ || info.states.len() != NX || info.inputs.len() != NU {
        return Err(ReportError::Inconsistent(format!(
            "the model {} does not have {NX} states and {NU} inputs",
            info.name
        )));
    }
    let first = runs.first().ok_or(ReportError::Empty)?.1;
    for (_, traj) in runs {
        validate(traj)?;
    }
    let digits = p.digits;
    let longest = runs
        .iter()
        .map(|r| r.1)
        .max_by_key(|t| t.t.len())
        .unwrap_or(first);
    let keep = frames(&longest.t, p.max_fps);
    let setpoint = json!({
        "t": numbers(keep.iter().map(|&k| longest.t[k]), digits),
        "x_d": keep.iter().map(|&k| numbers(longest.x_d[k], digits)).collect::<Vec<_>>(),
        "points": points_of::<NQ, NX>(info, points, &longest.x_d, &longest.t, &keep, digits)?,
    });
    let metrics = MetricsParams::for_model(info);
    // The time plots first show the motion: the fitted axis of the figures, over the runs
    // that did not diverge (all if every run did).
    let moving = runs
        .iter()
        .filter(|r| r.1.divergence.is_none())
        .map(|r| motion_end(r.1))
        .reduce(f64::max)
        .unwrap_or_else(|| {
            runs.iter()
                .map(|r| motion_end(r.1))
                .fold(f64::MIN, f64::max)
        });
    let (t0, t_last) = (longest.t[0], longest.t[longest.t.len() - 1]);
    let t_fit = fitted_end(t0, t_last, moving.max(t0));
    let mut out = Vec::with_capacity(runs.len());
    for (label, traj) in runs {
        let keep = frames(&traj.t, p.max_fps);
        let settle = Metrics::compute(traj, &metrics)?.convergence_time();
        out.push(json!({
            "label": label,
            "t": numbers(keep.iter().map(|&k| traj.t[k]), digits),
            "x": keep.iter().map(|&k| numbers(traj.x[k], digits)).collect::<Vec<_>>(),
            "u": keep.iter().map(|&k| numbers(traj.u[k], digits)).collect::<Vec<_>>(),
            "points": points_of::<NQ, NX>(info, points, &traj.x, &traj.t, &keep, digits)?,
            "settle": settle.map(|s| round_sig(s, digits)),
            "divergence": traj.divergence.as_ref().map(|d| divergence_note(info, d)),
        }));
    }
    let coordinates: Vec<Value> = info
        .coordinates
        .iter()
        .enumerate()
        .map(|(j, c)| json!({"name": c.name, "unit": c.unit, "doc": c.doc, "state": 2 * j}))
        .collect();
    let inputs: Vec<Value> = (0..NU)
        .map(|j| {
            let u = &info.inputs[j];
            json!({"name": input_label(first, j), "unit": u.unit, "doc": u.doc})
        })
        .collect();
    Ok(json!({
        "format": 1,
        "model": first.model,
        "test": first.test,
        "title": title,
        "points": info.points,
        "payload": payload_index(info),
        "coordinates": coordinates,
        "states": (0..NX).map(|i| state_label(first, i)).collect::<Vec<_>>(),
        "inputs": inputs,
        "t_fit": round_sig(t_fit, digits),
        "setpoint": setpoint,
        "runs": out,
    }))
}

/// Escapes text for HTML element content.
fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The replay page of `runs` (see [`replay_json`]) as HTML text.
pub fn replay_html<M, const NQ: usize, const NX: usize, const NU: usize>(
    params: &M::Params,
    title: &str,
    runs: &[(&str, &Trajectory<NX, NU>)],
    p: &ReplayParams,
) -> Result<String, ReportError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let points = |q: &SVector<f64, NQ>, out: &mut [[f64; 3]]| M::points(params, q, out);
    replay_html_described::<NQ, NX, NU>(M::info(), &points, title, runs, p)
}

/// [`replay_html`] for the model `info` describes (see [`replay_json_described`]).
fn replay_html_described<const NQ: usize, const NX: usize, const NU: usize>(
    info: &ModelInfo,
    points: &NamedPoints<'_, NQ>,
    title: &str,
    runs: &[(&str, &Trajectory<NX, NU>)],
    p: &ReplayParams,
) -> Result<String, ReportError> {
    if info.points.is_empty() {
        return Err(ReportError::Inconsistent(format!(
            "the model {} declares no named points, so there is no crane to replay",
            info.name
        )));
    }
    let data = replay_json_described::<NQ, NX, NU>(info, points, title, runs, p)?;
    let text = serde_json::to_string(&data).map_err(|e| ReportError::Json(e.to_string()))?;
    // Inside a script element `</` could end it; `<\/` is the same JSON string.
    let text = text.replace("</", "<\\/");
    let title = escape_html(title);
    Ok(fill(
        PAGE,
        &[
            ("TITLE", &title),
            ("CSS", STYLE.trim_end()),
            ("JS", SCRIPT.trim_end()),
            ("DATA", &text),
        ],
    ))
}

/// `template` with each `{{KEY}}` replaced by its value, in one pass (a value is never
/// searched for keys); unknown keys are kept.
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|v| v.1.len()).sum::<usize>());
    let mut rest = template;
    while let Some(start) = rest.find("{{") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        match after.find("}}").and_then(|end| {
            let key = &after[..end];
            values.iter().find(|v| v.0 == key).map(|v| (v.1, end))
        }) {
            Some((value, end)) => {
                out.push_str(value);
                rest = &after[end + 2..];
            }
            None => {
                out.push_str("{{");
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::{frames, round_sig};

    #[test]
    fn rounding_keeps_six_significant_digits() {
        assert_eq!(round_sig(0.123456789, 6), 0.123457);
        assert_eq!(round_sig(-1234567.0, 6), -1234570.0);
        assert_eq!(round_sig(-0.0, 6), 0.0);
        assert_eq!(round_sig(2.5e-9, 6), 2.5e-9);
    }

    #[test]
    fn frames_are_thinned_to_the_rate_and_keep_both_ends() {
        let t: Vec<f64> = (0..1001).map(|k| k as f64 * 0.01).collect();
        let k = frames(&t, 50.0);
        assert_eq!(k.first(), Some(&0));
        assert_eq!(k.last(), Some(&1000));
        assert_eq!(k.len(), 501);
        assert!(k.windows(2).all(|w| t[w[1]] - t[w[0]] >= 0.02 - 1e-9));
        let odd: Vec<f64> = (0..10).map(|k| k as f64 * 0.01).collect();
        assert_eq!(frames(&odd, 50.0), [0, 2, 4, 6, 8, 9]);
    }
}
