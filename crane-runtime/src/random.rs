//! The one pseudo-random generator of crane: splitmix64 for seeding and sampling test points,
//! xoshiro256** for the measurement noise, normals by Box-Muller.
//!
//! Written here rather than pulled in as a dependency: runs must be bit-for-bit reproducible
//! for a seed on every platform, which this small generator guarantees (integer arithmetic
//! only, then one `ln`/`sqrt`/`cos`/`sin` per pair of normals).

use nalgebra::SVector;

pub use crane_math::random::{splitmix64, SplitMix64};

/// xoshiro256** (Blackman and Vigna 2018), a fast 64-bit generator with a 2^256 - 1 period.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Xoshiro256StarStar {
    s: [u64; 4],
}

impl Xoshiro256StarStar {
    /// Seeds the state with four splitmix64 outputs of `seed` (never the all-zero state).
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        Self::from_state(s)
    }

    /// Uses `s` as the raw state; an all-zero state is replaced by the seed-0 state.
    pub fn from_state(s: [u64; 4]) -> Self {
        if s == [0; 4] {
            return Self::seed_from_u64(0);
        }
        Xoshiro256StarStar { s }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform on the open interval (0, 1), 53 random bits.
    pub fn uniform_open(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }
}

/// Standard normal samples from a seeded [`Xoshiro256StarStar`] (Box-Muller, pairs cached).
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianNoise {
    rng: Xoshiro256StarStar,
    spare: Option<f64>,
}

impl GaussianNoise {
    /// A generator whose whole output sequence is fixed by `seed`.
    pub fn new(seed: u64) -> Self {
        GaussianNoise {
            rng: Xoshiro256StarStar::seed_from_u64(seed),
            spare: None,
        }
    }

    /// One N(0, 1) sample.
    pub fn standard_normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // Box-Muller: u1 in (0, 1) keeps ln finite.
        let u1 = self.rng.uniform_open();
        let u2 = self.rng.uniform_open();
        let radius = crane_math::sqrt(-2.0 * crane_math::ln(u1));
        let angle = 2.0 * core::f64::consts::PI * u2;
        let (sin, cos) = (crane_math::sin(angle), crane_math::cos(angle));
        self.spare = Some(radius * sin);
        radius * cos
    }

    /// A vector of independent N(0, sigma_i^2) samples.
    pub fn normal_vector<const N: usize>(&mut self, sigma: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::<f64, N>::from_fn(|i, _| sigma[i] * self.standard_normal())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_reference_sequence() {
        // First outputs for seed 0 from Vigna's reference implementation.
        let mut s = 0u64;
        assert_eq!(splitmix64(&mut s), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64(&mut s), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(splitmix64(&mut s), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn xoshiro_matches_reference_sequence() {
        // Reference outputs for the state [1, 2, 3, 4] (as in the rand_xoshiro test suite).
        let mut rng = Xoshiro256StarStar::from_state([1, 2, 3, 4]);
        let expected: [u64; 10] = [
            11520,
            0,
            1509978240,
            1215971899390074240,
            1216172134540287360,
            607988272756665600,
            16172922978634559625,
            8476171486693032832,
            10595114339597558777,
            2904607092377533576,
        ];
        for e in expected {
            assert_eq!(rng.next_u64(), e);
        }
    }

    #[test]
    fn normals_have_unit_moments() {
        let mut g = GaussianNoise::new(7);
        let n = 200_000;
        let (mut s1, mut s2, mut s4) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let z = g.standard_normal();
            s1 += z;
            s2 += z * z;
            s4 += z * z * z * z;
        }
        let nf = n as f64;
        let mean = s1 / nf;
        let var = s2 / nf - mean * mean;
        let kurt = s4 / nf / (var * var);
        // Standard errors: mean 1/sqrt(n) = 2.2e-3, variance sqrt(2/n) = 3.2e-3.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "variance {var}");
        assert!((kurt - 3.0).abs() < 0.1, "kurtosis {kurt}");
    }

    #[test]
    fn same_seed_same_sequence_different_seed_different() {
        let mut a = GaussianNoise::new(42);
        let mut b = GaussianNoise::new(42);
        let mut c = GaussianNoise::new(43);
        let va: Vec<f64> = (0..16).map(|_| a.standard_normal()).collect();
        let vb: Vec<f64> = (0..16).map(|_| b.standard_normal()).collect();
        let vc: Vec<f64> = (0..16).map(|_| c.standard_normal()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
    }
}
