//! `impl GenericLagrangian for X`: `M`, `C q'`, `G` and `d` as straight-line code over the
//! scalar `T: Real`, from the same graph nodes as the `f64` cores but without any of the
//! generator's derived quantities (no symbolic Jacobian, no LDL' solve) and unchecked.

use super::body::{Check, Ctx, Leaves, Spec, Tail};
use super::function::Write;
use super::lit::index;
use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};

/// `impl GenericLagrangian for {ty}`, from `c`, the model with `C q'` as declared.
pub fn emit(c: &Ctx, ty: &Ident, params: &Ident) -> TokenStream {
    let (nq, nu) = (index(c.dy.nq), index(c.dy.nu));
    let nx = index(2 * c.dy.nq);
    let qa = quote!(q: &[T; #nq]);
    let qqd = quote!(#qa, qd: &[T; #nq]);
    let vector = |v: &[crate::ir::Sym]| {
        c.entries(
            v.iter().enumerate().map(|(i, s)| {
                let i = index(i);
                (Write::Assign(quote!(out[#i])), s)
            }),
            "",
        )
    };
    let mass = c.entries(
        c.dy.mass.iter().enumerate().flat_map(|(i, row)| {
            row.iter().enumerate().map(move |(j, s)| {
                let (i, j) = (index(i), index(j));
                (Write::Assign(quote!(out[#i][#j])), s)
            })
        }),
        "",
    );
    let vec_t = quote!([T; #nq]);
    let vec_zero = quote!([T::from(0.0); #nq]);
    let functions = [
        (
            "mass_matrix_generic",
            &qa,
            quote!([[T; #nq]; #nq]),
            quote!([[T::from(0.0); #nq]; #nq]),
            mass,
        ),
        (
            "coriolis_qd_generic",
            &qqd,
            vec_t.clone(),
            vec_zero.clone(),
            vector(&c.dy.cqd),
        ),
        (
            "gravity_generic",
            &qa,
            vec_t.clone(),
            vec_zero.clone(),
            vector(&c.dy.gravity),
        ),
        (
            "dissipation_generic",
            &qqd,
            vec_t,
            vec_zero,
            vector(&c.dy.dissipation),
        ),
    ];
    let spec = Spec {
        leaves: Leaves::Generic,
        check: Check::Nothing,
        tail: Tail::Out,
    };
    let functions = functions
        .into_iter()
        .map(|(name, args, ret, zero, outputs)| {
            let name = format_ident!("{}", name);
            let body = c.body(spec, outputs);
            quote! {
                #[inline]
                fn #name<T: ::crane_runtime::dual::Real>(p: &#params, #args) -> #ret {
                    let mut out = #zero;
                    #body
                }
            }
        });
    quote! {
        #[allow(non_snake_case, unused_variables, unused_mut, clippy::all, clippy::pedantic)]
        impl ::crane_runtime::model::GenericLagrangian<#nq, #nx, #nu> for #ty {
            #(#functions)*
        }
    }
}
