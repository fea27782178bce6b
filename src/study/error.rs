//! Why a study could not be read, resolved or run.

pub use crane_ron::Step;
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
#[derive(Clone, Copy, Debug)]
pub struct Source<'a> {
    /// The path shown in messages.
    pub path: &'a str,
    /// The text.
    pub text: &'a str,
}

impl Source<'_> {
    /// An [`StudyError::Invalid`] at the value at `path` from the top of the study (a map
    /// key itself with [`Step::Key`]). Where the path leads to something the file does not
    /// write (a field left out), the error is at the struct or map that lacks it; if the text
    /// cannot be scanned (the built-in default study has none), at the file.
    pub fn error(&self, path: &[Step<'_>], message: String) -> StudyError {
        let at = match crane_ron::scan(self.text) {
            Some(root) => {
                let pos = root.walk(path).0.at();
                format!("{}:{}:{}", self.path, pos.line, pos.col)
            }
            None => self.path.to_string(),
        };
        StudyError::Invalid { at, message }
    }

    /// Whether the text writes the value at `path` (every step of it is there).
    pub fn reaches(&self, path: &[Step<'_>]) -> bool {
        crane_ron::scan(self.text).is_some_and(|root| root.walk(path).1 == path.len())
    }
}
