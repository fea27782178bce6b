//! `crane basin`: the share of starts over the declared ranges from which each law converges.

use super::{model, usage, CliError, RunArgs};
use crane::report::stdout::{emit, note};
use crane::study::Law;
use std::path::PathBuf;

/// Arguments of `crane basin`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`).
    #[arg(long, default_value = "tower")]
    model: String,
    /// The laws, comma-separated (default: every law).
    #[arg(long, value_delimiter = ',')]
    laws: Vec<String>,
    /// Number of starts (1 to 100000).
    #[arg(long, default_value_t = 100)]
    samples: usize,
    /// Fraction of the declared ranges the starts are drawn from, in (0, 1].
    #[arg(long, default_value_t = 1.0)]
    scale: f64,
    /// The test whose setpoint and duration the runs use (1-based).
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

/// Runs `crane basin`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let m = model(&args.model)?;
    if !(1..=100_000).contains(&args.samples) {
        return Err(usage("--samples must be 1 to 100000."));
    }
    if !(args.scale.is_finite() && args.scale > 0.0 && args.scale <= 1.0) {
        return Err(usage("--scale must be a fraction in (0, 1]."));
    }
    let laws: Vec<Law> = if args.laws.is_empty() {
        Law::ALL.to_vec()
    } else {
        args.laws
            .iter()
            .map(|name| {
                Law::from_name(name.trim()).ok_or_else(|| {
                    usage(format!(
                        "--laws: unknown law `{name}`; the laws are {}.",
                        Law::names()
                    ))
                })
            })
            .collect::<Result<_, _>>()?
    };
    let options = args.run.options()?;
    if options.controller.law.is_some() {
        return Err(usage(
            "give the laws with --laws, not as the law of --controller.",
        ));
    }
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
    let outcome = m.basin(
        args.test,
        &laws,
        0..args.samples,
        args.scale,
        threads,
        &options,
    )?;
    let files = crane::basin::write(&dir, m.info(), &outcome)?;
    for f in files {
        note(&format!("wrote {}\n", f.display()));
    }
    let text = crane::basin::markdown(&outcome.summary, m.info());
    emit(|out| write!(out, "{text}")).map(drop)
}
