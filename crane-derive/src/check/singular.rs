//! An inertia whose LDL' factorization has a constant pivot that is not positive is singular
//! (or indefinite) everywhere, whatever the parameters: refused before any sample is drawn.
//! Pivots that depend on the coordinates or parameters are the sampled [`super::inertia`]
//! check's, and the generated code tests them at run time.

use super::locate;
use crate::derive::Dynamics;
use crate::parse::ast::{Model, ModelError};

/// One error per constant pivot that is NaN or not positive, at the first coordinate.
pub fn check(model: &Model, dy: &Dynamics) -> Vec<ModelError> {
    dy.ldl
        .d
        .iter()
        .enumerate()
        .filter_map(|(j, d)| d.as_const().map(|c| (j, c)))
        .filter(|&(_, c)| c.is_nan() || c <= 0.0)
        .map(|(j, c)| {
            locate::error(
                model,
                locate::first_coordinate(model),
                format!(
                    "the inertia matrix is singular: LDL' pivot {} is {c}",
                    j + 1
                ),
            )
        })
        .collect()
}
