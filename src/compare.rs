//! `crane compare`: every control law on every test of a study, on the same plant, noise and
//! filter, so that the paper's law is compared honestly with its baselines: the tables of
//! `compare.md`, the computation times of `compare_timing.md`, and per test the figure of
//! settle time against effort (the figure of the coordinates and the replay page are in
//! [`crate::report`]).

use crate::error::{clause, failed, input, Error};
use crate::report::{Metrics, Progress};
use crate::run::{
    describe, divergence_message, load_study, metrics, run, settings, ModelRef, RunOptions,
};
use crate::study::{Law, RunSettings, Study};
use crane_runtime::model::CraneModel;
use crane_runtime::simulate::Trajectory;
use nalgebra::SVector;
use plotters::prelude::*;
use std::fmt::Write as _;

/// One law's run of one test.
#[derive(Clone, Debug, PartialEq)]
pub struct LawRun {
    /// The law.
    pub law: Law,
    /// What happened: metrics and the curves to overlay, or why the run could not be made.
    pub outcome: Result<LawResult, String>,
}

/// The measured outcome of one run.
#[derive(Clone, Debug, PartialEq)]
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
    /// Integral of `|u - u_eq(x_d)|^2 dt`: the effort beyond the input that holds the
    /// setpoint (a hoist holding its load, or a slope, spends no energy here).
    pub excess_energy: f64,
    /// Samples at which an input was beyond the study's limits (only a law without limits
    /// can have any).
    pub limit_violations: usize,
    /// The law runs without input limits (the paper's bare law).
    pub unlimited: bool,
    /// The controller's computation time per control period, as the loop measured it.
    pub control_time: Option<TimeQuantiles>,
    /// The same test with the law's input weight `r` scaled (one point per factor of
    /// [`EFFORT_FACTORS`], the factor 1 being this run).
    pub sweep: Vec<EffortPoint>,
}

/// The factors of `r` of the effort sweep: laws compared at equal effort.
pub const EFFORT_FACTORS: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];

/// One run of the effort sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EffortPoint {
    /// The factor of `r`.
    pub factor: f64,
    /// [`LawResult::excess_energy`] of the run.
    pub excess_energy: f64,
    /// Its convergence time, `None` if it never settled or diverged.
    pub settle: Option<f64>,
}

/// Median, 99th percentile and maximum of a run's per-period computation times, seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeQuantiles {
    /// Median.
    pub median: f64,
    /// 99th percentile (nearest rank).
    pub p99: f64,
    /// Maximum.
    pub max: f64,
}

impl TimeQuantiles {
    /// Of `times` (`None` when empty or when no clock was read: all zero).
    pub fn of(times: &[f64]) -> Option<Self> {
        let mut v: Vec<f64> = times.iter().copied().filter(|t| t.is_finite()).collect();
        if v.is_empty() || v.iter().all(|t| *t == 0.0) {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let rank = |q: f64| v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Some(TimeQuantiles {
            median: rank(0.5),
            p99: rank(0.99),
            max: v[v.len() - 1],
        })
    }
}

/// What the loop measured of a run beyond its metrics.
#[derive(Clone, Debug, Default)]
pub struct RunEffort {
    /// [`LawResult::excess_energy`].
    pub excess_energy: f64,
    /// [`LawResult::limit_violations`].
    pub limit_violations: usize,
    /// [`LawResult::unlimited`].
    pub unlimited: bool,
    /// The controller's time per period, seconds.
    pub control_time: Vec<f64>,
}

impl LawResult {
    /// From a run's metrics and why it diverged, if it did.
    pub fn new<const NX: usize, const NU: usize>(
        m: &Metrics<NX, NU>,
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
            excess_energy: 0.0,
            limit_violations: 0,
            unlimited: false,
            control_time: None,
            sweep: Vec::new(),
        }
    }

