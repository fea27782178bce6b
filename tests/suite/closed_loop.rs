//! The paper's eight tower-crane tests converge, the trolley-mass sweep converges to +60 %,
//! and bad input ends a run with a typed error.

use crane::study::{tower_study, BuiltinStudy, Scenario, StudyError, StudyOptions, SweepPoint};
use crane_runtime::control::ControlError;
use crane_runtime::estimate::EstimateError;
use crane_runtime::simulate::{SimulationError, Trajectory};
use crane_testkit::handwritten::{TowerCrane, TowerCraneParams};

type TowerOptions = StudyOptions<TowerCraneParams, 8, 2, 4>;

fn study() -> BuiltinStudy<4, 8, 2, 4> {
    tower_study::<TowerCrane>()
}

fn run_test(n: usize, o: &TowerOptions) -> Result<Trajectory<8, 2>, StudyError> {
    study().run_test::<TowerCrane>(n, o)
}

fn sweep(deltas: &[f64], o: &TowerOptions) -> Result<Vec<SweepPoint<8, 2>>, StudyError> {
    study().sweep::<TowerCrane>(deltas, o)
}

fn tower_scenarios() -> Vec<Scenario<4, 8>> {
    study().scenarios().to_vec()
}

/// The study's input limits (slew torque, trolley force).
fn limits() -> [(f64, f64); 2] {
    study()
        .controller::<TowerCrane>(&Default::default())
        .unwrap()
        .params()
        .unwrap()
        .limits
        .unwrap()
}

/// Largest |e_i| from `t_from` on, per state.
fn worst_error_after(tr: &Trajectory<8, 2>, t_from: f64) -> [f64; 8] {
    let mut w = [0.0f64; 8];
    for k in 0..tr.t.len() {
        if tr.t[k] >= t_from {
            for (i, wi) in w.iter_mut().enumerate() {
                *wi = wi.max((tr.x[k][i] - tr.x_d[k][i]).abs());
            }
        }
    }
    w
}

/// Time of the last setpoint jump (0 for a smooth or constant reference).
fn last_jump(tr: &Trajectory<8, 2>) -> f64 {
    let mut t = 0.0;
    for k in 1..tr.t.len() {
        if (0..8).any(|i| (tr.x_d[k][i] - tr.x_d[k - 1][i]).abs() > 0.05) {
            t = tr.t[k];
        }
    }
    t
}

/// Converged: within 8 s of the last setpoint change (the paper's Table 4 reports 7-12 s)
/// every angle/position error stays below 5 mrad / 5 mm and every rate below 1e-2, and at
/// the end of the run below 2e-3.
fn assert_converged(tr: &Trajectory<8, 2>) {
    let t_settle = last_jump(tr) + 8.0;
    let worst = worst_error_after(tr, t_settle);
    for (i, w) in worst.iter().enumerate() {
        let tol = if i % 2 == 0 { 5e-3 } else { 1e-2 };
        assert!(
            *w < tol,
            "{}: |e{}| reaches {w:e} after t = {t_settle}",
            tr.test,
            i + 1
        );
    }
    let last = tr.t.len() - 1;
    for i in 0..8 {
        let e = (tr.x[last][i] - tr.x_d[last][i]).abs();
        assert!(e < 2e-3, "{}: final |e{}| = {e:e}", tr.test, i + 1);
    }
}

fn assert_limits_respected(tr: &Trajectory<8, 2>) {
    for u in &tr.u {
        assert!(u[0].abs() <= limits()[0].1 && u[1].abs() <= limits()[1].1);
    }
}

#[test]
fn all_eight_tests_converge_without_riccati_failures() {
    let scenarios = tower_scenarios();
    assert_eq!(scenarios.len(), 8);
    for n in 1..=8 {
        let tr = run_test(n, &TowerOptions::default()).unwrap();
        assert_eq!(tr.test, scenarios[n - 1].name.as_str());
        let expected = (scenarios[n - 1].duration / 0.01).round() as usize + 1;
        assert_eq!(tr.t.len(), expected);
        assert_converged(&tr);
        assert_limits_respected(&tr);
        assert_eq!(
            tr.controller_stats.count("riccati_failures").unwrap(),
            0,
            "{}",
            tr.test
        );
        assert_eq!(
            tr.controller_stats.count("riccati_solves").unwrap(),
            tr.t.len()
        );
        // The filter reconstructs the unmeasured rates: estimation error small at the end.
        let last = tr.t.len() - 1;
        for i in 0..8 {
            let est = (tr.x[last][i] - tr.x_hat[last][i]).abs();
            assert!(
                est < 1e-2,
                "{}: final estimation error of x{} = {est:e}",
                tr.test,
                i + 1
            );
        }
    }
}

