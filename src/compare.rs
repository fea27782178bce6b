//! `crane compare`: every control law on every test of a study, on the same plant, noise and
//! filter, so that the paper's law is compared honestly with its baselines. Writes
//! `compare.md` (one table per test) and one overlay figure per test (one curve per law).

use crate::report::Metrics;
use crate::study::Law;
use plotters::prelude::*;
use std::fmt::Write as _;

/// One law's run of one test.
#[derive(Clone, Debug)]
pub struct LawRun {
    /// The law.
    pub law: Law,
    /// What happened: metrics and the curves to overlay, or why the run could not be made.
    pub outcome: Result<LawResult, String>,
}

/// The measured outcome of one run.
#[derive(Clone, Debug)]
pub struct LawResult {
    /// Worst convergence time over the coordinates, `None` if one never settled.
    pub settle: Option<f64>,
    /// Root mean square of the position errors (all coordinates), over the run.
    pub position_rmse: f64,
    /// Peak swing (largest `|x_i|` over the unactuated coordinates).
    pub peak_swing: f64,
    /// Peak `|u_j|` over the inputs.
    pub peak_input: f64,
    /// Integral of `u'u dt`.
    pub control_energy: f64,
    /// Riccati solves that failed at the configured `rho` (the law's `riccati_failures`;
    /// `None` for a law that does not count them).
    pub failed_solves: Option<usize>,
    /// Steps solved at a raised `rho` (`rho_backoff_steps`).
    pub backed_off: Option<usize>,
    /// Steps with a stale gain (`stale_gain_steps`).
    pub stale: Option<usize>,
    /// Why and when the run diverged, if it did.
    pub diverged: Option<String>,
    /// `(t, |position error|_inf)` for the overlay.
    pub error_curve: Vec<(f64, f64)>,
    /// `(t, peak |swing|)` for the overlay.
    pub swing_curve: Vec<(f64, f64)>,
}

impl LawResult {
    /// From a run's metrics and samples; `swing` are the state indices of the swing angles.
    pub fn new<const NX: usize, const NU: usize>(
        m: &Metrics<NX, NU>,
        t: &[f64],
        e: impl Fn(usize) -> [f64; NX],
        x: impl Fn(usize) -> [f64; NX],
        diverged: Option<String>,
    ) -> Self {
        let positions: Vec<usize> = (0..NX).step_by(2).collect();
        let settle = m.convergence_time();
        let position_rmse = (positions
            .iter()
            .map(|&i| m.rmse[i] * m.rmse[i])
            .sum::<f64>()
            / positions.len().max(1) as f64)
            .sqrt();
        let stride = (t.len() / 1500).max(1);
        let error_curve = (0..t.len())
            .step_by(stride)
            .map(|k| {
                let ek = e(k);
                (
                    t[k],
                    positions.iter().map(|&i| ek[i].abs()).fold(0.0, f64::max),
                )
            })
            .collect();
        let swing_curve = (0..t.len())
            .step_by(stride)
            .map(|k| {
                let xk = x(k);
                (
                    t[k],
                    m.swing_indices
                        .iter()
                        .map(|&i| xk[i].abs())
                        .fold(0.0, f64::max),
                )
            })
            .collect();
        LawResult {
            settle,
            position_rmse,
            peak_swing: m.max_abs_swing.iter().copied().fold(0.0, f64::max),
            peak_input: m.max_abs_input.iter().copied().fold(0.0, f64::max),
            control_energy: m.control_energy,
            failed_solves: m.law_stats.count("riccati_failures"),
            backed_off: m.law_stats.count("rho_backoff_steps"),
            stale: m.law_stats.count("stale_gain_steps"),
            diverged,
            error_curve,
            swing_curve,
        }
    }
}

/// The comparison of one test.
#[derive(Clone, Debug)]
pub struct TestComparison {
    /// Test name.
    pub test: String,
    /// Its description.
    pub description: String,
    /// One run per law.
    pub runs: Vec<LawRun>,
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("never".into(), |v| format!("{v:.2}"))
}

/// A count the law keeps, or `-` for a law without it.
fn fmt_count(v: Option<usize>) -> String {
    v.map_or("-".into(), |v| v.to_string())
}

