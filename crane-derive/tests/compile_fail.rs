//! Model errors are compile errors naming `path:line:col`, the entry and a sample point.
//!
//! The UI cases name their model files relative to the workspace root: trybuild builds them
//! in `target/tests/trybuild/crane-derive`, which is then `CARGO_MANIFEST_DIR`, and the derive
//! falls back to the nearest ancestor directory that holds the path. Regenerate the expected
//! output with `TRYBUILD=overwrite cargo test -p crane-derive --test compile_fail`.

#[test]
fn model_errors_are_compile_errors() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
