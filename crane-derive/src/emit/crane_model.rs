//! `impl crane_runtime::CraneModel<NQ, NX, NU> for X`: the trait methods on nalgebra types,
//! thin wrappers around the checked cores (`&q.data.0[0]` views a column vector as an array).
//! `f`, `g`, `xdot` and `linearize` dispatch at run time, on x86-64 built without AVX2, to
//! a copy compiled for AVX2 when the CPU has it (see `crane_math::has_avx2`).

use super::lit::index;
use crate::derive::Dynamics;
use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};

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
            quote!(info() -> &'static ::crane_runtime::ModelInfo),
            quote!(&#info_static),
        ),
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
    // The methods of the control loop's hot path also exist compiled for AVX2, and on x86-64
    // built without it they run that copy when the CPU has it (detected once at run time).
    // The operations and their order are the same (Rust never fuses a multiply and an add on
    // its own), so are the results; the three-operand VEX encoding saves the register copies
    // that SSE2's two-operand form needs. The other methods are called once per run or by
    // the checks, where a second copy would only lengthen the build.
    let mut copies = Vec::new();
    let methods: Vec<TokenStream> = methods
        .into_iter()
        .map(|(sig, body)| {
            let name = method_name(&sig);
            let call = match name.to_string().as_str() {
                "f" | "g" => quote!(p, x),
                "xdot" | "linearize" => quote!(p, x, u),
                _ => {
                    return quote! {
                        #[inline]
                        fn #sig {
                            #body
                        }
                    }
                }
            };
            let avx2 = format_ident!("{}_avx2", name);
            let doc = format!(" `CraneModel::{name}` compiled for AVX2.");
            let avx2_sig = renamed(&sig, &avx2);
            copies.push(quote! {
                #[doc = #doc]
                #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
                #[target_feature(enable = "avx2")]
                unsafe fn #avx2_sig {
                    #body
                }
            });
            quote! {
                #[inline]
                fn #sig {
                    #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
                    {
                        if ::crane_runtime::math::has_avx2() {
                            // SAFETY: the CPU supports AVX2 (detected at run time).
                            return unsafe { Self::#avx2(#call) };
                        }
                    }
                    #body
                }
            }
        })
        .collect();
    quote! {
        impl ::crane_runtime::CraneModel<#nq, #nx, #nu> for #ty {
            type Params = #params;
            #(#methods)*
        }
        #[allow(non_snake_case, unused_variables, clippy::all, clippy::pedantic)]
        impl #ty {
            #(#copies)*
        }
    }
}

/// The method name a signature `name(args) -> R` starts with.
fn method_name(sig: &TokenStream) -> Ident {
    match sig.clone().into_iter().next() {
        Some(proc_macro2::TokenTree::Ident(i)) => i,
        _ => unreachable!("a signature starts with the method's name"),
    }
}

/// `sig` with its leading name replaced by `name`.
fn renamed(sig: &TokenStream, name: &Ident) -> TokenStream {
    let mut tokens = sig.clone().into_iter();
    tokens.next();
    let rest: TokenStream = tokens.collect();
    quote!(#name #rest)
}
