//! Study files and run options: errors located in the file, every knob reaching the run,
//! the gamma-iteration keeping a current gain, divergence reported, baselines and Monte Carlo.

use crane::registry::{find, RunOptions, StudySource};
use crane::study::{parse, ControllerSpec, UniqueMap};

fn tower_study_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/model/tower_crane.study.ron"
    ))
    .unwrap()
}

fn options_with_study(text: &str) -> RunOptions {
    RunOptions {
        study: Some(StudySource {
            path: "bad.study.ron".into(),
            text: text.into(),
        }),
        seed: 1,
        ..RunOptions::default()
    }
}

/// The error message of loading `text` as the tower's study, and the (line, col) of the first
/// occurrence of `needle` in it.
fn error_at(text: &str, needle: &str) -> (String, (usize, usize)) {
    let m = find("tower").unwrap();
    let err = m.tests(&options_with_study(text)).unwrap_err();
    let offset = text.find(needle).expect("needle in the text");
    let line = text[..offset].matches('\n').count() + 1;
    let col = offset - text[..offset].rfind('\n').map_or(0, |i| i + 1) + 1;
    (err.to_string(), (line, col))
}

#[test]
fn every_shipped_study_file_resolves_for_its_model() {
    for m in crane::registry::models() {
        let tests = m.tests(&RunOptions::default()).unwrap();
        assert!(!tests.is_empty(), "{}", m.key());
    }
}

#[test]
fn unknown_names_are_located_at_their_line_and_column() {
    let text = tower_study_text().replacen("\"deta\": 2.0", "\"detta\": 2.0", 1);
    let (msg, (line, col)) = error_at(&text, "\"detta\"");
    assert!(
        msg.starts_with(&format!("bad.study.ron:{line}:{col}:")),
        "{msg}"
    );
    assert!(
        msg.contains("unknown state `detta`") && msg.contains("deta"),
        "{msg}"
    );

    let text = tower_study_text().replacen("\"tau2\": (-10.0, 10.0)", "\"tau3\": (-10.0, 10.0)", 1);
    let (msg, (line, col)) = error_at(&text, "\"tau3\"");
    assert!(
        msg.starts_with(&format!("bad.study.ron:{line}:{col}:")),
        "{msg}"
    );
    assert!(msg.contains("unknown input `tau3`"), "{msg}");

    let text = tower_study_text().replacen("law: \"hinf\"", "law: \"hinff\"", 1);
    let (msg, _) = error_at(&text, "\"hinff\"");
    assert!(
        msg.contains("unknown control law `hinff`") && msg.contains("lqr"),
        "{msg}"
    );
}

#[test]
fn type_duplicate_and_unknown_field_errors_are_at_the_offending_text() {
    // A string where a number belongs, after a non-ASCII comment (columns count characters);
    // a key given twice; an unknown field.
    for (from, to, needle, what) in [
        (
            "r: 0.02,",
            "/* é */ r: \"small\",",
            "\"small\"",
            "Expected float",
        ),
        (
            "\"phi\": 20.0,",
            "\"phi\": 20.0, \"phi\": 21.0,",
            "\"phi\": 21.0",
            "given twice",
        ),
        ("r: 0.02,", "r: 0.02, gain: 3.0,", "gain", "gain"),
    ] {
        let text = tower_study_text().replacen(from, to, 1);
        assert_ne!(text, tower_study_text(), "{from}");
        let err = parse("bad.study.ron", &text).unwrap_err().to_string();
        let offset = text.find(needle).unwrap();
        let line = text[..offset].matches('\n').count() + 1;
        let col = text[..offset].rsplit('\n').next().unwrap().chars().count() + 1;
        assert!(
            err.starts_with(&format!("bad.study.ron:{line}:{col}: ")),
            "{to}: {err}"
        );
        assert!(err.contains(what), "{err}");
    }
}