/// The markdown report.
pub fn markdown(model: &str, header: &str, tests: &[TestComparison]) -> String {
    let mut s = format!(
        "# {model}: control laws compared\n\n\
         Every law runs every test of the study on the same plant, with the same noise (seed), \
         the same H-infinity Kalman filter and the same Q, r; laws: {}.\n\n## Settings (of the study's own law)\n\n{header}\n",
        Law::ALL
            .iter()
            .map(|l| format!("`{}` ({})", l.name(), l.description()))
            .collect::<Vec<_>>()
            .join("; ")
    );
    s.push_str(
        "Columns: worst convergence time over the coordinates (s; `never` if one did not \
         settle in its band), RMS of the position errors over the run, peak swing (rad), peak |u|, \
         control energy (integral of u'u dt), Riccati solves that failed at the configured rho, \
         steps solved at a raised rho, steps with a stale gain, and whether the run diverged.\n\n",
    );
    for t in tests {
        let _ = writeln!(s, "## {}: {}\n", t.test, t.description);
        s.push_str("| law | settle (s) | position RMSE | peak swing | peak input | control energy | failed solves | raised rho | stale gain | diverged |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
        for r in &t.runs {
            match &r.outcome {
                Ok(m) => {
                    let _ = writeln!(
                        s,
                        "| {} | {} | {:.4e} | {:.4} | {:.3} | {:.4e} | {} | {} | {} | {} |",
                        r.law.name(),
                        fmt_opt(m.settle),
                        m.position_rmse,
                        m.peak_swing,
                        m.peak_input,
                        m.control_energy,
                        fmt_count(m.failed_solves),
                        fmt_count(m.backed_off),
                        fmt_count(m.stale),
                        m.diverged.as_deref().unwrap_or("no"),
                    );
                }
                Err(e) => {
                    let _ = writeln!(s, "| {} | failed: {e} | | | | | | | | |", r.law.name());
                }
            }
        }
        s.push('\n');
        let best = t
            .runs
            .iter()
            .filter_map(|r| match &r.outcome {
                Ok(m) if m.diverged.is_none() => m.settle.map(|v| (r.law, v)),
                _ => None,
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((law, v)) = best {
            let _ = writeln!(s, "Fastest to settle: `{}` ({v:.2} s).\n", law.name());
        }
    }
    s
}

const COLORS: [RGBColor; 4] = [
    RGBColor(200, 30, 30),
    RGBColor(30, 60, 200),
    RGBColor(30, 150, 60),
    RGBColor(150, 100, 0),
];

/// Picks one curve of a run.
type CurveOf = fn(&LawResult) -> &Vec<(f64, f64)>;

/// One overlay figure (SVG text): position error and swing over time, one curve per law.
pub fn overlay_svg(t: &TestComparison) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let panels = root.split_evenly((2, 1));
        let series: [(&str, CurveOf); 2] = [
            ("max |position error|", |m| &m.error_curve),
            ("max |swing angle|", |m| &m.swing_curve),
        ];
        for (panel, (label, curve)) in panels.iter().zip(series) {
            let runs: Vec<(Law, &Vec<(f64, f64)>)> = t
                .runs
                .iter()
                .filter_map(|r| r.outcome.as_ref().ok().map(|m| (r.law, curve(m))))
                .collect();
            let t_max = runs
                .iter()
                .flat_map(|(_, c)| c.iter().map(|p| p.0))
                .fold(0.0, f64::max)
                .max(1e-3);
            let y_max = runs
                .iter()
                .flat_map(|(_, c)| c.iter().map(|p| p.1))
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max)
                .max(1e-6);
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{}: {label}", t.test), ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(60)
                .build_cartesian_2d(0.0..t_max, 0.0..(1.05 * y_max))
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(label)
                .draw()
                .map_err(|e| e.to_string())?;
            for (i, (law, c)) in runs.iter().enumerate() {
                let color = COLORS[i % COLORS.len()];
                chart
                    .draw_series(LineSeries::new(
                        c.iter().copied().filter(|p| p.1.is_finite()),
                        color,
                    ))
                    .map_err(|e| e.to_string())?
                    .label(law.name())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
