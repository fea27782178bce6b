//! Generation-time model checks, each a build error naming the entry, its `file:line:col`
//! and a sample point where it fails; each can be switched off in the model file's `checks`.
//! The undriven-coordinate check ([`held`]) looks at one operating point instead.
//!
//! Samples are deterministic (a fixed-seed PRNG), at the default parameters, coordinates in
//! their declared ranges and velocities in `[-1, 1]`; comparisons are relative to the size of
//! the compared quantity at the sample ([`sample::REL_TOL`]).

mod coriolis;
mod gravity;
mod held;
mod inertia;
mod locate;
mod points;
mod sample;

#[cfg(test)]
mod tests;

use crate::derive::Dynamics;
use crate::ir::Point;
use crate::parse::ast::{Model, ModelError};

/// Runs every enabled check; returns the problems found (empty when the model passes).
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
