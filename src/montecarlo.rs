//! `crane montecarlo`: robustness by sampling. Every run draws the plant's parameters around
//! nominal (each `p (1 + s u)`, `u` uniform in [-1, 1], `s` the spread; gravitational
//! accelerations, unit `m/s^2`, stay nominal), keeps the controller's and filter's model
//! nominal, and runs one test of the study with its own noise seed. Runs are independent: they
//! are spread over a pool of worker threads and collected in run order (see [`run_parallel`]).

use std::fmt::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{clause, failed, Error};
use crate::run::{describe, load_study, metrics, settings, verdict, ModelRef, RunOptions};
use crate::study::{RunSettings, Study};
use crane_runtime::model::{CraneModel, Parameters};

/// One Monte Carlo run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct McRun {
    /// Run index (0-based).
    pub run: usize,
    /// The plant's parameters, in the model's order.
    pub params: Vec<f64>,
    /// Every state settled and the run did not diverge.
    pub converged: bool,
    /// The run was stopped as diverged.
    pub diverged: bool,
    /// Convergence time (the worst settle time of the coordinates), s, for converged runs.
    pub settle_time: Option<f64>,
    /// What went wrong, if anything (a sentence).
    pub reason: String,
}

/// The summary JSON.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct McSummary {
    /// Model key.
    pub model: String,
    /// Test run.
    pub test: String,
    /// Spread, percent.
    pub spread_pct: f64,
    /// Seed.
    pub seed: u64,
    /// Number of runs.
    pub runs: usize,
    /// Runs that converged.
    pub converged: usize,
    /// Runs stopped as diverged.
    pub diverged: usize,
    /// Runs that neither converged nor diverged (did not settle, or failed).
    pub other: usize,
    /// `converged / runs`.
    pub success_rate: f64,
    /// Quantiles of the converged runs' convergence times (absent when no run converged).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub settle_quantiles: Option<SettleQuantiles>,
    /// The five slowest converged runs and every failed one (up to 20), by index.
    pub worst_runs: Vec<usize>,
}

/// Draws the plant parameters of run `run`.
pub fn draw(nominal: &[f64], units: &[&str], spread_pct: f64, seed: u64, run: usize) -> Vec<f64> {
    let mut rng =
        crane_runtime::random::SplitMix64(seed ^ (run as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    nominal
        .iter()
        .zip(units)
        .map(|(&p, unit)| {
            let u = rng.range(-1.0, 1.0);
            if *unit == "m/s^2" {
                p
            } else {
                p * (1.0 + spread_pct / 100.0 * u)
            }
        })
        .collect()
}

/// Runs `one` for every run index in `0..runs` on a pool of `threads` worker threads (at least
/// one) built for this call alone, and returns the runs in run order.
///
/// A run depends on its index only (its parameters and noise seed are derived from it), so the
/// result is the same for any number of threads. A run that fails is expected to come back as an
/// [`McRun`] with its reason; a run that panics instead ends the study with an error naming the
/// first such run by index, so no run is ever dropped.
pub fn run_parallel<T, F>(runs: usize, threads: usize, one: F) -> Result<Vec<T>, Error>
where
    T: Send,
    F: Fn(usize) -> T + Sync,
{
    let threads = threads.max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("montecarlo-{i}"))
        .build()
        .map_err(|e| {
            failed(format!(
                "cannot start {threads} worker threads: {}.",
                clause(e)
            ))
        })?;
    let results: Vec<Result<T, String>> = pool.install(|| {
        (0..runs)
            .into_par_iter()
            .map(|run| catch_unwind(AssertUnwindSafe(|| one(run))).map_err(|p| panic_text(&*p)))
            .collect()
    });
    results
        .into_iter()
        .enumerate()
        .map(|(run, r)| {
            r.map_err(|why| {
                failed(format!(
                    "Monte Carlo run {run} of {runs} panicked: {}.",
                    clause(why)
                ))
            })
        })
        .collect()
}

/// The message of a panic's payload (a `&str` or a `String`, as `panic!` makes them).
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "the panic carried no message".to_string())
}

/// Quantiles of the convergence times of the converged runs, seconds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SettleQuantiles {
    /// The fastest run.
    pub min: f64,
    /// 5 % of the runs converged sooner.
    pub p5: f64,
    /// The median.
    pub p50: f64,
    /// 95 % of the runs converged sooner.
    pub p95: f64,
    /// The slowest run.
    pub max: f64,
}

impl SettleQuantiles {
    /// The quantiles of `sorted` (ascending), `None` if it is empty.
    fn of(sorted: &[f64]) -> Option<Self> {
        (!sorted.is_empty()).then(|| SettleQuantiles {
            min: quantile(sorted, 0.0),
            p5: quantile(sorted, 0.05),
            p50: quantile(sorted, 0.5),
            p95: quantile(sorted, 0.95),
            max: quantile(sorted, 1.0),
        })
    }
}

