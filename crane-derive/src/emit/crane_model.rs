//! `impl crane_runtime::CraneModel<NQ, NX, NU> for X`: the trait methods on nalgebra types,
//! thin wrappers around the checked cores (`&q.data.0[0]` views a column vector as an array).

use super::lit::index;
use crate::derive::Dynamics;
use proc_macro2::{Ident, TokenStream};
use quote::quote;

/// `impl CraneModel for {ty}`.
pub fn emit(dy: &Dynamics, ty: &Ident, params: &Ident, info_static: &Ident) -> TokenStream {
    let np = dy.points.len();
    let (nq, nu, nx, np_) = (index(dy.nq), index(dy.nu), index(2 * dy.nq), index(np));
    let res = |t: TokenStream| quote!(::core::result::Result<#t, ::crane_runtime::DynamicsError>);
    let sv = |n: &proc_macro2::Literal| quote!(::crane_runtime::nalgebra::SVector<f64, #n>);
    let sm = |r: &proc_macro2::Literal, c: &proc_macro2::Literal| quote!(::crane_runtime::nalgebra::SMatrix<f64, #r, #c>);
    let (svq, svx, smqq, smqu, smxu, smxx) = (
        sv(&nq),
        sv(&nx),
        sm(&nq, &nq),
        sm(&nq, &nu),
        sm(&nx, &nu),
        sm(&nx, &nx),
    );
    let svu = sv(&nu);
    let q = quote!(q: &#svq);
    let qqd = quote!(#q, qd: &#svq);
    let x = quote!(x: &#svx);
    let xu = quote!(#x, u: &#svu);

    let mut methods: Vec<(TokenStream, TokenStream)> = vec![
        (
            {
                let r = res(smqq.clone());
                quote!(mass_matrix(p: &#params, #q) -> #r)
            },
            quote! {
                let mut m = <#smqq>::zeros();
                Self::core_mass_matrix(p, &q.data.0[0], |i, j, v| m[(i, j)] = v)?;
                Ok(m)
            },
        ),
        (
            {
                let r = res(svq.clone());
                quote!(coriolis_qd(p: &#params, #qqd) -> #r)
            },
            quote! {
                let mut c = <#svq>::zeros();
                Self::core_coriolis_qd(p, &q.data.0[0], &qd.data.0[0], |i, v| c[i] = v)?;
                Ok(c)
            },
        ),
        (
            {
                let r = res(svq.clone());
                quote!(gravity(p: &#params, #q) -> #r)
            },
            quote! {
                let mut g = <#svq>::zeros();
                Self::core_gravity(p, &q.data.0[0], |i, v| g[i] = v)?;
                Ok(g)
            },
        ),
        (
            {
                let r = res(svq.clone());
                quote!(dissipation(p: &#params, #qqd) -> #r)
            },
            quote! {
                let mut d = <#svq>::zeros();
                Self::core_dissipation(p, &q.data.0[0], &qd.data.0[0], |i, v| d[i] = v)?;
                Ok(d)
            },
        ),
        (
            {
                let r = res(quote!(::core::option::Option<f64>));
                quote!(potential(p: &#params, #q) -> #r)
            },
            quote!(Self::potential_value(p, &q.data.0[0])),
        ),
        (
            quote!(input_map() -> #smqu),
            quote! {
                let s = Self::input_map_array();
                <#smqu>::from_fn(|i, j| s[i][j])
            },
        ),
        (
            {
                let r = res(svx.clone());
                quote!(f(p: &#params, #x) -> #r)
            },
            quote! {
                let mut f = <#svx>::zeros();
                Self::core_f(p, &x.data.0[0], |i, v| f[i] = v)?;
                Ok(f)
            },
        ),
        (
            {
                let r = res(smxu.clone());
                quote!(g(p: &#params, #x) -> #r)
            },
            quote! {
                let mut g = <#smxu>::zeros();
                Self::core_g(p, &x.data.0[0], |i, j, v| g[(i, j)] = v)?;
                Ok(g)
            },
        ),
        (
            {
                let r = res(svx.clone());
                quote!(xdot(p: &#params, #xu) -> #r)
            },
            quote! {
                let mut xd = <#svx>::zeros();
                Self::core_xdot(p, &x.data.0[0], &u.data.0[0], |i, v| xd[i] = v)?;
                Ok(xd)
            },
        ),
        (
            {
                let r = res(quote!(::crane_runtime::Linearization<#nx, #nu>));
                quote!(linearize(p: &#params, #xu) -> #r)
            },
            quote! {
                let mut l = ::crane_runtime::Linearization {
                    xdot: <#svx>::zeros(),
                    a: <#smxx>::zeros(),
                    b: <#smxu>::zeros(),
                };
                let (xd, a, b) = (&mut l.xdot, &mut l.a, &mut l.b);
                Self::core_linearize(
                    p,
                    &x.data.0[0],
                    &u.data.0[0],
                    |i, v| xd[i] = v,
                    |i, j, v| a[(i, j)] = v,
                    |i, j, v| b[(i, j)] = v,
                )?;
                Ok(l)
            },
        ),
    ];
    if np > 0 {
        // Written into a local array first: on an error `out` is left as it was.
        let copy = |what: TokenStream, ty: TokenStream| {
            quote! {
                if out.len() != #np_ {
                    return Err(::crane_runtime::DynamicsError::OutputLength { expected: #np_, got: out.len() });
                }
                let v: #ty = Self::#what(p, &q.data.0[0])?;
                out.copy_from_slice(&v);
                Ok(())
            }
        };
        let unit = res(quote!(()));
        methods.push((
            quote!(points(p: &#params, #q, out: &mut [[f64; 3]]) -> #unit),
            copy(quote!(points_array), quote!([[f64; 3]; #np_])),
        ));
        methods.push((
            quote!(point_jacobian(p: &#params, #q, out: &mut [[[f64; #nq]; 3]]) -> #unit),
            copy(
                quote!(point_jacobian_array),
                quote!([[[f64; #nq]; 3]; #np_]),
            ),
        ));
    }
    // Out of line, each checked core compiled once, here: code generic over the model that
    // other crates instantiate calls these by name, so editing the model file (a formula, a
    // default) leaves that code unchanged and an incremental build does not recompile it.
    let methods = methods.into_iter().map(|(sig, body)| {
        quote! {
            #[inline(never)]
            fn #sig {
                #body
            }
        }
    });
    quote! {
        impl ::crane_runtime::CraneModel<#nq, #nx, #nu> for #ty {
            type Params = #params;
            // Only the address of the static: inlined, it does not change with the model.
            #[inline]
            fn info() -> &'static ::crane_runtime::ModelInfo {
                &#info_static
            }
            #(#methods)*
        }
    }
}