#[test]
fn syntax_type_and_duplicate_errors_carry_a_position() {
    // A missing comma, a string where a number belongs, a key given twice, an unknown field.
    for (from, to, what) in [
        ("r: 0.02,", "r: 0.02", "Expected"),
        ("r: 0.02,", "r: \"small\",", ""),
        (
            "\"phi\": 20.0,",
            "\"phi\": 20.0, \"phi\": 21.0,",
            "given twice",
        ),
        ("r: 0.02,", "r: 0.02, gain: 3.0,", "gain"),
    ] {
        let text = tower_study_text().replacen(from, to, 1);
        assert_ne!(text, tower_study_text(), "{from}");
        let err = parse("bad.study.ron", &text).unwrap_err().to_string();
        let at: Vec<&str> = err.splitn(4, ':').collect();
        assert_eq!(at[0], "bad.study.ron", "{err}");
        assert!(at[1].parse::<usize>().unwrap() > 1, "{err}");
        assert!(at[2].parse::<usize>().unwrap() >= 1, "{err}");
        assert!(err.contains(what), "{err}");
    }
}

#[test]
fn values_are_checked() {
    for (from, to, what) in [
        ("r: 0.02,", "r: -0.02,", "`r` must be"),
        ("rho: 15.0,", "rho: 0.0,", "`rho` must be"),
        ("duration: 40.0", "duration: -1.0", "duration"),
        ("theta: 10.0,", "theta: -1.0,", "theta"),
        ("test: 5,", "test: 9,", "sweep runs test 9"),
    ] {
        let text = tower_study_text().replacen(from, to, 1);
        assert_ne!(text, tower_study_text(), "{from}");
        let m = find("tower").unwrap();
        let o = options_with_study(&text);
        let err = m
            .tests(&o)
            .and_then(|_| {
                m.simulate(
                    1,
                    &RunOptions {
                        out_dir: None,
                        ..o.clone()
                    },
                )
            })
            .err()
            .unwrap_or_else(|| panic!("{to} was accepted"));
        assert_eq!(err.exit_code(), 2, "{err}");
        assert!(err.to_string().contains(what), "{to}: {err}");
    }
}

fn summary(key: &str, n: usize, options: &RunOptions) -> crane::registry::RunOutcome {
    find(key).unwrap().simulate(n, options).unwrap()
}

#[test]
fn controller_and_plant_options_change_the_run() {
    let base = summary(
        "tower",
        1,
        &RunOptions {
            seed: 1,
            ..RunOptions::default()
        },
    );
    let rho30 = summary(
        "tower",
        1,
        &RunOptions {
            seed: 1,
            controller: ControllerSpec {
                rho: Some(30.0),
                ..ControllerSpec::default()
            },
            ..RunOptions::default()
        },
    );
    assert_ne!(base.summary.rmse, rho30.summary.rmse);
    assert!(rho30.header.contains("rho = 30"), "{}", rho30.header);
    let heavy_trolley: UniqueMap<f64> = [("M".to_string(), 3.0)].into_iter().collect();
    let mismatch = summary(
        "tower",
        1,
        &RunOptions {
            seed: 1,
            plant_params: heavy_trolley,
            ..RunOptions::default()
        },
    );
    assert_ne!(base.summary.rmse, mismatch.summary.rmse);
    assert!(
        mismatch.header.contains("plant parameters: M = 3"),
        "{}",
        mismatch.header
    );
    assert!(
        base.header.contains("plant parameters: the model's"),
        "{}",
        base.header
    );
}

#[test]
fn the_bare_law_of_the_paper_runs_and_its_divergence_is_reported() {
    let paper = RunOptions {
        seed: 1,
        controller: ControllerSpec {
            law: Some("paper".into()),
            ..ControllerSpec::default()
        },
        ..RunOptions::default()
    };
    // A small move: the bare law converges.
    let ok = summary("tower", 1, &paper);
    assert!(ok.divergence.is_none(), "{:?}", ok.divergence);
    assert!(ok.header.contains("`paper`") && ok.header.contains("error bound: none"));
    // The 1.5 m trolley jump of test 4: the input-dependent linearization flips the unbounded
    // slew torque every period and the loop diverges, which is reported with its time.
    let bad = summary("tower", 4, &paper);
    let reason = bad.divergence.expect("diverges");
    assert!(reason.contains("diverged at t = "), "{reason}");
}