/// The result of a Monte Carlo study: its summary, every run, and the settings behind them.
#[derive(Clone, Debug)]
pub struct McOutcome {
    /// The summary.
    pub summary: McSummary,
    /// Every run, in run order.
    pub runs: Vec<McRun>,
    /// The settings behind the runs, as text (the settings header every run prints).
    pub header: String,
}

/// The nearest-rank quantile `q` of `sorted` (ascending, non-empty).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// Summarizes the runs.
pub fn summarize(model: &str, test: &str, spread_pct: f64, seed: u64, runs: &[McRun]) -> McSummary {
    let converged = runs.iter().filter(|r| r.converged).count();
    let diverged = runs.iter().filter(|r| r.diverged).count();
    let mut settle: Vec<f64> = runs
        .iter()
        .filter_map(|r| r.settle_time.filter(|_| r.converged))
        .collect();
    settle.sort_by(f64::total_cmp);
    let mut by_settle: Vec<&McRun> = runs.iter().filter(|r| r.converged).collect();
    by_settle.sort_by(|a, b| {
        b.settle_time
            .unwrap_or(0.0)
            .total_cmp(&a.settle_time.unwrap_or(0.0))
    });
    let mut worst: Vec<usize> = runs
        .iter()
        .filter(|r| !r.converged)
        .map(|r| r.run)
        .take(15)
        .collect();
    worst.extend(by_settle.iter().take(5).map(|r| r.run));
    McSummary {
        model: model.into(),
        test: test.into(),
        spread_pct,
        seed,
        runs: runs.len(),
        converged,
        diverged,
        other: runs.len() - converged - diverged,
        success_rate: if runs.is_empty() {
            0.0
        } else {
            converged as f64 / runs.len() as f64
        },
        settle_quantiles: SettleQuantiles::of(&settle),
        worst_runs: worst,
    }
}

/// Writes `montecarlo_<test>.csv`, `montecarlo_<test>.json` and `montecarlo_<test>.svg` (the
/// settle-time histogram) into `dir`, published together; returns the paths.
pub fn write(
    dir: &Path,
    param_names: &[&str],
    summary: &McSummary,
    runs: &[McRun],
) -> Result<Vec<PathBuf>, crate::error::Error> {
    let mut staging = crate::report::publish::Staging::new(dir)?;
    let stem = format!("montecarlo_{}", summary.test);
    let mut csv = String::from("run,");
    for p in param_names {
        let _ = write!(csv, "{p},");
    }
    csv.push_str("converged,diverged,settle_time,reason\n");
    for r in runs {
        let _ = write!(csv, "{},", r.run);
        for v in &r.params {
            let _ = write!(csv, "{v},");
        }
        let settle = r.settle_time.map_or("never".to_string(), |t| t.to_string());
        let _ = writeln!(
            csv,
            "{},{},{settle},\"{}\"",
            r.converged,
            r.diverged,
            r.reason.replace('"', "'")
        );
    }
    staging.write(&format!("{stem}.csv"), csv.as_bytes())?;
    let json = serde_json::to_string_pretty(summary).map_err(|e| {
        crate::error::failed(format!(
            "cannot write the summary: {}.",
            crate::error::clause(e)
        ))
    })?;
    staging.write(&format!("{stem}.json"), (json + "\n").as_bytes())?;
    let svg = histogram(summary, runs).map_err(|e| {
        crate::error::failed(format!(
            "cannot draw the histogram: {}.",
            crate::error::clause(e)
        ))
    })?;
    staging.write(&format!("{stem}.svg"), svg.as_bytes())?;
    Ok(staging.publish()?)
}

