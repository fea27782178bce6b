//! The simulation studies of the overhead and boom cranes on the generated models,
//! run through the command line's registry: every test converges, inputs respect the
//! actuator limits, and the boom holds a luff angle with no steady-state error because the
//! controller adds the gravity-holding input `u_eq`.

#[cfg(model = "boom")]
use crane::models::Boom;
#[cfg(model = "overhead")]
use crane::models::Overhead;
use crane::registry::{find, RunOptions};
use crane::report::RunSummary;
#[cfg(model = "overhead")]
use crane::study::overhead_study;
#[cfg(model = "boom")]
use crane::study::{boom_study, StudyError, StudyOptions};
#[cfg(model = "boom")]
use {
    crane_runtime::simulate::Trajectory,
    crane_runtime::{CraneModel, Parameters},
};

/// Final-error tolerance per state (`[q1, q1', ...]`): 1e-3 m or rad on the coordinates and
/// 5e-3 per s on the rates. The noise-driven residual at the end of every test (seed 1) is
/// below 1e-4 on the coordinates and 1.2e-3 on the rates, so this is a factor 4-10 above what
/// converged runs give, and far below any unsettled transient.
const FINAL_TOL: [f64; 8] = [1e-3, 5e-3, 1e-3, 5e-3, 1e-3, 5e-3, 1e-3, 5e-3];

#[cfg(model = "boom")]
type BoomOptionsFor<M> = StudyOptions<<M as CraneModel<4, 8, 2>>::Params, 8, 2, 4>;

#[cfg(model = "boom")]
fn run_boom_test<M: CraneModel<4, 8, 2>>(
    n: usize,
    options: &BoomOptionsFor<M>,
) -> Result<Trajectory<8, 2>, StudyError> {
    boom_study::<M>().run_test::<M>(n, options)
}

/// The upper input limits a study file sets.
fn upper_limits(limits: Option<[(f64, f64); 2]>) -> [f64; 2] {
    let l = limits.expect("the studies set input limits");
    [l[0].1, l[1].1]
}

fn run(key: &str, n: usize, delta_pct: f64) -> RunSummary {
    let model = find(key).unwrap();
    let options = RunOptions {
        seed: 1,
        out_dir: None,
        delta_pct,
        ..RunOptions::default()
    };
    model.simulate(n, &options).unwrap().summary
}

fn assert_converged(s: &RunSummary, limits: [f64; 2]) {
    let what = format!("{} test {}: {s:#?}", s.model, s.test);
    assert!(
        s.settle_time.iter().all(Option::is_some),
        "never settled: {what}"
    );
    for (e, tol) in s.final_error.iter().zip(FINAL_TOL) {
        assert!(*e <= tol, "final error {e} > {tol}: {what}");
    }
    for (u, lim) in s.max_abs_input.iter().zip(limits) {
        assert!(
            *u <= lim + 1e-12,
            "input {u} beyond the limit {lim}: {what}"
        );
    }
    assert_eq!(s.count("riccati_failures").unwrap(), 0, "{what}");
    assert!(s.count("riccati_solves").unwrap() > 0, "{what}");
}

#[test]
#[cfg(model = "overhead")]
fn overhead_tests_converge() {
    let model = find("overhead").unwrap();
    let tests = model.tests(&RunOptions::default()).unwrap();
    assert!(tests.len() >= 3);
    let study = overhead_study::<Overhead>();
    let limits = upper_limits(
        study
            .controller::<Overhead>(&Default::default())
            .unwrap()
            .params()
            .unwrap()
            .limits,
    );
    for n in 1..=tests.len() {
        assert_converged(&run("overhead", n, 0.0), limits);
    }
}

#[test]
#[cfg(model = "boom")]
fn boom_tests_converge() {
    let model = find("boom").unwrap();
    let tests = model.tests(&RunOptions::default()).unwrap();
    assert!(tests.len() >= 3);
    let study = boom_study::<Boom>();
    let limits = upper_limits(
        study
            .controller::<Boom>(&Default::default())
            .unwrap()
            .params()
            .unwrap()
            .limits,
    );
    for n in 1..=tests.len() {
        assert_converged(&run("boom", n, 0.0), limits);
    }
}

/// Sample indices of the last 5 s of a run.
#[cfg(model = "boom")]
fn last_5_s(traj: &Trajectory<8, 2>) -> Vec<usize> {
    let end = *traj.t.last().unwrap();
    (0..traj.t.len())
        .filter(|&k| traj.t[k] >= end - 5.0)
        .collect()
}

