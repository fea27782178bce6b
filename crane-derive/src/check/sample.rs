//! Deterministic sample points for the model checks.

use crate::ir::Point;
use crate::parse::ast::Model;
use crane_math::random::SplitMix64;

/// `n` points: default parameters, coordinates uniform in their declared ranges, velocities
/// uniform in `[-1, 1]`, zero inputs.
pub fn points(model: &Model, n: usize) -> Vec<Point> {
    let mut rng = SplitMix64(0x00C0_FFEE);
    (0..n)
        .map(|_| Point {
            params: model.params.iter().map(|p| p.default).collect(),
            q: model
                .coordinates
                .iter()
                .map(|c| rng.range(c.range.0, c.range.1))
                .collect(),
            qd: model
                .coordinates
                .iter()
                .map(|_| rng.range(-1.0, 1.0))
                .collect(),
            u: vec![0.0; model.inputs.len()],
        })
        .collect()
}

/// What of a sample point a message shows.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Shown {
    /// The coordinates: `q = (phi = 0.1, ...)`, for quantities of `q` alone.
    Coordinates,
    /// The coordinates and velocities: `q = (...), q' = (dphi = ..., ...)`.
    Velocities,
}

/// `q = (phi = 0.1, ...)`, and `q' = (dphi = ..., ...)` if `shown` says so, for messages.
pub fn describe(model: &Model, p: &Point, shown: Shown) -> String {
    let q: Vec<String> = model
        .coordinates
        .iter()
        .zip(&p.q)
        .map(|(c, v)| format!("{} = {v:.4}", c.name))
        .collect();
    let mut s = format!("q = ({})", q.join(", "));
    if shown == Shown::Velocities {
        let qd: Vec<String> = model
            .coordinates
            .iter()
            .zip(&p.qd)
            .map(|(c, v)| format!("{} = {v:.4}", c.velocity))
            .collect();
        s.push_str(&format!(", q' = ({})", qd.join(", ")));
    }
    s
}

/// Whether `a` and `b` differ by more than `rel` times `scale` (the magnitude of the
/// compared quantity at this point, so entries near zero are not judged on their own).
pub fn differ(a: f64, b: f64, scale: f64, rel: f64) -> bool {
    let tol = rel * scale.max(f64::MIN_POSITIVE);
    // NaN on either side counts as a difference.
    !matches!(
        (a - b).abs().partial_cmp(&tol),
        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
    )
}

/// The relative tolerance of every consistency check: far above rounding (1e-16 times the
/// size of the terms), far below any one-symbol slip.
pub const REL_TOL: f64 = 1e-9;
