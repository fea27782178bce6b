//! Explicit Coriolis entries against the inertia: `C q'` equal to the Christoffel `C q'`
//! (per row), and `M' - 2C` skew-symmetric (per entry, i.e. `M'_ij = c_ij + c_ji`).
//!
//! The per-entry identity is what attributes a failure to an inertia entry: a wrong `m_ij`
//! breaks `M'_ij = c_ij + c_ji` for a correct `C`, whatever row of `C q'` it then spoils.

use super::locate::{self, Shape};
use super::sample::{describe, differ, Shown, REL_TOL};
use crate::derive::christoffel::mass_dot;
use crate::derive::Dynamics;
use crate::ir::Point;
use crate::ir::{eval, Sym};
use crate::parse::ast::{Model, ModelError, Pos};

fn values(dy: &Dynamics, syms: &[Sym], p: &Point) -> Vec<f64> {
    let roots: Vec<_> = syms.iter().map(|s| s.id(dy.ctx)).collect();
    eval(dy.ctx, &roots, p)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |s, x| s.max(x.abs()))
}

/// One failure of `M'_ij = c_ij + c_ji` (`i <= j`).
struct SkewFailure {
    i: usize,
    j: usize,
    mdot: f64,
    sym: f64,
    point: usize,
}

/// The entries `(i <= j)` breaking `M'_ij = c_ij + c_ji`, each at its first failing sample.
fn skew_failures(dy: &Dynamics, c: &[Vec<Sym>], points: &[Point]) -> Vec<SkewFailure> {
    let n = dy.nq;
    let md = mass_dot(&dy.dm, &dy.qd);
    let mut syms: Vec<Sym> = md.concat();
    syms.extend(c.concat());
    let mut out: Vec<SkewFailure> = Vec::new();
    for (k, p) in points.iter().enumerate() {
        let v = values(dy, &syms, p);
        let (mdv, cv) = v.split_at(n * n);
        let scale = max_abs(mdv).max(max_abs(cv));
        for i in 0..n {
            for j in i..n {
                let (mdot, sym) = (mdv[i * n + j], cv[i * n + j] + cv[j * n + i]);
                if differ(mdot, sym, scale, REL_TOL) && !out.iter().any(|f| (f.i, f.j) == (i, j)) {
                    out.push(SkewFailure {
                        i,
                        j,
                        mdot,
                        sym,
                        point: k,
                    });
                }
            }
        }
    }
    out.sort_by_key(|f| (f.i, f.j));
    out
}

/// Runs the Christoffel (per row) and skew-symmetry (per entry) checks that are enabled.
pub fn check(model: &Model, dy: &Dynamics, points: &[Point]) -> Vec<ModelError> {
    let Some(c) = &dy.coriolis else {
        return Vec::new();
    };
    let n = dy.nq;
    let mut errors = Vec::new();
    let err = |pos: Pos, message: String| ModelError {
        path: model.path.clone(),
        pos,
        message,
    };
    let skew = skew_failures(dy, c, points);
    let label = |i: usize, j: usize| {
        locate::entry(locate::inertia(model), i, j, Shape::Symmetric)
            .map_or_else(|| locate::inertia_label(i, j), |e| e.label.clone())
    };
    // The inconsistent inertia entries row k of the Christoffel C q' depends on: those in
    // row/column k (through M' q') and those that vary with q_k (through dM/dq_k).
    let suspects_of_row = |k: usize| -> Vec<String> {
        skew.iter()
            .filter(|f| f.i == k || f.j == k || !dy.dm[k][f.i][f.j].is_zero())
            .map(|f| label(f.i, f.j))
            .collect()
    };

    if model.checks.christoffel {
        let mut syms = dy.cqd.clone();
        syms.extend(dy.christoffel_cqd.iter().copied());
        let mut reported = vec![false; n];
        for p in points {
            let v = values(dy, &syms, p);
            let (explicit, derived) = v.split_at(n);
            let scale = max_abs(explicit).max(max_abs(derived));
            for k in 0..n {
                if reported[k] || !differ(explicit[k], derived[k], scale, REL_TOL) {
                    continue;
                }
                reported[k] = true;
                let row: Vec<&crate::parse::ast::Entry> = locate::coriolis(model)
                    .iter()
                    .filter(|e| e.row == k)
                    .collect();
                let labels: Vec<&str> = row.iter().map(|e| e.label.as_str()).collect();
                let pos = row
                    .first()
                    .map_or_else(|| locate::fallback(model), |e| e.pos);
                let suspects = suspects_of_row(k);
                let hint = if suspects.is_empty() {
                    "; the inertia entries this row depends on are consistent with the \
                     Coriolis entries, so the slip is in this row of C"
                        .to_string()
                } else {
                    format!(
                        "; this row depends on inertia entries inconsistent with the Coriolis \
                         entries (M'_ij != c_ij + c_ji): {}",
                        suspects.join(", ")
                    )
                };
                errors.push(err(
                    pos,
                    format!(
                        "Coriolis row {} ({}): C q' = {:.6e}, but the Christoffel symbols of \
                         the declared inertia give {:.6e} at {}{hint}; switch off with \
                         `checks: (christoffel: false)`",
                        k + 1,
                        if labels.is_empty() {
                            "no entries".to_string()
                        } else {
                            labels.join(", ")
                        },
                        explicit[k],
                        derived[k],
                        describe(model, p, Shown::Velocities)
                    ),
                ));
            }
        }
    }

    if model.checks.skew_symmetry {
        for f in &skew {
            let m_entry = locate::entry(locate::inertia(model), f.i, f.j, Shape::Symmetric);
            let m_label =
                m_entry.map_or_else(|| locate::inertia_label(f.i, f.j), |e| e.label.clone());
            let c_lab = |a: usize, b: usize| {
                locate::entry(locate::coriolis(model), a, b, Shape::General)
                    .map_or_else(|| format!("c{}{}", a + 1, b + 1), |e| e.label.clone())
            };
            let (cij, cji) = (c_lab(f.i, f.j), c_lab(f.j, f.i));
            let sum = if f.i == f.j {
                format!("2 {cij}")
            } else {
                format!("{cij} + {cji}")
            };
            let pos = m_entry
                .map(|e| e.pos)
                .or_else(|| {
                    locate::entry(locate::coriolis(model), f.i, f.j, Shape::General).map(|e| e.pos)
                })
                .unwrap_or_else(|| locate::fallback(model));
            errors.push(err(
                pos,
                format!(
                    "M' - 2C is not skew-symmetric in entry ({}, {}): d/dt {m_label} = {:.6e} \
                     but {sum} = {:.6e} at {} (check {m_label}, {cij}{}); switch off with \
                     `checks: (skew_symmetry: false)`",
                    f.i + 1,
                    f.j + 1,
                    f.mdot,
                    f.sym,
                    describe(model, &points[f.point], Shown::Velocities),
                    if f.i == f.j {
                        String::new()
                    } else {
                        format!(", {cji}")
                    },
                ),
            ));
        }
    }
    errors
}