    /// With what the loop measured around the law.
    pub fn with_effort(mut self, effort: RunEffort) -> Self {
        self.excess_energy = effort.excess_energy;
        self.limit_violations = effort.limit_violations;
        self.unlimited = effort.unlimited;
        self.control_time = TimeQuantiles::of(&effort.control_time);
        self
    }
}

/// What `crane compare` reports: the markdown it wrote, and how many of its runs (every law on
/// every test, the effort sweep aside) finished without diverging.
#[derive(Clone, Debug)]
pub struct CompareReport {
    /// The report (`compare.md`).
    pub text: String,
    /// Runs of a law on a test.
    pub runs: usize,
    /// Those that were made and did not diverge.
    pub completed: usize,
}

impl CompareReport {
    /// The report of `tests`, whose markdown is `text`.
    pub fn new(text: String, tests: &[TestComparison]) -> Self {
        let all = tests.iter().flat_map(|t| &t.runs);
        let completed = all
            .clone()
            .filter(|r| matches!(&r.outcome, Ok(l) if l.diverged.is_none()))
            .count();
        Self {
            text,
            runs: all.count(),
            completed,
        }
    }
}

/// The comparison of one test.
#[derive(Clone, Debug, PartialEq)]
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

/// The markdown report (byte-reproducible: no computation times, see [`timing_markdown`]).
pub fn markdown(model: &str, header: &str, tests: &[TestComparison]) -> String {
    let laws: Vec<Law> = tests
        .first()
        .map(|t| t.runs.iter().map(|r| r.law).collect())
        .unwrap_or_default();
    let mut s = format!(
        "# {model}: control laws compared\n\n\
         Every law runs every test of the study on the same plant, with the same noise (seed), \
         the same H-infinity Kalman filter, the same Q, r and the same input limits (but \
         `paper`, the bare law, which has none); laws: {}.\n\n## Settings (of the study's own law)\n\n{header}\n",
        laws.iter()
            .map(|l| format!("`{}` ({})", l.name(), l.description()))
            .collect::<Vec<_>>()
            .join("; ")
    );
    s.push_str(
        "Columns: worst convergence time over the coordinates (s; `never` if one did not \
         settle in its band), RMS of the position errors over the run, peak swing (rad), peak |u|, \
         control energy beyond the input that holds the setpoint (integral of \
         |u - u_eq(x_d)|^2 dt), samples with an input beyond the study's limits, and whether the \
         run diverged. The law's own counts (Riccati failures, raised rho, stale gains, NMPC \
         failures) follow each table; the computation time per period is in \
         `compare_timing.md`, apart, so that this file is the same for the same run.\n\n",
    );
    for t in tests {
        let _ = writeln!(s, "## {}: {}\n", t.test, t.description);
        s.push_str("| law | settle (s) | position RMSE | peak swing | peak input | energy beyond holding | beyond limits | diverged |\n");
        s.push_str("|---|---|---|---|---|---|---|---|\n");
        let mut counts = Vec::new();
        for r in &t.runs {
            let name = r.law.name();
            match &r.outcome {
                Ok(m) => {
                    let label = if m.unlimited {
                        format!("{name} (unlimited)")
                    } else {
                        name.to_string()
                    };
                    let _ = writeln!(
                        s,
                        "| {label} | {} | {:.4e} | {:.4} | {:.3} | {:.4e} | {} | {} |",
                        fmt_opt(m.settle),
                        m.position_rmse,
                        m.peak_swing,
                        m.peak_input,
                        m.excess_energy,
                        m.limit_violations,
                        m.diverged.as_deref().unwrap_or("no"),
                    );
                    if m.failed_solves.is_some() || m.backed_off.is_some() || m.stale.is_some() {
                        counts.push(format!(
                            "`{name}`: {} failed Riccati solves, {} steps at a raised rho, {} with a stale gain",
                            fmt_count(m.failed_solves),
                            fmt_count(m.backed_off),
                            fmt_count(m.stale)
                        ));
                    }
                }
                Err(e) => {
                    let _ = writeln!(s, "| {name} | failed: {e} | | | | | | |");
                }
            }
        }
        s.push('\n');
        if !counts.is_empty() {
            let _ = writeln!(s, "{}.\n", counts.join("; "));
        }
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
        let swept: Vec<&LawRun> = t
            .runs
            .iter()
            .filter(|r| r.outcome.as_ref().is_ok_and(|m| !m.sweep.is_empty()))
            .collect();
        if !swept.is_empty() {
            let _ = writeln!(
                s,
                "At equal effort (`r` times {}): settle time (s) / energy beyond holding\n",
                EFFORT_FACTORS
                    .iter()
                    .map(|f| f.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            let _ = writeln!(
                s,
                "| law | {} |",
                EFFORT_FACTORS
                    .iter()
                    .map(|f| format!("r x {f}"))
                    .collect::<Vec<_>>()
                    .join(" | ")
            );
            let _ = writeln!(s, "|---|{}", "---|".repeat(EFFORT_FACTORS.len()));
            for r in swept {
                let m = r.outcome.as_ref().expect("filtered");
                let cells: Vec<String> = m
                    .sweep
                    .iter()
                    .map(|p| format!("{} / {:.3e}", fmt_opt(p.settle), p.excess_energy))
                    .collect();
                let _ = writeln!(s, "| {} | {} |", r.law.name(), cells.join(" | "));
            }
            s.push('\n');
        }
    }
    s
}

/// `compare_timing.md`: the controller's computation time per control period of every run,
/// as measured around each call by the loop (median, 99th percentile, max, microseconds). It
/// differs from run to run and machine to machine, so it is kept out of `compare.md`.
pub fn timing_markdown(model: &str, tests: &[TestComparison]) -> String {
    let mut s = format!(
        "# {model}: computation time per control period\n\n\
         The controller's step (linearization, solve, gain or QP) as the closed loop timed it \
         around each call, in microseconds, on this machine in this run (the runs of the \
         effort sweep are not timed: they run in parallel).\n\n"
    );
    for t in tests {
        let _ = writeln!(s, "## {}\n", t.test);
        s.push_str("| law | median (us) | 99th percentile (us) | max (us) |\n|---|---|---|---|\n");
        for r in &t.runs {
            match r.outcome.as_ref().ok().and_then(|m| m.control_time) {
                Some(q) => {
                    let _ = writeln!(
                        s,
                        "| {} | {:.1} | {:.1} | {:.1} |",
                        r.law.name(),
                        1e6 * q.median,
                        1e6 * q.p99,
                        1e6 * q.max
                    );
                }
                None => {
                    let _ = writeln!(s, "| {} | - | - | - |", r.law.name());
                }
            }
        }
        s.push('\n');
    }
    s
}

/// One figure per test: settle time against the energy beyond holding, each law swept over
/// its input weight ([`EFFORT_FACTORS`]); a run that never settled is drawn at the top edge
/// with an open marker.
pub fn effort_svg(t: &TestComparison) -> Result<String, String> {
    let runs: Vec<(Law, &Vec<EffortPoint>)> = t
        .runs
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok().map(|m| (r.law, &m.sweep)))
        .filter(|(_, s)| !s.is_empty())
        .collect();
    let settled = runs
        .iter()
        .flat_map(|(_, s)| s.iter().filter_map(|p| p.settle))
        .fold(0.0, f64::max);
    let y_top = if settled > 0.0 { 1.15 * settled } else { 1.0 };
    let energies: Vec<f64> = runs
        .iter()
        .flat_map(|(_, s)| s.iter().map(|p| p.excess_energy))
        .filter(|e| e.is_finite() && *e > 0.0)
        .collect();
    let lo = energies.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = energies.iter().copied().fold(0.0, f64::max);
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo / 1.3, hi * 1.3)
    } else {
        (1e-3, 1.0)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{}: settle time against effort (r x 0.25 ... 4)", t.test),
                ("sans-serif", 17),
            )
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(56)
            .build_cartesian_2d((lo..hi).log_scale(), 0.0..y_top)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("energy beyond holding, integral of |u - u_eq|^2 dt")
            .y_desc("settle time (s)")
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, (law, sweep)) in runs.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let pts: Vec<(f64, f64)> = sweep
                .iter()
                .filter(|p| p.excess_energy.is_finite() && p.excess_energy > 0.0)
                .map(|p| (p.excess_energy.clamp(lo, hi), p.settle.unwrap_or(y_top)))
                .collect();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(law.name())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            chart
                .draw_series(
                    sweep
                        .iter()
                        .filter(|p| p.excess_energy.is_finite() && p.excess_energy > 0.0)
                        .map(|p| {
                            let at = (p.excess_energy.clamp(lo, hi), p.settle.unwrap_or(y_top));
                            if p.settle.is_some() {
                                Circle::new(at, 4, color.filled())
                            } else {
                                Circle::new(at, 5, color.stroke_width(2))
                            }
                        }),
                )
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

