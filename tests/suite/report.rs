// Reports of closed-loop runs: metrics against closed-form answers, CSV round trip, SVG
// structure, tables, summary JSON, and typed errors on malformed or non-finite trajectories.

use crane::report::{
    setpoint_segments, swing_state_indices, write_csv, write_figures, write_run_outputs,
    FigureParams, Metrics, MetricsParams, Progress, ReportError, RunSummary, SettleParams,
    StudyReport,
};
use crane_runtime::control::HinfStats;
use crane_runtime::model::{CoordinateInfo, InputInfo, ModelInfo};
use crane_runtime::simulate::{StatValue, StatsRecord, Trajectory};

const NAMES: [&str; 8] = [
    "phi", "dphi", "eta", "deta", "delta1", "ddelta1", "delta2", "ddelta2",
];

/// A tower-crane-shaped trajectory on `n` samples of period `dt`, everything zero.
fn zero_run(n: usize, dt: f64) -> Trajectory<8, 2> {
    Trajectory {
        model: "tower".into(),
        test: "synthetic".into(),
        state_names: NAMES.iter().map(|s| s.to_string()).collect(),
        input_names: vec!["tau1".into(), "tau2".into()],
        t: (0..n).map(|k| k as f64 * dt).collect(),
        x: vec![[0.0; 8]; n],
        x_hat: vec![[0.0; 8]; n],
        x_d: vec![[0.0; 8]; n],
        u: vec![[0.0; 2]; n],
        ..Trajectory::default()
    }
}

