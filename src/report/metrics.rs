//! Performance metrics of one closed-loop run: RMSE, convergence time, peaks, energy.
//!
//! Definitions (all over the samples `k = 0..N-1` of the run, `e = x - x_d`):
//! - tracking RMSE of state i: `sqrt( (1/N) sum_k e_i(t_k)^2 )` (the paper's `RMSE_{x_i}`,
//!   Tables 1-2), every sample from t = 0 on, transient included;
//! - estimation RMSE of state i: the same with `x_i - x_hat_i` (paper Table 3);
//! - final error of state i: `|e_i(t_{N-1})|`;
//! - convergence (settle) time of state i, see [`SettleParams`] (paper Table 4);
//! - peak input j: `max_k |u_j(t_k)|`; peak swing: `max_k |x_i(t_k)|` for the swing indices;
//! - control energy: `sum_{k<N-1} u(t_k)' u(t_k) (t_{k+1} - t_k)`, the exact integral of
//!   `u'u dt` over `[t_0, t_{N-1}]` under the zero-order hold (the last sample's input acts
//!   after the end of the run and is not counted).

use super::error::ReportError;
use super::validate::validate;
use crane_runtime::model::ModelInfo;
use crane_runtime::simulate::{Divergence, StatsRecord, Trajectory};

/// How convergence (settle) time is measured.
///
/// The run is cut into setpoint segments at every jump of `x_d` (see `jump_abs`,
/// `jump_ratio`); a run without jumps is one segment from `t_0`. Inside a segment
/// `[t_s, t_end]` the band of state i is `band_i = max(abs_tol_i, frac * peak_i)` with
/// `peak_i = max |e_i|` over the segment (the step size for a monotone step response, the
/// transient excursion for a state that starts at zero error such as a swing angle). The
/// segment's settle time is `t_m - t_s` for the first sample `m` after which `|e_i| <= band_i`
/// at every remaining sample of the segment, provided it then stays there for at least
/// `min_hold` seconds; `None` (never) otherwise, in particular when the last sample is outside
/// the band (the hold keeps a persistent oscillation that happens to cross zero at the end of
/// the run from counting as settled). The run's settle time of state i is the worst (largest) over its
/// segments, `None` if any segment never settles.
#[derive(Clone, Debug, PartialEq)]
pub struct SettleParams {
    /// Band as a fraction of the segment's peak error (default 0.05, a 5 % band).
    pub frac: f64,
    /// Absolute floor of the band, in the state's own unit (default 1e-3).
    pub abs_tol: f64,
    /// Per-state floors overriding `abs_tol`; empty (default) or one per state.
    pub abs_tol_per_state: Vec<f64>,
    /// The band must hold for at least this long before the segment ends, s (default 1.0).
    pub min_hold: f64,
    /// A setpoint increment `|x_d_i(t_k) - x_d_i(t_{k-1})|` is a jump only above this (default 1e-6).
    pub jump_abs: f64,
    /// ...and only if it exceeds `jump_ratio` times both neighbouring increments, which tells
    /// a step from a smoothly moving reference (default 10).
    pub jump_ratio: f64,
}

impl Default for SettleParams {
    fn default() -> Self {
        Self {
            frac: 0.05,
            abs_tol: 1e-3,
            abs_tol_per_state: Vec::new(),
            min_hold: 1.0,
            jump_abs: 1e-6,
            jump_ratio: 10.0,
        }
    }
}

/// Parameters of [`Metrics::compute`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MetricsParams {
    /// Convergence-time definition.
    pub settle: SettleParams,
    /// State indices of the unactuated (swing) coordinates, e.g. `[4, 6]` for the tower crane;
    /// see [`swing_state_indices`].
    pub swing_indices: Vec<usize>,
}

impl MetricsParams {
    /// Default settle parameters, swing indices from the model's unactuated coordinates.
    pub fn for_model(info: &ModelInfo) -> Self {
        Self {
            settle: SettleParams::default(),
            swing_indices: swing_state_indices(info),
        }
    }
}

/// Settle times inside one setpoint segment.
#[derive(Clone, Debug, PartialEq)]
pub struct SettleSegment<const NX: usize> {
    /// Time of the segment's first sample (the setpoint change), s.
    pub start: f64,
    /// Time of the segment's last sample, s.
    pub end: f64,
    /// Band used per state (same unit as the state).
    pub band: [f64; NX],
    /// Settle time per state, measured from `start`; `None` if it never settles in the segment.
    pub settle_time: [Option<f64>; NX],
}

