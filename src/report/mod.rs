//! Reports of closed-loop runs (paper Section 6): metrics, CSV, SVG figures, HTML replays, the
//! paper's Tables 1-4 in Markdown and plain text, the run summary JSON, and a terminal progress
//! display.
//!
//! Every routine validates the [`Trajectory`](crane_runtime::simulate::Trajectory) first and returns
//! a [`ReportError`] for malformed or non-finite data; nothing here panics on bad input.
//!
//! Typical use by the CLI (`crane` with no arguments, and `crane simulate`):
//!
//! ```no_run
//! use crane::report::{
//!     write_run_outputs, FigureParams, Metrics, MetricsParams, Progress, RunSummary, StudyReport,
//! };
//! use crane_runtime::simulate::Trajectory;
//! # fn runs() -> (Vec<Trajectory<8, 2>>, Vec<(f64, Trajectory<8, 2>)>) { unimplemented!() }
//! # fn main() -> Result<(), crane::report::ReportError> {
//! let (tests, sweep) = runs(); // from crate::study
//! let params = MetricsParams { swing_indices: vec![4, 6], ..MetricsParams::default() };
//! let dir = std::path::Path::new("results/tower");
//! let mut progress = Progress::new(tests.len());
//! for t in &tests {
//!     progress.start(&t.test);
//!     write_run_outputs(t, dir, &t.test, &FigureParams::default())?; // CSV + 4 SVG
//!     progress.finish("ok");
//! }
//! let sweep_runs = sweep.iter().map(|(d, t)| (*d, t));
//! let report = StudyReport::from_trajectories(&tests, "test5", "M", sweep_runs, &params)?;
//! report.write_markdown(&dir.join("tables.md"))?;
//! print!("{}", report.text()?);
//! let m = Metrics::compute(&tests[0], &params)?;
//! RunSummary::new("tower", "1", &m).write_json(std::path::Path::new("summary.json"))?;
//! # Ok(())
//! # }
//! ```

pub mod csv;
pub mod error;
pub mod figures;
pub mod metrics;
pub mod operations;
pub mod outputs;
pub mod progress;
pub mod publish;
pub mod replay;
pub mod stdout;
pub mod summary;
pub mod tables;
pub mod validate;

pub use csv::{csv_header, csv_string, write_csv};
pub use error::ReportError;
pub use figures::{compare_svg, errors_svg, inputs_svg, states_svg, write_figures, FigureParams};
pub use metrics::{
    setpoint_segments, settle_time, swing_state_indices, Metrics, MetricsParams, SettleParams,
    SettleSegment,
};
pub use operations::{write_comparison, write_study};
pub use outputs::{stage_comparison, write_run_outputs, write_run_outputs_of};
pub use progress::Progress;
pub use replay::{replay_html, replay_json, ReplayParams};
pub use summary::RunSummary;
pub use tables::{StudyReport, Table};
pub use validate::{input_label, state_label, validate};
