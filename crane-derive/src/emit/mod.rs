//! Rust emission: the derived dynamics as readable, flattened straight-line Rust.
//!
//! The code is produced as text (one statement per line, indented) so that it can be shown
//! to users verbatim (`ModelInfo::generated`, `crane codegen`), then parsed into tokens.

mod function;
mod model;
mod names;

pub use model::{emit, Emitted};

use crate::parse::ast::ModelError;

/// The whole pipeline for one model file: load, derive, check, emit.
///
/// `written` is the path as the user wrote it (used in messages and `ModelInfo`),
/// `abs` the resolved path (used by `include_bytes!`).
pub fn generate(
    ty: &str,
    written: &str,
    abs: &str,
    source: &str,
) -> Result<Emitted, Vec<ModelError>> {
    let model = crate::parse::load_model(written, source)?;
    let ctx = crate::ir::Ctx::new(crate::ir::Graph::new());
    let dy = crate::derive::derive(&ctx, &model)?;
    let problems = crate::check::run(&model, &dy);
    if !problems.is_empty() {
        return Err(problems);
    }
    // Explicit Coriolis entries that passed the Christoffel check give the same C q' as the
    // Christoffel symbols of M; each of x' and the linearization uses the cheaper form. The
    // generic-scalar functions (the independent dual-number path) always use the declared one.
    let verified = matches!(model.coriolis, crate::parse::ast::Coriolis::Explicit(_))
        && model.checks.christoffel;
    if verified {
        let alt =
            crate::derive::derive_with(&ctx, &model, crate::derive::CoriolisForm::Christoffel)?;
        let fast = if alt.xdot_cost() < dy.xdot_cost() {
            &alt
        } else {
            &dy
        };
        let lin = if alt.linearize_cost() < dy.linearize_cost() {
            &alt
        } else {
            &dy
        };
        return Ok(emit(&model, fast, lin, &dy, ty, abs, written));
    }
    Ok(emit(&model, &dy, &dy, &dy, ty, abs, written))
}

#[cfg(test)]
mod tests;
