//! The law `shaped` (the fixed-gain LQR tracking a ZV or ZVD input-shaped setpoint) on the
//! generated overhead and tower cranes, through the command line's registry: every test of
//! their studies converges within the input limits, and on the large positioning moves the
//! peak swing is below that of the unshaped `lqr` with the same weights.

use crane::registry::{find, RunOptions};
use crane::report::RunSummary;
use crane::study::ControllerSpec;

fn run(key: &str, n: usize, law: &str, shaper: Option<&str>) -> RunSummary {
    let options = RunOptions {
        seed: 1,
        controller: ControllerSpec {
            law: Some(law.into()),
            shaper: shaper.map(Into::into),
            ..ControllerSpec::default()
        },
        ..RunOptions::default()
    };
    find(key).unwrap().simulate(n, &options).unwrap().summary
}

/// The final error is within 1e-3 (positions, angles) and 5e-3 (rates), no input leaves
/// `limit`, and (if `settles`) every coordinate settles in its band.
fn assert_converged(s: &RunSummary, limit: f64, settles: bool) {
    let what = format!("{} test {}: {s:#?}", s.model, s.test);
    assert!(!s.diverged, "diverged: {what}");
    assert!(
        !settles || s.settle_time.iter().all(Option::is_some),
        "never settled: {what}"
    );
    for (i, e) in s.final_error.iter().enumerate() {
        let tol = if i % 2 == 0 { 1e-3 } else { 5e-3 };
        assert!(*e <= tol, "final error {e} > {tol}: {what}");
    }
    for u in &s.max_abs_input {
        assert!(*u <= limit + 1e-12, "input {u} beyond {limit}: {what}");
    }
}

fn peak(s: &RunSummary) -> f64 {
    s.max_abs_swing.iter().fold(0.0, |m, v| m.max(*v))
}

/// `moves`: tests whose peak swing must be below `lqr`'s; `unsettled`: `(test, shaper)` pairs
/// that converge but do not settle by the settle-time rule (see the callers).
fn check_model(key: &str, limit: f64, moves: &[usize], unsettled: &[(usize, &str)]) {
    let model = find(key).unwrap();
    let n_tests = model.tests(&RunOptions::default()).unwrap().len();
    assert!(n_tests >= 3);
    for shaper in ["zv", "zvd"] {
        for n in 1..=n_tests {
            let s = run(key, n, "shaped", Some(shaper));
            assert_converged(&s, limit, !unsettled.contains(&(n, shaper)));
        }
    }
    for &n in moves {
        let plain = run(key, n, "lqr", None);
        for shaper in ["zv", "zvd"] {
            let s = run(key, n, "shaped", Some(shaper));
            assert!(
                peak(&s) < 0.9 * peak(&plain),
                "{key} test {n} {shaper}: peak swing {} not 10 % below lqr's {}",
                peak(&s),
                peak(&plain)
            );
        }
    }
}

#[test]
#[cfg(model = "overhead")]
fn shaped_converges_on_the_overhead_crane_with_less_swing() {
    // Test 1: x 0 -> 1 m, y 0 -> 0.5 m from rest; test 4: three setpoint jumps.
    check_model("overhead", 20.0, &[1, 4], &[]);
}

#[test]
#[cfg(model = "tower")]
fn shaped_converges_on_the_tower_crane_with_less_swing() {
    // Tests 1-4 move from rest; test 6 jumps three times, every 10 s. With ZVD the sway
    // delta2 of test 6's first segment (peak 0.027 rad, so a band of 1.3e-3 rad) enters its
    // band at 9.2 s, less than the settle rule's 1 s hold before the next jump: the run
    // converges (final errors below 1e-3) but its settle time is `never`.
    check_model("tower", 10.0, &[1, 2, 3, 4, 6], &[(6, "zvd")]);
}

#[test]
#[cfg(model = "tower")]
fn an_unknown_shaper_names_its_field() {
    let options = RunOptions {
        controller: ControllerSpec {
            law: Some("shaped".into()),
            shaper: Some("zvdd".into()),
            ..ControllerSpec::default()
        },
        ..RunOptions::default()
    };
    let e = find("tower").unwrap().simulate(1, &options).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("shaper") && msg.contains("zvdd"), "{msg}");
}