#[test]
#[cfg(model = "tower")]
fn a_heavy_crane_gets_a_current_gain_at_every_step() {
    use crane::models::Tower;
    use crane::study::{tower_study, StudyOptions};
    use crane_runtime::control::RhoBackoff;
    use crane_runtime::linalg::{rho_min, RhoMinParams};
    use crane_runtime::{CraneModel, Parameters};
    // rho_min of this crane exceeds the study's rho = 15 along the run: without the
    // gamma-iteration most solves failed and a stale gain was applied.
    let mut p = <Tower as CraneModel<4, 8, 2>>::Params::default();
    for (k, v) in [("M", 10.0), ("m", 2.5), ("L", 3.0), ("J", 6.0)] {
        p.set(k, v).unwrap();
    }
    let study = tower_study::<Tower>();
    for n in [2, 4] {
        let traj = study
            .run_test::<Tower>(
                n,
                &StudyOptions {
                    params: Some(p),
                    ..StudyOptions::default()
                },
            )
            .unwrap();
        let r = &traj.controller_stats;
        let failures = r.count("riccati_failures").unwrap();
        assert!(
            failures > 0,
            "test {n}: the test needs rho < rho_min somewhere"
        );
        assert!(
            r.count("rho_backoff_steps").unwrap() >= failures,
            "test {n}: every failed solve rescued"
        );
        assert_eq!(r.count("stale_gain_steps").unwrap(), 0, "test {n}");
        assert_eq!(traj.trace_name, Some("rho"));
        let max_rho = traj.trace.iter().copied().fold(0.0, f64::max);
        assert!(max_rho > 15.0, "test {n}");
        assert!(traj.divergence.is_none(), "test {n}: {:?}", traj.divergence);
        // The level tracks margin * rho_min: at the final operating point (at rest at the
        // setpoint, so the level has settled) it lies in [margin, relax * margin] * rho_min
        // (rho_min by an independent cold bisection), or is the configured rho.
        let b = RhoBackoff::default();
        let k = traj.t.len() - 1;
        let law = study.controller::<Tower>(&p).unwrap();
        let c = law.params().unwrap();
        let x_hat = nalgebra::SVector::<f64, 8>::from(traj.x_hat[k]);
        let u_prev = nalgebra::SVector::<f64, 2>::from(traj.u[k - 1]);
        let lin = <Tower as CraneModel<4, 8, 2>>::linearize(&p, &x_hat, &u_prev).unwrap();
        let fine = RhoMinParams {
            rel_tolerance: 1e-4,
            ..RhoMinParams::default()
        };
        let rho_min = rho_min(&lin.a, &lin.b, &c.q, c.r, &c.l, &fine).unwrap();
        let level = traj.trace[k];
        assert!(
            rho_min > c.rho / b.margin,
            "test {n}: the heavy crane needs a raised level at rest ({rho_min})"
        );
        assert!(
            level >= b.margin * rho_min * 0.98 && level <= b.relax * b.margin * rho_min * 1.02,
            "test {n}: level {level}, rho_min {rho_min}"
        );
        // The run settles: a current gain at every step is also a working one.
        let e = traj.x[k]
            .iter()
            .zip(&traj.x_d[k])
            .map(|(x, d)| (x - d).abs())
            .fold(0.0, f64::max);
        assert!(e < 1e-2, "test {n}: final error {e}");
    }
}

