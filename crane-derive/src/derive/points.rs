//! The named points in the world frame and their position Jacobians.
//!
//! A point written at `p = (a, b, z)` in a frame turning about z by `phi` is at
//! `r = (a cos phi - b sin phi, a sin phi + b cos phi, z)`; in the inertial frame `r = p`.
//! `J = dr/dq` comes from forward-mode duals seeded on the coordinates, so `r' = J q'` and a
//! point mass `m` has kinetic energy `1/2 m |J q'|^2`: the `T` of [`super::energy`], which
//! writes the same velocity in the turning frame.

use super::lower::lower;
use crate::ir::{map, Ctx, Sym, SymDual, Var};
use crate::parse::ast::{Frame, Func, PointMass};
use crane_math::rules::RuleScalar;

/// `r(q)` of `point`, world frame.
pub fn world_position<'g>(ctx: &'g Ctx, point: &PointMass) -> [Sym<'g>; 3] {
    let leaf = &mut |v: Var| Sym::var(ctx, v);
    let [a, b, z] = [0, 1, 2].map(|k| lower(&point.position[k], leaf));
    match point.frame {
        Frame::Inertial => [a, b, z],
        Frame::RotatingZ(i) => {
            let phi = Sym::var(ctx, Var::Coord(i));
            let (s, c) = (phi.apply(Func::Sin), phi.apply(Func::Cos));
            [a.mul(&c).sub(&b.mul(&s)), a.mul(&s).add(&b.mul(&c)), z]
        }
    }
}

/// `J[a][j] = d r_a / d q_j` of a world-frame position `r` (`nq` columns).
pub fn position_jacobian<'g>(ctx: &'g Ctx, r: &[Sym<'g>; 3], nq: usize) -> [Vec<Sym<'g>>; 3] {
    let roots: Vec<_> = r.iter().map(|s| s.id(ctx)).collect();
    let duals = map(ctx, &roots, |v| match v {
        Var::Coord(i) => SymDual::seed(Sym::var(ctx, v), i),
        _ => SymDual::constant_sym(Sym::var(ctx, v)),
    });
    [0, 1, 2].map(|a| (0..nq).map(|j| duals[a].tangent(j)).collect())
}
