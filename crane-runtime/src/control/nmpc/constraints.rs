//! The constraints besides the dynamics: hard input bounds and the optional soft state
//! bounds, as QP bounds on the Gauss-Newton step, and the exact penalty of a soft bound.

use super::options::SoftRanges;
use nalgebra::SVector;

/// The bounds of the step `du` at the input `u`: `lo - u <= du <= hi - u`.
pub fn input_step_bounds<const NU: usize>(
    limits: &[(f64, f64); NU],
    u: &SVector<f64, NU>,
    lo: &mut SVector<f64, NU>,
    hi: &mut SVector<f64, NU>,
) {
    for i in 0..NU {
        lo[i] = limits[i].0 - u[i];
        hi[i] = limits[i].1 - u[i];
    }
}

/// The soft bounds of the step `dx` at the state `x` (infinite where none).
pub fn state_step_bounds<const NX: usize>(
    soft: Option<&SoftRanges<NX>>,
    x: &SVector<f64, NX>,
    lo: &mut SVector<f64, NX>,
    hi: &mut SVector<f64, NX>,
) {
    for i in 0..NX {
        let (l, h) = soft.map_or((f64::NEG_INFINITY, f64::INFINITY), |s| s.bounds[i]);
        lo[i] = l - x[i];
        hi[i] = h - x[i];
    }
}

/// The penalty of the soft bounds at `x` with the slacks that minimize it (the violations):
/// `sum_i l1 v_i + l2 v_i^2`, `v_i = max(0, lo_i - x_i) + max(0, x_i - hi_i)`.
pub fn soft_penalty<const NX: usize>(soft: Option<&SoftRanges<NX>>, x: &SVector<f64, NX>) -> f64 {
    let Some(s) = soft else { return 0.0 };
    let mut j = 0.0;
    for i in 0..NX {
        let (lo, hi) = s.bounds[i];
        for v in [(lo - x[i]).max(0.0), (x[i] - hi).max(0.0)] {
            if v.is_finite() {
                j += s.l1 * v + s.l2 * v * v;
            }
        }
    }
    j
}

/// `u` clipped to the limits, and whether any input is at (within `1e-9` relative of) a limit.
pub fn clip<const NU: usize>(
    limits: &[(f64, f64); NU],
    u: &SVector<f64, NU>,
) -> (SVector<f64, NU>, bool) {
    let mut out = *u;
    let mut at_limit = false;
    for i in 0..NU {
        let (lo, hi) = limits[i];
        out[i] = u[i].clamp(lo, hi);
        let tol = 1e-9 * (hi - lo).clamp(1.0, 1e12);
        at_limit |= out[i] - lo <= tol || hi - out[i] <= tol;
    }
    (out, at_limit)
}
