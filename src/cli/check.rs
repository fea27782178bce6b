//! `crane check`: the generated Jacobian against finite differences and independent paths
//! (the dual-number Jacobian of the model's generic terms; a reference implementation if any).

use super::{model, CliError};
use crane::report::stdout::emit;

/// Arguments of `crane check`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`).
    #[arg(long, default_value = "tower")]
    model: String,
    /// Number of random states (1 to 10^7).
    #[arg(long, default_value_t = 1000)]
    points: u64,
}

/// The largest `--points` accepted.
pub const MAX_POINTS: u64 = 10_000_000;

/// Tolerances of the checks (relative, norm-wise per quantity).
const FD_TOL: f64 = 1e-6;
const REFERENCE_TOL: f64 = 1e-12;

/// Runs `crane check`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let m = model(&args.model)?;
    if !(1..=MAX_POINTS).contains(&args.points) {
        return Err(CliError::Input(format!(
            "--points must be between 1 and {MAX_POINTS} (10^7); got {}.",
            args.points
        )));
    }
    // In range, so it fits a usize on every supported platform.
    let points = args.points as usize;
    let r = m.battery(points).map_err(CliError::Failed)?;
    let cmp = m
        .compare_with_reference(points)
        .transpose()
        .map_err(CliError::Failed)?;
    let mut ok = r.jacobian_a_fd.value <= FD_TOL
        && r.jacobian_b_fd.value <= FD_TOL
        && r.point_jacobian_fd.value <= FD_TOL
        && r.jacobian_vs_dual.value <= REFERENCE_TOL
        && r.xdot_vs_dual.value <= REFERENCE_TOL
        && r.mass_min_eigen_ratio > 0.0
        && r.skew_symmetry.value <= FD_TOL
        && r.energy_drift <= 1e-8;
    if let Some(cmp) = &cmp {
        ok &= cmp.max() <= REFERENCE_TOL;
    }
    emit(|out| {
        writeln!(
            out,
            "model {} at {points} random states (worst relative errors):",
            m.key()
        )?;
        writeln!(out, "  A vs central differences        {}", r.jacobian_a_fd)?;
        writeln!(out, "  B vs central differences        {}", r.jacobian_b_fd)?;
        writeln!(
            out,
            "  point Jacobian vs differences   {}",
            r.point_jacobian_fd
        )?;
        writeln!(
            out,
            "  A, B vs dual generic path       {}",
            r.jacobian_vs_dual
        )?;
        writeln!(out, "  x' vs dual generic path         {}", r.xdot_vs_dual)?;
        writeln!(
            out,
            "  M asymmetry                     {}",
            r.mass_asymmetry
        )?;
        writeln!(
            out,
            "  M min eigenvalue ratio          {:.3e}",
            r.mass_min_eigen_ratio
        )?;
        writeln!(out, "  q'(M' - 2C)q' identity          {}", r.skew_symmetry)?;
        writeln!(
            out,
            "  energy drift (10 s, no friction) {:.3e}",
            r.energy_drift
        )?;
        if let Some(cmp) = &cmp {
            writeln!(out, "  against the independent implementation:")?;
            for (name, w) in [
                ("M", &cmp.mass_matrix),
                ("C q'", &cmp.coriolis_qd),
                ("G", &cmp.gravity),
                ("f", &cmp.f),
                ("g", &cmp.g),
                ("xdot", &cmp.xdot),
                ("A", &cmp.a),
                ("B", &cmp.b),
            ] {
                writeln!(out, "    {name:<5} {w}")?;
            }
        }
        if ok {
            writeln!(out, "ok")?;
        }
        Ok(())
    })?;
    // A reader that went away still gets the verdict as the exit code.
    if ok {
        Ok(())
    } else {
        Err(CliError::Failed(
            "some checks exceed their tolerance.".into(),
        ))
    }
}