fn swing_params() -> MetricsParams {
    MetricsParams {
        swing_indices: vec![4, 6],
        ..MetricsParams::default()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn exponential_error_rmse_and_settle_time() {
    let (a, tau, dt, tend) = (0.5, 1.5, 1e-3, 20.0);
    let n = (tend / dt) as usize + 1;
    let mut r = zero_run(n, dt);
    for k in 0..n {
        r.x_d[k][0] = 1.0;
        r.x[k][0] = 1.0 + a * (-r.t[k] / tau).exp();
    }
    let m = Metrics::compute(&r, &MetricsParams::default()).unwrap();
    // Sampled mean of a^2 q^(2k), q = exp(-dt/tau): a geometric series.
    let q2 = (-2.0 * dt / tau).exp();
    let sampled = (a * a * (1.0 - q2.powi(n as i32)) / (1.0 - q2) / n as f64).sqrt();
    assert!(
        rel(m.rmse[0], sampled) < 1e-10,
        "{} vs {sampled}",
        m.rmse[0]
    );
    // Continuous mean a^2 tau / (2T) (1 - exp(-2T/tau)); the rectangle rule differs by O(dt/tau).
    let analytic = (a * a * tau / (2.0 * tend) * (1.0 - (-2.0 * tend / tau).exp())).sqrt();
    assert!(
        rel(m.rmse[0], analytic) < 2.0 * dt / tau,
        "{} vs {analytic}",
        m.rmse[0]
    );
    // 5 % band of the peak a: settles when a exp(-t/tau) = 0.05 a.
    let expected = tau * (1.0_f64 / 0.05).ln();
    let got = m.settle_time[0].unwrap();
    assert!((got - expected).abs() <= dt, "{got} vs {expected}");
    assert_eq!(m.segments.len(), 1);
    assert!(rel(m.segments[0].band[0], 0.05 * a) < 1e-12);
    // The untouched states are exactly on target from the start.
    for i in 1..8 {
        assert_eq!(m.rmse[i], 0.0);
        assert_eq!(m.settle_time[i], Some(0.0));
    }
    // x = 1 + 8e-7 carries ~1e-16 absolute rounding, hence the loose relative tolerance.
    assert!(rel(m.final_error[0], a * (-tend / tau).exp()) < 1e-8);

    // An absolute floor larger than 5 % of the peak decides the band.
    let p = MetricsParams {
        settle: SettleParams {
            abs_tol: 0.1,
            ..SettleParams::default()
        },
        ..MetricsParams::default()
    };
    let got = Metrics::compute(&r, &p).unwrap().settle_time[0].unwrap();
    let expected = tau * (a / 0.1).ln();
    assert!((got - expected).abs() <= dt, "{got} vs {expected}");

    // Per-state floors override the scalar floor.
    let mut floors = vec![1e-3; 8];
    floors[0] = 0.2;
    let p = MetricsParams {
        settle: SettleParams {
            abs_tol_per_state: floors,
            ..SettleParams::default()
        },
        ..MetricsParams::default()
    };
    let got = Metrics::compute(&r, &p).unwrap().settle_time[0].unwrap();
    let expected = tau * (a / 0.2).ln();
    assert!((got - expected).abs() <= dt, "{got} vs {expected}");
}

#[test]
fn settling_needs_the_hold_time() {
    // Enters its 5 % band (tau ln 20 = 3.0 s) only 0.5 s before the end of the run.
    let (tau, dt) = (3.0 / 20f64.ln(), 0.01);
    let mut r = zero_run(351, dt);
    for k in 0..r.t.len() {
        r.x[k][0] = (-r.t[k] / tau).exp();
    }
    let m = Metrics::compute(&r, &MetricsParams::default()).unwrap();
    assert_eq!(m.settle_time[0], None);
    let p = MetricsParams {
        settle: SettleParams {
            min_hold: 0.4,
            ..SettleParams::default()
        },
        ..MetricsParams::default()
    };
    let got = Metrics::compute(&r, &p).unwrap().settle_time[0].unwrap();
    assert!((got - 3.0).abs() <= dt + 1e-9, "{got}");
}

#[test]
fn sinusoid_rmse_is_amplitude_over_sqrt2_and_never_settles() {
    let (amp, period, per_period) = (0.3, 2.0, 400);
    let periods = 5;
    let n = per_period * periods;
    let dt = period / per_period as f64;
    let mut r = zero_run(n, dt);
    for k in 0..n {
        r.x[k][2] = amp * (2.0 * std::f64::consts::PI * r.t[k] / period).sin();
        r.x_hat[k][2] = r.x[k][2];
    }
    let m = Metrics::compute(&r, &MetricsParams::default()).unwrap();
    assert!(rel(m.rmse[2], amp / 2f64.sqrt()) < 1e-12, "{}", m.rmse[2]);
    assert_eq!(m.estimation_rmse[2], 0.0);
    // A persistent oscillation is outside its 5 % band near the end of the run.
    assert_eq!(m.settle_time[2], None);
}

#[test]
fn estimation_rmse_of_known_offsets() {
    let mut r = zero_run(101, 0.01);
    for k in 0..101 {
        r.x[k][3] = (k as f64).sin();
        r.x_hat[k][3] = r.x[k][3] + 0.02;
        r.x_hat[k][5] = if k % 2 == 0 { 0.5 } else { -0.5 };
    }
    let m = Metrics::compute(&r, &MetricsParams::default()).unwrap();
    assert!(rel(m.estimation_rmse[3], 0.02) < 1e-12);
    assert!(rel(m.estimation_rmse[5], 0.5) < 1e-12);
    assert_eq!(m.estimation_rmse[0], 0.0);
}

#[test]
fn control_energy_peaks_and_swing() {
    let (n, dt) = (501, 0.01);
    let mut r = zero_run(n, dt);
    for k in 0..n {
        r.u[k] = [2.0, -3.0];
    }
    let m = Metrics::compute(&r, &swing_params()).unwrap();
    let tend = (n - 1) as f64 * dt;
    assert!(rel(m.control_energy, 13.0 * tend) < 1e-12);
    assert_eq!(m.max_abs_input, [2.0, 3.0]);

    // A sampled ramp u1 = t under the zero-order hold: dt^3 sum_{k<N-1} k^2.
    for k in 0..n {
        r.u[k] = [r.t[k], 0.0];
    }
    let nn = (n - 1) as f64;
    let expected = dt.powi(3) * (nn - 1.0) * nn * (2.0 * nn - 1.0) / 6.0;
    let m = Metrics::compute(&r, &swing_params()).unwrap();
    assert!(rel(m.control_energy, expected) < 1e-12);

    // Peak swing is the largest |x_i|, whatever its sign and time.
    r.x[123][4] = -0.31;
    r.x[400][4] = 0.2;
    r.x[7][6] = 0.05;
    r.x[8][0] = 9.0;
    let m = Metrics::compute(&r, &swing_params()).unwrap();
    assert_eq!(m.swing_indices, vec![4, 6]);
    assert_eq!(m.max_abs_swing, vec![0.31, 0.05]);

    let r1 = zero_run(1, dt);
    let m = Metrics::compute(&r1, &swing_params()).unwrap();
    assert_eq!(m.control_energy, 0.0);
    assert_eq!(m.duration, 0.0);
}

#[test]
fn riccati_stats_pass_through() {
    let mut r = zero_run(11, 0.01);
    r.controller_stats = StatsRecord::of(&HinfStats {
        solves: 11,
        failures: 1,
        warm_starts: 9,
        iterations: 25,
        worst_residual: 1e-14,
        ..HinfStats::default()
    });
    let m = Metrics::compute(&r, &MetricsParams::default()).unwrap();
    assert_eq!(m.law_stats, r.controller_stats);
    assert_eq!(
        m.law_stats.get("mean_iterations"),
        Some(StatValue::Real(2.5))
    );
    assert_eq!(m.law_stats.count("riccati_solves"), Some(11));
}

/// Steps of the setpoint at 10 s and 20 s, each followed by an exponential approach.
fn stepped_run() -> (Trajectory<8, 2>, [f64; 3], f64, f64) {
    let (dt, tau) = (0.01, 0.8);
    let levels = [0.6, -0.3, 0.2];
    let n = 3001;
    let mut r = zero_run(n, dt);
    let mut prev = 0.0;
    for k in 0..n {
        let seg = ((r.t[k] / 10.0 + 1e-9).floor() as usize).min(2);
        let start = seg as f64 * 10.0;
        let from = if seg == 0 { 0.0 } else { levels[seg - 1] };
        r.x_d[k][0] = levels[seg];
        r.x[k][0] = levels[seg] + (from - levels[seg]) * (-(r.t[k] - start) / tau).exp();
        // A smoothly moving setpoint in another state must not open segments.
        r.x_d[k][2] = 1.2 + 0.4 * (2.0 * std::f64::consts::PI * r.t[k] / 15.0).sin();
        r.x[k][2] = r.x_d[k][2];
        prev = r.x[k][0];
    }
    let _ = prev;
    (r, levels, tau, dt)
}

#[test]
fn setpoint_changes_open_segments_and_settle_time_is_worst_segment() {
    let (r, levels, tau, dt) = stepped_run();
    let starts = setpoint_segments(&r.x_d, &SettleParams::default());
    assert_eq!(starts, vec![0, 1000, 2000]);
    let m = Metrics::compute(&r, &MetricsParams::default()).unwrap();
    assert_eq!(m.segments.len(), 3);
    let steps = [levels[0], levels[1] - levels[0], levels[2] - levels[1]];
    let mut worst: f64 = 0.0;
    for (seg, step) in m.segments.iter().zip(steps) {
        // In each segment the peak error is the step; 5 % band => tau ln 20 (floor 1e-3 smaller).
        assert!(rel(seg.band[0], 0.05 * step.abs()) < 1e-9);
        let expected = tau * 20f64.ln();
        let got = seg.settle_time[0].unwrap();
        assert!((got - expected).abs() <= dt + 1e-12, "{got} vs {expected}");
        worst = worst.max(got);
    }
    assert_eq!(m.settle_time[0], Some(worst));
    assert!((m.segments[1].start - 10.0).abs() < 1e-9);
    assert!((m.segments[2].start - 20.0).abs() < 1e-9);

    // A segment that does not settle before the next change makes the run "never".
    let mut slow = r.clone();
    for k in 1000..2000 {
        slow.x[k][0] = levels[0] + 0.01 * (k as f64).sin().signum() - 0.9 * (k as f64 / 1000.0);
    }
    let m = Metrics::compute(&slow, &MetricsParams::default()).unwrap();
    assert_eq!(m.segments[1].settle_time[0], None);
    assert_eq!(m.settle_time[0], None);
}

#[test]
fn smooth_reference_is_one_segment() {
    let mut r = zero_run(4001, 0.01);
    for k in 0..r.t.len() {
        let t = r.t[k];
        let w = 2.0 * std::f64::consts::PI / 20.0;
        r.x_d[k][0] = 0.5 * (w * t).sin();
        r.x_d[k][1] = 0.5 * w * (w * t).cos();
    }
    assert_eq!(setpoint_segments(&r.x_d, &SettleParams::default()), vec![0]);
}

#[test]
fn swing_indices_are_the_unactuated_coordinates() {
    const fn c(name: &'static str) -> CoordinateInfo {
        CoordinateInfo {
            name,
            velocity: name,
            unit: "rad",
            doc: "",
            range: (-1.0, 1.0),
        }
    }
    const fn u(name: &'static str, drives: usize) -> InputInfo {
        InputInfo {
            name,
            drives,
            unit: "N",
            doc: "",
            limits: None,
        }
    }
    static COORDS: [CoordinateInfo; 4] = [c("phi"), c("eta"), c("delta1"), c("delta2")];
    static INPUTS: [InputInfo; 2] = [u("tau1", 0), u("tau2", 1)];
    let info = ModelInfo {
        name: "tower",
        doc: "",
        coordinates: &COORDS,
        states: &NAMES,
        inputs: &INPUTS,
        params: &[],
        outputs: &[0, 2, 4, 6],
        points: &[],
        source_path: "",
        source: "",
        generated: "",
    };
    assert_eq!(swing_state_indices(&info), vec![4, 6]);
    assert_eq!(MetricsParams::for_model(&info).swing_indices, vec![4, 6]);
}

/// A run with awkward numbers for the round trip.
fn busy_run() -> Trajectory<8, 2> {
    let mut r = zero_run(257, 0.01);
    for k in 0..r.t.len() {
        for i in 0..8 {
            let s = (k * 8 + i) as f64;
            r.x[k][i] = (0.37 * s).sin() * 10f64.powi((i as i32) - 4);
            r.x_hat[k][i] = r.x[k][i] + 1e-7 * (1.3 * s).cos();
            r.x_d[k][i] = if i % 2 == 0 { 0.1 * i as f64 } else { 0.0 };
        }
        r.u[k] = [(0.1 * k as f64).cos() * 3.3, -1e-300 * k as f64];
    }
    r.x[5][3] = 1e20;
    r.x[6][3] = -0.0;
    r.x[7][3] = 5e-324;
    r
}

fn tmp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("crane_report_{name}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn csv_round_trip() {
    let r = busy_run();
    let dir = tmp_dir("csv");
    let path = dir.join("run.csv");
    write_csv(&r, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 3 * 8 + 2 + 8);
    assert_eq!(header[0], "t");
    assert_eq!(header[1], "x_phi");
    assert_eq!(header[8], "x_ddelta2");
    assert_eq!(header[9], "x_hat_phi");
    assert_eq!(header[17], "x_d_phi");
    assert_eq!(header[25], "u_tau1");
    assert_eq!(header[26], "u_tau2");
    assert_eq!(header[27], "e_phi");
    assert_eq!(header[34], "e_ddelta2");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), r.t.len());
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), header.len());
        assert_eq!(row[0].to_bits(), r.t[k].to_bits());
        for i in 0..8 {
            assert_eq!(row[1 + i].to_bits(), r.x[k][i].to_bits(), "x[{k}][{i}]");
            assert_eq!(row[9 + i].to_bits(), r.x_hat[k][i].to_bits());
            assert_eq!(row[17 + i].to_bits(), r.x_d[k][i].to_bits());
            assert_eq!(row[27 + i], r.x[k][i] - r.x_d[k][i]);
        }
        assert_eq!(row[25].to_bits(), r.u[k][0].to_bits());
        assert_eq!(row[26].to_bits(), r.u[k][1].to_bits());
    }
    // Without names the columns are numbered from 1.
    let mut anon = r.clone();
    anon.state_names.clear();
    anon.input_names.clear();
    let h = crane::report::csv_header(&anon);
    assert_eq!(&h[..3], &["t", "x_1", "x_2"]);
    assert_eq!(h[25], "u_1");
    std::fs::remove_dir_all(&dir).ok();
}

