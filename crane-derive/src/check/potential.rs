//! Gravity derived from the potential needs a potential: declared, or that of the bodies of
//! a geometry-declared model.

use super::locate;
use crate::derive::Dynamics;
use crate::parse::ast::{Gravity, Model, ModelError};

/// An error at the first coordinate if gravity is to be `dV/dq` but there is no `V`.
pub fn check(model: &Model, dy: &Dynamics) -> Option<ModelError> {
    (matches!(model.gravity, Gravity::FromPotential) && dy.potential.is_none()).then(|| {
        locate::error(
            model,
            locate::first_coordinate(model),
            "gravity is to be derived from the potential, but no potential is declared".into(),
        )
    })
}
