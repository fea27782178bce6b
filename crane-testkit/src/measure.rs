//! How the battery measures a disagreement: norm-wise relative errors,
//! `max|a - b| / max(max|b|, floor)` over one quantity at one point (so that entries that are
//! exactly zero in the reference do not make the ratio meaningless), and the worst one seen.

use nalgebra::SMatrix;
use std::fmt;

/// The worst error of one check and where it happened.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Worst {
    /// Largest error seen.
    pub value: f64,
    /// Where: the case index or the state.
    pub at: String,
}

impl Worst {
    pub(crate) fn update(&mut self, value: f64, at: impl FnOnce() -> String) {
        // NaN must count as a failure, never be skipped by a comparison.
        if value.is_nan() || value > self.value {
            self.value = if value.is_nan() { f64::INFINITY } else { value };
            self.at = at();
        }
    }
}

impl fmt::Display for Worst {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // A check that never saw an error above zero has no place to name.
        if self.at.is_empty() {
            write!(f, "{:.3e}", self.value)
        } else {
            write!(f, "{:.3e} (at {})", self.value, self.at)
        }
    }
}

/// Norm-wise relative error of `a` against the reference `b`.
pub(crate) fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    let scale = b.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1e-12);
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()));
    if diff.is_nan() {
        f64::INFINITY
    } else {
        diff / scale
    }
}

/// The entries of `m`, row by row.
pub(crate) fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<f64> {
    (0..R)
        .flat_map(|i| (0..C).map(move |j| m[(i, j)]))
        .collect()
}
