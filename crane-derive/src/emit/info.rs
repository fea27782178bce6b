//! The `ModelInfo` static: names, units, ranges, admissible sets, the model file's text and
//! the generated Rust as text.

use super::lit::{index, number};
use crate::parse::ast::{Admissible, Model};
use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};

/// The name of the `ModelInfo` static of `ty`.
pub fn static_name(ty: &str) -> Ident {
    format_ident!("__CRANE_MODEL_INFO_{}", ty.to_uppercase())
}

/// `crane_runtime::Admissible` as a constant expression.
fn admissible(a: Admissible) -> TokenStream {
    match a {
        Admissible::Any => quote!(::crane_runtime::Admissible::Any),
        Admissible::Positive => quote!(::crane_runtime::Admissible::Positive),
        Admissible::Nonnegative => quote!(::crane_runtime::Admissible::Nonnegative),
        Admissible::Range(lo, hi) => {
            let (lo, hi) = (number(lo), number(hi));
            quote!(::crane_runtime::Admissible::Range { lo: #lo, hi: #hi })
        }
    }
}

/// `static __CRANE_MODEL_INFO_X: ModelInfo = ...;`, embedding `code` (the generated Rust as
/// users see it) as `generated`.
pub fn emit(
    model: &Model,
    ty: &str,
    code: &str,
    source_abs: &str,
    source_path: &str,
) -> TokenStream {
    let name = static_name(ty);
    let (model_name, doc) = (&model.name, &model.doc);
    let coordinates = model.coordinates.iter().map(|c| {
        let (n, v, u, d) = (&c.name, &c.velocity, &c.unit, &c.doc);
        let (lo, hi) = (number(c.range.0), number(c.range.1));
        quote! {
            ::crane_runtime::CoordinateInfo { name: #n, velocity: #v, unit: #u, doc: #d, range: (#lo, #hi) }
        }
    });
    let states = (model.coordinates.iter()).flat_map(|c| [&c.name, &c.velocity]);
    let inputs = model.inputs.iter().map(|i| {
        let limits = match i.limits {
            Some((lo, hi)) => {
                let (lo, hi) = (number(lo), number(hi));
                quote!(Some((#lo, #hi)))
            }
            None => quote!(None),
        };
        let (n, drives, u, d) = (&i.name, index(i.drives), &i.unit, &i.doc);
        quote! {
            ::crane_runtime::InputInfo { name: #n, drives: #drives, unit: #u, doc: #d, limits: #limits }
        }
    });
    let params = model.params.iter().map(|p| {
        let (n, default, u, d) = (&p.name, number(p.default), &p.unit, &p.doc);
        let a = admissible(p.admissible);
        quote! {
            ::crane_runtime::ParamInfo { name: #n, default: #default, unit: #u, doc: #d, admissible: #a }
        }
    });
    let outputs = model.outputs.iter().map(|&o| index(o));
    let points = model.points.iter().map(|p| &p.name);
    quote! {
        #[doc(hidden)]
        #[allow(non_upper_case_globals, clippy::all)]
        static #name: ::crane_runtime::ModelInfo = ::crane_runtime::ModelInfo {
            name: #model_name,
            doc: #doc,
            coordinates: &[#(#coordinates,)*],
            states: &[#(#states),*],
            inputs: &[#(#inputs,)*],
            params: &[#(#params,)*],
            outputs: &[#(#outputs),*],
            points: &[#(#points),*],
            source_path: #source_path,
            source: include_str!(#source_abs),
            generated: #code,
        };
        // The bytes are what makes cargo re-run the macro when the model file changes.
        const _: &[u8] = include_bytes!(#source_abs);
    }
}
