//! The typed error of every report routine.

use std::fmt;

/// What went wrong while computing metrics or writing a report.
#[derive(Clone, Debug, PartialEq)]
pub enum ReportError {
    /// The trajectory has no samples.
    Empty,
    /// A per-sample field has a different number of rows than `t`.
    LengthMismatch {
        /// Name of the field (`x`, `x_hat`, `x_d`, `u`).
        field: &'static str,
        /// Number of rows expected (the length of `t`).
        expected: usize,
        /// Number of rows found.
        found: usize,
    },
    /// A name list has the wrong length (it must be empty or have one name per entry).
    NameCount {
        /// Name of the list (`state_names`, `input_names`).
        field: &'static str,
        /// Number of names expected.
        expected: usize,
        /// Number of names found.
        found: usize,
    },
    /// A value is NaN or infinite.
    NonFinite {
        /// Name of the field (`t`, `x`, `x_hat`, `x_d`, `u`).
        field: &'static str,
        /// Sample index.
        sample: usize,
        /// Column index inside the row (0 for `t`).
        index: usize,
    },
    /// Sampling times are not strictly increasing at this sample.
    TimeNotIncreasing {
        /// Sample index `k` with `t[k] <= t[k-1]`.
        sample: usize,
    },
    /// A state index (e.g. of a swing coordinate) is out of range.
    IndexOutOfRange {
        /// The offending index.
        index: usize,
        /// Number of states.
        len: usize,
    },
    /// A parameter is invalid (negative tolerance, wrong length, ...).
    BadParameter(String),
    /// Tables were asked for runs of different state/input names or sizes.
    Inconsistent(String),
    /// Filesystem error while writing, with the path.
    Io(String),
    /// An output path cannot be used (a file in place of the folder, a symbolic link, a
    /// folder that cannot be written); found before any work where possible.
    Output(String),
    /// Another run holds the output folder's lock.
    Busy(String),
    /// Error of the plotting backend.
    Plot(String),
    /// JSON serialization error.
    Json(String),
}

impl fmt::Display for ReportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => write!(f, "trajectory has no samples"),
            Self::LengthMismatch {
                field,
                expected,
                found,
            } => write!(
                f,
                "trajectory field `{field}` has {found} rows, expected {expected} (one per time sample)"
            ),
            Self::NameCount {
                field,
                expected,
                found,
            } => write!(
                f,
                "`{field}` has {found} names, expected {expected} or none"
            ),
            Self::NonFinite {
                field,
                sample,
                index,
            } => write!(
                f,
                "non-finite value in `{field}` at sample {sample}, column {index}"
            ),
            Self::TimeNotIncreasing { sample } => {
                write!(f, "sampling times not strictly increasing at sample {sample}")
            }
            Self::IndexOutOfRange { index, len } => {
                write!(f, "state index {index} out of range (the model has {len} states)")
            }
            Self::BadParameter(s) => write!(f, "invalid report parameter: {s}"),
            Self::Inconsistent(s) => write!(f, "inconsistent runs: {s}"),
            Self::Io(s) => write!(f, "i/o error: {s}"),
            Self::Output(s) | Self::Busy(s) => write!(f, "{s}."),
            Self::Plot(s) => write!(f, "plotting error: {s}"),
            Self::Json(s) => write!(f, "json error: {s}"),
        }
    }
}

impl std::error::Error for ReportError {}

impl ReportError {
    /// Whether the fault is the caller's input (an unusable output path): exit code 2.
    /// Everything else (bad data, a failed write, a busy folder) is a failed computation.
    pub fn is_input_error(&self) -> bool {
        matches!(self, Self::Output(_))
    }
}

impl From<ReportError> for crate::error::Error {
    fn from(e: ReportError) -> Self {
        if e.is_input_error() {
            crate::error::Error::Input(e.to_string())
        } else {
            crate::error::Error::Failed(e.to_string())
        }
    }
}

/// Wraps an `std::io::Error` with the path it concerns.
pub(crate) fn io_error(path: &std::path::Path, e: std::io::Error) -> ReportError {
    ReportError::Io(format!("{}: {e}", path.display()))
}
