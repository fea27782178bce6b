//! `crane basin`: the region of attraction of each control law, by sampling.
//!
//! The paper claims global stability and convergence for its law (unlike NMPC). A claim of
//! that kind is tested by starting the closed loop far from the setpoint: every sample draws
//! an initial state uniformly over a box built from the model file's declared ranges, and
//! every law is run from it on the same plant, noise and filter towards the setpoint of one
//! study test. The share of starts from which a law converges (every coordinate settled, no
//! divergence) estimates the size of its basin within the box.
//!
//! The box, scaled by `scale` (1 = the whole declared ranges), each entry uniform in it:
//! - every coordinate over its declared range, shrunk about the range's centre;
//! - the rate of every coordinate no input drives (the swing) in `+-scale * omega * w / 2`,
//!   `w` the coordinate's range width and `omega` the slowest pendulum frequency at the
//!   setpoint: the peak rate of an oscillation over the half-range;
//! - the driven coordinates at rest: how fast a drive can be moving is the actuator's
//!   business, not the law's (a slew at `omega * pi` rad/s is beyond any drive's limits).
//!
//! A sample depends on its index and the seed only, so the result is the same on any number
//! of threads, and a law added later meets the same starts.

use std::fmt::Write as _;
use std::ops::Range;

use crate::error::{failed, Error};
use crate::montecarlo::run_parallel;
use crate::run::{load_study, metrics, params, run, settings, verdict, ModelRef, RunOptions};
use crate::study::Law;
use crane_runtime::model::{CraneModel, ModelInfo};
use plotters::prelude::*;
use serde::Serialize;

/// How the starts are drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BasinBox {
    /// Fraction of the declared ranges, in `(0, 1]`.
    pub scale: f64,
    /// The slowest pendulum frequency at the setpoint, rad/s.
    pub omega: f64,
    /// Seed of the draws.
    pub seed: u64,
}

/// The initial state of sample `index` (interleaved `[q1, q1', ...]`, `nx` entries).
pub fn draw_start(info: &ModelInfo, nx: usize, bbox: &BasinBox, index: usize) -> Vec<f64> {
    let mut rng = crane_runtime::random::SplitMix64(
        bbox.seed ^ (index as u64 ^ 0x000B_451A).wrapping_mul(0x9E37_79B9_7F4A_7C15),
    );
    let mut x = vec![0.0; nx];
    for (i, c) in info.coordinates.iter().enumerate() {
        let (lo, hi) = c.range;
        let centre = 0.5 * (lo + hi);
        let half = 0.5 * (hi - lo) * bbox.scale;
        if 2 * i < nx {
            x[2 * i] = centre + half * rng.range(-1.0, 1.0);
        }
        let driven = info.inputs.iter().any(|u| u.drives == i);
        let rate = bbox.omega * half * rng.range(-1.0, 1.0);
        if 2 * i + 1 < nx && !driven {
            x[2 * i + 1] = rate;
        }
    }
    x
}

/// What one law did from one start.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BasinRun {
    /// Sample index.
    pub sample: usize,
    /// The law's name.
    pub law: String,
    /// Every coordinate settled and the run did not diverge.
    pub converged: bool,
    /// The run was stopped as diverged.
    pub diverged: bool,
    /// Convergence time of a converged run, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub settle_time: Option<f64>,
    /// Why it did not converge (a sentence), empty when it did.
    pub reason: String,
}

/// One law's share of the starts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LawShare {
    /// The law's name.
    pub law: String,
    /// Starts from which it converged.
    pub converged: usize,
    /// Starts from which it diverged.
    pub diverged: usize,
    /// Starts from which it neither converged nor diverged (never settled, or refused).
    pub other: usize,
    /// `converged / samples`.
    pub share: f64,
    /// Median convergence time of the converged runs, s (absent when none converged).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub median_settle_time: Option<f64>,
}

/// The summary JSON of `crane basin`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BasinSummary {
    /// Model key.
    pub model: String,
    /// The test whose setpoint and duration the runs use.
    pub test: String,
    /// Number of starts.
    pub samples: usize,
    /// Seed of the draws.
    pub seed: u64,
    /// Fraction of the declared ranges.
    pub scale: f64,
    /// The pendulum frequency scaling the rates, rad/s.
    pub omega: f64,
    /// Per law, in the order asked for.
    pub laws: Vec<LawShare>,
    /// Starts from which every law converged.
    pub all_converged: usize,
}

