//! A `study:` names a file beside the model file; it must be there, or the tools that run
//! the study would fail later and far from the cause.

use crate::parse::ast::{Model, ModelError};
use std::path::Path;

/// An error at the `study:` value if `model_abs` (the model file's resolved path) has no
/// such file beside it.
pub fn check(model: &Model, model_abs: &str) -> Option<ModelError> {
    let (file, pos) = model.study.as_ref()?;
    let beside = Path::new(model_abs).with_file_name(file);
    (!beside.is_file()).then(|| ModelError {
        path: model.path.clone(),
        pos: *pos,
        message: format!("study: there is no file `{file}` beside the model file"),
    })
}