#[test]
fn moving_reference_of_test7_is_consistent() {
    // Velocities are the derivatives of the positions, and the swing setpoint is the
    // quasi-static swing of the commanded motion (zero at rest, small while moving).
    let tr = run_test(
        7,
        &TowerOptions {
            duration: Some(12.0),
            ..Default::default()
        },
    )
    .unwrap();
    for k in 1..tr.t.len() - 1 {
        let dt = tr.t[k + 1] - tr.t[k - 1];
        for i in [0, 2, 4, 6] {
            let fd = (tr.x_d[k + 1][i] - tr.x_d[k - 1][i]) / dt;
            assert!(
                (fd - tr.x_d[k][i + 1]).abs() < 1e-4,
                "x_d{} rate at t = {}",
                i + 1,
                tr.t[k]
            );
        }
    }
    let max_swing = tr
        .x_d
        .iter()
        .map(|x| x[4].abs().max(x[6].abs()))
        .fold(0.0, f64::max);
    assert!(
        max_swing > 1e-3 && max_swing < 0.05,
        "quasi-static swing {max_swing}"
    );
}

#[test]
fn trolley_mass_sweep_converges_to_sixty_percent() {
    let points = sweep(&[0.0, 30.0, 60.0], &TowerOptions::default()).unwrap();
    assert_eq!(points.len(), 3);
    for p in &points {
        assert_converged(&p.trajectory);
        assert_eq!(
            p.trajectory
                .controller_stats
                .count("riccati_failures")
                .unwrap(),
            0
        );
    }
    // The mismatch is real: the +60 % plant moves differently from the nominal one.
    let a = &points[0].trajectory;
    let b = &points[2].trajectory;
    let diff =
        a.x.iter()
            .zip(&b.x)
            .map(|(x, y)| (x[2] - y[2]).abs())
            .fold(0.0, f64::max);
    assert!(diff > 1e-3, "sweep endpoints identical ({diff:e})");
}

#[test]
fn unknown_test_and_bad_delta_are_typed_errors() {
    assert_eq!(
        run_test(9, &TowerOptions::default()).err(),
        Some(StudyError::UnknownTest { n: 9, available: 8 })
    );
    assert_eq!(
        run_test(0, &TowerOptions::default()).err(),
        Some(StudyError::UnknownTest { n: 0, available: 8 })
    );
    assert!(matches!(
        run_test(
            1,
            &TowerOptions {
                delta_pct: -150.0,
                ..Default::default()
            }
        ),
        Err(StudyError::Invalid { .. })
    ));
}

#[test]
fn non_finite_values_end_the_run_with_typed_errors() {
    let opts = TowerOptions {
        duration: Some(1.0),
        ..Default::default()
    };
    // NaN in the initial state.
    let mut setup = study().setup::<TowerCrane>(1, &opts).unwrap();
    setup.setup.x0[3] = f64::NAN;
    assert_eq!(
        setup.run().err(),
        Some(SimulationError::NonFiniteState { t: 0.0 })
    );
    // NaN measurement noise level gives an invalid setup, not NaN measurements.
    let mut setup = study().setup::<TowerCrane>(1, &opts).unwrap();
    setup.setup.noise_sigma[0] = f64::NAN;
    assert!(matches!(
        setup.run().err(),
        Some(SimulationError::InvalidSetup { .. })
    ));
    // A NaN initial estimate is a filter error.
    let mut setup = study().setup::<TowerCrane>(1, &opts).unwrap();
    setup.setup.initial_estimate = crane_runtime::simulate::InitialEstimate::Given([f64::NAN; 8]);
    assert!(matches!(
        setup.run().err(),
        Some(SimulationError::Estimate {
            error: EstimateError::NonFiniteInput,
            ..
        })
    ));
    // A plant that blows up (an absurd disturbance) is reported, not propagated as NaN.
    let mut setup = study().setup::<TowerCrane>(1, &opts).unwrap();
    setup.setup.disturbances = vec![Box::new(crane_runtime::simulate::DisturbancePulse {
        start: 0.2,
        duration: 0.1,
        force: [f64::INFINITY, 0.0, 0.0, 0.0],
    })];
    let err = setup.run().expect_err("must fail");
    assert!(
        matches!(
            err,
            SimulationError::Plant { .. } | SimulationError::NonFiniteState { .. }
        ),
        "{err:?}"
    );
    // Invalid controller settings.
    let mut setup = study().setup::<TowerCrane>(1, &opts).unwrap();
    setup.controller.params_mut().unwrap().r = 0.0;
    assert!(matches!(
        setup.run().err(),
        Some(SimulationError::Control {
            error: ControlError::InvalidParams { .. },
            ..
        })
    ));
}

#[test]
fn a_disturbance_pulse_is_rejected() {
    // A 2 N m slew push for 0.5 s at 15 s on test 5 (holding position).
    let mut setup = study()
        .setup::<TowerCrane>(5, &TowerOptions::default())
        .unwrap();
    setup.setup.disturbances = vec![Box::new(crane_runtime::simulate::DisturbancePulse {
        start: 15.0,
        duration: 0.5,
        force: [2.0, 2.0, 0.0, 0.0],
    })];
    let tr = setup.run().unwrap();
    let k15 = tr.t.iter().position(|t| *t >= 15.6).unwrap();
    let moved = (tr.x[k15][0] - tr.x_d[k15][0]).abs() + (tr.x[k15][2] - tr.x_d[k15][2]).abs();
    assert!(moved > 1e-3, "the pulse had no effect ({moved:e})");
    let worst = worst_error_after(&tr, 24.0);
    assert!(
        worst[0] < 5e-3 && worst[2] < 5e-3,
        "not rejected: {worst:?}"
    );
}
