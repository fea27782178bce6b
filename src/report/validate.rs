//! Checks that a trajectory is well formed before any report reads it.

use super::error::ReportError;
use crane_runtime::simulate::Trajectory;

/// Checks lengths, finiteness and strictly increasing time; every report routine calls it first.
///
/// Name lists may be empty (reports then use 1-based indices) or have exactly one name per
/// state/input.
pub fn validate<const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
) -> Result<(), ReportError> {
    let n = traj.t.len();
    if n == 0 {
        return Err(ReportError::Empty);
    }
    let rows = [
        ("x", traj.x.len()),
        ("x_hat", traj.x_hat.len()),
        ("x_d", traj.x_d.len()),
        ("u", traj.u.len()),
    ];
    for (field, found) in rows {
        if found != n {
            return Err(ReportError::LengthMismatch {
                field,
                expected: n,
                found,
            });
        }
    }
    for (field, names, expected) in [
        ("state_names", &traj.state_names, NX),
        ("input_names", &traj.input_names, NU),
    ] {
        if !names.is_empty() && names.len() != expected {
            return Err(ReportError::NameCount {
                field,
                expected,
                found: names.len(),
            });
        }
    }
    for (k, &t) in traj.t.iter().enumerate() {
        if !t.is_finite() {
            return Err(ReportError::NonFinite {
                field: "t",
                sample: k,
                index: 0,
            });
        }
        if k > 0 && t <= traj.t[k - 1] {
            return Err(ReportError::TimeNotIncreasing { sample: k });
        }
    }
    check_rows("x", &traj.x)?;
    check_rows("x_hat", &traj.x_hat)?;
    check_rows("x_d", &traj.x_d)?;
    check_rows("u", &traj.u)?;
    Ok(())
}

fn check_rows<const N: usize>(field: &'static str, rows: &[[f64; N]]) -> Result<(), ReportError> {
    for (sample, row) in rows.iter().enumerate() {
        if let Some(index) = row.iter().position(|v| !v.is_finite()) {
            return Err(ReportError::NonFinite {
                field,
                sample,
                index,
            });
        }
    }
    Ok(())
}

/// Display name of state `i`: its declared name, or `x{i+1}` when the trajectory has none.
pub fn state_label<const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
    i: usize,
) -> String {
    traj.state_names
        .get(i)
        .cloned()
        .unwrap_or_else(|| format!("x{}", i + 1))
}

/// Display name of input `j`: its declared name, or `u{j+1}` when the trajectory has none.
pub fn input_label<const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
    j: usize,
) -> String {
    traj.input_names
        .get(j)
        .cloned()
        .unwrap_or_else(|| format!("u{}", j + 1))
}