fn histogram(summary: &McSummary, runs: &[McRun]) -> Result<String, String> {
    let settle: Vec<f64> = runs
        .iter()
        .filter(|r| r.converged)
        .filter_map(|r| r.settle_time)
        .collect();
    let lo = settle.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = settle.iter().copied().fold(0.0, f64::max);
    let bins = 30usize;
    let (lo, hi) = if settle.is_empty() {
        (0.0, 1.0)
    } else {
        (lo.floor(), hi.ceil().max(lo.floor() + 1.0))
    };
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for s in &settle {
        let b = (((s - lo) / width) as usize).min(bins - 1);
        counts[b] += 1;
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let top = counts.iter().copied().max().unwrap_or(1).max(1);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "{} {}: settle time of {} converged runs of {} (spread {} %)",
                    summary.model,
                    summary.test,
                    summary.converged,
                    summary.runs,
                    summary.spread_pct
                ),
                ("sans-serif", 16),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(lo..hi, 0usize..top + 1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("convergence time: worst settle time of the coordinates (s)")
            .y_desc("runs")
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(counts.iter().enumerate().map(|(i, &c)| {
                let x0 = lo + i as f64 * width;
                Rectangle::new([(x0, 0), (x0 + width, c)], RGBColor(30, 60, 200).filled())
            }))
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The command line's checks of `--runs` and `--spread`.
pub fn check(runs: usize, spread_pct: f64) -> Result<(), Error> {
    if !(1..=1_000_000).contains(&runs) {
        return Err(crate::error::input("--runs must be 1 to 1000000."));
    }
    if !(spread_pct.is_finite() && (0.0..=90.0).contains(&spread_pct)) {
        return Err(crate::error::input(
            "--spread must be a percentage from 0 to 90.",
        ));
    }
    Ok(())
}

/// A Monte Carlo study of test `n` set up once: the study, the nominal settings and the
/// nominal plant. Each run ([`MonteCarlo::run`]) is a pure function of its index and the
/// seed, so runs can be made anywhere, in any order, and gathered with [`summarize`].
pub struct MonteCarlo<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    key: &'static str,
    study: Study<NQ, NX, NU, NY>,
    n: usize,
    spread_pct: f64,
    seed: u64,
    base: RunSettings<M::Params, NX, NU, NY>,
    nominal: Vec<f64>,
    /// The settings behind the runs, as text.
    pub header: String,
    /// The test's name.
    pub test: String,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    MonteCarlo<M, NQ, NX, NU, NY>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// Sets up Monte Carlo runs of test `n` (1-based) of the study in force, the plant's
    /// parameters drawn within `spread_pct` % of nominal.
    pub fn new(
        model: &ModelRef,
        n: usize,
        spread_pct: f64,
        options: &RunOptions,
    ) -> Result<Self, Error> {
        let study = load_study::<M, NQ, NX, NU, NY>(model, options)?;
        let test = study.scenario(n)?.name.clone();
        let base = settings::<M, NQ, NX, NU, NY>(&study, options)?;
        let header = describe::<M, NQ, NX, NU, NY>(&study, &base);
        let nominal: Vec<f64> = M::info()
            .params
            .iter()
            .map(|d| base.plant.get(d.name).unwrap_or(f64::NAN))
            .collect();
        Ok(MonteCarlo {
            key: model.key,
            study,
            n,
            spread_pct,
            seed: options.seed,
            base,
            nominal,
            header,
            test,
        })
    }

    /// Run `run` (0-based): its plant drawn by [`draw`], its noise seeded with `seed + run`.
    pub fn run(&self, run: usize) -> McRun {
        let info = M::info();
        let units: Vec<&str> = info.params.iter().map(|d| d.unit).collect();
        let values = draw(&self.nominal, &units, self.spread_pct, self.seed, run);
        let mut settings = self.base.clone();
        settings.seed = self.seed.wrapping_add(run as u64);
        let mut bad = None;
        for (d, v) in info.params.iter().zip(&values) {
            if let Err(e) = settings.plant.set(d.name, *v) {
                bad = Some(e.to_string());
            }
        }
        let outcome = match bad {
            Some(e) => Err(e),
            None => crate::run::run::<M, NQ, NX, NU, NY>(self.key, &self.study, self.n, &settings)
                .map_err(|e| e.to_string())
                .and_then(|traj| {
                    metrics::<M, NQ, NX, NU>(&traj)
                        .map(|m| (traj, m))
                        .map_err(|e| e.to_string())
                }),
        };
        match outcome {
            Ok((traj, m)) => {
                let v = verdict(info, &traj, &m);
                McRun {
                    run,
                    params: values,
                    converged: v.converged,
                    diverged: v.diverged,
                    settle_time: v.settle,
                    reason: v.reason,
                }
            }
            Err(e) => McRun {
                run,
                params: values,
                converged: false,
                diverged: false,
                settle_time: None,
                reason: e,
            },
        }
    }

    /// The summary of `runs` (gathered from anywhere, in run order).
    pub fn summarize(&self, runs: &[McRun]) -> McSummary {
        summarize(self.key, &self.test, self.spread_pct, self.seed, runs)
    }
}

/// `runs` Monte Carlo runs of test `n` with the plant's parameters drawn within
/// `spread_pct` % of nominal, on `threads` threads.
pub fn montecarlo<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    model: &ModelRef,
    n: usize,
    runs: usize,
    spread_pct: f64,
    threads: usize,
    options: &RunOptions,
) -> Result<McOutcome, Error>
where
    M: CraneModel<NQ, NX, NU>,
{
    let mc = MonteCarlo::<M, NQ, NX, NU, NY>::new(model, n, spread_pct, options)?;
    let all = run_parallel(runs, threads, |run| mc.run(run))?;
    Ok(McOutcome {
        summary: mc.summarize(&all),
        runs: all,
        header: mc.header,
    })
}
