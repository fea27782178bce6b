//! The inertia may depend on the coordinates only: `M(q)`, never `M(q, q')`. Everything
//! downstream (the Christoffel symbols, the LDL' solve, the state Jacobian) assumes it.

use super::locate;
use crate::derive::Dynamics;
use crate::ir::{NodeId, Sym, Var};
use crate::parse::ast::{Model, ModelError};

/// For a geometry-declared model, one error at the energy declaration if `M = d2T/dq'dq'`
/// depends on the velocities; for explicit entries, one error per entry that does.
pub fn check(model: &Model, dy: &Dynamics) -> Vec<ModelError> {
    // A constant depends on nothing (and is not interned into the graph just to be asked).
    let node = |s: &Sym| s.as_const().is_none().then(|| s.id(dy.ctx));
    let on_velocities =
        |roots: &[NodeId]| (dy.ctx.borrow()).depends_on(roots, |v| matches!(v, Var::Vel(_)));
    if let Some(energy) = &model.energy {
        let roots: Vec<_> = dy.mass.iter().flatten().filter_map(node).collect();
        if !on_velocities(&roots) {
            return Vec::new();
        }
        return vec![locate::error(
            model,
            energy.pos,
            "the kinetic energy is not quadratic in the velocities, so M = d2T/dq'dq' \
             depends on them"
                .into(),
        )];
    }
    model
        .inertia
        .iter()
        .filter(|e| on_velocities(&node(&dy.mass[e.row][e.col]).into_iter().collect::<Vec<_>>()))
        .map(|e| {
            locate::error(
                model,
                e.pos,
                format!("inertia entry {} must not depend on velocities", e.label),
            )
        })
        .collect()
}
