//! `crane codegen`: the Rust generated from a model file, exactly as compiled.

use super::{model, CliError};

/// Arguments of `crane codegen`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`).
    #[arg(long, default_value = "tower")]
    model: String,
}

/// Runs `crane codegen`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let info = model(&args.model)?.info();
    if info.generated.is_empty() {
        return Err(CliError::Input(format!(
            "model `{}` is hand-written: nothing was generated",
            args.model
        )));
    }
    println!("// Generated from {} by crane-derive.", info.source_path);
    println!("{}", info.generated);
    Ok(())
}
