//! Explicit gravity entries against the gradient of the declared potential, per entry.

use super::locate::{self, Shape};
use super::sample::{describe, differ, Shown, REL_TOL};
use crate::derive::Dynamics;
use crate::ir::eval;
use crate::ir::Point;
use crate::parse::ast::{Gravity, Model, ModelError};

/// Entries `G_k` that differ from `dV/dq_k`, each at its first failing sample.
pub fn check(model: &Model, dy: &Dynamics, points: &[Point]) -> Vec<ModelError> {
    let (Gravity::Explicit(_), Some(grad)) = (&model.gravity, &dy.potential_gradient) else {
        return Vec::new();
    };
    let n = dy.nq;
    let mut roots: Vec<_> = dy.gravity.iter().map(|s| s.id(dy.ctx)).collect();
    roots.extend(grad.iter().map(|s| s.id(dy.ctx)));
    let mut reported = vec![false; n];
    let mut errors = Vec::new();
    for p in points {
        let v = eval(dy.ctx, &roots, p);
        let (g, dv) = v.split_at(n);
        let scale = g.iter().chain(dv).fold(0.0f64, |s, x| s.max(x.abs()));
        for k in 0..n {
            if reported[k] || !differ(g[k], dv[k], scale, REL_TOL) {
                continue;
            }
            reported[k] = true;
            let e = locate::entry(locate::gravity(model), k, 0, Shape::General);
            let label = e.map_or_else(|| format!("G{}", k + 1), |e| e.label.clone());
            let pos = e
                .map(|e| e.pos)
                .or_else(|| model.potential.as_ref().map(|v| v.pos()))
                .unwrap_or_else(|| locate::fallback(model));
            errors.push(ModelError {
                path: model.path.clone(),
                pos,
                message: format!(
                    "gravity entry {label} = {:.6e}, but the gradient of the potential gives \
                     dV/d{} = {:.6e} at {}; switch off with `checks: (potential_gradient: false)`",
                    g[k],
                    model.coordinates[k].name,
                    dv[k],
                    describe(model, p, Shown::Coordinates)
                ),
            });
        }
    }
    errors
}