#[test]
fn every_law_runs_on_the_same_tests_within_the_same_limits_and_at_equal_effort() {
    let dir = std::env::temp_dir().join(format!("crane-compare-{}", std::process::id()));
    let m = find("double-pendulum").unwrap();
    let mut progress = crane::report::Progress::hidden(8);
    let options = RunOptions {
        seed: 1,
        ..RunOptions::default()
    };
    let report = m.compare(&dir, &options, true, &mut progress).unwrap();
    // Every law completes every test of this study.
    let tests = m.tests(&options).unwrap().len();
    assert_eq!(report.runs, tests * crane::study::Law::ALL.len());
    assert_eq!(report.completed, report.runs);
    let text = &report.text;
    for law in [
        "hinf",
        "paper (unlimited)",
        "lqr-step",
        "lqr",
        "shaped",
        "nmpc",
    ] {
        assert!(text.contains(&format!("| {law} |")), "{law}: {text}");
    }
    // Every limited law stays within the study's limits at every sample: the column
    // "beyond limits" (the 7th) is 0 for each of them.
    for line in text
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| law"))
    {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() > 8 && !cells[1].contains("unlimited") && cells[1] != "law" {
            if let Some(v) = cells.get(7).and_then(|c| c.parse::<usize>().ok()) {
                if !cells[1].contains('/') {
                    assert_eq!(v, 0, "{line}");
                }
            }
        }
    }
    // At equal effort: a larger input weight buys less effort. For the fixed-gain LQR the
    // energy beyond holding falls from r x 0.25 to r x 4 (the weight scales the gain).
    let lqr = text
        .lines()
        .find(|l| l.starts_with("| lqr | ") && l.matches(" / ").count() == 5)
        .unwrap_or_else(|| panic!("no effort row of lqr: {text}"));
    let energies: Vec<f64> = lqr
        .split('|')
        .filter_map(|c| c.split(" / ").nth(1))
        .map(|e| e.trim().parse::<f64>().unwrap())
        .collect();
    assert_eq!(energies.len(), 5, "{lqr}");
    assert!(energies[4] < energies[0], "{lqr}");
    assert!(dir.join("compare.md").is_file());
    assert!(dir.join("compare_test1.svg").is_file());
    assert!(dir.join("compare_effort_test1.svg").is_file());
    let timing = std::fs::read_to_string(dir.join("compare_timing.md")).unwrap();
    assert!(timing.contains("| nmpc | "), "{timing}");
    assert!(
        !text.contains("median (us)"),
        "timings stay out of compare.md"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The double pendulum's study with its two tests cut to `duration` seconds: every law, and
/// short runs.
fn short_double_pendulum(duration: &str) -> RunOptions {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/model/double_pendulum.study.ron"
    ))
    .unwrap();
    assert_eq!(text.matches("duration: 30.0").count(), 2);
    let text = text.replace("duration: 30.0", &format!("duration: {duration}"));
    RunOptions {
        study: Some(StudySource {
            path: "short.study.ron".into(),
            text,
        }),
        seed: 1,
        ..RunOptions::default()
    }
}

/// The comparison without the computation times (they differ from run to run).
fn untimed(mut tests: Vec<crane::compare::TestComparison>) -> Vec<crane::compare::TestComparison> {
    for t in &mut tests {
        for r in &mut t.runs {
            if let Ok(m) = &mut r.outcome {
                m.control_time = None;
            }
        }
    }
    tests
}

