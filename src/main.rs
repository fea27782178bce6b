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
    /// Run one closed-loop test of a model's study.
    Simulate(cli::simulate::Args),
    /// Find rho_min, the smallest attenuation with a stabilizing Riccati solution.
    Tune(cli::tune::Args),
    /// Run a model's whole study (all tests and the robustness sweep); the default command.
    Run(cli::study::Args),
    /// Run every control law (hinf, paper, lqr-step, lqr, shaped, nmpc) on every test of a model's study.
    Compare(cli::compare::Args),
    /// Success rate and settle times over plants drawn around nominal, in parallel.
    Montecarlo(cli::montecarlo::Args),
    /// Solve the NMPC's optimal control problem once, to convergence, and print it as JSON.
    Ocp(cli::ocp::Args),
    /// Region of attraction: the share of starts over the declared ranges each law converges from.
    Basin(cli::basin::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => cli::study::run(&cli::study::Args::default()),
        Some(Command::Models) => cli::models::run(),
        Some(Command::Eval(args)) => cli::eval::run(&args),
        Some(Command::Codegen(args)) => cli::codegen::run(&args),
        Some(Command::Check(args)) => cli::check::run(&args),
        Some(Command::Simulate(args)) => cli::simulate::run(&args),
        Some(Command::Tune(args)) => cli::tune::run(&args),
        Some(Command::Run(args)) => cli::study::run(&args),
        Some(Command::Compare(args)) => cli::compare::run(&args),
        Some(Command::Montecarlo(args)) => cli::montecarlo::run(&args),
        Some(Command::Ocp(args)) => cli::ocp::run(&args),
        Some(Command::Basin(args)) => cli::basin::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A closed stderr must not turn into a panic: the exit code still tells the class.
            crane::report::stdout::note(&format!("error: {e}\n"));
            ExitCode::from(e.exit_code())
        }
    }
}
