//! The test battery: one set of helpers that cross-checks every evaluation path of any model
//! (generated, hand-written, dual numbers of a generic path, finite differences, reference
//! data), so that every
//! new model gets the whole battery by calling [`battery`].
//!
//! Every check returns the worst error it saw, so tests assert on it and tools (`crane check`)
//! print it.

pub mod counting_allocator;
pub mod fixtures;
pub mod handwritten;

mod cases;
mod checks;
mod dual_path;
mod measure;
mod rng;

pub use cases::{load_cases, Case, CaseError};
pub use checks::{
    battery, compare_models, compare_with_cases, energy_drift, jacobian_vs_finite_differences,
    mass_matrix_spd, point_jacobian_vs_finite_differences, skew_symmetry, BatteryReport,
    CaseComparison, Worst,
};
pub use dual_path::{dual_linearize, jacobian_vs_dual};
pub use rng::{random_state, SplitMix64};
