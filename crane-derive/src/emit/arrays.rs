//! `impl X { *_array }`: the public plain-array API (matrices row-major, `m[i][j]`), thin
//! wrappers around the `CraneModel` methods (the points around their checked cores), so that
//! each core is compiled once.

use super::lit::{index, number};
use crate::derive::Dynamics;
use proc_macro2::{Ident, TokenStream};
use quote::quote;

/// `impl {ty} { mass_matrix_array, ..., linearize_array }`.
pub fn emit(dy: &Dynamics, ty: &Ident, params: &Ident) -> TokenStream {
    let (nq, nu) = (dy.nq, dy.nu);
    let nx = 2 * nq;
    let np = dy.points.len();
    let (nq, nu, nx, np_) = (index(nq), index(nu), index(nx), index(np));
    let res = |t: TokenStream| quote!(::core::result::Result<#t, ::crane_runtime::DynamicsError>);
    let qa = quote!(q: &[f64; #nq]);
    let qqd = quote!(#qa, qd: &[f64; #nq]);
    let xa = quote!(x: &[f64; #nx]);
    let xu = quote!(#xa, u: &[f64; #nu]);
    // The dynamics are compiled once, in the trait methods: these convert.
    let model = quote!(::crane_runtime::CraneModel<#nq, #nx, #nu>);
    // A column-major `SMatrix` as row-major arrays.
    let rows =
        |m: TokenStream| quote!(::core::array::from_fn(|i| ::core::array::from_fn(|j| #m[(i, j)])));
    let (m_rows, g_rows, a_rows, b_rows) = (
        rows(quote!(m)),
        rows(quote!(g)),
        rows(quote!(l.a)),
        rows(quote!(l.b)),
    );

    let s_entries = dy.input_map.iter().enumerate().flat_map(|(i, row)| {
        row.iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(move |(j, v)| {
                let (i, j, v) = (index(i), index(j), number(*v));
                quote!(s[#i][#j] = #v;)
            })
    });
    let s_entries: Vec<TokenStream> = s_entries.collect();
    let potential = if dy.potential.is_some() {
        quote! {
            let mut v = 0.0;
            Self::core_potential(p, q, |_, x| v = x)?;
            Ok(Some(v))
        }
    } else {
        quote!(Ok(None))
    };
    let points_body = if np == 0 {
        quote!(Ok([]))
    } else {
        quote! {
            let mut r = [[0.0; 3]; #np_];
            Self::core_points(p, q, |i, a, v| r[i][a] = v)?;
            Ok(r)
        }
    };
    let jacobian_body = if np == 0 {
        quote!(Ok([]))
    } else {
        quote! {
            let mut j = [[[0.0; #nq]; 3]; #np_];
            Self::core_point_jacobian(p, q, |i, a, k, v| j[i][a][k] = v)?;
            Ok(j)
        }
    };
    let functions: [(&str, TokenStream, TokenStream, TokenStream); 12] = [
        (
            "`M(q)`, row-major.",
            quote!(mass_matrix_array(p: &#params, #qa)),
            res(quote!([[f64; #nq]; #nq])),
            quote! {
                let m = <Self as #model>::mass_matrix(p, &(*q).into())?;
                Ok(#m_rows)
            },
        ),
        (
            "`C(q, q') q'`.",
            quote!(coriolis_qd_array(p: &#params, #qqd)),
            res(quote!([f64; #nq])),
            quote! {
                Ok(<Self as #model>::coriolis_qd(p, &(*q).into(), &(*qd).into())?.data.0[0])
            },
        ),
        (
            "`G(q)`.",
            quote!(gravity_array(p: &#params, #qa)),
            res(quote!([f64; #nq])),
            quote! {
                Ok(<Self as #model>::gravity(p, &(*q).into())?.data.0[0])
            },
        ),
        (
            "`d(q, q')`.",
            quote!(dissipation_array(p: &#params, #qqd)),
            res(quote!([f64; #nq])),
            quote! {
                Ok(<Self as #model>::dissipation(p, &(*q).into(), &(*qd).into())?.data.0[0])
            },
        ),
        (
            "`V(q)`: `Ok(None)` if the model declares no potential.",
            quote!(potential_value(p: &#params, #qa)),
            res(quote!(::core::option::Option<f64>)),
            potential,
        ),
        (
            "`S`, the map from inputs to generalized forces.",
            quote!(input_map_array()),
            quote!([[f64; #nu]; #nq]),
            quote! {
                let mut s = [[0.0; #nu]; #nq];
                #(#s_entries)*
                s
            },
        ),
        (
            "`f(x)`.",
            quote!(f_array(p: &#params, #xa)),
            res(quote!([f64; #nx])),
            quote! {
                Ok(<Self as #model>::f(p, &(*x).into())?.data.0[0])
            },
        ),
        (
            "`g(x)`, row-major.",
            quote!(g_array(p: &#params, #xa)),
            res(quote!([[f64; #nu]; #nx])),
            quote! {
                let g = <Self as #model>::g(p, &(*x).into())?;
                Ok(#g_rows)
            },
        ),
        (
            "`x' = f(x) + g(x) u`.",
            quote!(xdot_array(p: &#params, #xu)),
            res(quote!([f64; #nx])),
            quote! {
                Ok(<Self as #model>::xdot(p, &(*x).into(), &(*u).into())?.data.0[0])
            },
        ),
        (
            "`(x', A, B)` at `(x, u)`, matrices row-major (paper eqs. 18-19).",
            quote!(linearize_array(p: &#params, #xu)),
            res(quote!(([f64; #nx], [[f64; #nx]; #nx], [[f64; #nu]; #nx]))),
            quote! {
                let l = <Self as #model>::linearize(p, &(*x).into(), &(*u).into())?;
                Ok((l.xdot.data.0[0], #a_rows, #b_rows))
            },
        ),
        (
            "The named points `r_i(q) = [x, y, z]`, world frame, z up (`ModelInfo::points` names them).",
            quote!(points_array(p: &#params, #qa)),
            res(quote!([[f64; 3]; #np_])),
            points_body,
        ),
        (
            "The points' position Jacobians, `j[i][a][k] = d r_{i,a} / d q_k`.",
            quote!(point_jacobian_array(p: &#params, #qa)),
            res(quote!([[[f64; #nq]; 3]; #np_])),
            jacobian_body,
        ),
    ];
    let functions = functions.into_iter().map(|(doc, sig, ret, body)| {
        let doc = format!(" {doc}");
        // Out of line for the reason the trait methods are (see `crane_model`).
        quote! {
            #[doc = #doc]
            #[inline(never)]
            pub fn #sig -> #ret {
                #body
            }
        }
    });
    quote! {
        #[allow(non_snake_case, unused_variables, clippy::all, clippy::pedantic)]
        impl #ty {
            #(#functions)*
        }
    }
}