/// Counts per law; `runs` holds every (sample, law) pair of the starts `samples`.
pub fn summarize(
    model: &str,
    test: &str,
    bbox: &BasinBox,
    samples: Range<usize>,
    laws: &[String],
    runs: &[BasinRun],
) -> BasinSummary {
    let shares = laws
        .iter()
        .map(|law| {
            let mine: Vec<&BasinRun> = runs.iter().filter(|r| &r.law == law).collect();
            let converged = mine.iter().filter(|r| r.converged).count();
            let diverged = mine.iter().filter(|r| r.diverged).count();
            let mut times: Vec<f64> = mine.iter().filter_map(|r| r.settle_time).collect();
            times.sort_by(f64::total_cmp);
            LawShare {
                law: law.clone(),
                converged,
                diverged,
                other: mine.len() - converged - diverged,
                share: if samples.is_empty() {
                    0.0
                } else {
                    converged as f64 / samples.len() as f64
                },
                median_settle_time: (!times.is_empty()).then(|| times[times.len() / 2]),
            }
        })
        .collect();
    let all_converged = samples
        .clone()
        .filter(|s| {
            laws.iter().all(|law| {
                runs.iter()
                    .any(|r| r.sample == *s && &r.law == law && r.converged)
            })
        })
        .count();
    BasinSummary {
        model: model.to_string(),
        test: test.to_string(),
        samples: samples.len(),
        seed: bbox.seed,
        scale: bbox.scale,
        omega: bbox.omega,
        laws: shares,
        all_converged,
    }
}

/// The table printed and written to `basin_<test>.md`.
pub fn markdown(summary: &BasinSummary, info: &ModelInfo) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Region of attraction: {} towards the setpoint of {}\n",
        summary.model, summary.test
    );
    let _ = writeln!(
        s,
        "{} starts drawn uniformly (seed {}) over {} of the declared ranges, swing rates up \
         to omega * half-range with omega = {:.4} rad/s:\n",
        summary.samples,
        summary.seed,
        if summary.scale == 1.0 {
            "all".to_string()
        } else {
            format!("{} %", summary.scale * 100.0)
        },
        summary.omega
    );
    for (i, c) in info.coordinates.iter().enumerate() {
        let (lo, hi) = c.range;
        let centre = 0.5 * (lo + hi);
        let half = 0.5 * (hi - lo) * summary.scale;
        let rate = if info.inputs.iter().any(|u| u.drives == i) {
            "0 (driven, at rest)".to_string()
        } else {
            format!("+-{:.4} {}/s", summary.omega * half, c.unit)
        };
        let _ = writeln!(
            s,
            "- `{}` in [{:.4}, {:.4}] {}, `{}` {rate}",
            c.name,
            centre - half,
            centre + half,
            c.unit,
            c.velocity,
        );
    }
    let _ = writeln!(
        s,
        "\n| law | converged | share | diverged | never settled or refused | median settle time (s) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for l in &summary.laws {
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} % | {} | {} | {} |",
            l.law,
            l.converged,
            100.0 * l.share,
            l.diverged,
            l.other,
            l.median_settle_time
                .map_or("-".to_string(), |t| format!("{t:.2}"))
        );
    }
    let _ = writeln!(
        s,
        "\nEvery law converged from {} of the {} starts.",
        summary.all_converged, summary.samples
    );
    s
}

/// `basin_<test>.csv`: one row per start and law: the start (`starts[k]` is the start of
/// index `first + k`), then the outcome.
pub fn csv(info: &ModelInfo, first: usize, starts: &[Vec<f64>], runs: &[BasinRun]) -> String {
    let mut s = String::from("sample,law");
    for name in info.states {
        let _ = write!(s, ",{name}");
    }
    s.push_str(",converged,diverged,settle_time\n");
    for r in runs {
        let _ = write!(s, "{},{}", r.sample, r.law);
        for v in &starts[r.sample - first] {
            let _ = write!(s, ",{v:e}");
        }
        let _ = writeln!(
            s,
            ",{},{},{}",
            r.converged as u8,
            r.diverged as u8,
            r.settle_time
                .map_or("never".to_string(), |t| format!("{t}"))
        );
    }
    s
}