#[test]
fn compare_runs_made_one_by_one_in_any_order_assemble_into_the_comparison() {
    use crane::compare::{CompareJob, EFFORT_FACTORS};
    use crane::study::Law;
    let m = find("double-pendulum").unwrap();
    let o = short_double_pendulum("6.0");
    let mut progress = crane::report::Progress::hidden(0);
    let (header, whole) = m.compare_tests(&o, true, None, &mut progress).unwrap();
    let plan = m.compare_plan(&o, true).unwrap();
    assert_eq!(plan.header, header);
    assert_eq!(plan.laws, Law::ALL);
    assert_eq!(plan.factors, [0.25, 0.5, 2.0, 4.0]);
    let jobs = plan.jobs();
    assert_eq!(jobs.len(), 2 * Law::ALL.len() * EFFORT_FACTORS.len());
    // Every (test, law, factor) once.
    for (i, a) in jobs.iter().enumerate() {
        assert!(!jobs[i + 1..].contains(a), "{a:?} twice");
    }
    // The runs one by one, in reverse order, in two batches (as two workers would).
    let mut reversed: Vec<CompareJob> = jobs.iter().rev().copied().collect();
    let tail = reversed.split_off(jobs.len() / 2);
    let mut outcomes = Vec::new();
    for batch in [reversed, tail] {
        let results = m.compare_runs(&o, &batch).unwrap();
        outcomes.extend(batch.into_iter().zip(results));
    }
    let assembled = plan.assemble(outcomes.clone()).unwrap();
    assert_eq!(untimed(assembled), untimed(whole.clone()));
    // The tables hold every law on every test, and each law's sweep every factor, in order,
    // the factor 1 being the run of the table.
    for t in &whole {
        assert_eq!(t.runs.iter().map(|r| r.law).collect::<Vec<_>>(), Law::ALL);
        for r in &t.runs {
            let res = r.outcome.as_ref().unwrap();
            let factors: Vec<f64> = res.sweep.iter().map(|p| p.factor).collect();
            assert_eq!(factors, EFFORT_FACTORS, "{}", r.law.name());
            assert_eq!(res.sweep[2].excess_energy, res.excess_energy);
        }
    }
    // Runs missing, given twice or foreign to the plan are refused with a sentence.
    let err = |o: Vec<_>| match plan.assemble(o) {
        Err(crane::error::Error::Input(m)) => m,
        other => panic!("not an input error: {other:?}"),
    };
    let missing = err(outcomes[1..].to_vec());
    assert!(
        missing.contains("1 of the 60 runs are missing"),
        "{missing}"
    );
    let mut twice = outcomes.clone();
    twice.push(outcomes[0].clone());
    assert!(err(twice).contains("is given twice"));
    let mut foreign = outcomes.clone();
    foreign[0].0.factor = 3.0;
    assert!(err(foreign).contains("is not a run of this comparison"));
    // A job outside the study is an input error before any run.
    let bad = CompareJob {
        test: 2,
        law: Law::Hinf,
        factor: 1.0,
    };
    let e = m.compare_runs(&o, &[bad]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "a comparison's test must be 1 to 2 for model `double-pendulum`, got 3."
    );
}

#[test]
fn monte_carlo_runs_are_reproducible_and_summarized() {
    let m = find("double-pendulum").unwrap();
    let o = RunOptions {
        seed: 3,
        ..RunOptions::default()
    };
    let first = m.montecarlo(1, 6, 10.0, 2, &o).unwrap();
    let (a, runs) = (first.summary, first.runs);
    let b = m.montecarlo(1, 6, 10.0, 1, &o).unwrap().summary;
    assert_eq!(a.runs, 6);
    assert_eq!(a.converged + a.diverged + a.other, 6);
    assert_eq!(a.converged, b.converged);
    assert_eq!(a.settle_quantiles, b.settle_quantiles);
    let q = a.settle_quantiles.expect("some runs converge");
    assert!(
        q.min <= q.p5 && q.p5 <= q.p50 && q.p50 <= q.p95 && q.p95 <= q.max,
        "{q:?}"
    );
    let json = serde_json::to_value(&a).unwrap();
    for key in ["min", "p5", "p50", "p95", "max"] {
        assert!(json["settle_quantiles"][key].is_number(), "{key}: {json}");
    }
    assert!(first.header.contains("- controller:"), "{}", first.header);
    // The plants really differ, within the spread.
    let nominal = 2.0; // the trolley mass M
    assert!(runs.iter().any(|r| (r.params[0] - nominal).abs() > 1e-3));
    assert!(runs
        .iter()
        .all(|r| (r.params[0] - nominal).abs() <= 0.1 * nominal + 1e-12));
}

#[test]
fn monte_carlo_is_independent_of_the_thread_count() {
    let m = find("double-pendulum").unwrap();
    let o = RunOptions {
        seed: 11,
        ..RunOptions::default()
    };
    let one = m.montecarlo(1, 5, 15.0, 1, &o).unwrap();
    let two = m.montecarlo(1, 5, 15.0, 2, &o).unwrap();
    assert_eq!(one.summary, two.summary);
    assert_eq!(one.runs, two.runs);
    let order: Vec<usize> = two.runs.iter().map(|r| r.run).collect();
    assert_eq!(order, [0, 1, 2, 3, 4]);
}

