//! Deterministic sample points for the model checks.

use crate::ir::Point;
use crate::parse::ast::Model;

/// SplitMix64: tiny, fast, and the same sequence on every machine and every build.
pub struct SplitMix(u64);

impl SplitMix {
    /// A generator with the given seed.
    pub fn new(seed: u64) -> Self {
        SplitMix(seed)
    }

    /// Uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// `n` points: default parameters, coordinates uniform in their declared ranges, velocities
/// uniform in `[-1, 1]`, zero inputs.
pub fn points(model: &Model, n: usize) -> Vec<Point> {
    let mut rng = SplitMix::new(0x00C0_FFEE);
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

/// `q = (phi = 0.1, ...), q' = (dphi = ..., ...)` for messages.
pub fn describe(model: &Model, p: &Point, with_velocities: bool) -> String {
    let q: Vec<String> = model
        .coordinates
        .iter()
        .zip(&p.q)
        .map(|(c, v)| format!("{} = {v:.4}", c.name))
        .collect();
    let mut s = format!("q = ({})", q.join(", "));
    if with_velocities {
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
