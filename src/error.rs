//! The application's error type: what went wrong, classified by whose fault it is. The command
//! line turns the class (never the message) into the exit code.

use std::fmt;

/// A failure of a command.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// The input is invalid (arguments, model or study files, parameter values, output paths):
    /// exit code 2.
    Input(String),
    /// The computation failed (a check above tolerance, a diverging or failed run): exit code 1.
    Failed(String),
}

impl Error {
    /// The process exit code.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Input(_) => 2,
            Error::Failed(_) => 1,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input(m) | Error::Failed(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {}

impl From<crate::study::StudyError> for Error {
    fn from(e: crate::study::StudyError) -> Self {
        if e.is_input_error() {
            Error::Input(e.to_string())
        } else {
            Error::Failed(e.to_string())
        }
    }
}

/// Shorthand: an invalid-input error.
pub fn input(msg: impl Into<String>) -> Error {
    Error::Input(msg.into())
}

/// Shorthand: a failed computation.
pub fn failed(msg: impl Into<String>) -> Error {
    Error::Failed(msg.into())
}

/// `e` as a clause inside a sentence: its own final period dropped.
pub fn clause(e: impl std::fmt::Display) -> String {
    let s = e.to_string();
    s.strip_suffix('.').map_or(s.clone(), str::to_string)
}
