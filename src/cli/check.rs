//! `crane check`: the generated Jacobian against finite differences and independent paths
//! (the dual-number Jacobian of the model's generic terms; a reference implementation if any).

use super::{model, CliError};

/// Arguments of `crane check`.
#[derive(clap::Args)]
pub struct Args {
    /// Model name (see `crane models`).
    #[arg(long, default_value = "tower")]
    model: String,
    /// Number of random states.
    #[arg(long, default_value_t = 1000)]
    points: usize,
}

/// Tolerances of the checks (relative, norm-wise per quantity).
const FD_TOL: f64 = 1e-6;
const REFERENCE_TOL: f64 = 1e-12;

/// Runs `crane check`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let m = model(&args.model)?;
    let r = m.battery(args.points).map_err(CliError::Failed)?;
    println!(
        "model {} at {} random states (worst relative errors):",
        m.key(),
        args.points
    );
    println!("  A vs central differences        {}", r.jacobian_a_fd);
    println!("  B vs central differences        {}", r.jacobian_b_fd);
    println!("  A, B vs dual generic path       {}", r.jacobian_vs_dual);
    println!("  x' vs dual generic path         {}", r.xdot_vs_dual);
    println!("  M asymmetry                     {}", r.mass_asymmetry);
    println!(
        "  M min eigenvalue ratio          {:.3e}",
        r.mass_min_eigen_ratio
    );
    println!("  q'(M' - 2C)q' identity          {}", r.skew_symmetry);
    println!("  energy drift (10 s, no friction) {:.3e}", r.energy_drift);
    let mut ok = r.jacobian_a_fd.value <= FD_TOL
        && r.jacobian_b_fd.value <= FD_TOL
        && r.jacobian_vs_dual.value <= REFERENCE_TOL
        && r.xdot_vs_dual.value <= REFERENCE_TOL
        && r.mass_min_eigen_ratio > 0.0
        && r.skew_symmetry.value <= FD_TOL
        && r.energy_drift <= 1e-8;
    if let Some(cmp) = m.compare_with_reference(args.points) {
        let cmp = cmp.map_err(CliError::Failed)?;
        println!("  against the independent implementation:");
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
            println!("    {name:<5} {w}");
        }
        ok &= cmp.max() <= REFERENCE_TOL;
    }
    if ok {
        println!("ok");
        Ok(())
    } else {
        Err(CliError::Failed(
            "some checks exceed their tolerance".into(),
        ))
    }
}