#[test]
fn a_panicking_monte_carlo_run_is_an_error_not_a_lost_run() {
    use crane::montecarlo::{run_parallel, McRun};
    let run = |i: usize| {
        assert!(i != 3 && i != 5, "run {i} cannot be simulated");
        McRun {
            run: i,
            params: vec![i as f64],
            converged: true,
            diverged: false,
            settle_time: Some(1.0),
            reason: String::new(),
        }
    };
    let all = run_parallel(3, 2, run).unwrap();
    assert_eq!(all.iter().map(|r| r.run).collect::<Vec<_>>(), [0, 1, 2]);
    for threads in [1, 2] {
        let e = run_parallel(8, threads, run).unwrap_err();
        assert_eq!(e.exit_code(), 1);
        assert_eq!(
            e.to_string(),
            "Monte Carlo run 3 of 8 panicked: run 3 cannot be simulated."
        );
    }
}

#[test]
fn tune_follows_the_parameters() {
    let m = find("tower").unwrap();
    let long: UniqueMap<f64> = [("L".to_string(), 5.0)].into_iter().collect();
    let short = m.tune(&RunOptions::default(), None, None).unwrap();
    let t = m
        .tune(
            &RunOptions {
                params: long,
                ..RunOptions::default()
            },
            None,
            None,
        )
        .unwrap();
    assert!(
        t.rho_min > 2.0 * short.rho_min,
        "{} vs {}",
        t.rho_min,
        short.rho_min
    );
}

