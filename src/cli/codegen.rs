//! `crane codegen`: the Rust generated from a model file, exactly as compiled.

use super::{model, CliError};
use crane::report::stdout::emit;

/// Arguments of `crane codegen`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`).
    #[arg(long, default_value = "tower")]
    model: String,
}

/// Runs `crane codegen` (a closed standard output ends the listing quietly).
pub fn run(args: &Args) -> Result<(), CliError> {
    let info = model(&args.model)?.info();
    if info.generated.is_empty() {
        return Err(CliError::Input(format!(
            "model `{}` is hand-written: nothing was generated.",
            args.model
        )));
    }
    emit(|out| {
        writeln!(
            out,
            "// Generated from {} by crane-derive.",
            info.source_path
        )?;
        writeln!(out, "{}", info.generated)
    })
    .map(drop)
}
