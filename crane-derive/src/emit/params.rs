//! The `XParams` struct: one `pub f64` field per parameter, `Default` from the model file,
//! and `crane_runtime::Parameters` (indexed access; the declared admissible sets come from
//! the `ModelInfo` static).

use super::lit::{index, number};
use super::names;
use crate::parse::ast::Model;
use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};

/// `pub struct {params}`, its `Default` and its `Parameters` implementation.
pub fn emit(model: &Model, params: &Ident, info_static: &Ident, source_path: &str) -> TokenStream {
    let doc = format!(
        " Parameters of the `{}` model (defaults from `{source_path}`).",
        model.name
    );
    let fields: Vec<Ident> = (model.params.iter())
        .map(|p| format_ident!("{}", names::field(&p.name)))
        .collect();
    let docs = (model.params.iter()).map(|p| format!(" {} [{}], {}.", p.doc, p.unit, p.admissible));
    let defaults = model.params.iter().map(|p| number(p.default));
    let indices: Vec<_> = (0..model.params.len()).map(index).collect();
    quote! {
        #[doc = #doc]
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[allow(non_snake_case, clippy::all)]
        pub struct #params {
            #(
                #[doc = #docs]
                pub #fields: f64,
            )*
        }

        impl ::core::default::Default for #params {
            // Out of line: the defaults change with the model file, the code that asks for
            // them (compiled in other crates) need not.
            #[inline(never)]
            fn default() -> Self {
                #params {
                    #(#fields: #defaults,)*
                }
            }
        }

        #[allow(clippy::all)]
        impl ::crane_runtime::Parameters for #params {
            fn declared() -> &'static [::crane_runtime::ParamInfo] {
                #info_static.params
            }

            fn value(&self, index: usize) -> ::core::option::Option<f64> {
                match index {
                    #(#indices => ::core::option::Option::Some(self.#fields),)*
                    _ => ::core::option::Option::None,
                }
            }

            fn value_mut(&mut self, index: usize) -> ::core::option::Option<&mut f64> {
                match index {
                    #(#indices => ::core::option::Option::Some(&mut self.#fields),)*
                    _ => ::core::option::Option::None,
                }
            }
        }
    }
}
