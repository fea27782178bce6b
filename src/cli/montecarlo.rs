//! `crane montecarlo`: success rate and settle-time distribution over plants drawn around
//! nominal.

use super::{model, usage, CliError, RunArgs};
use crane::report::stdout::{emit, note};
use std::path::PathBuf;

/// Arguments of `crane montecarlo`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`).
    #[arg(long, default_value = "tower")]
    model: String,
    /// Number of runs (1 to 1000000).
    #[arg(long, default_value_t = 100)]
    runs: usize,
    /// Spread of every plant parameter around nominal, percent (0 to 90).
    #[arg(long, default_value_t = 20.0)]
    spread: f64,
    /// Test number (1-based).
    #[arg(long, default_value_t = 1)]
    test: usize,
    /// Worker threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Output folder (default `results/<model>`).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    run: RunArgs,
}

/// Runs `crane montecarlo`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let m = model(&args.model)?;
    if !(1..=1_000_000).contains(&args.runs) {
        return Err(usage("--runs must be 1 to 1000000."));
    }
    if !(args.spread.is_finite() && (0.0..=90.0).contains(&args.spread)) {
        return Err(usage("--spread must be a percentage from 0 to 90."));
    }
    let options = args.run.options()?;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if !(1..=1024).contains(&threads) {
        return Err(usage("--threads must be 1 to 1024."));
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(m.key()));
    let outcome = m.montecarlo(args.test, args.runs, args.spread, threads, &options)?;
    note(&outcome.header);
    let (summary, runs) = (outcome.summary, outcome.runs);
    let names: Vec<&str> = m.info().params.iter().map(|p| p.name).collect();
    let files = crane::montecarlo::write(&dir, &names, &summary, &runs)?;
    let json = serde_json::to_string_pretty(&summary).map_err(|e| {
        CliError::Failed(format!(
            "cannot write the summary: {}.",
            crane::error::clause(e)
        ))
    })?;
    for f in files {
        note(&format!("wrote {}\n", f.display()));
    }
    emit(|out| writeln!(out, "{json}")).map(drop)
}
