//! CSV of one run: one row per sampling instant.
//!
//! Columns, in order: `t`, then `x_<s>` for every state, `x_hat_<s>`, `x_d_<s>`, `u_<v>` for
//! every input, and `e_<s>` with `e = x - x_d`; `<s>`/`<v>` is the state/input name (commas,
//! quotes and whitespace replaced by `_`) or its 1-based index when the trajectory has no
//! names. Numbers are written so that parsing them gives back the same `f64` exactly; a
//! non-finite value (including an error column that overflows) is an error, never written.

use std::fmt::Write as _;
use std::path::Path;

use super::error::ReportError;
use super::publish::write_atomic;
use super::validate::validate;
use crane_runtime::simulate::Trajectory;

/// The header line's column names.
pub fn csv_header<const NX: usize, const NU: usize>(traj: &Trajectory<NX, NU>) -> Vec<String> {
    let name = |names: &[String], i: usize| {
        names.get(i).map_or_else(
            || (i + 1).to_string(),
            |s| {
                s.chars()
                    .map(|c| {
                        if c == ',' || c == '"' || c.is_whitespace() {
                            '_'
                        } else {
                            c
                        }
                    })
                    .collect()
            },
        )
    };
    let mut cols = vec!["t".to_string()];
    for prefix in ["x", "x_hat", "x_d"] {
        cols.extend((0..NX).map(|i| format!("{prefix}_{}", name(&traj.state_names, i))));
    }
    cols.extend((0..NU).map(|j| format!("u_{}", name(&traj.input_names, j))));
    cols.extend((0..NX).map(|i| format!("e_{}", name(&traj.state_names, i))));
    cols
}

/// Formats a finite `f64` in the shortest form that parses back to the same value.
fn push_number(out: &mut String, v: f64) {
    let a = v.abs();
    // Display never uses an exponent, which would print 1e-300 as 300 digits.
    if v == 0.0 || (1e-4..1e15).contains(&a) {
        let _ = write!(out, "{v}");
    } else {
        let _ = write!(out, "{v:e}");
    }
}

/// The whole CSV text of a run (header and rows, `\n` line ends).
pub fn csv_string<const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
) -> Result<String, ReportError> {
    validate(traj)?;
    let cols = csv_header(traj);
    let mut out = String::with_capacity(traj.t.len() * cols.len() * 12);
    out.push_str(&cols.join(","));
    out.push('\n');
    for k in 0..traj.t.len() {
        push_number(&mut out, traj.t[k]);
        let values = traj.x[k]
            .iter()
            .chain(&traj.x_hat[k])
            .chain(&traj.x_d[k])
            .chain(&traj.u[k])
            .copied()
            .chain((0..NX).map(|i| traj.x[k][i] - traj.x_d[k][i]));
        for (c, v) in values.enumerate() {
            if !v.is_finite() {
                // Only the error column e = x - x_d can overflow; the rest was validated.
                return Err(ReportError::NonFinite {
                    field: "e",
                    sample: k,
                    index: c.saturating_sub(3 * NX + NU),
                });
            }
            out.push(',');
            push_number(&mut out, v);
        }
        out.push('\n');
    }
    Ok(out)
}

/// Writes the CSV of a run to `path` (parent directories must exist), atomically
/// ([`write_atomic`]).
pub fn write_csv<const NX: usize, const NU: usize>(
    traj: &Trajectory<NX, NU>,
    path: &Path,
) -> Result<(), ReportError> {
    let text = csv_string(traj)?;
    write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::push_number;

    #[test]
    fn numbers_round_trip_bit_exactly() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            0.1,
            1e-4,
            9.99e-5,
            1e15,
            1e15 - 1.0,
            123456.789,
            1e-300,
            5e-324,
            -f64::MAX,
            f64::MIN_POSITIVE,
            std::f64::consts::PI,
        ];
        for v in values {
            let mut s = String::new();
            push_number(&mut s, v);
            assert_eq!(
                s.parse::<f64>().unwrap().to_bits(),
                v.to_bits(),
                "{v} -> {s}"
            );
            assert!(s.len() <= 24, "{s}");
        }
    }
}
