//! `impl X { *_array }`: the public plain-array API (matrices row-major, `m[i][j]`), thin
//! wrappers around the checked cores.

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
                let mut m = [[0.0; #nq]; #nq];
                Self::core_mass_matrix(p, q, |i, j, v| m[i][j] = v)?;
                Ok(m)
            },
        ),
        (
            "`C(q, q') q'`.",
            quote!(coriolis_qd_array(p: &#params, #qqd)),
            res(quote!([f64; #nq])),
            quote! {
                let mut c = [0.0; #nq];
                Self::core_coriolis_qd(p, q, qd, |i, v| c[i] = v)?;
                Ok(c)
            },
        ),
        (
            "`G(q)`.",
            quote!(gravity_array(p: &#params, #qa)),
            res(quote!([f64; #nq])),
            quote! {
                let mut g = [0.0; #nq];
                Self::core_gravity(p, q, |i, v| g[i] = v)?;
                Ok(g)
            },
        ),
        (
            "`d(q, q')`.",
            quote!(dissipation_array(p: &#params, #qqd)),
            res(quote!([f64; #nq])),
            quote! {
                let mut d = [0.0; #nq];
                Self::core_dissipation(p, q, qd, |i, v| d[i] = v)?;
                Ok(d)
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
                let mut f = [0.0; #nx];
                Self::core_f(p, x, |i, v| f[i] = v)?;
                Ok(f)
            },
        ),
        (
            "`g(x)`, row-major.",
            quote!(g_array(p: &#params, #xa)),
            res(quote!([[f64; #nu]; #nx])),
            quote! {
                let mut g = [[0.0; #nu]; #nx];
                Self::core_g(p, x, |i, j, v| g[i][j] = v)?;
                Ok(g)
            },
        ),
        (
            "`x' = f(x) + g(x) u`.",
            quote!(xdot_array(p: &#params, #xu)),
            res(quote!([f64; #nx])),
            quote! {
                let mut xd = [0.0; #nx];
                Self::core_xdot(p, x, u, |i, v| xd[i] = v)?;
                Ok(xd)
            },
        ),
        (
            "`(x', A, B)` at `(x, u)`, matrices row-major (paper eqs. 18-19).",
            quote!(linearize_array(p: &#params, #xu)),
            res(quote!(([f64; #nx], [[f64; #nx]; #nx], [[f64; #nu]; #nx]))),
            quote! {
                let mut xd = [0.0; #nx];
                let mut a = [[0.0; #nx]; #nx];
                let mut b = [[0.0; #nu]; #nx];
                Self::core_linearize(p, x, u, |i, v| xd[i] = v, |i, j, v| a[i][j] = v, |i, j, v| b[i][j] = v)?;
                Ok((xd, a, b))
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
        quote! {
            #[doc = #doc]
            #[inline]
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
