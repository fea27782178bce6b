//! Hand-written models: what a user would write without the generator; the benches' baseline
//! and an independent evaluation path for the tests.

mod cholesky;
pub mod tower_crane;

pub use cholesky::cholesky_solve;
pub use tower_crane::{TowerCrane, TowerCraneParams};