const COLORS: [RGBColor; 6] = [
    RGBColor(200, 30, 30),
    RGBColor(30, 60, 200),
    RGBColor(30, 150, 60),
    RGBColor(150, 100, 0),
    RGBColor(130, 40, 170),
    RGBColor(20, 150, 160),
];

/// Every law on every test, run: what `crane compare` writes.
#[derive(Clone, Debug)]
pub struct Comparison<P, const NX: usize, const NU: usize> {
    /// The settings behind the runs (of the study's own law), as text.
    pub header: String,
    /// Per test, every law's outcome.
    pub tests: Vec<TestComparison>,
    /// Every run that finished, with its plant (the figures and replays draw them).
    pub runs: Vec<ComparedRun<P, NX, NU>>,
    /// The effort sweep was run.
    pub sweep: bool,
}

/// One finished run of a law on a test.
#[derive(Clone, Debug)]
pub struct ComparedRun<P, const NX: usize, const NU: usize> {
    /// The test, 0-based.
    pub test: usize,
    /// The plant's parameters.
    pub plant: P,
    /// The law.
    pub law: Law,
    /// The run.
    pub trajectory: Trajectory<NX, NU>,
}

/// One run of a comparison: a law on a test, with the law's input weight `r` scaled by
/// `factor` (1 for the tables, the other [`EFFORT_FACTORS`] for the effort sweep).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompareJob {
    /// The test, 0-based.
    pub test: usize,
    /// The law.
    pub law: Law,
    /// The factor of `r`.
    pub factor: f64,
}

