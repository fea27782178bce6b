//! Generation-time model checks, each a build error naming the entry and its
//! `file:line:col`, run by the driver in three passes, each only if the previous passed:
//!
//! 1. [`study`]: the model file's references to other files ([`before_derivation`]);
//! 2. [`velocities`], [`potential`], [`singular`], [`finite`]: what the derivation shows
//!    exactly, whatever the sample (an inertia that depends on velocities, gravity from a
//!    potential that is not there, a constant pivot that is not positive, a constant that is
//!    not finite) ([`exact`]); always on;
//! 3. the sampled consistency checks ([`run`]), each naming a sample point where it fails
//!    and each switchable in the model file's `checks`. The undriven-coordinate check
//!    ([`held`]) looks at one operating point instead.
//!
//! Samples are deterministic (a fixed-seed PRNG), at the default parameters, coordinates in
//! their declared ranges and velocities in `[-1, 1]`; comparisons are relative to the size of
//! the compared quantity at the sample ([`sample::REL_TOL`]).

mod coriolis;
mod finite;
mod gravity;
mod held;
mod inertia;
mod locate;
mod points;
mod potential;
mod sample;
mod singular;
mod study;
mod velocities;

#[cfg(test)]
mod tests;

use crate::derive::Dynamics;
use crate::ir::Point;
use crate::parse::ast::{Model, ModelError};

/// The checks of the model file itself, before anything is derived from it: `model_abs` is
/// its resolved path.
pub fn before_derivation(model: &Model, model_abs: &str) -> Vec<ModelError> {
    study::check(model, model_abs).into_iter().collect()
}

/// The exact checks of the derived dynamics (no sampling; not switchable).
pub fn exact(model: &Model, dy: &Dynamics) -> Vec<ModelError> {
    let mut errors = velocities::check(model, dy);
    errors.extend(potential::check(model, dy));
    errors.extend(singular::check(model, dy));
    errors.extend(finite::check(model, dy));
    errors
}

/// Runs every enabled sampled check; returns the problems found (empty when the model passes).
pub fn run(model: &Model, dy: &Dynamics) -> Vec<ModelError> {
    let points: Vec<Point> = sample::points(model, model.checks.samples.max(1));
    let mut errors = Vec::new();
    if model.checks.positive_definite {
        errors.extend(inertia::check(model, dy, &points));
    }
    errors.extend(coriolis::check(model, dy, &points));
    if model.checks.potential_gradient {
        errors.extend(gravity::check(model, dy, &points));
    }
    if model.checks.point_inertia {
        errors.extend(points::check(model, dy, &points));
    }
    if model.checks.undriven_held {
        errors.extend(held::check(model, dy, &points));
    }
    errors
}
