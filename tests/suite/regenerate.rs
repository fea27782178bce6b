//! Editing a model file and running `cargo build` regenerates the code: the workspace's crate
//! `tests/regen-probe` derives a model from a copy of `model/tower_crane.ron` (found through
//! `CRANE_MODEL_DIR`), is built and run, the copy is edited (one line: a parameter default and
//! one inertia entry, with the check of the inertia against the named points' masses switched
//! off), and the rebuilt binary must see it.
//!
//! The probe is built into this test's own target directory, with the features `cargo test`
//! gives its dependencies, so each build compiles only the probe.

use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `(target directory, profile directory)` of this test binary,
/// `<target>/<profile>/deps/suite-<hash>`.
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

fn build_and_run(target: &Path, profile: &str, models: &Path) -> String {
    let mut cargo = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cargo
        .args(["run", "--quiet", "--offline", "-p", "regen-probe"])
        .current_dir(workspace())
        .env("CARGO_TARGET_DIR", target)
        .env("CRANE_MODEL_DIR", models);
    if profile == "release" {
        cargo.arg("--release");
    }
    let out = cargo.output().expect("cargo runs");
    assert!(
        out.status.success(),
        "probe build failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap().trim().to_string()
}

#[test]
fn editing_the_model_file_regenerates_the_code() {
    let (target, profile) = target_of_this_test();
    let models = target.join("regen-probe");
    std::fs::create_dir_all(models.join("model")).unwrap();
    let copy = models.join("model").join("tower_crane.ron");

    let original = std::fs::read_to_string(workspace().join("model/tower_crane.ron")).unwrap();
    std::fs::write(&copy, &original).unwrap();
    assert_eq!(
        build_and_run(&target, &profile, &models),
        "2 3",
        "m22 = m + M at the defaults"
    );

    // One-line edits: the trolley mass default, and the m22 entry.
    let edited = original
        .replace(
            "(name: \"M\",  default: 2.0,",
            "(name: \"M\",  default: 3.5,",
        )
        .replace("\"m22\": \"m + M\"", "\"m22\": \"m + M + 1\"")
        // The edited m22 is no longer the inertia of the named points' masses.
        .replace(
            "checks: (samples: 64)",
            "checks: (samples: 64, point_inertia: false)",
        );
    assert_ne!(
        edited, original,
        "the edits must apply to model/tower_crane.ron"
    );
    std::fs::write(&copy, &edited).unwrap();
    assert_eq!(build_and_run(&target, &profile, &models), "3.5 5.5");
}