/// What a comparison runs: the settings header, the tests and laws, and the factors of the
/// effort sweep. [`compare()`] runs its [`ComparePlan::jobs`] with [`Comparer::run`] and
/// puts the outcomes together with [`ComparePlan::assemble`]; a front end that runs the
/// jobs elsewhere (the Python package's executors) does the same.
#[derive(Clone, Debug, PartialEq)]
pub struct ComparePlan {
    /// The settings behind the runs (of the study's own law), as text.
    pub header: String,
    /// Every test: `(name, description)`.
    pub tests: Vec<(String, String)>,
    /// The laws, in the order of the tables.
    pub laws: Vec<Law>,
    /// The factors of `r` of the effort sweep other than 1 (empty without the sweep).
    pub factors: Vec<f64>,
}

impl ComparePlan {
    /// The effort sweep is run.
    pub fn sweep(&self) -> bool {
        !self.factors.is_empty()
    }

    /// Every run: every (test, law) at the factor 1, test by test in the order of the laws,
    /// then (with the sweep) every (test, law, factor) of the sweep in the same order.
    pub fn jobs(&self) -> Vec<CompareJob> {
        let tests = 0..self.tests.len();
        let base = tests.clone().flat_map(|test| {
            self.laws.iter().map(move |&law| CompareJob {
                test,
                law,
                factor: 1.0,
            })
        });
        let swept = tests.flat_map(|test| {
            self.laws.iter().flat_map(move |&law| {
                self.factors
                    .iter()
                    .map(move |&factor| CompareJob { test, law, factor })
            })
        });
        base.chain(swept).collect()
    }

