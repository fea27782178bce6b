//! The controller: gain formula, limits, equilibrium input, kept gain on Riccati failure,
//! consistent setpoints, typed errors; and the filter's input-disturbance estimate it cancels
//! (its covariance blocks against the augmented filter written out, the load found).

use crane::study::tower_controller_params;
use crane_runtime::control::{
    consistent_setpoint, equilibrium_input, ControlError, Controller, ControllerParams,
    FixedGainLqr, NonlinearHinfController, StepStatus,
};
use crane_runtime::model::CraneModel;
use crane_testkit::fixtures::{ArmPendulum, LosesControl, OscParams};
use crane_testkit::handwritten::{TowerCrane, TowerCraneParams};
use nalgebra::{Matrix2, SVector, Vector1, Vector2};

fn toy_params() -> ControllerParams<2, 1> {
    ControllerParams {
        q: Matrix2::new(10.0, 0.0, 0.0, 1.0),
        r: 0.1,
        rho: 10.0,
        ..ControllerParams::default()
    }
}

#[test]
fn gain_solves_the_hinf_riccati_equation_and_limits_clip() {
    let p = OscParams { w: 2.0, c: 0.0 };
    let mut params = toy_params();
    params.limits = Some([(-1.0, 1.0)]);
    let mut ctl = NonlinearHinfController::<ArmPendulum, 1, 2, 1>::new(params.clone()).unwrap();
    let x = Vector2::new(0.3, -0.2);
    let x_d = Vector2::new(0.0, 0.0);
    let step = ctl.step(&p, &x, &x_d, &Vector2::zeros()).unwrap();
    // P satisfies A'P + PA + Q - P ((2/r) BB' - (1/rho^2) I) P = 0 at (x, u_prev = 0) ...
    let lin = ArmPendulum::linearize(&p, &x, &Vector1::zeros()).unwrap();
    let pm = *ctl.riccati_solution();
    let s = lin.b * lin.b.transpose() * (2.0 / params.r)
        - Matrix2::identity() / (params.rho * params.rho);
    let res = lin.a.transpose() * pm + pm * lin.a + params.q - pm * s * pm;
    assert!(res.norm() < 1e-9 * pm.norm(), "residual {:e}", res.norm());
    assert!(pm.symmetric_eigenvalues().min() > 0.0);
    // ... K = (1/r) B'P, u = u_eq - K e, clipped to the limits.
    let k = lin.b.transpose() * pm / params.r;
    assert!((ctl.gain() - k).norm() < 1e-12 * k.norm());
    let u_eq = 0.0; // x_d = 0: no gravity torque
    let expected = u_eq - (k * (x - x_d))[0];
    assert!((step.u_unclipped[0] - expected).abs() < 1e-12);
    assert_eq!(step.u[0], expected.clamp(-1.0, 1.0));
    assert_eq!(step.saturated, expected.abs() > 1.0);
    assert_eq!(ctl.last_input()[0], step.u[0]);
}

#[test]
fn equilibrium_input_holds_a_gravity_loaded_joint() {
    let p = OscParams { w: 2.0, c: 0.3 };
    for &qd in &[0.0, 0.4, -0.9] {
        let x_d = Vector2::new(qd, 0.0);
        let u = equilibrium_input::<ArmPendulum, 1, 2, 1>(&p, &x_d).unwrap();
        assert!(
            (u[0] - 2.0 * f64::sin(qd)).abs() < 1e-12,
            "u_eq({qd}) = {}",
            u[0]
        );
    }
    // Closed loop without steady error thanks to u_eq (no integrator in the law).
    let mut ctl = NonlinearHinfController::<ArmPendulum, 1, 2, 1>::new(toy_params()).unwrap();
    let x_d = Vector2::new(0.6, 0.0);
    let mut x = Vector2::new(0.0, 0.0);
    for _ in 0..1000 {
        let u = ctl.step(&p, &x, &x_d, &Vector2::zeros()).unwrap().u;
        x = crane_runtime::simulate::rk4_period::<ArmPendulum, 1, 2, 1>(
            &p,
            &x,
            &u,
            &Vector1::zeros(),
            0.01,
            4,
        )
        .unwrap();
    }
    assert!(
        (x - x_d).norm() < 1e-6,
        "steady error {:e}",
        (x - x_d).norm()
    );
}

#[test]
fn the_reference_input_follows_every_change_of_model_and_setpoint() {
    // The controllers keep the last setpoint's equilibrium input; whatever changes between
    // steps (the setpoint, or a parameter of the model it is given), u_ref must be the
    // equilibrium input of this step's arguments: `w sin(q_d)` for the arm.
    let mut hinf = NonlinearHinfController::<ArmPendulum, 1, 2, 1>::new(toy_params()).unwrap();
    let mut lqr = FixedGainLqr::<ArmPendulum, 1, 2, 1>::new(toy_params()).unwrap();
    reference_input_follows(&mut hinf);
    reference_input_follows(&mut lqr);
}

