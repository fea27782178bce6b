//! Model errors are compile errors naming `path:line:col`, the entry and a sample point.
//!
//! trybuild compiles the cases in a generated crate under its target directory, so
//! `CARGO_MANIFEST_DIR` is not this crate's; the derive resolves model paths against
//! `CRANE_MODEL_DIR` first, which this test sets to this crate. Regenerate the expected output
//! with `TRYBUILD=overwrite cargo test -p crane-derive --test compile_fail`.

/// trybuild builds its crate with the workspace's dev profile, which optimises every
/// dependency (the numerical tests need it), so the code generator's whole dependency tree
/// (syn, serde, ron) would be compiled twice more at `opt-level = 3` for a handful of compile
/// errors. A cargo configuration file in trybuild's own folder, which only the cargo that
/// trybuild runs reads, builds that crate unoptimised.
fn unoptimised_trybuild_profile() {
    let exe = std::env::current_exe().expect("the test knows its own path");
    // `<target>/<profile>/deps/compile_fail-<hash>`
    let Some(target) = exe.ancestors().nth(3) else {
        return;
    };
    let dir = target.join("tests").join("trybuild").join(".cargo");
    let config = "# Written by crane-derive's compile_fail test (see there).\n\
                  [profile.dev]\nopt-level = 0\ndebug = false\n\
                  [profile.dev.package.\"*\"]\nopt-level = 0\n\
                  [profile.dev.build-override]\nopt-level = 0\n";
    if std::fs::create_dir_all(&dir).is_ok() {
        let _ = std::fs::write(dir.join("config.toml"), config);
    }
}

#[test]
fn model_errors_are_compile_errors() {
    std::env::set_var("CRANE_MODEL_DIR", env!("CARGO_MANIFEST_DIR"));
    unoptimised_trybuild_profile();
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