    /// Every test's comparison from the outcome of every job of [`ComparePlan::jobs`], in
    /// any order (each exactly once). A run of the sweep that could not be made leaves its
    /// point out of its law's sweep.
    pub fn assemble(
        &self,
        outcomes: Vec<(CompareJob, Result<LawResult, String>)>,
    ) -> Result<Vec<TestComparison>, Error> {
        let jobs = self.jobs();
        let mut slots: Vec<Option<Result<LawResult, String>>> = vec![None; jobs.len()];
        for (job, outcome) in outcomes {
            let name = |j: &CompareJob| {
                let test = self.tests.get(j.test).map_or("?", |t| t.0.as_str());
                format!(
                    "law `{}` on test {} ({test}) with r x {}",
                    j.law.name(),
                    j.test + 1,
                    j.factor
                )
            };
            let at = jobs.iter().position(|j| *j == job).ok_or_else(|| {
                input(format!(
                    "invalid comparison runs: the {} is not a run of this comparison.",
                    name(&job)
                ))
            })?;
            if slots[at].is_some() {
                return Err(input(format!(
                    "invalid comparison runs: the {} is given twice.",
                    name(&job)
                )));
            }
            slots[at] = Some(outcome);
        }
        if let Some(at) = slots.iter().position(Option::is_none) {
            let missing = slots.iter().filter(|s| s.is_none()).count();
            let j = &jobs[at];
            return Err(input(format!(
                "invalid comparison runs: {missing} of the {} runs are missing, the first the law `{}` on test {} with r x {}.",
                jobs.len(),
                j.law.name(),
                j.test + 1,
                j.factor
            )));
        }
        let mut outcomes = slots.into_iter().flatten();
        let mut tests: Vec<TestComparison> = self
            .tests
            .iter()
            .map(|(test, description)| TestComparison {
                test: test.clone(),
                description: description.clone(),
                runs: self
                    .laws
                    .iter()
                    .map(|&law| LawRun {
                        law,
                        outcome: outcomes.next().expect("one outcome per job"),
                    })
                    .collect(),
            })
            .collect();
        if self.sweep() {
            for t in &mut tests {
                for run in &mut t.runs {
                    let swept: Vec<Option<EffortPoint>> = self
                        .factors
                        .iter()
                        .map(|&f| {
                            let outcome = outcomes.next().expect("one outcome per job");
                            outcome.ok().map(|r| r.effort_point(f))
                        })
                        .collect();
                    if let Ok(m) = &mut run.outcome {
                        let mut sweep: Vec<EffortPoint> = swept.into_iter().flatten().collect();
                        sweep.push(m.effort_point(1.0));
                        sweep.sort_by(|a, b| a.factor.total_cmp(&b.factor));
                        m.sweep = sweep;
                    }
                }
            }
        }
        Ok(tests)
    }
}

impl LawResult {
    /// The point of the effort sweep of this run, made with `r` times `factor`: its energy
    /// beyond holding and its convergence time (`None` if it diverged).
    pub fn effort_point(&self, factor: f64) -> EffortPoint {
        EffortPoint {
            factor,
            excess_energy: self.excess_energy,
            settle: if self.diverged.is_none() {
                self.settle
            } else {
                None
            },
        }
    }
}

