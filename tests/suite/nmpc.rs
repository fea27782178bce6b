//! NMPC (real-time iteration) in the closed loop of the tower crane's study on the generated
//! model, beside the study's H-infinity law on the same tests; and `crane ocp`. Compiled
//! where `model/` has the model `tower`.

#![cfg(model = "tower")]

use crane::models::Tower;
use crane::report::{Metrics, MetricsParams};
use crane::study::{tower_study, StudyOptions};
use crane_runtime::control::nmpc::{NmpcController, NmpcMode, NmpcParams};
use crane_runtime::estimate::HinfKalmanFilter;
use crane_runtime::simulate::{simulate_closed_loop, Trajectory};
use crane_runtime::CraneModel;
use serde_json::Value;
use std::process::{Command, Output};

type Options = StudyOptions<<Tower as CraneModel<4, 8, 2>>::Params, 8, 2, 4>;

/// Test `n` of the tower study with the NMPC (the study's `Q`, `r`, limits and `Ts`, the
/// NMPC defaults otherwise) in place of the study's law, and with the study's law.
fn run_both(n: usize) -> (Trajectory<8, 2>, Trajectory<8, 2>) {
    let study = tower_study::<Tower>();
    let s = study.setup::<Tower>(n, &Options::default()).unwrap();
    s.check_feasible().unwrap();
    let c = s
        .controller
        .params()
        .expect("the study's law has ControllerParams");
    let params = NmpcParams {
        q: c.q,
        r: c.r,
        limits: c.limits,
        ts: c.ts,
        mode: NmpcMode::Rti,
        ..NmpcParams::default()
    };
    let mut nmpc = NmpcController::<Tower, 4, 8, 2>::new(params).unwrap();
    let mut filter =
        HinfKalmanFilter::<Tower, 4, 8, 2, 4>::new(s.filter, nalgebra::SVector::zeros()).unwrap();
    if let Some(d) = s.disturbance_model {
        filter = filter.with_input_disturbance(d).unwrap();
    }
    let traj = simulate_closed_loop(&s.setup, &mut nmpc, &mut filter, &s.scenario.name).unwrap();
    let st = nmpc.nmpc_stats();
    assert_eq!(st.failures, 0, "test {n}: {st:?}");
    println!(
        "test {n}: {} steps, {:.2} QP iterations per step (at most {}), last KKT {:e}",
        st.steps,
        st.qp_iterations as f64 / st.steps as f64,
        st.max_qp_iterations,
        st.last_kkt
    );
    (traj, s.run().unwrap())
}

fn settle(traj: &Trajectory<8, 2>) -> Option<f64> {
    Metrics::compute(traj, &MetricsParams::for_model(Tower::info()))
        .unwrap()
        .convergence_time()
}

#[test]
fn nmpc_converges_on_the_tower_study_tests_within_the_limits() {
    // Positioning (1, 2), slewing (3), swing suppression (5), a swinging start (8).
    for n in [1, 2, 3, 5, 8] {
        let (nmpc, hinf) = run_both(n);
        assert!(nmpc.divergence.is_none(), "test {n}: {:?}", nmpc.divergence);
        for u in &nmpc.u {
            assert!(u.iter().all(|v| v.abs() <= 10.0 + 1e-12), "test {n}: {u:?}");
        }
        let (ts_nmpc, ts_hinf) = (settle(&nmpc), settle(&hinf));
        println!("test {n}: settle time nmpc {ts_nmpc:?} s, hinf {ts_hinf:?} s");
        let t = ts_nmpc.unwrap_or_else(|| panic!("test {n}: NMPC never settled"));
        let last = nmpc.x.len() - 1;
        for i in (0..8).step_by(2) {
            let e = (nmpc.x[last][i] - nmpc.x_d[last][i]).abs();
            assert!(e < 2e-3, "test {n}: final error of state {i}: {e}");
        }
        assert!(t < 15.0, "test {n}: {t}");
    }
}

fn crane(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_crane"))
        .args(args)
        .output()
        .expect("the crane binary runs")
}

#[test]
fn crane_ocp_prints_a_converged_solution() {
    let o = crane(&[
        "ocp",
        "--model",
        "tower",
        "--x0",
        r#"{"eta": 1.0, "delta1": 0.2}"#,
        "--setpoint",
        r#"{"phi": 0.5, "eta": 1.5}"#,
        "--controller",
        r#"{"horizon": 2.0, "intervals": 20}"#,
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["converged"], Value::Bool(true));
    let u = v["u"].as_array().unwrap();
    let x = v["x"].as_array().unwrap();
    assert_eq!((u.len(), x.len()), (20, 21));
    assert!(u.iter().all(|r| r.as_array().unwrap().len() == 2));
    assert!(x.iter().all(|r| r.as_array().unwrap().len() == 8));
    assert!(v["kkt_residual"].as_f64().unwrap() <= 1e-8);
    assert!(v["iterations"].as_u64().unwrap() >= 1);
    // x_0 is the given start; the limits of the study hold.
    assert_eq!(x[0][2].as_f64(), Some(1.0));
    assert_eq!(x[0][4].as_f64(), Some(0.2));
    let peak = u
        .iter()
        .flat_map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap().abs())
        })
        .fold(0.0, f64::max);
    assert!(
        peak <= 10.0 + 1e-9 && peak > 9.99,
        "the slew saturates: {peak}"
    );
    // The same problem through clarabel: the same cost.
    let o2 = crane(&[
        "ocp",
        "--x0",
        r#"{"eta": 1.0, "delta1": 0.2}"#,
        "--setpoint",
        r#"{"phi": 0.5, "eta": 1.5}"#,
        "--controller",
        r#"{"horizon": 2.0, "intervals": 20, "qp_solver": "clarabel"}"#,
    ]);
    assert_eq!(
        o2.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o2.stderr)
    );
    let v2: Value = serde_json::from_slice(&o2.stdout).unwrap();
    let (c1, c2) = (v["cost"].as_f64().unwrap(), v2["cost"].as_f64().unwrap());
    assert!((c1 - c2).abs() <= 1e-7 * c1, "{c1} vs {c2}");
}

#[test]
fn crane_ocp_refuses_bad_input_and_reports_non_convergence() {
    let sp = r#"{"phi": 0.5}"#;
    for (x0, ctrl, what) in [
        (r#"{"etaa": 1.0}"#, "{}", "unknown state"),
        (r#"{"eta": 1.0}"#, r#"{"intervals": 0}"#, "intervals"),
        (r#"{"eta": 1.0}"#, r#"{"horizon": -1}"#, "horizon"),
        (r#"{"eta": 1.0}"#, r#"{"r": 0}"#, "r must be"),
        (r#"{"eta": 1.0}"#, r#"{"bogus": 1}"#, "unknown field"),
        (r#"{"eta": 1.0}"#, r#"{"qp_solver": "osqp"}"#, "qp_solver"),
        (r#"{"eta": 1e999}"#, "{}", "x0"),
    ] {
        let o = crane(&["ocp", "--x0", x0, "--setpoint", sp, "--controller", ctrl]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains(what), "{what}: {err}");
        assert!(o.stdout.is_empty());
    }
    // One SQP iteration is not enough from far away: exit 1, and still a finite result.
    let o = crane(&[
        "ocp",
        "--x0",
        r#"{"eta": 1.0}"#,
        "--setpoint",
        r#"{"phi": 1.5, "eta": 2.5}"#,
        "--controller",
        r#"{"max_iterations": 1}"#,
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("did not converge"), "{err}");
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!text.contains("null") && !text.contains("NaN"), "{text}");
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["converged"], Value::Bool(false));
}