fn count(s: &str, pat: &str) -> usize {
    s.matches(pat).count()
}

/// Data curves are the polylines in a curve colour (axes and ticks are black polylines).
fn curves(svg: &str) -> usize {
    svg.split('<')
        .filter(|e| e.starts_with("polyline"))
        .filter(|e| {
            ["#DC1E1E", "#1E3CDC", "#14A028"]
                .iter()
                .any(|c| e.contains(c))
        })
        .count()
}

#[test]
fn svg_figures_have_the_expected_curves() {
    let mut r = busy_run();
    r.test = "test1".into();
    let dir = tmp_dir("svg");
    let paths = write_figures(&r, &dir, "test1", &FigureParams::default()).unwrap();
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "test1_states_a.svg",
            "test1_states_b.svg",
            "test1_inputs.svg",
            "test1_errors.svg"
        ]
    );
    // 3 curves (setpoint, real, estimate) per state panel, 1 per input, 1 per position error.
    let expected = [12, 12, 2, 4];
    for (path, want) in paths.iter().zip(expected) {
        let svg = std::fs::read_to_string(path).unwrap();
        assert!(svg.trim_start().starts_with("<svg"), "{}", path.display());
        assert!(svg.trim_end().ends_with("</svg>"));
        assert_eq!(count(&svg, "<svg"), 1);
        assert_eq!(curves(&svg), want, "{}", path.display());
        assert!(svg.contains("t [s]"));
        assert!(svg.contains("<text"));
    }
    let a = std::fs::read_to_string(&paths[0]).unwrap();
    for color in ["#DC1E1E", "#1E3CDC", "#14A028"] {
        assert_eq!(count(&a, color), 4, "colour {color} once per panel");
    }
    assert!(a.contains("x1: phi") && a.contains("x4: deta"));
    let b = std::fs::read_to_string(&paths[1]).unwrap();
    assert!(b.contains("x5: delta1") && b.contains("x8: ddelta2"));
    let e = std::fs::read_to_string(&paths[3]).unwrap();
    for k in ["e1 ", "e3 ", "e5 ", "e7 "] {
        assert!(e.contains(k), "{k}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn long_runs_are_thinned_but_keep_their_peaks() {
    let mut r = zero_run(30001, 0.001);
    r.u[12345][0] = 7.5;
    let svg = crane::report::inputs_svg(&r, &FigureParams::default()).unwrap();
    let poly = svg
        .split("<polyline")
        .find(|e| e.contains("#1E3CDC"))
        .unwrap();
    let pts = poly
        .split("points=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let n = pts.split_whitespace().count();
    assert!(n <= 1600, "{n} points");
    // The spike is the highest point, i.e. the smallest pixel y in the panel.
    let ys: Vec<i64> = pts
        .split_whitespace()
        .map(|p| p.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    let (min, max) = (ys.iter().min().unwrap(), ys.iter().max().unwrap());
    assert!(max - min > 100, "spike kept: {min}..{max}");
}

fn study() -> StudyReport<8, 2> {
    let (stepped, ..) = stepped_run();
    let mut t1 = busy_run();
    t1.controller_stats = StatsRecord::of(&HinfStats {
        solves: 257,
        failures: 2,
        warm_starts: 250,
        iterations: 3 * 255,
        worst_residual: 2.5e-13,
        rho_backoff_steps: 7,
        stale_gain_steps: 3,
        ..HinfStats::default()
    });
    let m1 = Metrics::compute(&t1, &swing_params()).unwrap();
    let m6 = Metrics::compute(&stepped, &swing_params()).unwrap();
    StudyReport {
        model: "tower".into(),
        state_names: NAMES.iter().map(|s| s.to_string()).collect(),
        input_names: vec!["tau1".into(), "tau2".into()],
        tests: vec![("test1".into(), m1.clone()), ("test6".into(), m6.clone())],
        sweep_test: "test5".into(),
        sweep_parameter: "trolley mass M".into(),
        sweep: vec![(0.0, m6), (10.0, m1)],
        settle: SettleParams::default(),
    }
}

/// Cells of the row starting with `label` in the Markdown table whose caption contains `caption`.
fn md_row(md: &str, caption: &str, label: &str) -> Vec<String> {
    let start = md
        .find(caption)
        .unwrap_or_else(|| panic!("no table {caption}"));
    md[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .find(|l| l.starts_with(&format!("| {label} |")))
        .unwrap_or_else(|| panic!("no row {label} in {caption}"))
        .trim_matches('|')
        .split(" | ")
        .map(|c| c.trim().to_string())
        .collect()
}

#[test]
fn tables_md_has_the_four_tables_with_the_right_numbers() {
    let s = study();
    let md = s.markdown().unwrap();
    let (m1, m6) = (&s.tests[0].1, &s.tests[1].1);
    for (caption, label, m, est) in [
        ("Table 1.", "test1", m1, false),
        ("Table 1.", "test6", m6, false),
        ("Table 3.", "test1", m1, true),
        ("Table 3.", "test6", m6, true),
        ("Table 2.", "10 %", m1, false),
        ("Table 2.", "0 %", m6, false),
    ] {
        let row = md_row(&md, caption, label);
        assert_eq!(row.len(), 9, "{row:?}");
        for i in 0..8 {
            let want = if est { m.estimation_rmse[i] } else { m.rmse[i] };
            let got: f64 = row[1 + i].parse().unwrap();
            assert!(
                (got - want * 1e3).abs() <= 5e-5,
                "{caption} {label} x{}: {got}",
                i + 1
            );
        }
    }
    let row = md_row(&md, "Table 4.", "test6");
    let t: f64 = row[1].parse().unwrap();
    assert!((t - m6.settle_time[0].unwrap()).abs() <= 0.005);
    let row = md_row(&md, "Table 4.", "test1");
    for i in 0..8 {
        match m1.settle_time[i] {
            None => assert_eq!(row[1 + i], "never"),
            Some(v) => assert!((row[1 + i].parse::<f64>().unwrap() - v).abs() <= 0.005),
        }
    }
    assert!(md.contains("RMSE x 10^3") && md.contains("units of 10^-3"));
    // test6 has setpoint changes at 10 s and 20 s: one row per segment.
    md_row(&md, "per setpoint segment", "test6 from 10.00 s");
    md_row(&md, "per setpoint segment", "test6 from 20.00 s");
    let row = md_row(&md, "Riccati statistics", "test1");
    assert_eq!(&row[1..4], &["257", "2", "250"]);
    // Rho backoff and stale gain steps; wall-clock times are not in tables.md.
    assert_eq!(&row[4..6], &["7", "3"]);
    assert!(!md.contains("µs"));
    assert_eq!(row[7], "2.50e-13");
    let row = md_row(&md, "Peak inputs", "test1");
    assert!((row[1].parse::<f64>().unwrap() - m1.max_abs_input[0]).abs() <= 5e-5);
    assert!((row[3].parse::<f64>().unwrap() - m1.control_energy).abs() <= 5e-5);
    let row = md_row(&md, "Peak swing", "test5 Δa = 10 %");
    assert_eq!(row.len(), 5);
    assert!((row[1].parse::<f64>().unwrap() - m1.max_abs_swing[0]).abs() <= 5e-5);
    assert!(md.contains("## Definitions"));
    assert!(md.contains("**Tracking RMSE**") && md.contains("**Convergence time**"));

    // The text rendering carries the same numbers, aligned.
    let text = s.text().unwrap();
    assert!(text.contains("Table 1.") && text.contains("Table 4."));
    assert!(text.contains(&format!("{:.4}", m1.rmse[0] * 1e3)));
    let t1: Vec<&str> = text.lines().skip(1).take(4).collect();
    let width = t1[0].len();
    assert!(t1[1].chars().all(|c| c == '-'));
    assert!(t1[2..].iter().all(|l| l.len() == width), "{t1:?}");
}

#[test]
fn tables_reject_inconsistent_runs() {
    let mut s = study();
    s.tests[1].1.swing_indices = vec![4];
    s.tests[1].1.max_abs_swing = vec![0.0];
    assert!(matches!(s.markdown(), Err(ReportError::Inconsistent(_))));
    let mut s = study();
    s.state_names.pop();
    assert!(matches!(s.text(), Err(ReportError::NameCount { .. })));
}

#[test]
fn summary_json_has_exactly_the_required_keys() {
    let (r, ..) = stepped_run();
    let mut r = r;
    r.controller_stats = StatsRecord::of(&HinfStats {
        solves: 3001,
        failures: 4,
        ..HinfStats::default()
    });
    r.estimator_stats = StatsRecord::of(&crane_runtime::estimate::FilterStats::default());
    // State 6 oscillates to the end: its settle time is "never".
    for k in 0..r.t.len() {
        r.x[k][6] = 0.1 * (3.0 * r.t[k]).sin();
    }
    let m = Metrics::compute(&r, &swing_params()).unwrap();
    let s = RunSummary::new("tower", "6", &m);
    let json = s.to_json().unwrap();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort_unstable();
    let mut want = [
        "model",
        "test",
        "final_error",
        "rmse",
        "estimation_rmse",
        "settle_time",
        "max_abs_input",
        "max_abs_swing",
        "riccati_solves",
        "riccati_failures",
        "rho_backoff_steps",
        "stale_gain_steps",
        "rejected_measurements",
        "diverged",
    ];
    want.sort_unstable();
    assert_eq!(keys, want);
    for (k, len) in [
        ("final_error", 8),
        ("rmse", 8),
        ("estimation_rmse", 8),
        ("settle_time", 8),
        ("max_abs_input", 2),
        ("max_abs_swing", 2),
    ] {
        assert_eq!(obj[k].as_array().unwrap().len(), len, "{k}");
    }
    assert_eq!(obj["model"], "tower");
    assert_eq!(obj["test"], "6");
    assert_eq!(obj["riccati_solves"], 3001);
    assert_eq!(obj["riccati_failures"], 4);
    assert_eq!(obj["settle_time"][6], "never");
    assert!((obj["settle_time"][0].as_f64().unwrap() - m.settle_time[0].unwrap()).abs() < 1e-12);
    assert!((obj["max_abs_swing"][1].as_f64().unwrap() - m.max_abs_swing[1]).abs() < 1e-15);
    // serde_json parses floats to within an ulp, not always bit-exactly.
    let same = |a: &RunSummary, b: &RunSummary| {
        let close = |x: &[f64], y: &[f64]| {
            x.len() == y.len()
                && x.iter()
                    .zip(y)
                    .all(|(p, q)| (p - q).abs() <= 1e-15 * q.abs())
        };
        a.model == b.model
            && a.test == b.test
            && close(&a.final_error, &b.final_error)
            && close(&a.rmse, &b.rmse)
            && close(&a.estimation_rmse, &b.estimation_rmse)
            && a.settle_time
                .iter()
                .map(Option::is_some)
                .eq(b.settle_time.iter().map(Option::is_some))
            && close(
                &a.settle_time.iter().flatten().copied().collect::<Vec<_>>(),
                &b.settle_time.iter().flatten().copied().collect::<Vec<_>>(),
            )
            && close(&a.max_abs_input, &b.max_abs_input)
            && close(&a.max_abs_swing, &b.max_abs_swing)
            && a.count("riccati_solves").unwrap() == b.count("riccati_solves").unwrap()
            && a.count("riccati_failures").unwrap() == b.count("riccati_failures").unwrap()
    };
    assert!(same(
        &serde_json::from_str::<RunSummary>(&json).unwrap(),
        &s
    ));

    let dir = tmp_dir("json");
    let path = dir.join("summary.json");
    s.write_json(&path).unwrap();
    let back: RunSummary = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert!(same(&back, &s));
    std::fs::remove_dir_all(&dir).ok();

    let mut bad = s.clone();
    bad.rmse[3] = f64::NAN;
    assert!(matches!(bad.to_json(), Err(ReportError::Json(_))));
}

#[test]
fn non_finite_and_malformed_trajectories_give_typed_errors() {
    let p = swing_params();
    let fp = FigureParams::default();
    let dir = tmp_dir("bad");
    let mut r = zero_run(50, 0.01);
    r.x[17][5] = f64::NAN;
    let want = ReportError::NonFinite {
        field: "x",
        sample: 17,
        index: 5,
    };
    assert_eq!(Metrics::compute(&r, &p).unwrap_err(), want);
    assert_eq!(crane::report::csv_string(&r).unwrap_err(), want);
    assert_eq!(write_figures(&r, &dir, "bad", &fp).unwrap_err(), want);
    assert!(!dir.join("bad_states_a.svg").exists());

    let mut r = zero_run(50, 0.01);
    r.u[3][1] = f64::INFINITY;
    assert!(matches!(
        Metrics::compute(&r, &p),
        Err(ReportError::NonFinite {
            field: "u",
            sample: 3,
            index: 1
        })
    ));
    let mut r = zero_run(50, 0.01);
    r.x_hat[0][0] = f64::NEG_INFINITY;
    assert!(matches!(
        Metrics::compute(&r, &p),
        Err(ReportError::NonFinite { field: "x_hat", .. })
    ));
    let mut r = zero_run(50, 0.01);
    r.t[10] = r.t[9];
    assert_eq!(
        Metrics::compute(&r, &p).unwrap_err(),
        ReportError::TimeNotIncreasing { sample: 10 }
    );
    let mut r = zero_run(50, 0.01);
    r.x_d.pop();
    assert!(matches!(
        Metrics::compute(&r, &p),
        Err(ReportError::LengthMismatch {
            field: "x_d",
            expected: 50,
            found: 49
        })
    ));
    let r = zero_run(0, 0.01);
    assert_eq!(Metrics::compute(&r, &p).unwrap_err(), ReportError::Empty);
    let mut r = zero_run(5, 0.01);
    r.input_names.push("extra".into());
    assert!(matches!(
        write_csv(&r, &dir.join("x.csv")),
        Err(ReportError::NameCount { .. })
    ));

    let r = zero_run(5, 0.01);
    let bad_swing = MetricsParams {
        swing_indices: vec![8],
        ..MetricsParams::default()
    };
    assert_eq!(
        Metrics::compute(&r, &bad_swing).unwrap_err(),
        ReportError::IndexOutOfRange { index: 8, len: 8 }
    );
    let bad_frac = MetricsParams {
        settle: SettleParams {
            frac: f64::NAN,
            ..SettleParams::default()
        },
        ..MetricsParams::default()
    };
    assert!(matches!(
        Metrics::compute(&r, &bad_frac),
        Err(ReportError::BadParameter(_))
    ));
    let bad_floors = MetricsParams {
        settle: SettleParams {
            abs_tol_per_state: vec![1e-3; 3],
            ..SettleParams::default()
        },
        ..MetricsParams::default()
    };
    assert!(matches!(
        Metrics::compute(&r, &bad_floors),
        Err(ReportError::BadParameter(_))
    ));
    // An unwritable destination is an output error naming the path, not a panic.
    let file = dir.join("plain_file");
    std::fs::write(&file, "x").unwrap();
    assert!(matches!(
        write_figures(&r, &file, "f", &fp),
        Err(ReportError::Output(_))
    ));
    assert!(matches!(
        write_csv(&r, &file.join("sub.csv")),
        Err(ReportError::Io(_))
    ));
    let tiny = FigureParams {
        width: 10,
        ..FigureParams::default()
    };
    assert!(matches!(
        crane::report::inputs_svg(&r, &tiny),
        Err(ReportError::BadParameter(_))
    ));
    // Errors display as readable messages.
    assert!(want.to_string().contains("sample 17"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn generic_over_sizes() {
    // A 3-state, 1-input system: odd split of the states, one input panel.
    let n = 200;
    let r = Trajectory::<3, 1> {
        model: "toy".into(),
        test: "t".into(),
        state_names: vec![],
        input_names: vec![],
        t: (0..n).map(|k| k as f64 * 0.05).collect(),
        x: (0..n)
            .map(|k| [(-(k as f64) * 0.05).exp(), 0.0, 1.0])
            .collect(),
        x_hat: vec![[0.0, 0.0, 1.0]; n],
        x_d: vec![[0.0, 0.0, 1.0]; n],
        u: vec![[1.0]; n],
        ..Trajectory::default()
    };
    let m = Metrics::compute(&r, &MetricsParams::default()).unwrap();
    assert_eq!(m.max_abs_swing.len(), 0);
    assert!(m.settle_time[0].is_some());
    let dir = tmp_dir("generic");
    let paths = write_figures(&r, &dir, "toy", &FigureParams::default()).unwrap();
    let want = [6, 3, 1, 2]; // states x1-x2, x3; the input; e1, e3
    for (p, w) in paths.iter().zip(want) {
        let svg = std::fs::read_to_string(p).unwrap();
        assert_eq!(curves(&svg), w, "{}", p.display());
    }
    let a = std::fs::read_to_string(&paths[0]).unwrap();
    assert!(a.contains("x1: x1"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn progress_counts_items() {
    let mut p = Progress::hidden(3);
    assert_eq!((p.done(), p.total()), (0, 3));
    p.start("test1");
    assert_eq!(p.message(), "test1 running");
    p.finish("ok");
    p.start("test2");
    assert_eq!(p.message(), "test2 running");
    p.finish("ok");
    assert_eq!((p.done(), p.total()), (2, 3));
    assert_eq!(p.message(), "test2");
    p.start("test3");
    p.finish("ok");
    assert_eq!(p.done(), 3);
}

#[test]
fn study_report_from_trajectories_and_run_outputs() {
    let (mut six, ..) = stepped_run();
    six.test = "test6".into();
    let mut one = busy_run();
    one.test = "test1".into();
    let tests = vec![one.clone(), six.clone()];
    let sweep = [(0.0, &six), (30.0, &one)];
    let p = swing_params();
    let s = StudyReport::from_trajectories(&tests, "test5", "M", sweep, &p).unwrap();
    assert_eq!(s.model, "tower");
    assert_eq!(s.tests[0].0, "test1");
    assert_eq!(s.tests[1].1, Metrics::compute(&six, &p).unwrap());
    assert_eq!(s.sweep[1].0, 30.0);
    assert_eq!(s.sweep[1].1, Metrics::compute(&one, &p).unwrap());
    let md = s.markdown().unwrap();
    let row = md_row(&md, "Table 2.", "30 %");
    let got: f64 = row[1].parse().unwrap();
    assert!((got - s.sweep[1].1.rmse[0] * 1e3).abs() <= 5e-5);

    let mut renamed = six.clone();
    renamed.state_names[0] = "theta".into();
    let bad = StudyReport::from_trajectories(&[one.clone(), renamed], "test5", "M", [], &p);
    assert!(matches!(bad, Err(ReportError::Inconsistent(_))));
    let mut nan = six.clone();
    nan.x_d[3][2] = f64::NAN;
    let bad = StudyReport::from_trajectories(&tests, "test5", "M", [(0.0, &nan)], &p);
    assert!(matches!(
        bad,
        Err(ReportError::NonFinite { field: "x_d", .. })
    ));

    let dir = tmp_dir("outputs").join("results").join("tower");
    let paths = write_run_outputs(&one, &dir, "test1", &FigureParams::default()).unwrap();
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "test1.csv",
            "test1_states_a.svg",
            "test1_states_b.svg",
            "test1_inputs.svg",
            "test1_errors.svg"
        ]
    );
    assert!(paths.iter().all(|p| p.exists()));
    s.write_markdown(&dir.join("tables.md")).unwrap();
    assert_eq!(std::fs::read_to_string(dir.join("tables.md")).unwrap(), md);
    std::fs::remove_dir_all(dir.parent().unwrap().parent().unwrap()).ok();
}