/// The runs of a comparison: the study in force loaded once and the limits every law is held
/// to. A run is a pure function of the options and
/// its [`CompareJob`], so runs made anywhere, in any order, give the same comparison.
pub struct Comparer<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    key: &'static str,
    study: Study<NQ, NX, NU, NY>,
    options: RunOptions,
    limits: [Option<(f64, f64)>; NU],
    plan: ComparePlan,
    model: std::marker::PhantomData<fn() -> M>,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    Comparer<M, NQ, NX, NU, NY>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// Loads the study in force and resolves what every run shares; with `sweep`, the plan
    /// holds the effort sweep.
    pub fn new(model: &ModelRef, options: &RunOptions, sweep: bool) -> Result<Self, Error> {
        let study = load_study::<M, NQ, NX, NU, NY>(model, options)?;
        let own = settings::<M, NQ, NX, NU, NY>(&study, options)?;
        let header = describe::<M, NQ, NX, NU, NY>(&study, &own);
        // Every law is held to the study's limits (the section's, as the study's own law
        // reads them); `paper` has none and is marked.
        let mut common = options.clone();
        common.controller.law = Some(Law::LqrStep.name().to_string());
        let common = settings::<M, NQ, NX, NU, NY>(&study, &common)?.controller;
        let limits = common
            .limits::<M, NQ>()
            .map_err(|e| input(format!("the study's controller section: {}.", clause(e))))?;
        let plan = ComparePlan {
            header,
            tests: study
                .scenarios
                .iter()
                .map(|s| (s.name.clone(), s.description.clone()))
                .collect(),
            laws: Law::ALL.to_vec(),
            factors: if sweep {
                EFFORT_FACTORS.into_iter().filter(|f| *f != 1.0).collect()
            } else {
                Vec::new()
            },
        };
        Ok(Comparer {
            key: model.key,
            study,
            options: options.clone(),
            limits,
            plan,
            model: std::marker::PhantomData,
        })
    }

    /// What the comparison runs.
    pub fn plan(&self) -> &ComparePlan {
        &self.plan
    }

    /// Whether `job` is a run of this study: its test exists and its factor of `r` is a
    /// positive number.
    pub fn check(&self, job: &CompareJob) -> Result<(), Error> {
        let tests = self.study.scenarios.len();
        if job.test >= tests {
            return Err(input(format!(
                "a comparison's test must be 1 to {tests} for model `{}`, got {}.",
                self.key,
                job.test + 1
            )));
        }
        if !(job.factor.is_finite() && job.factor > 0.0) {
            return Err(input(format!(
                "a comparison's factor of r must be a positive number, got {}.",
                job.factor
            )));
        }
        Ok(())
    }

    /// One run: its metrics, with what the loop measured around the law (for the factor 1,
    /// the tables and `compare_timing.md`; for the others, a point of the sweep).
    pub fn run(&self, job: CompareJob) -> Result<LawResult, Error> {
        self.run_kept(job).map(|(result, _)| result)
    }

    /// [`Comparer::run`], with the run itself for the figures and replays.
    fn run_kept(
        &self,
        job: CompareJob,
    ) -> Result<(LawResult, ComparedRun<M::Params, NX, NU>), Error> {
        self.check(&job)?;
        let mut opts = self.options.clone();
        opts.controller.law = Some(job.law.name().to_string());
        let mut resolved = settings::<M, NQ, NX, NU, NY>(&self.study, &opts)?;
        if job.factor != 1.0 {
            // The law's own input weight (a `by_law` entry may give it one) times the factor.
            let r = resolved.controller.weights().1;
            opts.controller.set_r_for(job.law.name(), r * job.factor);
            resolved = settings::<M, NQ, NX, NU, NY>(&self.study, &opts)?;
        }
        let settings = resolved;
        let traj = run::<M, NQ, NX, NU, NY>(self.key, &self.study, job.test + 1, &settings)?;
        let effort = effort::<M, NQ, NX, NU, NY>(&settings, &traj, &self.limits)?;
        let m = metrics::<M, NQ, NX, NU>(&traj)?;
        let diverged = traj
            .divergence
            .as_ref()
            .map(|d| divergence_message(M::info(), d));
        let result = LawResult::new(&m, diverged).with_effort(effort);
        Ok((
            result,
            ComparedRun {
                test: job.test,
                plant: settings.plant,
                law: job.law,
                trajectory: traj,
            },
        ))
    }
}

