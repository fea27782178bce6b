//! The output folder of `crane simulate` under hostile file-system states, reproducibility of
//! its files, and the summary JSON: exit codes by class, nothing outside the output folder
//! touched, no partial output after a failure.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

use crane::report::publish::{Staging, LOCK_NAME, TEMP_PREFIX};
use crane::report::{Metrics, MetricsParams, ReportError, RunSummary};
use crane_runtime::control::HinfStats;
use crane_runtime::estimate::FilterStats;
use crane_runtime::simulate::{Divergence, DivergenceReason, StatsRecord, Trajectory};

fn crane(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_crane"))
        .args(args)
        .output()
        .expect("the crane binary runs")
}

fn sandbox(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("crane-cli-outputs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Every entry under `root`, links not followed: path -> file bytes, `link:<target>` or `dir`.
fn snapshot(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            let m = std::fs::symlink_metadata(&p).unwrap();
            let rel = p.strip_prefix(root).unwrap().to_path_buf();
            if m.file_type().is_symlink() {
                let t = std::fs::read_link(&p).unwrap();
                out.insert(rel, format!("link:{}", t.display()).into_bytes());
            } else if m.is_dir() {
                out.insert(rel, b"dir".to_vec());
                stack.push(p);
            } else {
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A failure with exit code `code` and one `error: ...` sentence naming `path`, no panic.
fn assert_refused(o: &Output, code: i32, path: &Path) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let last = err.lines().last().unwrap_or_default();
    assert!(last.starts_with("error: ") && last.ends_with('.'), "{err}");
    assert!(last.contains(&path.display().to_string()), "{err}");
    assert!(o.stdout.is_empty(), "no summary after a refusal");
}

const RUN: [&str; 5] = ["simulate", "--model", "tower", "--test", "1"];

fn simulate(out: &Path, extra: &[&str]) -> Output {
    let out = out.to_str().unwrap();
    let mut args: Vec<&str> = RUN.to_vec();
    args.extend(["--out", out]);
    args.extend(extra);
    crane(&args)
}

fn no_leftovers(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            !name.starts_with(TEMP_PREFIX) && name != LOCK_NAME,
            "left over in {}: {name}",
            dir.display()
        );
    }
}

#[test]
fn identical_runs_give_byte_identical_files() {
    let root = sandbox("repro");
    let (a, b) = (root.join("a"), root.join("b"));
    for dir in [&a, &b] {
        let json = dir.with_extension("json");
        let o = simulate(dir, &["--summary-json", json.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        no_leftovers(dir);
    }
    let (sa, sb) = (snapshot(&a), snapshot(&b));
    let names: Vec<_> = sa.keys().map(|p| p.display().to_string()).collect();
    assert_eq!(
        names,
        [
            "test1.csv",
            "test1.html",
            "test1_errors.svg",
            "test1_inputs.svg",
            "test1_states_a.svg",
            "test1_states_b.svg"
        ]
    );
    assert_eq!(sa.keys().collect::<Vec<_>>(), sb.keys().collect::<Vec<_>>());
    for (k, v) in &sa {
        assert!(
            v == &sb[k],
            "{} differs between identical runs",
            k.display()
        );
    }
    assert_eq!(
        std::fs::read(a.with_extension("json")).unwrap(),
        std::fs::read(b.with_extension("json")).unwrap()
    );
    std::fs::remove_dir_all(&root).ok();
}

/// States of the file system at the output path that must be refused before any work.
#[test]
fn unusable_output_folders_are_refused_before_any_work() {
    let root = sandbox("refuse");
    let victim = root.join("victim");
    std::fs::create_dir(&victim).unwrap();
    std::fs::write(victim.join("keep.txt"), "keep").unwrap();
    std::fs::write(root.join("afile"), "content").unwrap();
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(root.join("missing"), root.join("dangling")).unwrap();
        std::os::unix::fs::symlink(&victim, root.join("link")).unwrap();
    }
    let mut cases = vec![root.join("afile"), root.join("afile").join("sub")];
    if cfg!(unix) {
        cases.extend([root.join("dangling"), root.join("link")]);
    }
    let before = snapshot(&root);
    for out in &cases {
        let o = simulate(out, &[]);
        assert_refused(&o, 2, out);
        // The run's settings header is printed after the simulation: it must not appear.
        assert!(!stderr(&o).contains("controller:"), "{}", stderr(&o));
        assert_eq!(
            snapshot(&root),
            before,
            "{} touched something",
            out.display()
        );
    }
    // An unwritable --summary-json is refused before the output folder is even created.
    let out = root.join("fresh");
    for json in [root.join("victim"), root.join("missing").join("s.json")] {
        let o = simulate(&out, &["--summary-json", json.to_str().unwrap()]);
        assert_refused(&o, 2, &json);
        assert_eq!(snapshot(&root), before);
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn a_summary_inside_a_new_output_folder_is_written() {
    // `--out DIR --summary-json DIR/s.json` with DIR not there yet: the folder is made, then
    // the summary's place in it is checked.
    let root = sandbox("summary-inside");
    let out = root.join("new");
    let json = out.join("s.json");
    let o = simulate(&out, &["--summary-json", json.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&json).unwrap();
    assert!(text.contains("\"settle_time\""), "{text}");
    assert!(out.join("test1.csv").is_file());
    no_leftovers(&out);
    std::fs::remove_dir_all(&root).ok();
}

#[cfg(unix)]
#[test]
fn read_only_output_folder_is_refused() {
    use std::os::unix::fs::PermissionsExt;
    let root = sandbox("readonly");
    let dir = root.join("ro");
    std::fs::create_dir(&dir).unwrap();
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o555)).unwrap();
    // Privileged users (root in a container) write through permission bits, and then so
    // does crane: there is nothing to refuse. Detect that by trying, and skip.
    let probe = dir.join("probe");
    if std::fs::write(&probe, "x").is_ok() {
        std::fs::remove_file(&probe).ok();
        eprintln!("skipped: permission bits do not stop this user's writes");
    } else {
        let o = simulate(&dir, &[]);
        assert_refused(&o, 2, &dir);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    }
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::remove_dir_all(&root).ok();
}

#[cfg(unix)]
#[test]
fn a_link_at_an_output_file_is_replaced_never_written_through() {
    let root = sandbox("filelink");
    let out = root.join("out");
    std::fs::create_dir(&out).unwrap();
    let target = root.join("precious.csv");
    std::fs::write(&target, "precious").unwrap();
    std::os::unix::fs::symlink(&target, out.join("test1.csv")).unwrap();
    std::os::unix::fs::symlink(root.join("nowhere"), out.join("test1_inputs.svg")).unwrap();
    let o = simulate(&out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious");
    assert!(!root.join("nowhere").exists());
    for name in ["test1.csv", "test1_inputs.svg"] {
        let m = std::fs::symlink_metadata(out.join(name)).unwrap();
        assert!(m.is_file(), "{name} is a regular file now");
    }
    no_leftovers(&out);
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn a_failed_publish_leaves_the_old_files_untouched() {
    let root = sandbox("partial");
    let out = root.join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("test1.csv"), "old csv").unwrap();
    std::fs::write(out.join("test1_errors.svg"), "old svg").unwrap();
    // A folder where a figure must go: publishing must fail before any file is replaced.
    std::fs::create_dir(out.join("test1_inputs.svg")).unwrap();
    let before = snapshot(&root);
    let o = simulate(&out, &[]);
    assert_refused(&o, 2, &out.join("test1_inputs.svg"));
    assert_eq!(
        snapshot(&root),
        before,
        "old files untouched, staging removed"
    );
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn concurrent_runs_into_one_folder_do_not_interleave() {
    let root = sandbox("concurrent");
    let refs: Vec<_> = ["1", "2"]
        .iter()
        .map(|seed| {
            let dir = root.join(format!("ref{seed}"));
            assert!(simulate(&dir, &["--seed", seed]).status.success());
            snapshot(&dir)
        })
        .collect();
    assert_ne!(refs[0], refs[1], "different seeds give different files");
    let shared = root.join("shared");
    for _ in 0..4 {
        let spawn = |seed: &str| {
            let mut args: Vec<&str> = RUN.to_vec();
            args.extend(["--out", shared.to_str().unwrap(), "--seed", seed]);
            Command::new(env!("CARGO_BIN_EXE_crane"))
                .args(&args)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .unwrap()
        };
        let (mut a, mut b) = (spawn("1"), spawn("2"));
        assert!(a.wait().unwrap().success() && b.wait().unwrap().success());
        let got = snapshot(&shared);
        assert!(
            got == refs[0] || got == refs[1],
            "the folder mixes the files of two runs"
        );
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn a_held_lock_is_reported_and_nothing_is_published() {
    let root = sandbox("lock");
    std::fs::write(root.join(LOCK_NAME), "4242\n").unwrap();
    let mut staging = Staging::new(&root).unwrap();
    staging.write("tables.md", b"new").unwrap();
    let err = staging.publish_within(Duration::ZERO).unwrap_err();
    assert!(matches!(err, ReportError::Busy(_)), "{err}");
    let msg = err.to_string();
    assert!(msg.contains(LOCK_NAME) && msg.ends_with('.'), "{msg}");
    assert_eq!(
        crane::error::Error::from(err).exit_code(),
        1,
        "a busy folder is not bad input"
    );
    assert!(!root.join("tables.md").exists());
    let names: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, [LOCK_NAME], "the staging folder is removed");
    std::fs::remove_dir_all(&root).ok();
}

fn no_null(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => false,
        serde_json::Value::Array(a) => a.iter().all(no_null),
        serde_json::Value::Object(m) => m.values().all(no_null),
        _ => true,
    }
}

const SUMMARY_KEYS: [&str; 14] = [
    "model",
    "test",
    "final_error",
    "rmse",
    "estimation_rmse",
    "settle_time",
    "max_abs_input",
    "max_abs_swing",
    "riccati_solves",
    "riccati_failures",
    "rho_backoff_steps",
    "stale_gain_steps",
    "rejected_measurements",
    "diverged",
];

#[test]
fn summary_json_of_a_run_has_the_documented_keys_and_no_null() {
    let root = sandbox("summary");
    let json = root.join("s.json");
    let o = simulate(
        &root.join("out"),
        &["--summary-json", json.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let file: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(file, printed);
    let keys: Vec<&str> = file
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    let mut want = SUMMARY_KEYS.to_vec();
    let mut got = keys.clone();
    want.sort_unstable();
    got.sort_unstable();
    assert_eq!(got, want);
    assert!(no_null(&file));
    assert_eq!(file["diverged"], false);
    // The file's text: settle times on the 0.01 s grid are printed as such (`3.53`, never
    // `3.5300000000000002`).
    let text = std::fs::read_to_string(&json).unwrap();
    for t in file["settle_time"].as_array().unwrap() {
        assert!(
            t.as_f64().is_some_and(f64::is_finite) || t == "never",
            "{t}"
        );
        if let Some(v) = t.as_f64() {
            let printed = serde_json::to_string(t).unwrap();
            let decimals = printed.split('.').nth(1).map_or(0, str::len);
            assert!(decimals <= 2, "{printed} in {text}");
            assert!(((v * 100.0).round() - v * 100.0).abs() < 1e-9, "{v}");
        }
    }
    std::fs::remove_dir_all(&root).ok();
}

fn short_run() -> Trajectory<8, 2> {
    let n = 300;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let x: Vec<[f64; 8]> = t
        .iter()
        .map(|&t| {
            let mut x = [0.0; 8];
            x[0] = (-t).exp();
            x[4] = 0.1 * (9.0 * t).sin();
            x
        })
        .collect();
    Trajectory {
        model: "tower".into(),
        test: "test1".into(),
        t,
        x_hat: x.clone(),
        x_d: vec![[0.0; 8]; n],
        u: vec![[0.0; 2]; n],
        x,
        ..Trajectory::default()
    }
}

#[test]
fn a_diverged_run_has_reason_and_time_and_never_as_strings() {
    let mut run = short_run();
    run.controller_stats = StatsRecord::of(&HinfStats {
        rho_backoff_steps: 11,
        stale_gain_steps: 2,
        ..HinfStats::default()
    });
    run.estimator_stats = StatsRecord::of(&FilterStats::default());
    run.divergence = Some(Divergence {
        t: 2.99,
        reason: DivergenceReason::ErrorBound {
            state: 4,
            error: 1.25,
            bound: 1.0,
        },
    });
    let p = MetricsParams {
        swing_indices: vec![4, 6],
        ..MetricsParams::default()
    };
    let m = Metrics::compute(&run, &p).unwrap();
    let names: Vec<String> = ["phi", "dphi", "eta", "deta", "d1", "dd1", "d2", "dd2"]
        .map(String::from)
        .to_vec();
    let s = RunSummary::with_names("tower", "1", &m, &names);
    let v: serde_json::Value = serde_json::from_str(&s.to_json().unwrap()).unwrap();
    assert!(no_null(&v));
    assert_eq!(v["diverged"], true);
    assert_eq!(v["diverged_at"], 2.99);
    assert_eq!(v["rho_backoff_steps"], 11);
    assert_eq!(v["stale_gain_steps"], 2);
    let reason = v["reason"].as_str().unwrap().to_string();
    assert!(
        reason.contains("t = 2.99 s") && reason.contains("d1"),
        "{reason}"
    );
    // x5 oscillates to the end: never settled.
    assert_eq!(v["settle_time"][4], "never");
    assert_eq!(v.as_object().unwrap().len(), SUMMARY_KEYS.len() + 2);
    let back: RunSummary = serde_json::from_value(v).unwrap();
    assert_eq!(back.settle_time[4], None);
    assert_eq!(back.reason, Some(reason));

    // A non-finite number is refused, never written as null.
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut b = s.clone();
        b.diverged_at = Some(bad);
        assert!(matches!(b.to_json(), Err(ReportError::Json(_))));
        let mut b = s.clone();
        b.settle_time[0] = Some(bad);
        assert!(matches!(b.to_json(), Err(ReportError::Json(_))));
    }
    // An error column that overflows is refused in the CSV.
    let mut big = short_run();
    big.x[5][2] = f64::MAX;
    big.x_d[5][2] = -f64::MAX;
    assert!(matches!(
        crane::report::csv_string(&big),
        Err(ReportError::NonFinite {
            field: "e",
            sample: 5,
            index: 2
        })
    ));
}
