//! Inertia positive definite at sampled points of the coordinate ranges.
//!
//! On failure the message names an entry: a non-positive diagonal entry `m_ii`, else an
//! off-diagonal `m_ij` with `m_ij^2 >= m_ii m_jj` (which rules out definiteness on its own),
//! else the failing LDL' pivot's diagonal entry.

use super::locate::{self, Shape};
use super::sample::{describe, Shown};
use crate::derive::{ldl, Dynamics};
use crate::ir::eval;
use crate::ir::Point;
use crate::parse::ast::{Model, ModelError};

/// The first sample at which `M` is not positive definite, as an error.
pub fn check(model: &Model, dy: &Dynamics, points: &[Point]) -> Option<ModelError> {
    let n = dy.nq;
    let roots: Vec<_> = dy.mass.iter().flatten().map(|s| s.id(dy.ctx)).collect();
    for p in points {
        let flat = eval(dy.ctx, &roots, p);
        let m: Vec<Vec<f64>> = flat.chunks(n).map(<[f64]>::to_vec).collect();
        let f = ldl::factor(&m);
        let Some(bad) =
            f.d.iter()
                .position(|d| d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater))
        else {
            continue;
        };
        let (i, j, why) = if let Some(i) =
            (0..n).find(|&i| m[i][i].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater))
        {
            (i, i, format!("the diagonal entry is {:.6e}", m[i][i]))
        } else if let Some((i, j)) = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .find(|&(i, j)| m[i][j] * m[i][j] >= m[i][i] * m[j][j])
        {
            (
                i,
                j,
                format!(
                    "|{}| = {:.6e} is not below sqrt(m{}{} m{}{}) = {:.6e}",
                    locate::inertia_label(i, j),
                    m[i][j].abs(),
                    i + 1,
                    i + 1,
                    j + 1,
                    j + 1,
                    (m[i][i] * m[j][j]).sqrt()
                ),
            )
        } else if let Some((i, j)) = culprit(&m, bad) {
            (
                i,
                j,
                format!(
                    "LDL' pivot {} is {:.6e}, and without {} the matrix would be positive \
                     definite there",
                    bad + 1,
                    f.d[bad],
                    locate::inertia_label(i, j)
                ),
            )
        } else {
            (
                bad,
                bad,
                format!("LDL' pivot {} is {:.6e}", bad + 1, f.d[bad]),
            )
        };
        let e = locate::entry(locate::inertia(model), i, j, Shape::Symmetric);
        let label = e.map_or_else(|| locate::inertia_label(i, j), |e| e.label.clone());
        return Some(ModelError {
            path: model.path.clone(),
            pos: e.map_or_else(|| locate::fallback(model), |e| e.pos),
            message: format!(
                "inertia matrix not positive definite at {} (entry {label}: {why}); \
                 switch off with `checks: (positive_definite: false)`",
                describe(model, p, Shown::Coordinates)
            ),
        });
    }
    None
}

/// An off-diagonal entry of the leading block up to `bad` whose removal makes `m` positive
/// definite, preferring the one that leaves the largest smallest pivot.
fn culprit(m: &[Vec<f64>], bad: usize) -> Option<(usize, usize)> {
    let mut best: Option<((usize, usize), f64)> = None;
    for i in 0..=bad {
        for j in i + 1..m.len() {
            if m[i][j] == 0.0 || (j > bad && i > bad) {
                continue;
            }
            let mut t = m.to_vec();
            t[i][j] = 0.0;
            t[j][i] = 0.0;
            let min = ldl::factor(&t)
                .d
                .iter()
                .fold(f64::INFINITY, |a, &d| a.min(d));
            if min > 0.0 && best.is_none_or(|(_, b)| min > b) {
                best = Some(((i, j), min));
            }
        }
    }
    best.map(|b| b.0)
}
