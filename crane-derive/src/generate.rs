//! The generator's flow for one model file: parse, derive, check, emit.
//!
//! Each stage lives in its folder and knows nothing of the others' order: [`crate::parse`]
//! reads the file, [`crate::derive`] builds the symbolic dynamics, [`crate::check`] refuses
//! a model whose dynamics are wrong, and [`crate::emit`] writes Rust. What ties them
//! together, and the one choice between stages (which of two verified-equal forms of
//! `C q'` each emitted function uses), is here.

use crate::check;
use crate::derive::{derive, derive_with, CoriolisForm, Dynamics};
use crate::emit::{emit, Emitted};
use crate::ir::{Ctx, Graph};
use crate::parse::ast::{Coriolis, Model, ModelError};

/// The whole pipeline for one model file: load, derive, check, emit.
///
/// `ty` is the unit struct the items are generated on, `written` the path as the user wrote
/// it (used in messages and `ModelInfo`), `abs` the resolved path (used by `include_bytes!`
/// and to find a `study:` file beside the model).
pub fn generate(
    ty: &str,
    written: &str,
    abs: &str,
    source: &str,
) -> Result<Emitted, Vec<ModelError>> {
    let model = crate::parse::load_model(written, source)?;
    refuse(check::before_derivation(&model, abs))?;
    let ctx = Ctx::new(Graph::new());
    let dy = derive(&ctx, &model);
    refuse(check::exact(&model, &dy))?;
    refuse(check::run(&model, &dy))?;
    if !christoffel_verified(&model) {
        return Ok(emit(&model, &dy, &dy, &dy, ty, abs, written));
    }
    let alt = derive_with(&ctx, &model, CoriolisForm::Christoffel);
    let (fast, lin) = cheaper_forms(&dy, &alt);
    Ok(emit(&model, fast, lin, &dy, ty, abs, written))
}

/// `Err(errors)` unless there are none: each check pass runs only if the previous passed.
fn refuse(errors: Vec<ModelError>) -> Result<(), Vec<ModelError>> {
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

/// Whether the model's explicit Coriolis entries passed the Christoffel check, so that they
/// give the same `C q'` as the Christoffel symbols of `M` and either form may be emitted.
fn christoffel_verified(model: &Model) -> bool {
    matches!(model.coriolis, Coriolis::Explicit(_)) && model.checks.christoffel
}

/// Of the declared and the Christoffel derivation of one model, the cheaper for `x'` and
/// the cheaper for the linearization (the declared one on a tie). The generic-scalar
/// functions, the independent dual-number path, always use the declared one.
fn cheaper_forms<'a, 'g>(
    declared: &'a Dynamics<'g>,
    christoffel: &'a Dynamics<'g>,
) -> (&'a Dynamics<'g>, &'a Dynamics<'g>) {
    let fast = if christoffel.xdot_cost() < declared.xdot_cost() {
        christoffel
    } else {
        declared
    };
    let lin = if christoffel.linearize_cost() < declared.linearize_cost() {
        christoffel
    } else {
        declared
    };
    (fast, lin)
}
