//! The control library's integration tests, one module per part, in one test binary: each
//! binary links the library and instantiates its generic stack for the hand-written models
//! again, so one binary builds once what six built six times.

mod counting_allocator;
mod disturbance;
mod energy;
mod filter;
mod nmpc;
mod riccati;
mod shaping;

use crane_testkit::handwritten::TowerCraneParams;

/// The hand-written tower crane without friction (the modules' common plant).
fn frictionless() -> TowerCraneParams {
    TowerCraneParams {
        w1: 0.0,
        w2: 0.0,
        w3: 0.0,
        w4: 0.0,
        ..TowerCraneParams::default()
    }
}
