//! Model errors are compile errors naming `path:line:col`, the entry and a sample point, with
//! the span of the attribute that names the model file.
//!
//! Each case `tests/ui/NAME.rs` is built as the whole source of the workspace's crate
//! `crane-derive/ui-probe`, into this test's own target directory, and the compiler's
//! rendering of its errors must be `tests/ui/NAME.stderr`. The probe depends on the generator
//! alone, with the features every build of the workspace gives it, so each case compiles
//! only the probe: no second build of the generator and its dependencies. Model paths in the
//! cases are relative to this crate: the derive looks them up in `CRANE_MODEL_DIR` first,
//! which the test sets to this crate's directory. Write the expected output anew with
//! `CRANE_UI=overwrite cargo test -p crane-derive --test compile_fail`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn this_crate() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `(target directory, profile directory)` of this test binary,
/// `<target>/<profile>/deps/compile_fail-<hash>`.
fn target_of_this_test() -> (PathBuf, String) {
    let exe = std::env::current_exe().expect("the test knows its own path");
    let mut up = exe.ancestors().skip(2);
    let profile = up
        .next()
        .and_then(|p| p.file_name())
        .expect("a profile directory");
    let target = up.next().expect("a target directory");
    (target.to_path_buf(), profile.to_string_lossy().into_owned())
}

/// The compiler's errors for `case`, rendered as a terminal shows them, separated by blank
/// lines, with this crate's directory taken out of the paths.
fn errors_of(case: &Path, target: &Path, profile: &str) -> String {
    let mut cargo = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cargo
        .args([
            "build",
            "--quiet",
            "--offline",
            "-p",
            "ui-probe",
            "--features",
            "case",
        ])
        .args(["--message-format", "json"])
        .current_dir(this_crate())
        .env("CARGO_TARGET_DIR", target)
        .env("CRANE_MODEL_DIR", this_crate())
        .env("CRANE_UI_CASE", case);
    if profile == "release" {
        cargo.arg("--release");
    }
    let out = cargo.output().expect("cargo runs");
    assert!(
        !out.status.success(),
        "{} compiled, but it must not",
        case.display()
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let prefix = format!("{}/", this_crate().display());
    let errors: Vec<String> = stdout
        .lines()
        .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
        .filter(|m| m["reason"] == "compiler-message" && m["message"]["level"] == "error")
        .filter_map(|m| m["message"]["rendered"].as_str().map(str::to_string))
        .map(|text| text.replace(&prefix, "").trim_end().to_string())
        .collect();
    assert!(
        !errors.is_empty(),
        "{} failed without a compiler error:\n{}",
        case.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    errors.join("\n\n") + "\n"
}

#[test]
fn model_errors_are_compile_errors() {
    let (target, profile) = target_of_this_test();
    let overwrite = std::env::var("CRANE_UI").is_ok_and(|v| v == "overwrite");
    let mut cases: Vec<PathBuf> = std::fs::read_dir(this_crate().join("tests/ui"))
        .expect("tests/ui is there")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "rs"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 10, "the cases of tests/ui are found");
    let mut wrong = Vec::new();
    for case in &cases {
        let got = errors_of(case, &target, &profile);
        let expected_file = case.with_extension("stderr");
        if overwrite {
            std::fs::write(&expected_file, &got).expect("the expected output is written");
            continue;
        }
        let expected = std::fs::read_to_string(&expected_file).unwrap_or_default();
        if got != expected {
            wrong.push(format!(
                "{}: expected\n{expected}\ngot\n{got}",
                case.display()
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
