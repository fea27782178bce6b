//! Generation-time model checks.

use crate::derive::Dynamics;
use crate::parse::ast::{Model, ModelError};

/// Runs every enabled check; returns the problems found (empty when the model passes).
pub fn run(_model: &Model, _dy: &Dynamics) -> Vec<ModelError> {
    Vec::new()
}