fn reference_input_follows(ctl: &mut impl Controller<ArmPendulum, 1, 2, 1>) {
    let x = Vector2::new(0.1, 0.0);
    let cases = [
        (2.0, 0.6),
        (2.0, 0.6),
        (3.0, 0.6),
        (3.0, 0.6),
        (3.0, -0.4),
        (2.0, -0.4),
        (2.0, 0.6),
    ];
    for (w, qd) in cases {
        let p = OscParams { w, c: 0.3 };
        let x_d = Vector2::new(qd, 0.0);
        let step = ctl.step(&p, &x, &x_d, &Vector2::zeros()).unwrap();
        let expected = equilibrium_input::<ArmPendulum, 1, 2, 1>(&p, &x_d).unwrap();
        assert_eq!(step.u_ref, expected, "w = {w}, q_d = {qd}");
        assert!((step.u_ref[0] - w * f64::sin(qd)).abs() < 1e-12);
    }
}

#[test]
fn riccati_failure_keeps_the_last_gain_and_is_counted() {
    let p = OscParams::default();
    let mut ctl = NonlinearHinfController::<LosesControl, 1, 2, 1>::new(toy_params()).unwrap();
    let x_d = Vector2::zeros();
    let z = Vector2::zeros();
    // Controllable region: a valid gain.
    let s1 = ctl.step(&p, &Vector2::new(0.5, 0.0), &x_d, &z).unwrap();
    assert_eq!(s1.status, StepStatus::Computed);
    assert!(ctl.last_solve().is_some());
    let k_valid = *ctl.gain();
    assert!(k_valid.norm() > 0.0);
    // Beyond q = 1 the pair (A, B) is not stabilizable: the solve fails, the gain is kept.
    let x_bad = Vector2::new(1.5, 0.1);
    let s2 = ctl.step(&p, &x_bad, &x_d, &z).unwrap();
    assert_eq!(s2.status, StepStatus::Kept);
    assert!(ctl.last_solve().is_none());
    assert_eq!(*ctl.gain(), k_valid);
    let expected = -(k_valid * x_bad)[0];
    assert_eq!(s2.u[0], expected.clamp(-5.0, 5.0), "model limits apply");
    let stats = ctl.riccati_stats();
    assert_eq!((stats.solves, stats.failures), (2, 1));
    // Back in the controllable region the gain is updated again.
    let s3 = ctl.step(&p, &Vector2::new(0.2, 0.0), &x_d, &z).unwrap();
    assert_eq!(s3.status, StepStatus::Computed);
    assert_eq!(ctl.riccati_stats().failures, 1);
}

#[test]
fn failure_before_any_valid_gain_is_a_typed_error() {
    let p = OscParams::default();
    let mut ctl = NonlinearHinfController::<LosesControl, 1, 2, 1>::new(toy_params()).unwrap();
    let r = ctl.step(
        &p,
        &Vector2::new(1.5, 0.0),
        &Vector2::zeros(),
        &Vector2::zeros(),
    );
    assert!(matches!(r, Err(ControlError::NoValidGain(_))), "{r:?}");
}

#[test]
fn non_finite_inputs_and_bad_parameters_are_typed_errors() {
    let p = OscParams::default();
    let mut ctl = NonlinearHinfController::<ArmPendulum, 1, 2, 1>::new(toy_params()).unwrap();
    let z = Vector2::zeros();
    assert_eq!(
        ctl.step(&p, &Vector2::new(f64::NAN, 0.0), &z, &z),
        Err(ControlError::NonFiniteState)
    );
    assert_eq!(
        ctl.step(&p, &z, &Vector2::new(0.0, f64::INFINITY), &z),
        Err(ControlError::NonFiniteSetpoint)
    );
    for bad in [
        ControllerParams {
            r: -1.0,
            ..toy_params()
        },
        ControllerParams {
            rho: 0.0,
            ..toy_params()
        },
        ControllerParams {
            ts: f64::NAN,
            ..toy_params()
        },
        ControllerParams {
            q: Matrix2::new(1.0, 2.0, 0.0, 1.0),
            ..toy_params()
        },
        ControllerParams {
            limits: Some([(1.0, -1.0)]),
            ..toy_params()
        },
    ] {
        assert!(matches!(
            NonlinearHinfController::<ArmPendulum, 1, 2, 1>::new(bad),
            Err(ControlError::InvalidParams { .. })
        ));
    }
}

