//! `impl X { consts; core_* }`: the model's sizes and one private `#[inline(always)]`
//! straight-line core per quantity, which checks its inputs, pivots and outputs and writes
//! the non-zero outputs through sink closures (`out_a(i, j, value)`). The nalgebra trait
//! methods hold the cores (out of line) and the array functions convert their results (the
//! named points the other way round), so the code is compiled once for both layouts.

use super::body::{Arg, Check, Ctx, Leaves, Pivots, Spec, Tail};
use super::function::Write;
use super::lit::index;
use crate::derive::Dynamics;
use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};

/// A checked body over `q`/`qd` arrays (a Lagrangian term: no solve, no pivots).
const fn on_coordinates(args: &'static [Arg]) -> Spec {
    Spec {
        leaves: Leaves::Coordinates,
        check: Check::Finite {
            args,
            pivots: Pivots::Ignore,
        },
        tail: Tail::Ok,
    }
}

/// A checked body over the state `x` (and input `u`), solving with M.
const fn on_state(args: &'static [Arg]) -> Spec {
    Spec {
        leaves: Leaves::State,
        check: Check::Finite {
            args,
            pivots: Pivots::Check,
        },
        tail: Tail::Ok,
    }
}

/// `mut {name}: impl FnMut(usize, .., f64)`, a sink taking `indices` indices.
fn sink(name: &str, indices: usize) -> TokenStream {
    let name = format_ident!("{}", name);
    let usize = (0..indices).map(|_| quote!(usize));
    quote!(mut #name: impl FnMut(#(#usize,)* f64))
}

/// `impl {ty} { NQ, NX, NU, NY, core_* }`. `c` gives `M`, `C q'`, `G`, `d`, `V`, `f`, `g`
/// and `x'`; `lin` (the same model, possibly with another verified-equal `C q'`) gives the
/// linearization.
pub fn emit(c: &Ctx, lin: &Ctx, ty: &Ident, params: &Ident) -> TokenStream {
    let dy: &Dynamics = c.dy;
    let (nq, nu) = (dy.nq, dy.nu);
    let nx = 2 * nq;
    let ny = c.model.outputs.len();
    let np = dy.points.len();
    let (nq_, nx_, nu_, ny_, np_) = (index(nq), index(nx), index(nu), index(ny), index(np));

    let core = |name: &str, doc: &str, args: &TokenStream, sinks: TokenStream, body| {
        let (name, doc) = (format_ident!("{}", name), format!(" {doc}"));
        quote! {
            #[doc = #doc]
            #[inline(always)]
            fn #name(p: &#params, #args, #sinks) -> ::core::result::Result<(), ::crane_runtime::DynamicsError> {
                #body
            }
        }
    };
    let qa = quote!(q: &[f64; #nq_]);
    let qqd = quote!(#qa, qd: &[f64; #nq_]);
    let xa = quote!(x: &[f64; #nx_]);
    let xu = quote!(#xa, u: &[f64; #nu_]);
    use Arg::{Qd, Q, U, X};

    let mut cores = vec![
        core(
            "core_mass_matrix",
            "`M(q)`: writes the non-zero entries.",
            &qa,
            sink("out", 2),
            c.body(on_coordinates(&[Q]), c.matrix("out", &dy.mass, "M")),
        ),
        core(
            "core_coriolis_qd",
            "`C(q, q') q'`: writes the non-zero entries.",
            &qqd,
            sink("out", 1),
            c.body(on_coordinates(&[Q, Qd]), c.vector("out", &dy.cqd, "C q'")),
        ),
        core(
            "core_gravity",
            "`G(q)`: writes the non-zero entries.",
            &qa,
            sink("out", 1),
            c.body(on_coordinates(&[Q]), c.vector("out", &dy.gravity, "G")),
        ),
        core(
            "core_dissipation",
            "`d(q, q')`: writes the non-zero entries.",
            &qqd,
            sink("out", 1),
            c.body(
                on_coordinates(&[Q, Qd]),
                c.vector("out", &dy.dissipation, "d"),
            ),
        ),
    ];
    if let Some(v) = &dy.potential {
        cores.push(core(
            "core_potential",
            "`V(q)`.",
            &qa,
            sink("out", 1),
            c.body(
                on_coordinates(&[Q]),
                c.vector("out", std::slice::from_ref(v), "V"),
            ),
        ));
    }
    cores.push(core(
        "core_f",
        "`f(x)`: writes the non-zero entries.",
        &xa,
        sink("out", 1),
        c.body(on_state(&[X]), c.vector("out", &dy.f, "f")),
    ));
    cores.push(core(
        "core_g",
        "`g(x)`: writes the non-zero entries.",
        &xa,
        sink("out", 2),
        c.body(on_state(&[X]), c.matrix("out", &dy.g, "g")),
    ));
    cores.push(core(
        "core_xdot",
        "`x' = f(x) + g(x) u` with one solve of `M q'' = S u - h`.",
        &xu,
        sink("out", 1),
        c.body(on_state(&[X, U]), c.vector("out", &dy.xdot, "x'")),
    ));
    let mut lin_out = lin.vector("out_x", &lin.dy.xdot, "x'");
    lin_out.extend(lin.matrix("out_a", &lin.dy.a, "A"));
    lin_out.extend(lin.matrix("out_b", &lin.dy.g, "B"));
    let (sx, sa, sb) = (sink("out_x", 1), sink("out_a", 2), sink("out_b", 2));
    cores.push(core(
        "core_linearize",
        "`x'`, `A = d(f + g u)/dx` and `B = g(x)` in one pass.",
        &xu,
        quote!(#sx, #sa, #sb),
        lin.body(on_state(&[X, U]), lin_out),
    ));
    if np > 0 {
        cores.push(core(
            "core_points",
            "The named points `r_i(q)`, world frame: writes the non-zero `r_{i,a}`.",
            &qa,
            sink("out", 2),
            c.body(
                on_coordinates(&[Q]),
                c.entries(
                    dy.points.iter().enumerate().flat_map(|(i, r)| {
                        r.iter()
                            .enumerate()
                            .map(move |(a, s)| (Write::call("out", &[i, a]), s))
                    }),
                    "points",
                ),
            ),
        ));
        cores.push(core(
            "core_point_jacobian",
            "`d r_{i,a} / d q_j`: writes the non-zero entries as `out(i, a, j, v)`.",
            &qa,
            sink("out", 3),
            c.body(
                on_coordinates(&[Q]),
                c.entries(
                    dy.point_jacobian.iter().enumerate().flat_map(|(i, jac)| {
                        jac.iter().enumerate().flat_map(move |(a, row)| {
                            row.iter()
                                .enumerate()
                                .map(move |(j, s)| (Write::call("out", &[i, a, j]), s))
                        })
                    }),
                    "point Jacobian",
                ),
            ),
        ));
    }
    quote! {
        #[allow(non_snake_case, unused_variables, clippy::all, clippy::pedantic)]
        impl #ty {
            /// Number of generalized coordinates.
            pub const NQ: usize = #nq_;
            /// Number of states (interleaved `[q1, q1', ...]`).
            pub const NX: usize = #nx_;
            /// Number of inputs.
            pub const NU: usize = #nu_;
            /// Number of measured outputs.
            pub const NY: usize = #ny_;
            /// Number of named points.
            pub const NP: usize = #np_;
            #(#cores)*
        }
    }
}