/// Mean and largest absolute luff error `beta - beta_d` over the last 5 s.
#[cfg(model = "boom")]
fn luff_error_tail(traj: &Trajectory<8, 2>) -> (f64, f64) {
    let tail = last_5_s(traj);
    let err: Vec<f64> = tail
        .iter()
        .map(|&k| traj.x[k][2] - traj.x_d[k][2])
        .collect();
    let worst = err.iter().fold(0.0f64, |w, e| w.max(e.abs()));
    (err.iter().sum::<f64>() / err.len() as f64, worst)
}

/// Test 3 (beta 0.5 -> 1.0 rad, held): over the last 5 s the luff error stays below 1e-3 rad
/// and averages out (noise only, no offset), and the luff torque that holds the boom is the
/// static gravity torque `(mb lb / 2 + m lb) g cos beta` computed here from the parameters,
/// independently of the generated model.
#[test]
#[cfg(model = "boom")]
fn boom_holds_a_luff_angle_without_steady_state_error() {
    let options = BoomOptionsFor::<Boom>::default();
    let traj = run_boom_test::<Boom>(3, &options).unwrap();
    let end = *traj.t.last().unwrap();
    let tail: Vec<usize> = (0..traj.t.len())
        .filter(|&k| traj.t[k] >= end - 5.0)
        .collect();
    let err: Vec<f64> = tail
        .iter()
        .map(|&k| traj.x[k][2] - traj.x_d[k][2])
        .collect();
    let worst = err.iter().fold(0.0f64, |w, e| w.max(e.abs()));
    let mean = err.iter().sum::<f64>() / err.len() as f64;
    assert!(worst < 1e-3, "beta error over the last 5 s up to {worst}");
    assert!(mean.abs() < 1e-4, "beta offset {mean}");
    assert_eq!(traj.x_d[tail[0]][2], 1.0);

    let p = <Boom as CraneModel<4, 8, 2>>::Params::default();
    let v = |name: &str| p.get(name).unwrap();
    let hold = (v("mb") * v("lb") / 2.0 + v("m") * v("lb")) * v("g") * 1.0f64.cos();
    let tau2 = tail.iter().map(|&k| traj.u[k][1]).sum::<f64>() / tail.len() as f64;
    assert!(
        (tau2 - hold).abs() < 0.05,
        "luff torque {tau2} N m, gravity {hold} N m"
    );
}

/// A payload 30 % heavier in the plant than in the controller's model: `u_eq` is short by
/// `0.3 m g lb cos beta` (3.2 N m). Uncompensated, the boom sags below its setpoint; the
/// study's input-disturbance estimate (cancelled by the controller) removes the offset, and so
/// does integral action in its place.
#[test]
#[cfg(model = "boom")]
fn a_heavier_payload_than_modelled_is_held_by_the_disturbance_estimate() {
    let options = BoomOptionsFor::<Boom> {
        delta_pct: 30.0,
        ..Default::default()
    };
    let traj = run_boom_test::<Boom>(3, &options).unwrap();
    let (offset, _) = luff_error_tail(&traj);
    assert!(
        offset.abs() < 1e-3,
        "beta offset {offset} with the disturbance estimate"
    );

    let study = boom_study::<Boom>()
        .controller::<Boom>(&Default::default())
        .unwrap()
        .params()
        .unwrap()
        .clone();
    assert!(study.disturbance_feedforward && study.integral_time.is_none());
    let run = |disturbance_feedforward: bool, integral_time: Option<f64>| {
        let mut params = study.clone();
        params.disturbance_feedforward = disturbance_feedforward;
        params.integral_time = integral_time;
        let traj = run_boom_test::<Boom>(
            3,
            &BoomOptionsFor::<Boom> {
                controller: Some(params),
                ..options.clone()
            },
        )
        .unwrap();
        luff_error_tail(&traj).0
    };
    let bare = run(false, None);
    assert!(bare < -1e-2, "beta offset {bare} uncompensated");
    let integral = run(false, Some(4.0));
    assert!(
        integral.abs() < 1e-3,
        "beta offset {integral} with integral action"
    );
}

#[test]
#[cfg(all(model = "tower", model = "tower-geometry"))]
fn tower_geometry_runs_the_tower_study() {
    let geometry = find("tower-geometry").unwrap();
    let o = RunOptions::default();
    assert_eq!(geometry.tests(&o), find("tower").unwrap().tests(&o));
    let a = run("tower-geometry", 5, 0.0);
    let b = run("tower", 5, 0.0);
    assert_converged(&a, [10.0, 10.0]);
    for (x, y) in a.rmse.iter().zip(&b.rmse) {
        assert!((x - y).abs() <= 1e-9 * (1.0 + y.abs()), "{a:#?} {b:#?}");
    }
}