/// The two state indices the figure plots: the first two coordinates no input drives (the
/// swing angles), else the first undriven coordinate and its rate, else the first coordinate
/// and its rate.
pub fn figure_axes(info: &ModelInfo) -> (usize, usize) {
    let undriven: Vec<usize> = (0..info.coordinates.len())
        .filter(|c| !info.inputs.iter().any(|i| i.drives == *c))
        .collect();
    match undriven.as_slice() {
        [a, b, ..] => (2 * a, 2 * b),
        [a] => (2 * a, 2 * a + 1),
        [] => (0, 1),
    }
}

/// `basin_<test>.svg`: one panel per law, every start at its two figure coordinates
/// ([`figure_axes`]), a filled dot where the law converged, a cross where it diverged, a ring
/// where it never settled (`starts[k]` is the start of index `first + k`).
pub fn scatter_svg(
    info: &ModelInfo,
    first: usize,
    starts: &[Vec<f64>],
    laws: &[String],
    runs: &[BasinRun],
) -> Result<String, String> {
    let (ia, ib) = figure_axes(info);
    let name = |i: usize| info.states.get(i).copied().unwrap_or("?");
    let unit = |i: usize| {
        let c = &info.coordinates[i / 2];
        if i.is_multiple_of(2) {
            c.unit.to_string()
        } else {
            format!("{}/s", c.unit)
        }
    };
    let span = |i: usize| {
        let (lo, hi) = starts
            .iter()
            .map(|s| s[i])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        if lo.is_finite() && hi > lo {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        } else {
            (-1.0, 1.0)
        }
    };
    let (xa, xb) = (span(ia), span(ib));
    let cols = laws.len().clamp(1, 3);
    let rows = laws.len().div_ceil(cols).max(1);
    let (w, h) = (420 * cols as u32, 400 * rows as u32 + 30);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (title, body) = root.split_vertically(30);
        title
            .draw_text(
                "filled: converged   x: diverged   ring: never settled",
                &TextStyle::from(("sans-serif", 15).into_font()),
                (10, 8),
            )
            .map_err(|e| e.to_string())?;
        let panels = body.split_evenly((rows, cols));
        for (law, panel) in laws.iter().zip(panels.iter()) {
            let mine: Vec<&BasinRun> = runs.iter().filter(|r| &r.law == law).collect();
            let converged = mine.iter().filter(|r| r.converged).count();
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!("{law}: {converged} of {} converged", mine.len()),
                    ("sans-serif", 16),
                )
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(52)
                .build_cartesian_2d(xa.0..xa.1, xb.0..xb.1)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(format!("{} ({})", name(ia), unit(ia)))
                .y_desc(format!("{} ({})", name(ib), unit(ib)))
                .light_line_style(WHITE)
                .draw()
                .map_err(|e| e.to_string())?;
            let blue = RGBColor(31, 119, 180);
            let red = RGBColor(214, 39, 40);
            let orange = RGBColor(255, 127, 14);
            chart
                .draw_series(mine.iter().filter(|r| r.converged).map(|r| {
                    let s = &starts[r.sample - first];
                    Circle::new((s[ia], s[ib]), 3, blue.filled())
                }))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(mine.iter().filter(|r| r.diverged).map(|r| {
                    let s = &starts[r.sample - first];
                    Cross::new((s[ia], s[ib]), 4, red.stroke_width(2))
                }))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(
                    mine.iter()
                        .filter(|r| !r.converged && !r.diverged)
                        .map(|r| {
                            let s = &starts[r.sample - first];
                            Circle::new((s[ia], s[ib]), 4, orange.stroke_width(2))
                        }),
                )
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// Everything `crane basin` computed: the summary, the starts and every run.
#[derive(Clone, Debug)]
pub struct BasinOutcome {
    /// Shares per law.
    pub summary: BasinSummary,
    /// The index of the first start.
    pub first: usize,
    /// The starts: `starts[k]` is the start of index `first + k`.
    pub starts: Vec<Vec<f64>>,
    /// Every (sample, law) run, sample-major.
    pub runs: Vec<BasinRun>,
    /// The laws, in the order asked for.
    pub laws: Vec<String>,
}

/// Writes `basin_<test>.md`, `.csv`, `.json` and `.svg` into `dir` together (staged, as every
/// output), and returns their paths.
pub fn write(
    dir: &std::path::Path,
    info: &ModelInfo,
    outcome: &BasinOutcome,
) -> Result<Vec<std::path::PathBuf>, crate::error::Error> {
    use crate::error::{clause, failed};
    let mut staging = crate::report::publish::Staging::new(dir)?;
    let stem = format!("basin_{}", outcome.summary.test);
    staging.write(
        &format!("{stem}.md"),
        markdown(&outcome.summary, info).as_bytes(),
    )?;
    staging.write(
        &format!("{stem}.csv"),
        csv(info, outcome.first, &outcome.starts, &outcome.runs).as_bytes(),
    )?;
    let json = serde_json::to_string_pretty(&outcome.summary)
        .map_err(|e| failed(format!("cannot write the summary: {}.", clause(e))))?;
    staging.write(&format!("{stem}.json"), (json + "\n").as_bytes())?;
    let svg = scatter_svg(
        info,
        outcome.first,
        &outcome.starts,
        &outcome.laws,
        &outcome.runs,
    )
    .map_err(|e| failed(format!("cannot draw the starts: {}.", clause(e))))?;
    staging.write(&format!("{stem}.svg"), svg.as_bytes())?;
    Ok(staging.publish()?)
}

/// `crane basin`: every law in `laws` from the starts of index `samples` (`0..N` for the
/// first `N`; a start is a function of its index and the seed only, so any sub-range runs the
/// same starts as the whole) drawn over the declared ranges (scaled by `scale`), towards the
/// setpoint of test `n`, on `threads` threads.
pub fn basin<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    model: &ModelRef,
    n: usize,
    laws: &[Law],
    samples: Range<usize>,
    scale: f64,
    threads: usize,
    options: &RunOptions,
) -> Result<BasinOutcome, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let study = load_study::<M, NQ, NX, NU, NY>(model, options)?;
    let scenario = study.scenario(n)?.clone();
    let (p, _) = params::<M, NQ, NX, NU>(options)?;
    let (x_d, _) = scenario.reference.at(scenario.duration);
    let omega = crate::study::bryson::at_operating_point::<M, NQ, NX, NU>(&p, &x_d, None)
        .map_err(|e| {
            failed(format!(
                "the pendulum frequency at the setpoint of {} is unknown: {e}.",
                scenario.name
            ))
        })?
        .omega;
    let bbox = BasinBox {
        scale,
        omega,
        seed: options.seed,
    };
    let info = M::info();
    let starts: Vec<Vec<f64>> = samples
        .clone()
        .map(|i| draw_start(info, NX, &bbox, i))
        .collect();
    let mut per_law = Vec::with_capacity(laws.len());
    for law in laws {
        let mut opts = options.clone();
        opts.controller.law = Some(law.name().to_string());
        per_law.push(settings::<M, NQ, NX, NU, NY>(&study, &opts)?);
    }
    let names: Vec<String> = laws.iter().map(|l| l.name().to_string()).collect();
    let one = |job: usize| -> BasinRun {
        let (k, l) = (job / laws.len(), job % laws.len());
        let sample = samples.start + k;
        let mut st = study.clone();
        st.scenarios[n - 1].x0 = core::array::from_fn(|i| starts[k][i]);
        let mut settings = per_law[l].clone();
        settings.seed = options.seed.wrapping_add(sample as u64);
        let outcome = run::<M, NQ, NX, NU, NY>(model.key, &st, n, &settings).and_then(|traj| {
            let m = metrics::<M, NQ, NX, NU>(&traj)?;
            Ok((traj, m))
        });
        let law = names[l].clone();
        match outcome {
            Ok((traj, m)) => {
                let v = verdict(info, &traj, &m);
                BasinRun {
                    sample,
                    law,
                    converged: v.converged,
                    diverged: v.diverged,
                    settle_time: if v.diverged { None } else { v.settle },
                    reason: v.reason,
                }
            }
            Err(e) => BasinRun {
                sample,
                law,
                converged: false,
                diverged: false,
                settle_time: None,
                reason: e.to_string(),
            },
        }
    };
    let runs = run_parallel(samples.len() * laws.len(), threads, one)?;
    let first = samples.start;
    let summary = summarize(model.key, &scenario.name, &bbox, samples, &names, &runs);
    Ok(BasinOutcome {
        summary,
        first,
        starts,
        runs,
        laws: names,
    })
}
