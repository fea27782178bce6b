//! `impl X { consts; core_* }`: the model's sizes and one private `#[inline(always)]`
//! straight-line core per quantity, which checks its inputs, pivots and outputs and writes
//! the non-zero outputs through sink closures (`out_a(i, j, value)`). The array functions and
//! the nalgebra trait methods are thin wrappers, so the code exists once for both layouts.
//! The cores of the hot path (`f`, `g`, `x'`, the linearization) dispatch at run time, on
//! x86-64 built without AVX2, to a copy compiled for AVX2 when the CPU has it (same
//! operations, same order, same bits; see `crane_math::has_avx2`).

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

/// The cores of the control loop's hot path, which get an AVX2 copy: the others are called
/// once per run or by the checks, where a second copy would only lengthen the build.
const DISPATCHED: [&str; 4] = ["core_f", "core_g", "core_xdot", "core_linearize"];

/// The names of the sinks in a list of `mut name: impl FnMut(..)` parameters.
fn sink_names(sinks: &TokenStream) -> Vec<Ident> {
    let mut names = Vec::new();
    let mut after_mut = false;
    for t in sinks.clone() {
        match t {
            proc_macro2::TokenTree::Ident(i) if i == "mut" => after_mut = true,
            proc_macro2::TokenTree::Ident(i) if after_mut => {
                names.push(i);
                after_mut = false;
            }
            _ => after_mut = false,
        }
    }
    names
}

/// The sink parameters without `mut` (for the functions that only pass them on).
fn strip_mut(sinks: &TokenStream) -> TokenStream {
    sinks
        .clone()
        .into_iter()
        .filter(|t| !matches!(t, proc_macro2::TokenTree::Ident(i) if i == "mut"))
        .collect()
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

    // Each core is a dispatcher, the body (inlined into both callers) and, on x86-64 built
    // without AVX2, a copy of the body compiled for AVX2 that the dispatcher runs when the
    // CPU has it: the same operations in the same order, so the same results.
    let core = |name: &str, doc: &str, args: &(TokenStream, TokenStream), sinks: TokenStream, body| {
        let (args, pass) = args;
        let sink_names = sink_names(&sinks);
        let doc = format!(" {doc}");
        let body_doc = format!(" The body of `{name}`.");
        let avx2_doc = format!(" The body of `{name}`, compiled for AVX2.");
        let (name, body_name, avx2_name) = (
            format_ident!("{}", name),
            format_ident!("{}_body", name),
            format_ident!("{}_avx2", name),
        );
        let result = quote!(::core::result::Result<(), ::crane_runtime::DynamicsError>);
        let plain_sinks = strip_mut(&sinks);
        if !DISPATCHED.contains(&name.to_string().as_str()) {
            return quote! {
                #[doc = #doc]
                #[inline(always)]
                fn #name(p: &#params, #args, #sinks) -> #result {
                    #body
                }
            };
        }
        quote! {
            #[doc = #doc]
            #[inline(always)]
            fn #name(p: &#params, #args, #plain_sinks) -> #result {
                #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
                {
                    if ::crane_runtime::math::has_avx2() {
                        // SAFETY: the CPU supports AVX2 (detected at run time).
                        return unsafe { Self::#avx2_name(p, #pass, #(#sink_names),*) };
                    }
                }
                Self::#body_name(p, #pass, #(#sink_names),*)
            }
            #[doc = #avx2_doc]
            #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
            #[target_feature(enable = "avx2")]
            unsafe fn #avx2_name(p: &#params, #args, #plain_sinks) -> #result {
                Self::#body_name(p, #pass, #(#sink_names),*)
            }
            #[doc = #body_doc]
            #[inline(always)]
            fn #body_name(p: &#params, #args, #sinks) -> #result {
                #body
            }
        }
    };
    let qa = (quote!(q: &[f64; #nq_]), quote!(q));
    let qqd = (quote!(q: &[f64; #nq_], qd: &[f64; #nq_]), quote!(q, qd));
    let xa = (quote!(x: &[f64; #nx_]), quote!(x));
    let xu = (quote!(x: &[f64; #nx_], u: &[f64; #nu_]), quote!(x, u));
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
