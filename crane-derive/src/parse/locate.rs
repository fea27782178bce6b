//! Source positions of the values of a model file: the RON position scanner of `crane-ron`,
//! which the study files of the application share (see that crate for how it works).

pub use crane_ron::{char_column, scan, Node};
