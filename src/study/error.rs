//! Why a study could not be read, resolved or run.

use crane_runtime::simulate::SimulationError;
use std::fmt;

/// Why a study could not be read, resolved or run.
#[derive(Clone, Debug, PartialEq)]
pub enum StudyError {
    /// The study file (or a `--controller`/`--filter` argument) is invalid: `at` is
    /// `path:line:col` (or the argument's name), `message` says what is wrong.
    Invalid { at: String, message: String },
    /// There is no test `n`; the study has tests `1..=available`.
    UnknownTest { n: usize, available: usize },
    /// The closed loop of `test` failed.
    Simulation {
        test: String,
        error: SimulationError,
    },
    /// A setpoint of `test` cannot be held within the input limits (a failed run, found
    /// before it starts); `message` says which input needs how much.
    Infeasible { test: String, message: String },
}

impl StudyError {
    /// True if the input was at fault (exit code 2), false if a computation failed (1).
    pub fn is_input_error(&self) -> bool {
        !matches!(
            self,
            StudyError::Simulation { .. } | StudyError::Infeasible { .. }
        )
    }
}

impl fmt::Display for StudyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StudyError::Invalid { at, message } => write!(f, "{at}: {message}"),
            StudyError::UnknownTest { n, available } => {
                write!(
                    f,
                    "there is no test {n}: the study has tests 1 to {available}"
                )
            }
            StudyError::Simulation { test, error } => write!(f, "{test} failed {error}"),
            StudyError::Infeasible { test, message } => write!(f, "{test} cannot run: {message}"),
        }
    }
}

impl std::error::Error for StudyError {}

/// Where a study's text came from, to point errors at `path:line:col`.
#[derive(Clone, Debug)]
pub struct Source<'a> {
    /// The path shown in messages.
    pub path: &'a str,
    /// The text.
    pub text: &'a str,
}

impl Source<'_> {
    /// An [`StudyError::Invalid`] at the first occurrence of `needle` (a quoted name, a field)
    /// at or after the first occurrence of `section`, or at the file if neither is found.
    pub fn error(&self, section: &str, needle: &str, message: String) -> StudyError {
        let start = self.text.find(section).unwrap_or(0);
        let at = self.text[start..]
            .find(needle)
            .map(|i| start + i)
            .or_else(|| self.text.find(section));
        let at = match at {
            Some(offset) => {
                let (line, col) = line_col(self.text, offset);
                format!("{}:{line}:{col}", self.path)
            }
            None => self.path.to_string(),
        };
        StudyError::Invalid { at, message }
    }
}

/// 1-based line and column (in characters) of byte `offset`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}
