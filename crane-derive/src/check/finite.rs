//! Constants the derivation folded must be finite: an infinite or NaN constant in `x'`, `A`,
//! `B`, `M` or a named point is a division by zero (or an overflow) in the model itself, not
//! something the generated code could report at run time.

use super::locate;
use crate::derive::Dynamics;
use crate::ir::Sym;
use crate::parse::ast::{Model, ModelError};

/// One error at the first coordinate if any emitted constant is not finite.
pub fn check(model: &Model, dy: &Dynamics) -> Option<ModelError> {
    let mut constants = (dy.xdot.iter())
        .chain(dy.a.iter().flatten())
        .chain(dy.g.iter().flatten())
        .chain(dy.mass.iter().flatten())
        .chain(dy.points.iter().flatten())
        .filter_map(Sym::as_const);
    constants.any(|c| !c.is_finite()).then(|| {
        locate::error(
            model,
            locate::first_coordinate(model),
            "the dynamics contain a constant that is not finite (a division by zero?)".into(),
        )
    })
}