/// Metrics of one trajectory (definitions in the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics<const NX: usize, const NU: usize> {
    /// Number of samples N.
    pub samples: usize,
    /// `t_{N-1} - t_0`, s.
    pub duration: f64,
    /// Tracking RMSE per state.
    pub rmse: [f64; NX],
    /// Estimation RMSE per state.
    pub estimation_rmse: [f64; NX],
    /// `|e_i|` at the last sample.
    pub final_error: [f64; NX],
    /// Convergence time per state (worst over segments), `None` if never.
    pub settle_time: [Option<f64>; NX],
    /// Per-segment detail of the convergence time.
    pub segments: Vec<SettleSegment<NX>>,
    /// Peak `|u_j|` per input.
    pub max_abs_input: [f64; NU],
    /// State indices of the swing coordinates, as given.
    pub swing_indices: Vec<usize>,
    /// Peak `|x_i|` for each swing index, in the same order.
    pub max_abs_swing: Vec<f64>,
    /// Integral of `u'u dt` under the zero-order hold.
    pub control_energy: f64,
    /// The controller's statistics, passed through (read by name: any law).
    pub law_stats: StatsRecord,
    /// The estimator's statistics, passed through.
    pub estimator_stats: StatsRecord,
    /// Why and when the run was stopped early, passed through (`None`: it ran to the end).
    pub divergence: Option<Divergence>,
}

/// State indices of the coordinates that no input drives (x interleaved: coordinate j is
/// state `2 j`), i.e. the swing angles of a crane.
pub fn swing_state_indices(info: &ModelInfo) -> Vec<usize> {
    (0..info.coordinates.len())
        .filter(|&j| info.inputs.iter().all(|u| u.drives != j))
        .map(|j| 2 * j)
        .collect()
}

/// Sample indices where a new setpoint segment starts (always contains 0); see [`SettleParams`].
pub fn setpoint_segments<const NX: usize>(x_d: &[[f64; NX]], p: &SettleParams) -> Vec<usize> {
    let mut starts = vec![0];
    let inc = |k: usize, i: usize| (x_d[k][i] - x_d[k - 1][i]).abs();
    for k in 1..x_d.len() {
        let jump = (0..NX).any(|i| {
            let d = inc(k, i);
            let before = if k >= 2 { inc(k - 1, i) } else { 0.0 };
            let after = if k + 1 < x_d.len() {
                inc(k + 1, i)
            } else {
                0.0
            };
            d > p.jump_abs && d > p.jump_ratio * before.max(after)
        });
        if jump {
            starts.push(k);
        }
    }
    starts
}

/// Settle time of one error signal over one segment `t`/`e` (non-empty, same length):
/// `(band, time from t[0])`, with `band = max(abs_tol, frac * max|e|)` and the hold rule of
/// [`SettleParams`].
pub fn settle_time(
    t: &[f64],
    e: &[f64],
    frac: f64,
    abs_tol: f64,
    min_hold: f64,
) -> (f64, Option<f64>) {
    let peak = e.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let band = abs_tol.max(frac * peak);
    let first_in = match e.iter().rposition(|v| v.abs() > band) {
        None => 0,
        Some(last) if last + 1 >= e.len() => return (band, None),
        Some(last) => last + 1,
    };
    let (Some(&t_in), Some(&t_end), Some(&t0)) = (t.get(first_in), t.last(), t.first()) else {
        return (band, None);
    };
    // A segment shorter than the hold counts as settled only if it is in band throughout.
    if first_in > 0 && t_end - t_in < min_hold {
        return (band, None);
    }
    (band, Some(on_grid(t_in - t0)))
}

/// `t` on a nanosecond grid: `k ts` with `ts = 0.01` is `3.5300000000000002` for `k = 353`;
/// the nearest nanosecond, divided exactly rounded, is the double printed as `3.53`.
pub fn on_grid(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}

fn rms(values: impl Iterator<Item = f64>, n: usize) -> f64 {
    (values.map(|v| v * v).sum::<f64>() / n as f64).sqrt()
}

impl<const NX: usize, const NU: usize> Metrics<NX, NU> {
    /// The convergence time of the run: the worst settle time over the generalized
    /// coordinates (the even states `x = (q_0, q_0', q_1, q_1', ...)`), `None` if one never
    /// settled. The rates are left out of the verdict: at rest they carry the sensor noise
    /// through the filter (a few 1e-4 rad/s on a swing rate), which can cross a 1e-3 band
    /// at any time without the crane moving.
    pub fn convergence_time(&self) -> Option<f64> {
        self.settle_time
            .iter()
            .step_by(2)
            .try_fold(0.0f64, |w, s| s.map(|s| w.max(s)))
    }

