//! NMPC (real-time iteration) in the closed loop of the tower crane's study on the generated
//! model, beside the study's H-infinity law on the same tests; and `crane ocp`. Compiled
//! where `model/` has the model `tower`.

#![cfg(model = "tower")]

use crane::models::Tower;
use crane::registry::{find, models, AnyModel, RunOptions, StudySource};
use crane::report::RunSummary;
use crane::report::{Metrics, MetricsParams};
use crane::study::{tower_study, StudyOptions};
use crane_runtime::control::nmpc::{NmpcController, NmpcMode, NmpcParams};
use crane_runtime::control::{ControlError, Controller, StepInfo};
use crane_runtime::estimate::HinfKalmanFilter;
use crane_runtime::simulate::{simulate_closed_loop, Trajectory};
use crane_runtime::stats::LawStats;
use crane_runtime::CraneModel;
use nalgebra::SVector;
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
    // With the default 25 intervals (every test of every shipped study runs with 10 below):
    // slewing (3) and a swinging start (8).
    for n in [3, 8] {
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

/// A shipped study: a model and one of its study files (`model/NAME.study.ron` or a study
/// beside it, `model/NAME.*.study.ron`).
struct Shipped {
    model: &'static dyn AnyModel,
    path: String,
    study: Option<StudySource>,
}

/// Every study file in `model/` with the model it belongs to (each model once: the
/// hand-written tower crane shares the generated one's study).
fn shipped_studies() -> Vec<Shipped> {
    let mut out = Vec::new();
    let mut seen = Vec::new();
    for &model in models() {
        let Some(own) = model.study_path() else {
            continue;
        };
        if seen.contains(&own) {
            continue;
        }
        seen.push(own.clone());
        let stem = own.trim_end_matches(".study.ron").to_string();
        let mut beside: Vec<String> = std::fs::read_dir("model")
            .unwrap()
            .map(|e| format!("model/{}", e.unwrap().file_name().to_string_lossy()))
            .filter(|p| {
                p.starts_with(&format!("{stem}.")) && p.ends_with(".study.ron") && *p != own
            })
            .collect();
        beside.sort();
        out.push(Shipped {
            model,
            path: own,
            study: None,
        });
        for path in beside {
            let text = std::fs::read_to_string(&path).unwrap();
            out.push(Shipped {
                model,
                study: Some(StudySource {
                    path: path.clone(),
                    text,
                }),
                path,
            });
        }
    }
    out
}

/// Test `n` of `s` with `law` (the study's own settings otherwise; `intervals` for `nmpc`).
fn run_law(s: &Shipped, n: usize, law: &str, intervals: Option<usize>) -> RunSummary {
    let mut options = RunOptions {
        seed: 1,
        study: s.study.clone(),
        ..RunOptions::default()
    };
    options.controller.law = Some(law.to_string());
    options.controller.intervals = intervals;
    s.model
        .simulate(n, &options)
        .unwrap_or_else(|e| panic!("{} test {n} with {law}: {e}", s.path))
        .summary
}

/// The worst settle time over the coordinates, `None` if one never settles.
fn settle_of(s: &RunSummary) -> Option<f64> {
    s.settle_time
        .iter()
        .step_by(2)
        .try_fold(0.0f64, |w, t| t.map(|t| w.max(t)))
}

/// The RMS over the coordinates of their tracking RMSE (`crane compare`'s position RMSE).
fn position_rmse(s: &RunSummary) -> f64 {
    let e: Vec<f64> = s.rmse.iter().step_by(2).copied().collect();
    (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt()
}

fn fmt_settle(t: Option<f64>) -> String {
    t.map_or("never".into(), |t| format!("{t:.2}"))
}

/// Every test of every shipped study with `hinf` and `nmpc` (`intervals` for the NMPC, on
/// two threads): wherever `hinf` converges, so does the NMPC, no run diverges, and at most
/// 10 of the NMPC's steps fail (of at least 3000 in every shipped test; a failed step
/// applies the previous plan). Prints the table.
fn nmpc_on_every_shipped_study(intervals: Option<usize>) {
    let studies = shipped_studies();
    assert!(studies.len() >= 6, "{} studies", studies.len());
    let mut cases = Vec::new();
    for s in &studies {
        let tests = s
            .model
            .tests(&RunOptions {
                study: s.study.clone(),
                ..RunOptions::default()
            })
            .unwrap();
        assert!(!tests.is_empty(), "{}", s.path);
        for (i, (name, _)) in tests.into_iter().enumerate() {
            cases.push((s, i + 1, name));
        }
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some((s, n, name)) = cases.get(i) else {
                    break;
                };
                let hinf = run_law(s, *n, "hinf", None);
                let nmpc = run_law(s, *n, "nmpc", intervals);
                results
                    .lock()
                    .unwrap()
                    .push((i, s.path.clone(), name.clone(), hinf, nmpc));
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| r.0);
    println!("| study | test | hinf settle | nmpc settle | hinf RMSE | nmpc RMSE |");
    let mut bad = Vec::new();
    for (_, path, name, hinf, nmpc) in &results {
        let (th, tn) = (settle_of(hinf), settle_of(nmpc));
        println!(
            "| {path} | {name} | {} | {} | {:.4} | {:.4} |",
            fmt_settle(th),
            fmt_settle(tn),
            position_rmse(hinf),
            position_rmse(nmpc)
        );
        if nmpc.diverged {
            bad.push(format!("{path} {name}: diverged: {:?}", nmpc.reason));
        }
        // A failed step applies the previous plan (counted); the loop must not live on it.
        let failed = nmpc
            .count("nmpc_failures")
            .expect("the NMPC counts failed steps");
        if failed > 0 {
            println!("  ({path} {name}: {failed} failed steps)");
        }
        if failed > 10 {
            bad.push(format!("{path} {name}: {failed} failed steps"));
        }
        if th.is_some() && tn.is_none() {
            bad.push(format!("{path} {name}: never settles (hinf does)"));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

#[test]
fn nmpc_converges_on_every_shipped_study_with_ten_intervals() {
    nmpc_on_every_shipped_study(Some(10));
}

#[test]
#[ignore = "every shipped test with the NMPC's default 25 intervals: the suite's slowest \
            check, run by hand (`cargo test --test suite -- --ignored`)"]
fn nmpc_converges_on_every_shipped_study_with_the_default_intervals() {
    nmpc_on_every_shipped_study(None);
}

/// The law `inner` without its preview: every stage holds the step's setpoint.
struct WithoutPreview<C>(C);

impl<C: Controller<Tower, 4, 8, 2>> Controller<Tower, 4, 8, 2> for WithoutPreview<C> {
    fn reset(&mut self, u_prev: &SVector<f64, 2>) {
        self.0.reset(u_prev)
    }
    fn step(
        &mut self,
        model: &<Tower as CraneModel<4, 8, 2>>::Params,
        x_hat: &SVector<f64, 8>,
        x_d: &SVector<f64, 8>,
        xdot_d: &SVector<f64, 8>,
    ) -> Result<StepInfo<2>, ControlError> {
        self.0.step(model, x_hat, x_d, xdot_d)
    }
    fn stats(&self) -> &dyn LawStats {
        self.0.stats()
    }
    fn uses_reference_feedforward(&self) -> bool {
        self.0.uses_reference_feedforward()
    }
    fn set_input_disturbance(&mut self, d: &SVector<f64, 2>) {
        self.0.set_input_disturbance(d)
    }
}

#[test]
fn on_fast_tracking_the_nmpc_tracks_at_least_as_well_as_hinf() {
    let tower = find("tower").unwrap();
    let hard_path = "model/tower_crane.hard.study.ron";
    let hard = Shipped {
        model: tower,
        path: hard_path.into(),
        study: Some(StudySource {
            path: hard_path.into(),
            text: std::fs::read_to_string(hard_path).unwrap(),
        }),
    };
    let fasttrack = 1 + hard
        .model
        .tests(&RunOptions {
            study: hard.study.clone(),
            ..RunOptions::default()
        })
        .unwrap()
        .iter()
        .position(|(name, _)| name == "fasttrack")
        .expect("the hard study has `fasttrack`");
    // Fast tracking: nothing settles in the band; the NMPC's RMSE is at most hinf's.
    let (hinf, nmpc) = (
        run_law(&hard, fasttrack, "hinf", None),
        run_law(&hard, fasttrack, "nmpc", None),
    );
    let (eh, en) = (position_rmse(&hinf), position_rmse(&nmpc));
    println!(
        "fasttrack: settle hinf {} s, nmpc {} s; position RMSE hinf {eh:.4}, nmpc {en:.4}",
        fmt_settle(settle_of(&hinf)),
        fmt_settle(settle_of(&nmpc))
    );
    assert!(en <= eh, "position RMSE nmpc {en}, hinf {eh}");
    assert!(!nmpc.diverged && nmpc.count("nmpc_failures") == Some(0));
}

#[test]
fn on_smooth_tracking_the_nmpc_settles_no_later_than_hinf_and_lags_without_its_preview() {
    // Test 7 through the same loop: the same NMPC, once handed the preview and once not, and
    // the study's own law (hinf).
    let study = tower_study::<Tower>();
    let s = study.setup::<Tower>(7, &Options::default()).unwrap();
    let c = s.controller.params().unwrap();
    let params = NmpcParams {
        q: c.q,
        r: c.r,
        limits: c.limits,
        ts: c.ts,
        ..NmpcParams::default()
    };
    let run = |preview: bool| {
        let nmpc = NmpcController::<Tower, 4, 8, 2>::new(params.clone()).unwrap();
        let mut filter =
            HinfKalmanFilter::<Tower, 4, 8, 2, 4>::new(s.filter, SVector::zeros()).unwrap();
        if let Some(d) = s.disturbance_model {
            filter = filter.with_input_disturbance(d).unwrap();
        }
        let (traj, failures) = if preview {
            let mut law = nmpc;
            let traj = simulate_closed_loop(&s.setup, &mut law, &mut filter, "test7");
            (traj, law.nmpc_stats().failures)
        } else {
            let mut law = WithoutPreview(nmpc);
            let traj = simulate_closed_loop(&s.setup, &mut law, &mut filter, "test7");
            (traj, law.0.nmpc_stats().failures)
        };
        let traj = traj.unwrap();
        assert!(traj.divergence.is_none(), "{:?}", traj.divergence);
        let m = Metrics::compute(&traj, &MetricsParams::for_model(Tower::info())).unwrap();
        let e = (m.rmse[0] * m.rmse[0] + m.rmse[2] * m.rmse[2]).sqrt();
        (m.convergence_time(), e, failures)
    };
    let ((t_with, e_with, failed), (t_without, e_without, _)) = (run(true), run(false));
    let t_hinf = settle(&s.run().unwrap());
    println!(
        "test7 slew and trolley RMSE: with preview {e_with:.5} (settle {t_with:?}), without \
         {e_without:.5} (settle {t_without:?}); hinf settles {t_hinf:?}"
    );
    assert_eq!(failed, 0, "failed NMPC steps with the preview");
    let (t_with, t_hinf) = (
        t_with.expect("the NMPC settles"),
        t_hinf.expect("hinf settles"),
    );
    assert!(t_with <= t_hinf, "nmpc {t_with} s, hinf {t_hinf} s");
    assert!(e_with < 0.5 * e_without, "{e_with} vs {e_without}");
}
