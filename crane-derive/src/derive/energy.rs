//! Kinetic and potential energy of a geometry-declared crane, and `M = d2T/dq'dq'`.
//!
//! A point mass at `p(q)` in a frame turning about z by `phi` moves with
//! `v = dp/dt + phi' e_z x p` (written in the turning frame, which preserves `|v|`), so
//! `T = sum 1/2 m |v|^2 + T_extra` and `V = sum m g z + V_extra`.

use super::lower::lower;
use crate::ir::{map, Ctx, Sym, SymDual, Var};
use crate::parse::ast::{Energy, Frame};
use crane_math::rules::RuleScalar;

/// `(T, V_bodies)`: the kinetic energy and the gravitational potential of the bodies.
pub fn energies<'g>(ctx: &'g Ctx, energy: &Energy, nq: usize) -> (Sym<'g>, Sym<'g>) {
    let leaf = &mut |v: Var| Sym::var(ctx, v);
    let qd: Vec<Sym> = (0..nq).map(|i| Sym::var(ctx, Var::Vel(i))).collect();
    let gravity = energy.gravity.as_ref().map(|g| lower(g, leaf));
    let mut t = energy
        .kinetic
        .as_ref()
        .map_or(Sym::Const(0.0), |k| lower(k, leaf));
    let mut v = Sym::Const(0.0);
    for body in &energy.bodies {
        // A point without a mass carries no energy.
        let Some(mass) = &body.mass else {
            continue;
        };
        let mass = lower(mass, leaf);
        let p: Vec<Sym> = body.position.iter().map(|e| lower(e, leaf)).collect();
        let roots: Vec<_> = p.iter().map(|s| s.id(ctx)).collect();
        let duals = map(ctx, &roots, |v| match v {
            Var::Coord(i) => SymDual::seed(Sym::var(ctx, v), i),
            _ => SymDual::constant_sym(Sym::var(ctx, v)),
        });
        let mut vel: Vec<Sym> = duals
            .iter()
            .map(|d| {
                d.tangents
                    .iter()
                    .fold(Sym::Const(0.0), |s, (i, t)| s.add(&t.mul(&qd[*i])))
            })
            .collect();
        if let Frame::RotatingZ(r) = body.frame {
            vel[0] = vel[0].sub(&qd[r].mul(&p[1]));
            vel[1] = vel[1].add(&qd[r].mul(&p[0]));
        }
        let speed2 = vel.iter().fold(Sym::Const(0.0), |s, c| s.add(&c.powi(2)));
        t = t.add(&Sym::Const(0.5).mul(&mass).mul(&speed2));
        if let Some(g) = &gravity {
            v = v.add(&mass.mul(g).mul(&p[2]));
        }
    }
    (t, v)
}

/// `M_ij = d2T / dq'_i dq'_j` (full, symmetric), by duals applied twice.
pub fn hessian_in_velocities<'g>(ctx: &'g Ctx, t: Sym<'g>, nq: usize) -> Vec<Vec<Sym<'g>>> {
    let seed = |v: Var| match v {
        Var::Vel(i) => SymDual::seed(Sym::var(ctx, v), i),
        _ => SymDual::constant_sym(Sym::var(ctx, v)),
    };
    let grad = &map(ctx, &[t.id(ctx)], seed)[0];
    let roots: Vec<_> = (0..nq).map(|i| grad.tangent(i).id(ctx)).collect();
    let second = map(ctx, &roots, seed);
    (0..nq)
        .map(|i| {
            (0..nq)
                .map(|j| {
                    // The graph is exactly symmetric only up to operand order; use one triangle.
                    let (a, b) = (i.min(j), i.max(j));
                    second[a].tangent(b)
                })
                .collect()
        })
        .collect()
}