    /// Computes the metrics; a malformed or non-finite trajectory or bad parameters give an error.
    pub fn compute(traj: &Trajectory<NX, NU>, p: &MetricsParams) -> Result<Self, ReportError> {
        validate(traj)?;
        let s = &p.settle;
        if !(s.frac >= 0.0 && s.frac.is_finite()) {
            return Err(ReportError::BadParameter(format!(
                "settle frac = {}",
                s.frac
            )));
        }
        if !(s.abs_tol >= 0.0 && s.abs_tol.is_finite()) {
            return Err(ReportError::BadParameter(format!(
                "settle abs_tol = {}",
                s.abs_tol
            )));
        }
        if !s.abs_tol_per_state.is_empty() && s.abs_tol_per_state.len() != NX {
            return Err(ReportError::BadParameter(format!(
                "abs_tol_per_state has {} entries, the model has {NX} states",
                s.abs_tol_per_state.len()
            )));
        }
        if s.abs_tol_per_state
            .iter()
            .any(|v| !(*v >= 0.0 && v.is_finite()))
        {
            return Err(ReportError::BadParameter(
                "abs_tol_per_state must be >= 0".into(),
            ));
        }
        if !(s.min_hold >= 0.0 && s.min_hold.is_finite()) {
            return Err(ReportError::BadParameter(format!(
                "settle min_hold = {}",
                s.min_hold
            )));
        }
        if !(s.jump_abs >= 0.0 && s.jump_ratio >= 1.0) {
            return Err(ReportError::BadParameter(
                "jump_abs must be >= 0 and jump_ratio >= 1".into(),
            ));
        }
        if let Some(&index) = p.swing_indices.iter().find(|&&i| i >= NX) {
            return Err(ReportError::IndexOutOfRange { index, len: NX });
        }

        let n = traj.t.len();
        let err = |k: usize, i: usize| traj.x[k][i] - traj.x_d[k][i];
        let rmse = std::array::from_fn(|i| rms((0..n).map(|k| err(k, i)), n));
        let estimation_rmse =
            std::array::from_fn(|i| rms((0..n).map(|k| traj.x[k][i] - traj.x_hat[k][i]), n));
        let final_error = std::array::from_fn(|i| err(n - 1, i).abs());

        let starts = setpoint_segments(&traj.x_d, s);
        let mut segments = Vec::with_capacity(starts.len());
        let mut column = Vec::with_capacity(n);
        for (j, &a) in starts.iter().enumerate() {
            let b = starts.get(j + 1).copied().unwrap_or(n);
            let mut band = [0.0; NX];
            let mut settle = [None; NX];
            for i in 0..NX {
                column.clear();
                column.extend((a..b).map(|k| err(k, i)));
                let floor = s.abs_tol_per_state.get(i).copied().unwrap_or(s.abs_tol);
                (band[i], settle[i]) =
                    settle_time(&traj.t[a..b], &column, s.frac, floor, s.min_hold);
            }
            segments.push(SettleSegment {
                start: traj.t[a],
                end: traj.t[b - 1],
                band,
                settle_time: settle,
            });
        }
        let settle_time = std::array::from_fn(|i| {
            segments.iter().try_fold(0.0_f64, |worst, seg| {
                seg.settle_time[i].map(|v| worst.max(v))
            })
        });

        let max_abs_input =
            std::array::from_fn(|j| traj.u.iter().fold(0.0_f64, |m, u| m.max(u[j].abs())));
        let max_abs_swing = p
            .swing_indices
            .iter()
            .map(|&i| traj.x.iter().fold(0.0_f64, |m, x| m.max(x[i].abs())))
            .collect();
        let control_energy = (0..n.saturating_sub(1))
            .map(|k| {
                let uu: f64 = traj.u[k].iter().map(|v| v * v).sum();
                uu * (traj.t[k + 1] - traj.t[k])
            })
            .sum();

        Ok(Self {
            samples: n,
            duration: traj.t[n - 1] - traj.t[0],
            rmse,
            estimation_rmse,
            final_error,
            settle_time,
            segments,
            max_abs_input,
            swing_indices: p.swing_indices.clone(),
            max_abs_swing,
            control_energy,
            law_stats: traj.controller_stats.clone(),
            estimator_stats: traj.estimator_stats.clone(),
            divergence: traj.divergence,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::settle_time;

    #[test]
    fn settle_time_edge_cases() {
        let t: Vec<f64> = (0..300).map(|k| k as f64 * 0.01).collect();
        // Never leaves a band: settled at once, whatever the hold.
        assert_eq!(
            settle_time(&t, &[0.0; 300], 0.05, 1e-3, 1.0),
            (1e-3, Some(0.0))
        );
        // Out of band at the very end: never.
        let mut e = vec![0.0; 300];
        e[299] = 1.0;
        assert_eq!(settle_time(&t, &e, 0.05, 1e-3, 0.0).1, None);
        // A single excursion at sample 100: enters the band at sample 101.
        let mut e = vec![0.0; 300];
        e[100] = -1.0;
        let (band, s) = settle_time(&t, &e, 0.05, 1e-3, 1.0);
        assert_eq!(band, 0.05);
        assert!((s.unwrap() - 1.01).abs() < 1e-12);
        // ...but not with a hold longer than the remaining 1.98 s.
        assert_eq!(settle_time(&t, &e, 0.05, 1e-3, 2.5).1, None);
        // Empty input does not panic.
        assert_eq!(settle_time(&[], &[], 0.05, 1e-3, 1.0).1, None);
    }
}
