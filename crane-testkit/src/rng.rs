//! A tiny deterministic PRNG for sampling test states (no dependency, reproducible by seed).

use crane_runtime::model::ModelInfo;
use nalgebra::SVector;

/// SplitMix64: fast, statistically fine for sampling test points.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// A random state: coordinates inside the model's declared ranges, velocities in `[-1, 1]`.
pub fn random_state<const NX: usize>(info: &ModelInfo, rng: &mut SplitMix64) -> SVector<f64, NX> {
    SVector::from_fn(|i, _| {
        let coord = info.coordinates.get(i / 2);
        match (i % 2, coord) {
            (0, Some(c)) => rng.range(c.range.0, c.range.1),
            _ => rng.range(-1.0, 1.0),
        }
    })
}
