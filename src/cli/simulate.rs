//! `crane simulate`: one closed-loop test of a model's study.

use super::{model, usage, CliError, RunArgs};
use crane::report::publish::{check_file_target, prepare_dir};
use crane::report::stdout::{emit, note};
use std::path::PathBuf;

/// Arguments of `crane simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`).
    #[arg(long, default_value = "tower")]
    model: String,
    /// Test number (1-based; `crane simulate --model M --list` shows them).
    #[arg(long, required_unless_present = "list")]
    test: Option<usize>,
    /// List the study's tests and exit.
    #[arg(long)]
    list: bool,
    /// Retune the study's weights to the crane of --params first (the closed-loop search of
    /// `crane tune --retune`) and run with them.
    #[arg(long)]
    retune: bool,
    #[command(flatten)]
    run: RunArgs,
    /// Change of the study's sweep parameter (e.g. the trolley mass) in the plant only, percent.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    delta_mass: f64,
    /// Write the run summary as JSON to this file.
    #[arg(long)]
    summary_json: Option<PathBuf>,
    /// Folder for the CSV and figures (default `results/<model>`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `crane simulate`: checks the output folder and the summary path first, runs the test,
/// publishes its files together, prints the summary JSON. A run that diverged still writes
/// its files and summary (with `diverged`, `reason`, `diverged_at`) and then fails.
pub fn run(args: &Args) -> Result<(), CliError> {
    let m = model(&args.model)?;
    let mut options = args.run.options()?;
    let tests = m.tests(&options)?;
    if args.list {
        // Columns as wide as the longest number and name.
        let number = tests.len().to_string().len();
        let widest = tests.iter().map(|(name, _)| name.chars().count()).max();
        let width = widest.unwrap_or(0);
        return emit(|out| {
            for (n, (name, doc)) in tests.iter().enumerate() {
                writeln!(out, "{:>number$}  {name:<width$}  {doc}", n + 1)?;
            }
            Ok(())
        })
        .map(drop);
    }
    let n = args.test.unwrap_or_default();
    if n == 0 || n > tests.len() {
        return Err(usage(format!(
            "--test must be 1 to {} for model `{}`.",
            tests.len(),
            args.model
        )));
    }
    if !args.delta_mass.is_finite() || args.delta_mass <= -100.0 {
        return Err(usage(
            "--delta-mass must be a finite percentage above -100.",
        ));
    }
    options.delta_pct = args.delta_mass;
    if args.retune {
        options = super::retuned(m, options)?;
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(m.key()));
    // Unusable output paths are found before any simulation work (and before the output
    // folder is created); a summary inside the output folder is checked once that exists.
    let in_out_dir = |path: &PathBuf| path.parent() == Some(dir.as_path());
    if let Some(path) = args.summary_json.as_ref().filter(|p| !in_out_dir(p)) {
        check_file_target(path)?;
    }
    prepare_dir(&dir)?;
    if let Some(path) = args.summary_json.as_ref().filter(|p| in_out_dir(p)) {
        check_file_target(path)?;
    }
    options.out_dir = Some(dir);
    let outcome = m.simulate(n, &options)?;
    note(&outcome.header);
    let json = outcome.summary.to_json()?;
    if let Some(path) = &args.summary_json {
        outcome.summary.write_json(path)?;
    }
    let mut wrote = String::new();
    for f in &outcome.files {
        wrote.push_str(&format!("wrote {}\n", f.display()));
    }
    note(&wrote);
    emit(|out| writeln!(out, "{json}"))?;
    // A diverged run, or one that never settled, is a failed computation (its files and
    // summary are written all the same).
    match outcome.divergence {
        Some(reason) => Err(CliError::Failed(format!(
            "test {n} of model `{}`: {reason}",
            m.key()
        ))),
        None => Ok(()),
    }
}
