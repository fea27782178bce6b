//! `impl X { consts; core_* }`: the model's sizes and one private `#[inline(always)]`
//! straight-line core per quantity, which checks its inputs, pivots and outputs and writes
//! the non-zero outputs through sink closures (`out_a(i, j, value)`). The array functions and
//! the nalgebra trait methods are thin wrappers, so the code exists once for both layouts.

use super::body::{Arg, Check, Ctx, Leaves, Pivots, Spec};
use crate::derive::Dynamics;
use std::fmt::Write;

/// A checked body over `q`/`qd` arrays (a Lagrangian term: no solve, no pivots).
const fn on_coordinates(args: &'static [Arg]) -> Spec<'static> {
    Spec {
        leaves: Leaves::Coordinates,
        check: Check::Finite {
            args,
            pivots: Pivots::Ignore,
        },
        tail: Some("Ok(())"),
    }
}

/// A checked body over the state `x` (and input `u`), solving with M.
const fn on_state(args: &'static [Arg]) -> Spec<'static> {
    Spec {
        leaves: Leaves::State,
        check: Check::Finite {
            args,
            pivots: Pivots::Check,
        },
        tail: Some("Ok(())"),
    }
}

/// One core function's signature.
struct Core<'a> {
    name: &'a str,
    doc: &'a str,
    args: String,
    sinks: String,
}

/// `impl {ty} { NQ, NX, NU, NY, core_* }`. `c` gives `M`, `C q'`, `G`, `d`, `V`, `f`, `g`
/// and `x'`; `lin` (the same model, possibly with another verified-equal `C q'`) gives the
/// linearization.
pub fn emit(w: &mut String, c: &Ctx, lin: &Ctx, ty: &str, params: &str) {
    let dy: &Dynamics = c.dy;
    let (nq, nu) = (dy.nq, dy.nu);
    let nx = 2 * nq;
    let ny = c.model.outputs.len();
    let _ = writeln!(
        w,
        "#[allow(non_snake_case, unused_variables, clippy::all, clippy::pedantic)]"
    );
    let _ = writeln!(w, "impl {ty} {{");
    let _ = writeln!(
        w,
        "    /// Number of generalized coordinates.\n    pub const NQ: usize = {nq};"
    );
    let _ = writeln!(
        w,
        "    /// Number of states (interleaved `[q1, q1', ...]`).\n    pub const NX: usize = {nx};"
    );
    let _ = writeln!(
        w,
        "    /// Number of inputs.\n    pub const NU: usize = {nu};"
    );
    let _ = writeln!(
        w,
        "    /// Number of measured outputs.\n    pub const NY: usize = {ny};"
    );
    let _ = writeln!(
        w,
        "    /// Number of named points.\n    pub const NP: usize = {};\n",
        dy.points.len()
    );

    let core = |w: &mut String, sig: Core, body: String| {
        let _ = writeln!(w, "    /// {}", sig.doc);
        let _ = writeln!(w, "    #[inline(always)]");
        let _ = writeln!(
            w,
            "    fn {}(p: &{params}, {}, {}) -> ::core::result::Result<(), ::crane_runtime::DynamicsError> {{",
            sig.name, sig.args, sig.sinks
        );
        w.push_str(&body);
        let _ = writeln!(w, "    }}\n");
    };
    let vsink = |n: &str| format!("mut {n}: impl FnMut(usize, f64)");
    let msink = |n: &str| format!("mut {n}: impl FnMut(usize, usize, f64)");
    let qa = format!("q: &[f64; {nq}]");
    let qqd = format!("{qa}, qd: &[f64; {nq}]");
    let xa = format!("x: &[f64; {nx}]");
    let xu = format!("{xa}, u: &[f64; {nu}]");
    use Arg::{Qd, Q, U, X};

    let sig = |name, doc, args: &String, sinks: String| Core {
        name,
        doc,
        args: args.clone(),
        sinks,
    };
    core(
        w,
        sig(
            "core_mass_matrix",
            "`M(q)`: writes the non-zero entries.",
            &qa,
            msink("out"),
        ),
        c.body(on_coordinates(&[Q]), c.matrix("out", &dy.mass, "M")),
    );
    core(
        w,
        sig(
            "core_coriolis_qd",
            "`C(q, q') q'`: writes the non-zero entries.",
            &qqd,
            vsink("out"),
        ),
        c.body(on_coordinates(&[Q, Qd]), c.vector("out", &dy.cqd, "C q'")),
    );
    core(
        w,
        sig(
            "core_gravity",
            "`G(q)`: writes the non-zero entries.",
            &qa,
            vsink("out"),
        ),
        c.body(on_coordinates(&[Q]), c.vector("out", &dy.gravity, "G")),
    );
    core(
        w,
        sig(
            "core_dissipation",
            "`d(q, q')`: writes the non-zero entries.",
            &qqd,
            vsink("out"),
        ),
        c.body(
            on_coordinates(&[Q, Qd]),
            c.vector("out", &dy.dissipation, "d"),
        ),
    );
    if let Some(v) = &dy.potential {
        core(
            w,
            sig("core_potential", "`V(q)`.", &qa, vsink("out")),
            c.body(
                on_coordinates(&[Q]),
                c.vector("out", std::slice::from_ref(v), "V"),
            ),
        );
    }
    core(
        w,
        sig(
            "core_f",
            "`f(x)`: writes the non-zero entries.",
            &xa,
            vsink("out"),
        ),
        c.body(on_state(&[X]), c.vector("out", &dy.f, "f")),
    );
    core(
        w,
        sig(
            "core_g",
            "`g(x)`: writes the non-zero entries.",
            &xa,
            msink("out"),
        ),
        c.body(on_state(&[X]), c.matrix("out", &dy.g, "g")),
    );
    core(
        w,
        sig(
            "core_xdot",
            "`x' = f(x) + g(x) u` with one solve of `M q'' = S u - h`.",
            &xu,
            vsink("out"),
        ),
        c.body(on_state(&[X, U]), c.vector("out", &dy.xdot, "x'")),
    );
    let mut lin_out = lin.vector("out_x", &lin.dy.xdot, "x'");
    lin_out.extend(lin.matrix("out_a", &lin.dy.a, "A"));
    lin_out.extend(lin.matrix("out_b", &lin.dy.g, "B"));
    core(
        w,
        sig(
            "core_linearize",
            "`x'`, `A = d(f + g u)/dx` and `B = g(x)` in one pass.",
            &xu,
            format!("{}, {}, {}", vsink("out_x"), msink("out_a"), msink("out_b")),
        ),
        lin.body(on_state(&[X, U]), lin_out),
    );
    if !dy.points.is_empty() {
        let p4 = "mut out: impl FnMut(usize, usize, usize, f64)";
        core(
            w,
            sig(
                "core_points",
                "The named points `r_i(q)`, world frame: writes the non-zero `r_{i,a}`.",
                &qa,
                msink("out"),
            ),
            c.body(
                on_coordinates(&[Q]),
                c.entries(
                    dy.points.iter().enumerate().flat_map(|(i, r)| {
                        r.iter()
                            .enumerate()
                            .map(move |(a, s)| (format!("out({i}, {a}, {{}});"), s))
                    }),
                    "points",
                ),
            ),
        );
        core(
            w,
            sig(
                "core_point_jacobian",
                "`d r_{i,a} / d q_j`: writes the non-zero entries as `out(i, a, j, v)`.",
                &qa,
                p4.to_string(),
            ),
            c.body(
                on_coordinates(&[Q]),
                c.entries(
                    dy.point_jacobian.iter().enumerate().flat_map(|(i, jac)| {
                        jac.iter().enumerate().flat_map(move |(a, row)| {
                            row.iter()
                                .enumerate()
                                .map(move |(j, s)| (format!("out({i}, {a}, {j}, {{}});"), s))
                        })
                    }),
                    "point Jacobian",
                ),
            ),
        );
    }
    let _ = writeln!(w, "}}\n");
}
