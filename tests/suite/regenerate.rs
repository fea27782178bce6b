//! Editing a model file and running `cargo build` regenerates the code: a scratch crate
//! derives a model from a copy of `model/tower_crane.ron`, is built and run, the copy is edited
//! (one line: a parameter default and one inertia entry, with the check of the inertia against
//! the named points' masses switched off), and the rebuilt binary must see it.
//!
//! The scratch crate lives in `target/regen-probe` and keeps its own target directory, so
//! only the first run compiles its dependencies.

use std::path::{Path, PathBuf};
use std::process::Command;

const MAIN: &str = r#"
use crane_derive::CraneModel;
use crane_runtime::CraneModel as _;

#[derive(CraneModel)]
#[crane(model = "model.ron")]
pub struct Probe;

fn main() {
    let p = ProbeParams::default();
    let q = crane_runtime::nalgebra::Vector4::new(0.1, 1.0, 0.2, 0.3);
    let m = Probe::mass_matrix(&p, &q).expect("M at a finite state");
    println!("{} {}", p.M, m[(1, 1)]);
}
"#;

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

fn build_and_run(dir: &Path) -> String {
    let out = cargo()
        .args(["run", "--quiet", "--offline"])
        .current_dir(dir)
        .env("CARGO_TARGET_DIR", dir.join("target"))
        .env_remove("RUSTFLAGS")
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "probe build failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap().trim().to_string()
}

#[test]
fn editing_the_model_file_regenerates_the_code() {
    let root = workspace();
    let dir = root.join("target").join("regen-probe");
    std::fs::create_dir_all(dir.join("src")).unwrap();
    // Without debug information: nobody debugs the probe, and a fresh clone builds it whole.
    let manifest = format!(
        "[package]\nname = \"regen-probe\"\nversion = \"0.0.0\"\nedition = \"2021\"\npublish = false\n\n\
         [dependencies]\ncrane-derive = {{ path = {:?} }}\ncrane-runtime = {{ path = {:?} }}\n\n\
         [workspace]\n\n[profile.dev]\ndebug = false\n",
        root.join("crane-derive"),
        root.join("crane-runtime"),
    );
    std::fs::write(dir.join("Cargo.toml"), manifest).unwrap();
    // The workspace's lock file pins the same versions, so `--offline` finds them cached.
    std::fs::copy(root.join("Cargo.lock"), dir.join("Cargo.lock")).unwrap();
    std::fs::write(dir.join("src/main.rs"), MAIN).unwrap();

    let original = std::fs::read_to_string(root.join("model/tower_crane.ron")).unwrap();
    std::fs::write(dir.join("model.ron"), &original).unwrap();
    assert_eq!(build_and_run(&dir), "2 3", "m22 = m + M at the defaults");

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
    std::fs::write(dir.join("model.ron"), &edited).unwrap();
    assert_eq!(build_and_run(&dir), "3.5 5.5");
}
