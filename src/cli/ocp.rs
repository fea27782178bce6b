//! `crane ocp`: the NMPC's optimal control problem solved once, to convergence, as JSON
//! (`u`, `x`, `cost`, `kkt_residual`, `iterations`, `converged`; see [`crane::ocp`]).
//!
//! Invalid input exits with 2 before any work; a solve that fails or does not converge
//! exits with 1 and the reason (an unconverged solve still prints its last, finite iterate).

use super::{json_arg, model, CliError, RunArgs};
use crane::ocp::OcpSpec;
use crane::report::stdout::emit;
use crane::study::UniqueMap;

/// Arguments of `crane ocp`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`).
    #[arg(long, default_value = "tower")]
    model: String,
    /// A study file replacing the model's own (its controller section gives q, r, limits).
    #[arg(long)]
    study: Option<std::path::PathBuf>,
    /// Parameter values of the model, as a JSON object, e.g. '{"m": 1.5}'.
    #[arg(long)]
    params: Option<String>,
    /// The initial state by state name, as a JSON object (states left out are 0).
    #[arg(long)]
    x0: String,
    /// The setpoint by state name, as a JSON object (states left out are 0).
    #[arg(long)]
    setpoint: String,
    /// NMPC settings over the study's, as JSON: any of q (by state), r, limits (by input,
    /// [lo, hi]), horizon (s), intervals, max_iterations, tolerance, soft_ranges, soft_l1,
    /// soft_l2, qp_solver ("riccati", "clarabel").
    #[arg(long)]
    controller: Option<String>,
}

/// Runs `crane ocp`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let m = model(&args.model)?;
    let spec: OcpSpec = match &args.controller {
        Some(t) => json_arg("controller", t)?,
        None => OcpSpec::default(),
    };
    let x0: UniqueMap<f64> = json_arg("x0", &args.x0)?;
    let setpoint: UniqueMap<f64> = json_arg("setpoint", &args.setpoint)?;
    let options = RunArgs {
        study: args.study.clone(),
        params: args.params.clone(),
        ..RunArgs::default()
    }
    .options()?;
    let (out, converged) = m.ocp(&options, &x0, &setpoint, &spec)?;
    let text = serde_json::to_string_pretty(&out).map_err(|e| {
        CliError::Failed(format!(
            "cannot format the result: {}.",
            crane::error::clause(e)
        ))
    })?;
    if text.contains("null") {
        return Err(CliError::Failed(
            "the solve gave a non-finite number, which JSON cannot represent.".into(),
        ));
    }
    emit(|w| writeln!(w, "{text}")).map(drop)?;
    if converged {
        Ok(())
    } else {
        Err(CliError::Failed(format!(
            "the SQP did not converge: the KKT residual is {:e} after {} iterations, above the tolerance.",
            out["kkt_residual"].as_f64().unwrap_or(f64::NAN),
            out["iterations"]
        )))
    }
}
