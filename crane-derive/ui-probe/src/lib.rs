//! One case of crane-derive's compile-error test: with the feature `case`, the file that
//! `CRANE_UI_CASE` names (an absolute path) is this crate's whole source. `env!` makes cargo
//! rebuild the crate when the variable changes, and the included file is tracked like any
//! source file.

#[cfg(feature = "case")]
include!(env!(
    "CRANE_UI_CASE",
    "the feature `case` builds the compile-error case whose path CRANE_UI_CASE holds \
     (crane-derive/tests/compile_fail.rs sets it); without a case, build without the feature"
));
