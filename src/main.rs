//! `crane`: the command line of the toolchain. See `crane --help`.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod cli;

/// Dynamics and nonlinear H-infinity control of underactuated cranes.
#[derive(Parser)]
#[command(name = "crane", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// List the built-in models with their states, inputs and parameters.
    Models,
    /// Evaluate M, C q', G, f, g, x', A, B at one point (or at every point of a cases file).
    Eval(cli::eval::Args),
    /// Print the Rust generated from a model file.
    Codegen(cli::codegen::Args),
    /// Check the generated Jacobian against finite differences and an independent implementation.
    Check(cli::check::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None | Some(Command::Models) => cli::models::run(),
        Some(Command::Eval(args)) => cli::eval::run(&args),
        Some(Command::Codegen(args)) => cli::codegen::run(&args),
        Some(Command::Check(args)) => cli::check::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
