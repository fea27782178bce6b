//! `crane run` (and `cargo run --release` without arguments): the whole study of a model.

use super::{model, CliError, RunArgs};
use crane::report::publish::prepare_dir;
use crane::report::stdout::emit;
use crane::report::Progress;
use std::path::PathBuf;

/// Arguments of `crane run`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`), or `all` for every model with a study.
    #[arg(long, default_value = "tower")]
    pub model: String,
    /// Output folder; each model writes `<out>/<model>/`.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    #[command(flatten)]
    pub run: RunArgs,
}

impl Default for Args {
    fn default() -> Self {
        Args {
            model: "tower".into(),
            out: PathBuf::from("results"),
            run: RunArgs::default(),
        }
    }
}

/// Runs every test and the robustness sweep of the chosen models, prints the tables and
/// writes CSV, SVG figures and `tables.md` under `<out>/<model>/` (each model's files
/// published together). Every output folder is checked before the first run.
pub fn run(args: &Args) -> Result<(), CliError> {
    let models: Vec<_> = if args.model == "all" {
        crane::registry::models()
            .iter()
            .copied()
            .filter(|m| !m.key().ends_with("-handwritten"))
            .collect()
    } else {
        vec![model(&args.model)?]
    };
    let options = args.run.options()?;
    let mut runs = 0;
    for m in &models {
        runs += m.study_runs(&options)?;
        prepare_dir(&args.out.join(m.key()))?;
    }
    let mut progress = Progress::new(runs);
    for m in models {
        let dir = args.out.join(m.key());
        let tables = m.study(&dir, &options, &mut progress)?;
        emit(|out| {
            writeln!(out, "\n{tables}")?;
            writeln!(
                out,
                "wrote {}/ (CSV and SVG per test, tables.md)",
                dir.display()
            )
        })?;
    }
    Ok(())
}
