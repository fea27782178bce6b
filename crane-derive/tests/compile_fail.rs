//! Model errors are compile errors naming `path:line:col`, the entry and a sample point.
//!
//! trybuild compiles the cases in a generated crate under its target directory, so
//! `CARGO_MANIFEST_DIR` is not this crate's; the derive resolves model paths against
//! `CRANE_MODEL_DIR` first, which this test sets to this crate. Regenerate the expected output
//! with `TRYBUILD=overwrite cargo test -p crane-derive --test compile_fail`.

#[test]
fn model_errors_are_compile_errors() {
    std::env::set_var("CRANE_MODEL_DIR", env!("CARGO_MANIFEST_DIR"));
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
