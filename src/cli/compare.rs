//! `crane compare`: every control law on every test of a model's study.

use super::{model, CliError, RunArgs};
use crane::error::failed;
use crane::report::stdout::{emit, note};
use crane::report::Progress;
use std::path::PathBuf;

/// Arguments of `crane compare`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`).
    #[arg(long, default_value = "tower")]
    model: String,
    /// Output folder (default `results/<model>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Skip the effort sweep (every law again with its input weight r times 0.25, 0.5, 2
    /// and 4, and the figures of settle time against effort).
    #[arg(long)]
    no_sweep: bool,
    /// Retune the study's weights to the crane of --params first (the closed-loop search of
    /// `crane tune --retune`) and run every law with them.
    #[arg(long)]
    retune: bool,
    #[command(flatten)]
    run: RunArgs,
}

/// Runs `crane compare`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let m = model(&args.model)?;
    let mut options = args.run.options()?;
    if args.retune {
        options = super::retuned(m, options)?;
    }
    // One step per run of a law on a test, and one for the whole effort sweep.
    let runs =
        m.tests(&options)?.len() * crane::study::Law::ALL.len() + usize::from(!args.no_sweep);
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(m.key()));
    let mut progress = Progress::new(runs);
    let report = m.compare(&dir, &options, !args.no_sweep, &mut progress)?;
    note(&format!(
        "wrote {}/compare.md, compare_timing.md, compare_<test>.svg, compare_effort_<test>.svg and compare_<test>.html\n",
        dir.display()
    ));
    emit(|out| writeln!(out, "{}", report.text))?;
    // Some laws failing on some tests is a finding; none completing is a failed comparison.
    if report.completed == 0 {
        return Err(failed(format!(
            "no run of the comparison completed: all {} runs of a law on a test failed or diverged ({}/compare.md says why each stopped).",
            report.runs,
            dir.display()
        )));
    }
    Ok(())
}
