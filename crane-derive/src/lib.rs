//! crane-derive: model file -> parse -> symbolic IR -> derive -> check -> emit.
//!
//! This file is the proc-macro entry only: it reads the attribute, finds the model file (the
//! `model_file` module) and turns the outcome of the `generate` module, which runs the
//! stages, into tokens or compile errors.
//!
//! ```ignore
//! use crane_derive::CraneModel;
//!
//! #[derive(CraneModel)]
//! #[crane(model = "model/tower_crane.ron")]
//! pub struct TowerCrane;
//! ```
//!
//! On a unit struct `X` this generates, at build time and from the model file:
//! - `XParams`: one `pub f64` field per parameter, `Default` from the file, implementing
//!   `crane_runtime::Parameters`;
//! - `Clone`, `Copy`, `Default` and `Debug` for `X` (do not derive them yourself);
//! - inherent functions on plain arrays (matrices row-major, `m[i][j]`) and `X::NQ`, `X::NX`,
//!   `X::NU`, `X::NP`: `mass_matrix_array(p, q)`, `coriolis_qd_array(p, q, qd)`,
//!   `gravity_array(p, q)`, `dissipation_array(p, q, qd)`, `potential_value(p, q)`,
//!   `input_map_array()`, `f_array(p, x)`, `g_array(p, x)`, `xdot_array(p, x, u)`,
//!   `linearize_array(p, x, u) -> Result<(xdot, A, B), DynamicsError>`, and for the `NP`
//!   named points (the bodies, or the `points` section) `points_array(p, q)` (world frame)
//!   and `point_jacobian_array(p, q)` (`d r_i / d q`);
//! - `impl crane_runtime::CraneModel<NQ, NX, NU> for X`, whose `info()` also holds the model
//!   file's text and the generated Rust as text;
//! - `impl crane_runtime::model::GenericLagrangian<NQ, NX, NU> for X`: M, C q', G and d as
//!   plain expressions over any `T: Real` (no symbolic Jacobian, no generated solve), the
//!   independent path the test battery differentiates with run-time dual numbers.
//!
//! Nothing else is implemented for `X`: derive `Clone`, `Debug` and so on yourself if you
//! want them. The generated code uses `core` only (elementary functions through
//! `crane_runtime::math`), so it builds in a `#![no_std]` crate.
//!
//! The path is relative to `CARGO_MANIFEST_DIR` of the crate that uses the derive; if no such
//! file exists there, the ancestors of that directory are tried in turn (so a path relative to
//! the workspace root also works from tools that build in `target/`). If the environment
//! variable `CRANE_MODEL_DIR` is set when the macro runs, it is tried first (the tests that
//! build a probe crate from model files elsewhere set it). The file is included with
//! `include_bytes!`, so editing it makes `cargo build` regenerate.
//!
//! Every problem in the model file (syntax, names, arity, a parameter default outside its
//! declared admissible set, and the model checks: positive
//! definite inertia, Christoffel-consistent Coriolis terms, skew-symmetry of `M' - 2C`,
//! gravity = gradient of the potential, inertia = that of the declared point masses, every
//! undriven coordinate held by gravity) is a compile error `path:line:col: message`.
//! The generated code needs the `crane-runtime` crate as a dependency.

/// `shipped_model!("NAME.ron")`: in a unit test, the text of `model/NAME.ron` of the workspace,
/// read when the test runs; the test returns early, saying so, where `model/` has no such file
/// (a user may rename or remove any model but `tower_crane.ron`).
#[cfg(test)]
macro_rules! shipped_model {
    ($name:literal) => {{
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../model/", $name);
        match std::fs::read_to_string(path) {
            Ok(text) => &*Box::leak(text.into_boxed_str()),
            Err(_) => {
                eprintln!("model/{} is absent: this test is skipped", $name);
                return;
            }
        }
    }};
}
#[cfg(test)]
pub(crate) use shipped_model;

/// In a unit test, the complete model files shown in `model/README.md` (the code blocks that
/// start with `Crane(`; the `checks:` snippet is not a model).
#[cfg(test)]
fn readme_models() -> Vec<&'static str> {
    include_str!("../../model/README.md")
        .split("```ron\n")
        .skip(1)
        .filter_map(|b| b.split("```").next())
        .filter(|b| b.starts_with("Crane("))
        .collect()
}

mod check;
mod derive;
mod emit;
mod generate;
mod ir;
mod model_file;
mod parse;

use model_file::{model_path, resolve};
use proc_macro::TokenStream;
use syn::{parse_macro_input, DeriveInput};

/// Generates a crane model from a RON model file; see the crate documentation.
#[proc_macro_derive(CraneModel, attributes(crane))]
pub fn derive_crane_model(input: TokenStream) -> TokenStream {
    let input = parse_macro_input!(input as DeriveInput);
    match expand(&input) {
        Ok(ts) => ts.into(),
        Err(e) => e.to_compile_error().into(),
    }
}

fn expand(input: &DeriveInput) -> syn::Result<proc_macro2::TokenStream> {
    let unit = matches!(&input.data, syn::Data::Struct(s) if matches!(s.fields, syn::Fields::Unit));
    if !unit || !input.generics.params.is_empty() {
        return Err(syn::Error::new_spanned(
            &input.ident,
            "#[derive(CraneModel)] needs a unit struct without generics: `pub struct Name;`",
        ));
    }
    let lit = model_path(input)?;
    let written = lit.value();
    let abs = resolve(&written).ok_or_else(|| {
        syn::Error::new(
            lit.span(),
            // The directory itself is left out: where it lies depends on the build (a
            // generated crate under the target directory, for instance), the rule does not.
            format!(
                "model file `{written}` not found in CRANE_MODEL_DIR (if set), the directory of \
                 the crate that uses the derive, or any of its ancestors"
            ),
        )
    })?;
    let source = std::fs::read_to_string(&abs).map_err(|e| {
        syn::Error::new(lit.span(), format!("cannot read `{}`: {e}", abs.display()))
    })?;
    let ty = input.ident.to_string();
    let abs_text = abs.to_string_lossy().into_owned();
    // A bug in the generator must not take the compiler down with an opaque panic message.
    let outcome =
        std::panic::catch_unwind(|| generate::generate(&ty, &written, &abs_text, &source))
            .map_err(|_| {
                syn::Error::new(
                    lit.span(),
                    format!(
                        "crane-derive failed internally on `{written}` (a bug; please report it)"
                    ),
                )
            })?;
    let generated = outcome.map_err(|errors| {
        errors
            .iter()
            .map(|e| syn::Error::new(lit.span(), e.to_string()))
            .reduce(|mut all, e| {
                all.combine(e);
                all
            })
            .unwrap_or_else(|| syn::Error::new(lit.span(), "model rejected"))
    })?;
    Ok(generated.tokens)
}