#[test]
fn a_constant_load_leaves_no_offset() {
    let load: UniqueMap<f64> = [("tau1", 1.0), ("tau2", 1.0)]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
    let m = find("tower").unwrap();
    let plain = RunOptions {
        seed: 1,
        disturbance: load.clone(),
        ..RunOptions::default()
    };
    // The study estimates the load with the state and cancels it: no offset.
    let estimated = m.simulate(1, &plain).unwrap().summary;
    for i in [0, 2] {
        assert!(
            estimated.final_error[i] < 1e-3,
            "state {i}: {:?}",
            estimated.final_error
        );
    }
    // The load is unknown to the model: uncompensated, the positions sag.
    let uncompensated = ControllerSpec {
        disturbance_feedforward: Some(false),
        ..ControllerSpec::default()
    };
    let bare = RunOptions {
        controller: uncompensated.clone(),
        ..plain.clone()
    };
    let without = m.simulate(1, &bare).unwrap().summary;
    assert!(
        without.final_error[0] > 1e-2 && without.final_error[2] > 1e-2,
        "{:?}",
        without.final_error
    );
    // Integral action in its place, and a filter that lets the rates follow an unmodelled
    // acceleration (with 1e-6 the rate estimates stay biased by the load and the integral
    // settles on the estimate's offset).
    let with = RunOptions {
        controller: ControllerSpec {
            integral_time: Some(4.0),
            ..uncompensated
        },
        filter: serde_json::from_str(r#"{"q_f": {"dphi": 1e-5, "deta": 1e-5}}"#).unwrap(),
        ..plain
    };
    let s = m.simulate(1, &with).unwrap();
    assert!(
        s.header.contains("integral action: T_i = 4 s"),
        "{}",
        s.header
    );
    for i in [0, 2] {
        assert!(
            s.summary.final_error[i] < 1e-3,
            "state {i}: {:?}",
            s.summary.final_error
        );
    }
}

#[test]
fn the_controller_section_tune_prints_is_a_valid_study_section() {
    let m = find("tower").unwrap();
    let long: UniqueMap<f64> = [("L".to_string(), 5.0)].into_iter().collect();
    let o = RunOptions {
        params: long,
        seed: 1,
        ..RunOptions::default()
    };
    let t = m.tune(&o, None, None).unwrap();
    let section = t.controller_section(3.0);
    // Put it in place of the study's own controller section.
    let text = tower_study_text();
    let start = text.find("    controller: (").unwrap();
    let end = start + text[start..].find("\n    ),\n").unwrap() + "\n    ),\n".len();
    let replaced = format!("{}{}{}", &text[..start], section, &text[end..]);
    let with = RunOptions {
        study: Some(StudySource {
            path: "tuned.study.ron".into(),
            text: replaced,
        }),
        ..o
    };
    let s = m.simulate(1, &with).unwrap();
    assert!(
        s.header.contains(&format!("rho = {:.4}", 3.0 * t.rho_min)),
        "{}",
        s.header
    );
    // At 3 rho_min of the 5 m rope's setpoint, no solve needs a raised rho in test 1.
    let json = s.summary.to_json().unwrap();
    assert!(json.contains("\"rho_backoff_steps\": 0"), "{json}");
}

#[test]
fn stuck_and_dead_sensors_are_reported_and_a_spike_is_rejected() {
    use crane::registry::SensorFaultSpec;
    use crane::study::FilterSpec;
    let m = find("tower").unwrap();
    // The study's own gate (on by default).
    let gated = RunOptions {
        seed: 1,
        ..RunOptions::default()
    };
    // The healthy run passes the gate.
    let ok = m.simulate(1, &gated).unwrap();
    assert!(ok.divergence.is_none(), "{:?}", ok.divergence);
    let fault = |output: &str, kind: &str, start: f64, size: f64| RunOptions {
        sensor_fault: Some(SensorFaultSpec {
            output: output.into(),
            kind: kind.into(),
            start,
            size,
        }),
        ..gated.clone()
    };
    // Encoders stuck or dead while the crane moves, a dead swing sensor while it swings.
    for (output, kind, start) in [
        ("eta", "stuck", 1.0),
        ("phi", "stuck", 0.5),
        ("eta", "dead", 1.0),
        ("delta1", "dead", 1.5),
    ] {
        let err = m.simulate(1, &fault(output, kind, start, 0.0)).unwrap_err();
        assert_eq!(err.exit_code(), 1, "{err}");
        assert!(err.to_string().contains("innovation check"), "{err}");
    }
    // Without the gate the stuck encoder drives the trolley off silently; the run does not
    // converge (the silent drive-off the gate prevents).
    let silent = RunOptions {
        filter: FilterSpec {
            innovation_threshold: Some(0.0),
            ..FilterSpec::default()
        },
        ..fault("eta", "stuck", 1.0, 0.0)
    };
    let s = m.simulate(1, &silent).unwrap();
    assert!(
        s.divergence.is_some(),
        "a stuck encoder went unnoticed and the run converged"
    );
    // A single 0.5 m spike is rejected and the run converges.
    let spike = m.simulate(1, &fault("eta", "spike", 3.0, 0.5)).unwrap();
    assert!(spike.divergence.is_none(), "{:?}", spike.divergence);
    // ... and reported: the healthy run refused nothing.
    assert!(
        spike.summary.count("rejected_measurements").unwrap() >= 1,
        "{:?}",
        spike.summary
    );
    assert_eq!(ok.summary.count("rejected_measurements").unwrap(), 0);
}

#[test]
fn a_setpoint_the_drives_cannot_hold_is_refused_before_the_run() {
    // A payload three times heavier: holding the boom at beta = 0.6 takes
    // (mb lb / 2 + m lb) g cos(0.6) = 64.8 N m, beyond the luff drive's 50 N m.
    let m = find("boom").unwrap();
    let heavy = RunOptions {
        seed: 1,
        params: serde_json::from_str(r#"{"m": 3.0}"#).unwrap(),
        ..RunOptions::default()
    };
    let err = m.simulate(1, &heavy).unwrap_err();
    assert_eq!(err.exit_code(), 1, "{err}");
    let text = err.to_string();
    assert!(
        text.contains("tau2 = 64.77") && text.contains("cannot hold"),
        "{text}"
    );
    // Half as heavy again fits: 40.5 N m.
    let ok = RunOptions {
        params: serde_json::from_str(r#"{"m": 1.5}"#).unwrap(),
        ..heavy.clone()
    };
    assert!(m.simulate(1, &ok).is_ok());
    // A payload released from a swing need not be held there: a tower crane with a 20 kg
    // payload runs its swing-suppression test (holding the swung payload would take 44 N m).
    let tower = find("tower").unwrap();
    let swung = RunOptions {
        params: serde_json::from_str(r#"{"m": 20.0}"#).unwrap(),
        ..heavy
    };
    assert!(tower.simulate(5, &swung).is_ok());
}

#[test]
fn linearizing_at_the_reference_input_keeps_a_long_rope_from_diverging() {
    // Tower crane with a 5 m rope, the large manoeuvre of test 8: linearized at u(t_{k-1}),
    // the saturated torques flip sign period after period, and so does A; the trolley is
    // driven through the tower axis. At the setpoint's reference input the run stays in its
    // ranges.
    let m = find("tower").unwrap();
    let rope = |linearize_at: &str| RunOptions {
        seed: 1,
        params: serde_json::from_str(r#"{"L": 5.0}"#).unwrap(),
        controller: ControllerSpec {
            linearize_at: Some(linearize_at.into()),
            ..ControllerSpec::default()
        },
        ..RunOptions::default()
    };
    let last = m.simulate(8, &rope("last_input")).unwrap();
    assert!(last.summary.diverged, "{:?}", last.summary);
    let reference = m.simulate(8, &rope("reference")).unwrap();
    assert!(!reference.summary.diverged, "{:?}", reference.divergence);
    let swing = reference
        .summary
        .max_abs_swing
        .iter()
        .fold(0.0, |a: f64, b| a.max(*b));
    assert!(swing < 0.5, "peak swing {swing} rad");
}

#[path = "studies/locations.rs"]
mod locations;

/// A `by_law` entry gives the law it names its own settings and leaves the others' alone; a
/// bad entry fails whichever law runs, at its place in the file.
#[test]
fn a_by_law_entry_sets_one_law_and_its_errors_are_located_in_the_file() {
    let with_entries = |entries: &str| {
        tower_study_text().replacen(
            "        rho: 15.0,\n",
            &format!("        rho: 15.0,\n        by_law: {{{entries}}},\n"),
            1,
        )
    };
    let text = with_entries(r#""lqr": (r: 0.005), "shaped": (shaper_modes: "closed_loop")"#);
    let law = |study: &str, law: &str, modes: Option<&str>| RunOptions {
        controller: ControllerSpec {
            law: Some(law.into()),
            shaper_modes: modes.map(Into::into),
            ..ControllerSpec::default()
        },
        ..options_with_study(study)
    };
    let m = find("tower").unwrap();
    let lqr = m.simulate(1, &law(&text, "lqr", None)).unwrap();
    assert!(lqr.header.contains("r = 0.005,"), "{}", lqr.header);
    for other in ["hinf", "lqr-step"] {
        let run = m.simulate(1, &law(&text, other, None)).unwrap();
        assert!(run.header.contains("r = 0.02,"), "{other}: {}", run.header);
    }
    // The entry's shaper modes are those the command line would set: the same run, and not
    // the default's.
    let own = tower_study_text();
    let entry = m.simulate(1, &law(&text, "shaped", None)).unwrap().summary;
    let argument = m
        .simulate(1, &law(&own, "shaped", Some("closed_loop")))
        .unwrap()
        .summary;
    let default = m.simulate(1, &law(&own, "shaped", None)).unwrap().summary;
    assert_eq!(entry.max_abs_swing, argument.max_abs_swing);
    assert_ne!(entry.max_abs_swing, default.max_abs_swing);

    let located = |text: &str, needle: &str, says: &str| {
        let (msg, (line, col)) = error_at(text, needle);
        assert!(
            msg.starts_with(&format!("bad.study.ron:{line}:{col}:")),
            "{needle}: {msg}"
        );
        assert!(msg.contains(says), "{needle}: {msg}");
    };
    // The study's own law is `hinf`: the entry of `lqr` is checked all the same.
    located(
        &with_entries(r#""lqr": (q: {"detta": 1.0})"#),
        "\"detta\"",
        "unknown state `detta`",
    );
    located(
        &with_entries(r#""shaped": (shaper_modes: "open")"#),
        "\"open\"",
        "`shaper_modes` must be",
    );
    located(
        &with_entries(r#""lqrr": (r: 0.01)"#),
        "\"lqrr\"",
        "unknown law `lqrr`",
    );
    located(
        &with_entries(r#""lqr": (law: "hinf")"#),
        "(law:",
        "cannot set `law`",
    );
}
