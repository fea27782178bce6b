//! `crane run` (and `cargo run --release` without arguments): the whole study of a model.

use super::{model, CliError};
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
}

impl Default for Args {
    fn default() -> Self {
        Args {
            model: "tower".into(),
            out: PathBuf::from("results"),
        }
    }
}

/// Runs every test and the robustness sweep of the chosen models, prints the tables and
/// writes CSV, SVG figures and `tables.md` under `<out>/<model>/`.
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
    let runs = models.iter().map(|m| m.study_runs()).sum();
    let mut progress = Progress::new(runs);
    for m in models {
        let dir = args.out.join(m.key());
        let tables = m.study(&dir, &mut progress).map_err(CliError::Failed)?;
        println!("\n{tables}");
        println!("wrote {}/ (CSV and SVG per test, tables.md)", dir.display());
    }
    Ok(())
}