/// Runs every law on every test of the study in force (and, with `sweep`, every law again
/// with its `r` scaled by [`EFFORT_FACTORS`], in parallel). Every law is held to the study's
/// limits (the section's, as the study's own law reads them); `paper` has none and is marked.
pub fn compare<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    model: &ModelRef,
    options: &RunOptions,
    sweep: bool,
    progress: &mut Progress,
) -> Result<Comparison<M::Params, NX, NU>, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let c = Comparer::<M, NQ, NX, NU, NY>::new(model, options, sweep)?;
    let plan = c.plan();
    let jobs = plan.jobs();
    let (base, swept) = jobs.split_at(plan.tests.len() * plan.laws.len());
    let mut outcomes = Vec::with_capacity(jobs.len());
    let mut kept = Vec::new();
    for &job in base {
        progress.start(&format!(
            "{} {} {}",
            model.key,
            plan.tests[job.test].0,
            job.law.name()
        ));
        let outcome = c.run_kept(job).map(|(result, run)| {
            kept.push(run);
            result
        });
        let note = match &outcome {
            Ok(r) if r.diverged.is_some() => "diverged".to_string(),
            Ok(r) => r
                .settle
                .map_or("did not settle".into(), |t| format!("settled in {t:.1} s")),
            Err(_) => "failed".into(),
        };
        progress.finish(&note);
        outcomes.push((job, outcome.map_err(|e| e.to_string())));
    }
    if !swept.is_empty() {
        // Every (test, law, factor) but the factor 1, in parallel; each run is a pure
        // function of its job, so the order of the threads does not matter.
        progress.start(&format!(
            "{}: {} runs of the effort sweep (r x 0.25 ... 4)",
            model.key,
            swept.len()
        ));
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        let points = crate::montecarlo::run_parallel(swept.len(), threads, |k| {
            c.run(swept[k]).map_err(|e| e.to_string())
        })?;
        progress.finish("done");
        outcomes.extend(swept.iter().copied().zip(points));
    }
    let tests = plan.assemble(outcomes)?;
    Ok(Comparison {
        header: plan.header.clone(),
        tests,
        runs: kept,
        sweep: plan.sweep(),
    })
}

/// The effort of a run beyond holding the setpoint, and its samples beyond `limits`.
pub fn effort<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    settings: &RunSettings<M::Params, NX, NU, NY>,
    traj: &Trajectory<NX, NU>,
    limits: &[Option<(f64, f64)>; NU],
) -> Result<RunEffort, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut energy = 0.0;
    let mut violations = 0;
    let mut held: Option<([f64; NX], SVector<f64, NU>)> = None;
    for k in 0..traj.t.len() {
        let x_d = traj.x_d[k];
        let u_eq = match held {
            Some((at, u)) if at == x_d => u,
            _ => {
                let u = crane_runtime::control::equilibrium_input::<M, NQ, NX, NU>(
                    &settings.model,
                    &SVector::from(x_d),
                )
                .map_err(|e| {
                    failed(format!(
                        "no input holds the setpoint at t = {:.2} s: {}.",
                        traj.t[k],
                        clause(e)
                    ))
                })?;
                held = Some((x_d, u));
                u
            }
        };
        let u = SVector::<f64, NU>::from(traj.u[k]);
        if k + 1 < traj.t.len() {
            energy += (u - u_eq).norm_squared() * (traj.t[k + 1] - traj.t[k]);
        }
        let beyond = u.iter().zip(limits).any(|(v, l)| match l {
            Some((lo, hi)) => {
                *v < lo - 1e-9 * lo.abs().max(1.0) || *v > hi + 1e-9 * hi.abs().max(1.0)
            }
            None => false,
        });
        violations += usize::from(beyond);
    }
    let unlimited = settings
        .controller
        .limits::<M, NQ>()
        .map(|l| {
            l.iter()
                .all(|b| b.is_none_or(|(lo, hi)| lo.is_infinite() && hi.is_infinite()))
        })
        .unwrap_or(false);
    Ok(RunEffort {
        excess_energy: energy,
        limit_violations: violations,
        unlimited,
        control_time: traj.control_time.clone(),
    })
}
