//! Reports of closed-loop runs (paper Section 6): metrics, CSV, SVG figures, the paper's
//! Tables 1-4 in Markdown and plain text, the run summary JSON, and a terminal progress display.
//!
//! Every routine validates the [`Trajectory`](crate::simulate::Trajectory) first and returns
//! a [`ReportError`] for malformed or non-finite data; nothing here panics on bad input.

pub mod csv;
pub mod error;
pub mod figures;
pub mod metrics;
pub mod outputs;
pub mod progress;
pub mod summary;
pub mod tables;
pub mod validate;

pub use csv::{csv_header, csv_string, write_csv};
pub use error::ReportError;
pub use figures::{errors_svg, inputs_svg, states_svg, write_figures, FigureParams};
pub use metrics::{
    setpoint_segments, settle_time, swing_state_indices, Metrics, MetricsParams, SettleParams,
    SettleSegment,
};
pub use outputs::write_run_outputs;
pub use progress::Progress;
pub use summary::RunSummary;
pub use tables::{StudyReport, Table};
pub use validate::{input_label, state_label, validate};
