//! The command line under bad input: exit codes by class (2 invalid input, 1 failed), messages
//! that are sentences, no panics on random JSON, quiet ends on closed pipes, and the streaming
//! `eval --cases`.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

use crane_testkit::SplitMix64;

fn crane(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_crane"))
        .args(args)
        .output()
        .expect("the crane binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit code in {0, 1, 2}, no panic; a failure is one `error: ` sentence without Debug dumps.
fn assert_well_behaved(o: &Output, what: &str) {
    let err = stderr(o);
    let code = o.status.code();
    assert!(matches!(code, Some(0..=2)), "{what}: exit {code:?}: {err}");
    assert!(!err.contains("panicked"), "{what}: {err}");
    if code != Some(0) {
        let last = err.lines().last().unwrap_or_default();
        assert!(last.starts_with("error: "), "{what}: {err}");
        for dump in ["Some(", "None,", " { ", "Error(", "\\\""] {
            assert!(!last.contains(dump), "{what}: Debug output in {last}");
        }
    }
}

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("crane-cli-input-{name}-{}", std::process::id()))
}

#[test]
fn counts_are_bounded_with_a_sentence() {
    for points in ["0", "10000001", "18446744073709551615"] {
        let o = crane(&["check", "--model", "tower", "--points", points]);
        assert_well_behaved(&o, points);
        assert_eq!(o.status.code(), Some(2), "{points}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains("between 1 and 10000000") && err.contains(points),
            "{err}"
        );
    }
    // Beyond u64 it is the argument parser's invalid input: still exit code 2.
    let o = crane(&["check", "--points", "18446744073709551616"]);
    assert_eq!(o.status.code(), Some(2));
    let o = crane(&["check", "--model", "overhead", "--points", "1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn classes_map_to_exit_codes() {
    for (args, code) in [
        (
            &["eval", "--model", "nope", "--x", "[]", "--u", "[]"][..],
            2,
        ),
        (&["simulate", "--model", "tower", "--test", "99"][..], 2),
        (&["codegen", "--model", "tower-handwritten"][..], 2),
        // A singular inertia at the operating point is a failed computation.
        (
            &["tune", "--model", "tower", "--x", "[0,0,1e300,0,0,0,0,0]"][..],
            1,
        ),
        (
            &[
                "eval",
                "--model",
                "tower",
                "--x",
                "[0,0,1,0,0.1,0,0.2,0]",
                "--u",
                "[1,2]",
            ][..],
            0,
        ),
    ] {
        let o = crane(args);
        assert_well_behaved(&o, &args.join(" "));
        assert_eq!(o.status.code(), Some(code), "{args:?}: {}", stderr(&o));
    }
}

/// A comparison in which every run diverges (a 500 N wind on the payload: every law's trolley
/// is blown out of its range within a second) is a failed command, exit code 1, with its
/// report written; the shipped study's comparison, where runs complete, exits 0 (the
/// package's and the suite's comparison checks).
#[test]
fn a_comparison_in_which_every_run_fails_exits_with_failure() {
    // The hard study's settings (its robustness sweep names no test), with one test.
    let study = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/model/tower_crane.hard.study.ron"
    ))
    .unwrap();
    let head = &study[..study.find("\n    tests: [").expect("the study's tests")];
    let text = format!(
        "{head}\n    tests: [\n        (name: \"storm\", description: \"hold eta 2.0 m in 500 N of wind\",\n         duration: 5.0, x0: {{\"eta\": 2.0}}, reference: Constant({{\"eta\": 2.0}}),\n         wind: (point: \"payload\", steady: [500.0, 0.0, 0.0])),\n    ],\n)\n"
    );
    let dir = tmp("storm");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("storm.study.ron");
    std::fs::write(&path, text).unwrap();
    let out = dir.join("out");
    let o = crane(&[
        "compare",
        "--model",
        "tower",
        "--study",
        path.to_str().unwrap(),
        "--no-sweep",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_well_behaved(&o, "compare in a storm");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let laws = crane::study::Law::ALL.len();
    let err = stderr(&o);
    assert!(
        err.contains(&format!(
            "no run of the comparison completed: all {laws} runs"
        )),
        "{err}"
    );
    let report = std::fs::read_to_string(out.join("compare.md")).unwrap();
    let diverged = report
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains("| the run diverged at t = "))
        .count();
    assert_eq!(diverged, laws, "{report}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A random JSON value: numbers huge, tiny, negative, integers, strings, nesting, and objects
/// with duplicated keys.
fn random_json(rng: &mut SplitMix64, depth: u32) -> String {
    let numbers = [
        "0",
        "-0",
        "1",
        "-1",
        "1.5",
        "1e308",
        "-1e308",
        "1e-320",
        "5e-324",
        "1e400",
        "-1e400",
        "18446744073709551616",
        "0.1",
        "-7",
        "3",
        "2.0",
    ];
    let names = [
        "m", "M", "L", "g", "J", "w1", "x", "", "rho", "r", "q", "limits", "law",
    ];
    match rng.next_u64() % if depth == 0 { 4 } else { 7 } {
        0 | 1 => numbers[(rng.next_u64() % numbers.len() as u64) as usize].into(),
        2 => ["\"a\"", "true", "null", "\"hinf\"", "\"1\""][(rng.next_u64() % 5) as usize].into(),
        3 => "[]".into(),
        4 | 5 => {
            let n = rng.next_u64() % 9;
            let items: Vec<String> = (0..n).map(|_| random_json(rng, depth - 1)).collect();
            format!("[{}]", items.join(","))
        }
        _ => {
            let n = rng.next_u64() % 4;
            let mut items: Vec<String> = (0..n)
                .map(|_| {
                    let k = names[(rng.next_u64() % names.len() as u64) as usize];
                    format!("\"{k}\":{}", random_json(rng, depth - 1))
                })
                .collect();
            if rng.next_u64().is_multiple_of(3) {
                if let Some(first) = items.first().cloned() {
                    items.push(first); // a duplicated key
                }
            }
            format!("{{{}}}", items.join(","))
        }
    }
}

fn no_null(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => false,
        serde_json::Value::Array(a) => a.iter().all(no_null),
        serde_json::Value::Object(m) => m.values().all(no_null),
        _ => true,
    }
}

#[test]
fn random_json_arguments_never_panic() {
    let mut rng = SplitMix64(20240611);
    let x = "[0,0,1,0,0.1,0,0.2,0]";
    for case in 0..60 {
        let v = random_json(&mut rng, 3);
        let which = case % 4;
        // `--name=value`, so that a value such as -0 is not taken for an option.
        let args: Vec<String> = match which {
            0 => vec![
                "eval".into(),
                "--model=tower".into(),
                format!("--x={x}"),
                "--u=[1,2]".into(),
                format!("--params={v}"),
            ],
            1 => vec![
                "eval".into(),
                "--model=tower".into(),
                format!("--x={v}"),
                "--u=[1,2]".into(),
            ],
            2 => vec![
                "eval".into(),
                "--model=overhead".into(),
                "--x=[0,0,1,0,0,0]".into(),
                format!("--u={v}"),
            ],
            _ => vec![
                "tune".into(),
                "--model=tower".into(),
                format!("--controller={v}"),
            ],
        };
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = crane(&args);
        let what = args.join(" ");
        assert_well_behaved(&o, &what);
        if o.status.success() && which < 3 {
            let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            assert!(no_null(&out), "{what}: null in the output");
        }
    }
    // Duplicated keys are invalid input, whatever their values.
    for dup in [r#"{"m":1,"m":1}"#, r#"{"m":1.5,"M":2,"m":3}"#] {
        let o = crane(&["eval", "--x", x, "--u", "[1,2]", "--params", dup]);
        assert_eq!(o.status.code(), Some(2), "{dup}: {}", stderr(&o));
    }
}

/// Runs `args` with a standard output whose reader is gone before the first write.
fn with_closed_stdout(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_crane"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

#[test]
fn closed_pipes_end_quietly() {
    let cases = tmp("pipe.json");
    let one = r#"{"x":[0,0,1,0,0.1,0,0.2,0],"u":[1,2]}"#;
    std::fs::write(&cases, format!("[{}]", vec![one; 2000].join(","))).unwrap();
    let out = tmp("pipe-out");
    for args in [
        vec!["models"],
        vec!["codegen", "--model", "tower"],
        vec!["eval", "--x", "[0,0,1,0,0.1,0,0.2,0]", "--u", "[1,2]"],
        vec!["eval", "--cases", cases.to_str().unwrap()],
        vec!["check", "--model", "overhead", "--points", "1"],
        vec!["simulate", "--model", "tower", "--list"],
        vec![
            "simulate",
            "--model",
            "tower",
            "--test",
            "1",
            "--out",
            out.to_str().unwrap(),
        ],
    ] {
        let o = with_closed_stdout(&args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            !err.lines().any(|l| l.starts_with("error")),
            "{args:?}: {err}"
        );
    }
    // The files of a run are complete even when nobody reads the summary.
    assert!(out.join("test1.csv").is_file());
    std::fs::remove_dir_all(&out).ok();
    std::fs::remove_file(&cases).ok();
}

#[test]
fn eval_cases_streams_one_array_equal_to_single_evaluations() {
    let points = [
        (r#"[0,0,1,0,0.1,0,0.2,0]"#, "[1,2]", None),
        (
            r#"[0.5,0.1,2,0,-0.2,0.3,0.1,0]"#,
            "[0,-1]",
            Some(r#"{"m":1.5}"#),
        ),
        (
            r#"[1,0,1.5,0,0,0,0,0]"#,
            "[3,0]",
            Some(r#"{"M":3,"L":0.7}"#),
        ),
    ];
    let mut text = String::from("[\n");
    let mut want = Vec::new();
    let mut texts = Vec::new();
    for (k, (x, u, p)) in points.iter().enumerate() {
        if k > 0 {
            text.push(',');
        }
        let params = p.map_or(String::new(), |p| format!(r#""params":{p},"#));
        text.push_str(&format!("{{{params}\"x\":{x},\"u\":{u}}}\n"));
        let mut args = vec!["eval", "--model", "tower", "--x", x, "--u", u];
        if let Some(p) = p {
            args.extend(["--params", p]);
        }
        let o = crane(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        want.push(serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap());
        let single = String::from_utf8(o.stdout).unwrap();
        let indented: Vec<String> = single.lines().map(|l| format!("  {l}")).collect();
        texts.push(indented.join("\n"));
    }
    text.push(']');
    let file = tmp("cases.json");
    std::fs::write(&file, &text).unwrap();
    let path = file.to_str().unwrap();
    let o = crane(&["eval", "--model", "tower", "--cases", path]);
    assert!(o.status.success(), "{}", stderr(&o));
    let got: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(got, serde_json::Value::from(want));
    // Byte for byte the single evaluations' texts, laid out as one pretty-printed array.
    let whole = format!("[\n{}\n]\n", texts.join(",\n"));
    assert_eq!(String::from_utf8(o.stdout).unwrap(), whole);

    // Bad files: invalid input with the file and, for a bad case, its index.
    let one = r#"{"x":[0,0,1,0,0.1,0,0.2,0],"u":[1,2]}"#;
    for (body, needle) in [
        ("[]", ""),
        ("{}", "invalid cases"),
        ("[1, 2]", "invalid cases"),
        (&format!("[{one}] trailing"), "invalid cases"),
        (&format!("[{one},{{\"x\":[1],\"u\":[1,2]}}]"), "case 1"),
        (
            &format!("[{one},{{\"params\":{{\"m\":1,\"m\":2}},\"x\":[],\"u\":[]}}]"),
            "invalid cases",
        ),
        (
            &format!("[{one},{{\"x\":[0,0,1,0,0,0,0,0],\"u\":[1,2],\"extra\":1}}]"),
            "invalid cases",
        ),
        (&format!("[{one}"), "invalid cases"),
        ("[{\"x\":[1e400],\"u\":[]}]", "invalid cases"),
    ] {
        std::fs::write(&file, body).unwrap();
        let o = crane(&["eval", "--cases", path]);
        assert_well_behaved(&o, body);
        if needle.is_empty() {
            assert_eq!(o.stdout, b"[]\n");
            continue;
        }
        assert_eq!(o.status.code(), Some(2), "{body}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains(path) && err.contains(needle), "{body}: {err}");
        // A failed stream never looks like a complete array.
        assert!(serde_json::from_slice::<serde_json::Value>(&o.stdout).is_err());
    }
    let o = crane(&["eval", "--cases", tmp("missing.json").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    std::fs::remove_file(&file).ok();
}

#[cfg(unix)]
#[test]
fn eval_cases_answers_before_the_input_ends() {
    use std::io::Read;
    use std::time::Duration;
    // A FIFO as the cases file: results must come out while the array is still open.
    let fifo = tmp("cases.fifo");
    let _ = std::fs::remove_file(&fifo);
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("skipped: mkfifo is not available");
        return;
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_crane"))
        .args(["eval", "--cases", fifo.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut input = std::fs::OpenOptions::new().write(true).open(&fifo).unwrap();
    let one = r#"{"x":[0,0,1,0,0.1,0,0.2,0],"u":[1,2]}"#;
    // More results than the output buffer holds, so some must be written out.
    write!(input, "[{one}").unwrap();
    for _ in 0..200 {
        write!(input, ",{one}").unwrap();
    }
    input.flush().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = std::thread::spawn(move || {
        let mut first = [0u8; 1];
        let n = stdout.read(&mut first).unwrap();
        tx.send(n).unwrap();
        let mut rest = Vec::new();
        stdout.read_to_end(&mut rest).unwrap();
        rest
    });
    let got = rx.recv_timeout(Duration::from_secs(60));
    // Close the array whatever happened, so that crane ends.
    write!(input, "]").unwrap();
    drop(input);
    assert_eq!(got, Ok(1), "no output before the end of the input");
    let rest = reader.join().unwrap();
    assert!(child.wait().unwrap().success());
    let text = format!("[{}", String::from_utf8(rest).unwrap());
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 201);
    std::fs::remove_file(&fifo).ok();
}

/// `crane eval` prints the named points by name, at the trolley and payload positions of the
/// tower crane's geometry: `(eta, 0, 0)` and `(eta + L s1 c2, L s2, -L c1 c2)` in the jib frame,
/// turned by `phi`.
#[test]
fn eval_prints_the_named_points() {
    let (phi, eta, d1, d2): (f64, f64, f64, f64) = (0.3, 1.5, 0.2, -0.1);
    let x = format!("[{phi},0.1,{eta},0,{d1},0,{d2},0]");
    let o = crane(&["eval", "--model", "tower", "--x", &x, "--u", "[0,0]"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let points = out["points"].as_object().expect("points object");
    let names: Vec<&str> = points.keys().map(String::as_str).collect();
    assert_eq!(names, ["payload", "trolley"]);
    let (s, c) = phi.sin_cos();
    let turned = |a: f64, b: f64, z: f64| [c * a - s * b, s * a + c * b, z];
    let l = 1.0;
    for (name, want) in [
        ("trolley", turned(eta, 0.0, 0.0)),
        (
            "payload",
            turned(
                eta + l * d1.sin() * d2.cos(),
                l * d2.sin(),
                -l * d1.cos() * d2.cos(),
            ),
        ),
    ] {
        let got: Vec<f64> = points[name]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(got.len(), 3, "{name}");
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-14, "{name}: {got:?} vs {want:?}");
        }
    }
}
