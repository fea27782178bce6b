//! `crane tune`: the smallest attenuation `rho_min` at an operating point, by bisection, with
//! the study's weights and with Bryson's rule ([`crane::study::bryson`]), and a controller
//! section for a study file with each.

use super::{json_arg, model, CliError, RunArgs};
use crane::report::stdout::emit;
use crane::study::bryson::RHO_FACTOR;

/// Arguments of `crane tune`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`).
    #[arg(long, default_value = "tower")]
    model: String,
    /// Operating state as a JSON list (default: the setpoint of test 1).
    #[arg(long)]
    x: Option<String>,
    /// Operating input as a JSON list (default: the equilibrium input that holds x).
    #[arg(long)]
    u: Option<String>,
    /// Also search, law by law, the weights with which every limited law settles on every
    /// test of the study, by closed-loop runs on this crane, and print them as a controller
    /// section (the laws whose weights differ in its `by_law` entries).
    #[arg(long)]
    retune: bool,
    #[command(flatten)]
    run: RunArgs,
}

/// Runs `crane tune`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let m = model(&args.model)?;
    let x: Option<Vec<f64>> = args.x.as_deref().map(|t| json_arg("x", t)).transpose()?;
    let u: Option<Vec<f64>> = args.u.as_deref().map(|t| json_arg("u", t)).transpose()?;
    let options = args.run.options()?;
    let t = m.tune(&options, x.as_deref(), u.as_deref())?;
    let retuned = if args.retune {
        let family = crane::study::retune::family();
        let mut progress = crane::report::Progress::new(family.len());
        Some(m.retune(&options, &family, &[], &mut progress)?)
    } else {
        None
    };
    emit(|out| {
        writeln!(out, "model {} at x = {:?}, u = {:?}", m.key(), t.x, t.u)?;
        writeln!(
            out,
            "  with the weights of {}: Q as below, L = I and r = {}:",
            t.study, t.r
        )?;
        writeln!(
            out,
            "  rho_min = {:.6}  (no stabilizing P > 0 below it)",
            t.rho_min
        )?;
        writeln!(
            out,
            "  the study uses rho = {} ({:.2} rho_min)",
            t.rho,
            t.rho / t.rho_min
        )?;
        writeln!(
            out,
            "\n// The study's weights as a controller section (rho = {RHO_FACTOR} rho_min here):"
        )?;
        write!(out, "{}", t.controller_section(RHO_FACTOR))?;
        writeln!(
            out,
            "\n// Bryson's rule at the same point (rho_min = {:.6} with its weights; rho = {RHO_FACTOR} rho_min):",
            t.bryson.rho_min
        )?;
        write!(out, "{}", t.bryson_section(RHO_FACTOR))?;
        writeln!(
            out,
            "\n// The study's weights refit to this crane: the swing weighed against the drives and the\n// input so that the linearized closed loop decays as with the model file's parameters (rho_min = {:.6} with them; rho = {RHO_FACTOR} rho_min):",
            t.refit.rho_min
        )?;
        write!(out, "{}", t.refit_section(RHO_FACTOR))?;
        if let Some(r) = &retuned {
            writeln!(
                out,
                "\n// The study's weights retuned in closed loop: {}",
                super::describe_retuning(r).replace('\n', "\n// ")
            )?;
            write!(out, "{}", t.retuned_section(r, RHO_FACTOR))?;
            writeln!(out, "\n// The candidates tried, in order:")?;
            for line in super::describe_trials(r).lines() {
                writeln!(out, "//   {line}")?;
            }
        }
        Ok(())
    })
    .map(drop)
}
