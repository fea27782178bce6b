//! `crane simulate`: one closed-loop test of a model's study.

use super::{json_arg, model, usage, CliError};
use crane::registry::RunOptions;
use serde_json::{Map, Value};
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
    /// List the model's tests and exit.
    #[arg(long)]
    list: bool,
    /// Parameter overrides as a JSON object (controller model and plant), e.g. '{"m":1.5}'.
    #[arg(long)]
    params: Option<String>,
    /// Change of the trolley mass (the study's robustness parameter) in the plant only, percent.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    delta_mass: f64,
    /// Seed of the measurement noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the run summary as JSON to this file.
    #[arg(long)]
    summary_json: Option<PathBuf>,
    /// Folder for the CSV and figures (default `results/<model>`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `crane simulate`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let m = model(&args.model)?;
    let tests = m.tests();
    if args.list {
        for (n, (name, doc)) in tests.iter().enumerate() {
            println!("{:>2}  {name:<8} {doc}", n + 1);
        }
        return Ok(());
    }
    let n = args.test.unwrap_or_default();
    if n == 0 || n > tests.len() {
        return Err(usage(format!(
            "--test must be 1 to {} for model `{}`",
            tests.len(),
            args.model
        )));
    }
    if !args.delta_mass.is_finite() || args.delta_mass <= -100.0 {
        return Err(usage("--delta-mass must be a finite percentage above -100"));
    }
    let params: Map<String, Value> = match &args.params {
        Some(text) => json_arg("params", text)?,
        None => Map::new(),
    };
    let options = RunOptions {
        params,
        delta_pct: args.delta_mass,
        seed: args.seed,
        out_dir: Some(
            args.out
                .clone()
                .unwrap_or_else(|| PathBuf::from("results").join(m.key())),
        ),
    };
    // Parameter errors are the user's; a diverging simulation is a failure.
    let outcome = m.simulate(n, &options).map_err(|e| {
        if e.contains("parameter") {
            CliError::Usage(e)
        } else {
            CliError::Failed(e)
        }
    })?;
    let json = outcome
        .summary
        .to_json()
        .map_err(|e| CliError::Failed(e.to_string()))?;
    if let Some(path) = &args.summary_json {
        outcome
            .summary
            .write_json(path)
            .map_err(|e| CliError::Failed(e.to_string()))?;
    }
    println!("{json}");
    for f in &outcome.files {
        eprintln!("wrote {}", f.display());
    }
    Ok(())
}
