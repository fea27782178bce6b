//! Model errors are compile errors naming `path:line:col`, the entry and a sample point.
//!
//! trybuild compiles the cases in a generated crate under its target directory, so
//! `CARGO_MANIFEST_DIR` is not this crate's; the derive resolves model paths against
//! `CRANE_MODEL_DIR` first, which this test sets to this crate. Regenerate the expected output
//! with `TRYBUILD=overwrite cargo test -p crane-derive --test compile_fail`.

/// trybuild builds its crate with the workspace's dev profile, which optimises the code
/// generator and the dependencies (the numerical tests need it), so they would be compiled
/// once more, optimised, for a handful of compile errors. A cargo configuration
/// file in trybuild's own folder, which only the cargo that trybuild runs reads, builds that
/// crate unoptimised: every package the workspace's manifest names in its dev profile is
/// named here too, since a named package's setting outranks `"*"`.
fn unoptimised_trybuild_profile() {
    let exe = std::env::current_exe().expect("the test knows its own path");
    // `<target>/<profile>/deps/compile_fail-<hash>`
    let Some(target) = exe.ancestors().nth(3) else {
        return;
    };
    let manifest = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.toml");
    let workspace = std::fs::read_to_string(manifest).unwrap_or_default();
    let mut config = String::from(
        "# Written by crane-derive's compile_fail test (see there).\n\
         [profile.dev]\nopt-level = 0\ndebug = false\n\
         [profile.dev.package.\"*\"]\nopt-level = 0\n\
         [profile.dev.build-override]\nopt-level = 0\n",
    );
    for line in workspace.lines() {
        if let Some(name) = line
            .trim()
            .strip_prefix("[profile.dev.package.")
            .and_then(|rest| rest.strip_suffix(']'))
            .filter(|name| *name != "\"*\"")
        {
            config.push_str(&format!("[profile.dev.package.{name}]\nopt-level = 0\n"));
        }
    }
    let dir = target.join("tests").join("trybuild").join(".cargo");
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
