//! Every coordinate that no input drives must be held at rest by the potential forces.
//!
//! At the operating point `q0` (each coordinate at 0 if 0 lies in its declared range, else at
//! the middle of the range; parameters at their defaults) and for the set `U` of undriven
//! coordinates, nothing but `G` acts on `U` at rest, so `q0` is a rest state only if
//! `G_U(q0) = 0`, and a stable one only if the stiffness `K = dG_U/dq_U (q0)` is positive
//! definite (its symmetric part: `dq_U' K dq_U > 0`, a restoring force for every
//! displacement). A coordinate failing either accelerates away or drifts, and no controller
//! acting through the other inputs holds it there.

use super::sample::{describe, differ, Shown, REL_TOL};
use crate::derive::{ldl, Dynamics};
use crate::ir::{eval, map, Point, Sym, SymDual, Var};
use crate::parse::ast::{Model, ModelError};

/// The operating point `q0` (zero velocities and inputs).
pub fn operating_point(model: &Model) -> Point {
    Point {
        params: model.params.iter().map(|p| p.default).collect(),
        q: model
            .coordinates
            .iter()
            .map(|c| match c.range {
                (lo, hi) if lo <= 0.0 && 0.0 <= hi => 0.0,
                (lo, hi) => 0.5 * (lo + hi),
            })
            .collect(),
        qd: vec![0.0; model.coordinates.len()],
        u: vec![0.0; model.inputs.len()],
    }
}

/// The generalized force's unit for a coordinate's unit.
fn force_unit(unit: &str) -> &'static str {
    match unit {
        "m" => " N",
        "rad" => " N m",
        _ => "",
    }
}

/// The first undriven coordinate not held at `q0`, as an error; `samples` set the scale
/// against which `G_U(q0)` counts as zero.
pub fn check(model: &Model, dy: &Dynamics, samples: &[Point]) -> Option<ModelError> {
    let n = dy.nq;
    let undriven: Vec<usize> = (0..n)
        .filter(|&k| model.inputs.iter().all(|u| u.drives != k))
        .collect();
    if undriven.is_empty() {
        return None;
    }
    let q0 = operating_point(model);
    let roots: Vec<_> = dy.gravity.iter().map(|s| s.id(dy.ctx)).collect();
    let g0 = eval(dy.ctx, &roots, &q0);
    // The size of the gravity forces of this model, below which G_U(q0) is rounding.
    let scale = samples
        .iter()
        .chain(std::iter::once(&q0))
        .flat_map(|p| eval(dy.ctx, &roots, p))
        .fold(0.0f64, |s, x| s.max(x.abs()));
    let at = describe(model, &q0, Shown::Coordinates);
    let error = |k: usize, why: String| ModelError {
        path: model.path.clone(),
        pos: model.coordinates[k].pos,
        message: format!(
            "coordinate `{}` has no input and nothing holds it: {why}; drive it by an input or \
             switch off with `checks: (undriven_held: false)`",
            model.coordinates[k].name
        ),
    };
    if let Some(&k) = undriven
        .iter()
        .find(|&&k| differ(g0[k], 0.0, scale, REL_TOL))
    {
        let c = &model.coordinates[k];
        return Some(error(
            k,
            format!(
                "at rest at the operating point {at} gravity gives G_{} = {}{}, so it accelerates",
                c.name,
                g0[k],
                force_unit(&c.unit)
            ),
        ));
    }
    let duals = map(dy.ctx, &roots, |v| match v {
        Var::Coord(i) => SymDual::seed(Sym::var(dy.ctx, v), i),
        _ => SymDual::constant_sym(Sym::var(dy.ctx, v)),
    });
    let stiffness: Vec<_> = undriven
        .iter()
        .flat_map(|&i| undriven.iter().map(move |&j| (i, j)))
        .map(|(i, j)| duals[i].tangent(j).id(dy.ctx))
        .collect();
    let kv = eval(dy.ctx, &stiffness, &q0);
    let u = undriven.len();
    let sym: Vec<Vec<f64>> = (0..u)
        .map(|a| {
            (0..u)
                .map(|b| 0.5 * (kv[a * u + b] + kv[b * u + a]))
                .collect()
        })
        .collect();
    let name = |k: usize| model.coordinates[k].name.as_str();
    if let Some(a) =
        (0..u).find(|&a| sym[a][a].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater))
    {
        let k = undriven[a];
        return Some(error(
            k,
            format!(
                "at the operating point {at} gravity has no restoring force on it \
                 (dG_{}/d{} = {}), so it drifts",
                name(k),
                name(k),
                sym[a][a]
            ),
        ));
    }
    let f = ldl::factor(&sym);
    let bad =
        f.d.iter()
            .position(|d| d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater))?;
    let names: Vec<&str> = undriven.iter().map(|&k| name(k)).collect();
    Some(error(
        undriven[bad],
        format!(
            "at the operating point {at} the stiffness dG/dq of the undriven coordinates ({}) \
             is not positive definite (LDL' pivot {} is {:.6e}), so some displacement meets no \
             restoring force",
            names.join(", "),
            bad + 1,
            f.d[bad]
        ),
    ))
}
