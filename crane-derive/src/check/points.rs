//! The inertia entries of a model with a `points` section against the inertia of its point
//! masses: with `J_i = dr_i/dq` the position Jacobian of point `i` (world frame) and
//! `T_extra` the section's `kinetic` term,
//!
//! ```text
//! M(q) = sum_i m_i J_i(q)' J_i(q) + d2 T_extra / dq' dq'
//! ```
//!
//! entry by entry at the sample points, i.e. `1/2 q' M q'` is the kinetic energy
//! `sum_i 1/2 m_i |r_i'|^2 + T_extra`. This is how a geometry-declared model's `M` is
//! derived, so the check holds exactly (up to rounding) for a consistent file.

use super::locate::{self, Shape};
use super::sample::{describe, differ, Shown, REL_TOL};
use crate::derive::energy::{energies, hessian_in_velocities};
use crate::derive::Dynamics;
use crate::ir::{eval, Point};
use crate::parse::ast::{Energy, Model, ModelError};

/// Entries `m_ij` (`i <= j`) that differ from the points' inertia, each at its first failing
/// sample; nothing if the model has no `points` section with a mass or a `kinetic` term.
pub fn check(model: &Model, dy: &Dynamics, points: &[Point]) -> Vec<ModelError> {
    let Some(section) = &model.point_section else {
        return Vec::new();
    };
    if section.kinetic.is_none() && model.points.iter().all(|p| p.mass.is_none()) {
        return Vec::new();
    }
    let n = dy.nq;
    let energy = Energy {
        bodies: model.points.clone(),
        kinetic: section.kinetic.clone(),
        gravity: None,
        pos: section.pos,
    };
    let (t, _) = energies(dy.ctx, &energy, n);
    let from_points = hessian_in_velocities(dy.ctx, t, n);
    let mut roots: Vec<_> = dy.mass.iter().flatten().map(|s| s.id(dy.ctx)).collect();
    roots.extend(from_points.iter().flatten().map(|s| s.id(dy.ctx)));
    let mut reported = vec![false; n * n];
    let mut errors = Vec::new();
    for p in points {
        let v = eval(dy.ctx, &roots, p);
        let (declared, derived) = v.split_at(n * n);
        let scale = v.iter().fold(0.0f64, |s, x| s.max(x.abs()));
        for i in 0..n {
            for j in i..n {
                let k = i * n + j;
                if reported[k] || !differ(declared[k], derived[k], scale, REL_TOL) {
                    continue;
                }
                reported[k] = true;
                let entry = locate::entry(locate::inertia(model), i, j, Shape::Symmetric);
                let (label, pos, given) = match entry {
                    Some(e) => (e.label.clone(), e.pos, "is"),
                    None => (locate::inertia_label(i, j), section.pos, "(not given) is"),
                };
                errors.push(ModelError {
                    path: model.path.clone(),
                    pos,
                    message: format!(
                        "inertia entry {label} {given} {:.6e}, but the masses of the `points` \
                         section{} give {:.6e} at {} (M = sum m_i J_i' J_i{}, J_i the \
                         position Jacobian of point i); switch off with \
                         `checks: (point_inertia: false)`",
                        declared[k],
                        if section.kinetic.is_some() {
                            " and its `kinetic` term"
                        } else {
                            ""
                        },
                        derived[k],
                        describe(
                            model,
                            p,
                            if section.kinetic.is_some() {
                                Shown::Velocities
                            } else {
                                Shown::Coordinates
                            },
                        ),
                        if section.kinetic.is_some() {
                            " + d2T_kinetic/dq'dq'"
                        } else {
                            ""
                        },
                    ),
                });
            }
        }
    }
    errors
}
