//! Random test states, drawn with the runtime's one generator.

use crane_runtime::model::ModelInfo;
pub use crane_runtime::random::SplitMix64;
use nalgebra::SVector;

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