#[test]
fn consistent_setpoint_makes_the_reference_dynamically_feasible() {
    // A tower-crane setpoint slewing and moving the trolley with accelerations: the returned
    // swing and input make every acceleration row match the reference.
    let p = TowerCraneParams::default();
    let x_d = SVector::<f64, 8>::from([0.2, 0.15, 1.3, 0.1, 0.0, 0.0, 0.0, 0.0]);
    let mut xdot_d = SVector::<f64, 8>::zeros();
    xdot_d[0] = 0.15;
    xdot_d[1] = -0.05; // phi''
    xdot_d[2] = 0.1;
    xdot_d[3] = 0.07; // eta''
    let (xc, u) = consistent_setpoint::<TowerCrane, 4, 8, 2>(&p, &x_d, &xdot_d).unwrap();
    let acc = TowerCrane::xdot(&p, &xc, &u).unwrap();
    for i in [1, 3, 5, 7] {
        assert!(
            (acc[i] - xdot_d[i]).abs() < 1e-9,
            "row {i}: {} vs {}",
            acc[i],
            xdot_d[i]
        );
    }
    // Actuated coordinates and all rates untouched; the trolley acceleration tilts delta1 back.
    for i in [0, 1, 2, 3, 5, 7] {
        assert_eq!(xc[i], x_d[i]);
    }
    assert!(xc[4] < 0.0 && xc[4].abs() < 0.05, "delta1 = {}", xc[4]);
    // At rest it is the plain equilibrium: zero swing, zero input.
    let rest = SVector::<f64, 8>::from([0.2, 0.0, 1.3, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let (xr, ur) =
        consistent_setpoint::<TowerCrane, 4, 8, 2>(&p, &rest, &SVector::zeros()).unwrap();
    assert_eq!(xr, rest);
    assert!(ur.norm() < 1e-12);
}

#[test]
fn tuned_tower_controller_accepts_its_own_parameters() {
    let ctl =
        NonlinearHinfController::<TowerCrane, 4, 8, 2>::new(tower_controller_params()).unwrap();
    assert_eq!(ctl.limits()[0], Some((-10.0, 10.0)));
    assert_eq!(ctl.limits()[1], Some((-10.0, 10.0)));
}

#[test]
fn the_blocks_match_the_augmented_filter_and_the_estimate_finds_the_load() {
    let p = OscParams { w: 2.0, c: 0.3 };
    let ts = 0.01;
    let theta = 5.0;
    let params = crane_runtime::estimate::HinfFilterParams::<2, 1> {
        q_f: Matrix2::new(1e-8, 0.0, 0.0, 1e-6),
        r: nalgebra::Matrix1::new(1e-6),
        theta,
        p0: Matrix2::new(1e-4, 0.0, 0.0, 1e-2),
        substeps: 4,
        ..crane_runtime::estimate::HinfFilterParams::default()
    };
    let model = crane_runtime::estimate::InputDisturbanceModel::from_rates([0.1], [1.0], ts);
    let mut f = crane_runtime::estimate::HinfKalmanFilter::<ArmPendulum, 1, 2, 1, 1>::new(
        params,
        Vector2::zeros(),
    )
    .unwrap()
    .with_input_disturbance(model)
    .unwrap();
    // The augmented filter on z = (q, dq, d), written out: C_a = [1 0 0], W_a = diag(1, 1, 0).
    let mut pa = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1e-4, 1e-2, 1.0));
    let ca = nalgebra::RowVector3::new(1.0, 0.0, 0.0);
    let wa = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, 0.0));
    let qa = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1e-8, 1e-6, model.q_d[0]));
    let (u, d_true) = (Vector1::new(0.5), Vector1::new(0.8));
    let mut x = Vector2::new(0.2, 0.0);
    let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-9 * scale;
    for k in 0..1500 {
        let noise = (((k * 7919) % 1000) as f64 / 1000.0 - 0.5) * 2e-3;
        let info = f.update(&Vector1::new(x[0] + noise)).unwrap();
        let info_a = pa.try_inverse().unwrap() - wa * info.theta + ca.transpose() * ca * 1e6;
        pa = info_a.try_inverse().unwrap();
        let dist = f.disturbance_state().unwrap();
        let scale = pa.amax();
        for i in 0..2 {
            for j in 0..2 {
                assert!(close(f.covariance()[(i, j)], pa[(i, j)], scale), "k {k}");
            }
            assert!(close(dist.pxd[(i, 0)], pa[(i, 2)], scale), "k {k}");
        }
        assert!(close(dist.pdd[(0, 0)], pa[(2, 2)], scale), "k {k}");
        // Time update of the augmented linearization [A B; 0 0] at the input the plant sees.
        let lin = ArmPendulum::linearize(&p, f.estimate(), &(u + dist.d)).unwrap();
        let mut aa = nalgebra::Matrix3::zeros();
        aa.fixed_view_mut::<2, 2>(0, 0).copy_from(&lin.a);
        aa.fixed_view_mut::<2, 1>(0, 2).copy_from(&lin.b);
        let phi_a = crane_runtime::linalg::expm(&(aa * ts)).unwrap();
        pa = phi_a * pa * phi_a.transpose() + qa;
        f.predict(&p, &u, ts).unwrap();
        x = crane_runtime::integrate::rk4_period::<ArmPendulum, 1, 2, 1>(
            &p,
            &x,
            &(u + d_true),
            &SVector::zeros(),
            ts,
            4,
        )
        .unwrap();
    }
    // 15 s after the start the load is found within three of its own standard deviations
    // (and 6 %), and the state estimate is unbiased.
    let dist = f.disturbance_state().unwrap();
    let (d, sd) = (dist.d[0], dist.pdd[(0, 0)].sqrt());
    assert!(
        (d - d_true[0]).abs() < 3.0 * sd && (d - d_true[0]).abs() < 0.05,
        "d = {d} +- {sd}"
    );
    let e = f.estimate() - x;
    assert!(e[0].abs() < 1e-3 && e[1].abs() < 5e-3, "{e}");
}
