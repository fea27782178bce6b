//! The subcommands of `crane`, one file each.

pub mod check;
pub mod codegen;
pub mod eval;
pub mod models;
pub mod simulate;
pub mod study;
pub mod tune;

use std::fmt;

/// A command's failure: bad input (exit code 2) or a failed computation (exit code 1).
#[derive(Debug)]
pub enum CliError {
    /// The arguments or input files are invalid.
    Usage(String),
    /// The computation failed (e.g. a check found errors above tolerance).
    Failed(String),
}

impl CliError {
    /// The process exit code.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Usage(_) => 2,
            CliError::Failed(_) => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Usage(m) | CliError::Failed(m) => f.write_str(m),
        }
    }
}

/// Shorthand: an invalid-input error.
pub fn usage(msg: impl Into<String>) -> CliError {
    CliError::Usage(msg.into())
}

/// Looks up `--model`.
pub fn model(key: &str) -> Result<&'static dyn crane::registry::AnyModel, CliError> {
    crane::registry::find(key).map_err(CliError::Usage)
}

/// Parses a JSON argument, naming the argument in the error.
pub fn json_arg<T: serde::de::DeserializeOwned>(name: &str, text: &str) -> Result<T, CliError> {
    serde_json::from_str(text).map_err(|e| usage(format!("--{name}: invalid JSON: {e}")))
}
