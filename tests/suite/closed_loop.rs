//! The paper's eight tower-crane tests converge, the trolley-mass sweep converges to +60 %,
//! and bad input ends a run with a typed error.

use crane::study::{tower_study, BuiltinStudy, Scenario, StudyError, StudyOptions, SweepPoint};
use crane_runtime::control::ControlError;
use crane_runtime::control::{consistent_setpoint, reference_input};
use crane_runtime::estimate::EstimateError;
use crane_runtime::model::{CraneModel, Parameters};
use crane_runtime::simulate::{
    consistent_reference, Reference, SimulationError, Sinusoid, Trajectory,
};
use crane_testkit::handwritten::{TowerCrane, TowerCraneParams};
use nalgebra::SVector;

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
    // Velocities are the derivatives of the positions, and the swing setpoint is the swing
    // of the commanded motion (zero at rest, small while moving).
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
        "swing setpoint {max_swing}"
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

/// The trolley moving as `1.2 + 0.4 sin(2 pi t / period)` m, the slew at rest.
fn trolley_sinusoid(period: f64) -> Reference<8> {
    Reference::Sinusoids {
        base: [0.0, 0.0, 1.2, 0.0, 0.0, 0.0, 0.0, 0.0],
        waves: vec![Sinusoid {
            coordinate: 1,
            amplitude: 0.4,
            period,
            phase: 0.0,
        }],
    }
}

/// The worst mismatch, over 15 s of `reference`, between the swing acceleration of a
/// reference `x_d(t)` (its swing rates differenced in time) and the one the model gives at
/// `x_d` under the reference input, relative to the largest swing acceleration.
fn swing_row_mismatch(
    p: &TowerCraneParams,
    reference: &Reference<8>,
    x_d: &dyn Fn(f64) -> SVector<f64, 8>,
) -> f64 {
    let (h, mut worst, mut largest) = (1e-3, 0.0f64, 0.0f64);
    for k in 0..60 {
        let t = 5.0 + 0.25 * k as f64;
        let x = x_d(t);
        let (_, xdot_ref) = reference.at(t);
        let u = reference_input::<TowerCrane, 4, 8, 2>(p, &x, &xdot_ref).unwrap();
        let model = TowerCrane::xdot(p, &x, &u).unwrap();
        let (xp, xm) = (x_d(t + h), x_d(t - h));
        for rate in [5, 7] {
            let accel = (xp[rate] - xm[rate]) / (2.0 * h);
            worst = worst.max((accel - model[rate]).abs());
            largest = largest.max(accel.abs());
        }
    }
    worst / largest
}

#[test]
fn moving_reference_swings_as_the_pendulum_it_drives() {
    // A 5 m rope under a trolley moving as 0.4 sin(omega t), a 15 s period: the linear
    // pendulum `delta'' = -(g/L) delta - a/L` sustains `delta_0 / (1 - r^2)`, `r^2 = omega^2
    // L / g` (0.089), where the quasi-static swing is `delta_0 = -a/g`. The consistent
    // reference is `delta_0 (1 + r^2)`: the second-order term, short of the sustained swing by
    // `r^4`.
    let mut p = TowerCraneParams::default();
    p.set("L", 5.0).unwrap();
    let period = 15.0;
    let reference = trolley_sinusoid(period);
    let omega = 2.0 * std::f64::consts::PI / period;
    let r2 = omega * omega * p.L / p.g;
    let quasi_static = |t: f64| {
        let q = |s: f64| {
            let (x, xd) = reference.at(s);
            consistent_setpoint::<TowerCrane, 4, 8, 2>(&p, &x, &xd)
                .unwrap()
                .0
        };
        let mut x = q(t);
        for i in [4, 6] {
            x[i + 1] = (q(t + 1e-3)[i] - q(t - 1e-3)[i]) / 2e-3;
        }
        x
    };
    let consistent =
        |t: f64| consistent_reference::<TowerCrane, 4, 8, 2>(&p, &reference, t).unwrap();
    for t in [2.0, 9.0, 10.0, 11.0, 19.75, 24.0] {
        let (q0, q1) = (quasi_static(t), consistent(t));
        // Within 5 % of the linear theory's correction (the crane's rope damping and the
        // swing's own nonlinearity shift it by about 1 %).
        let gain = (q1[4] / q0[4] - 1.0) / r2;
        assert!(
            (gain - 1.0).abs() < 0.05,
            "swing at t = {t}: 1 + {gain} r^2 times the quasi-static one, not 1 + r^2"
        );
        assert!(
            q1[6].abs() < 1e-12,
            "a radial motion swings the payload sideways"
        );
    }
    // So the swing rows of the model hold along the consistent reference but for the next
    // term (`r^2 / (1 + r^2)` of the swing's acceleration, 0.082); the quasi-static swing's
    // rows miss by all of it.
    let (qs, dynamic) = (
        swing_row_mismatch(&p, &reference, &quasi_static),
        swing_row_mismatch(&p, &reference, &consistent),
    );
    assert!(qs > 0.9, "the quasi-static swing's rows miss by {qs}");
    assert!(
        dynamic < 1.2 * r2 / (1.0 + r2),
        "the consistent reference's rows miss by {dynamic}"
    );
}

#[test]
fn a_motion_faster_than_the_pendulum_keeps_the_quasi_static_swing() {
    // A 1 m rope (omega_p = 3.1 rad/s) under trolley motions of 0.5-1.2 s periods (omega
    // 5.2-12.6 rad/s): above the resonance the second-order series diverges (it would ask for
    // `1 + r^2`, up to 17 times the quasi-static swing, where the pendulum's sustained swing
    // is of the other sign), so the consistent reference keeps the quasi-static swing.
    let p = TowerCraneParams::default();
    for period in [0.5, 0.8, 1.2] {
        let reference = trolley_sinusoid(period);
        for k in 0..200 {
            let t = k as f64 * 0.013;
            let (x_d, xdot_d) = reference.at(t);
            let q0 = consistent_setpoint::<TowerCrane, 4, 8, 2>(&p, &x_d, &xdot_d)
                .unwrap()
                .0;
            let x = consistent_reference::<TowerCrane, 4, 8, 2>(&p, &reference, t).unwrap();
            for i in [0, 2, 4, 6] {
                assert_eq!(x[i], q0[i], "period {period} s, t = {t}: position {i}");
            }
            assert!(x.iter().all(|v| v.is_finite()));
        }
    }
}
