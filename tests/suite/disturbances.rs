//! Disturbances through the study runner and the command line on the tower crane: the
//! H-infinity design's wind channel under a steady wind and a gust, its `rho_min` against an
//! independent computation of `L`, a delayed measurement, a plant with another payload and
//! rope, and study files and arguments that reach every kind (with their errors).
//! Compiled where `model/` has the model `tower`.

#![cfg(model = "tower")]

use crane::models::Tower;
use crane::registry::{find, RunOptions, StudySource};
use crane::study::{ControllerSpec, UniqueMap};
use crane_runtime::linalg::{rho_min, RhoMinParams};
use crane_runtime::CraneModel;
use nalgebra::{SMatrix, SVector};
use std::process::Command;

fn wind_channel() -> ControllerSpec {
    ControllerSpec {
        disturbance_channel: Some("wind".into()),
        ..ControllerSpec::default()
    }
}

#[test]
fn the_wind_channel_converges_under_a_steady_wind_and_a_gust() {
    use crane::study::tower::{run_test, TowerOptions};
    use crane::study::{tower_controller_params, ExtraDisturbances, WindSettings};
    use crane_runtime::control::DisturbanceChannel;
    use crane_runtime::simulate::Gust;
    use crane_testkit::handwritten::{TowerCrane, TowerCraneParams};
    let (f, m, g) = (
        0.5,
        TowerCraneParams::default().m,
        TowerCraneParams::default().g,
    );
    let wind = WindSettings {
        point: "payload".into(),
        steady: [f, 0.0, 0.0],
        gusts: vec![Gust {
            start: 10.0,
            duration: 2.0,
            peak: [2.0, 1.0, 0.0],
        }],
        turbulence: None,
    };
    let run = |channel: DisturbanceChannel| {
        let mut c = tower_controller_params();
        c.disturbance_channel = channel;
        // Integral action holds the driven coordinates against the steady part.
        c.integral_time = Some(4.0);
        run_test(
            1,
            &TowerOptions {
                controller: Some(c),
                extra: ExtraDisturbances {
                    wind: Some(wind.clone()),
                    ..ExtraDisturbances::default()
                },
                ..TowerOptions::default()
            },
        )
        .unwrap()
    };
    let tr = run(DisturbanceChannel::PointForce { point: 1 });
    assert!(tr.divergence.is_none(), "{:?}", tr.divergence);
    assert_eq!(tr.trace_name, Some("rho"));
    assert_eq!(tr.controller_stats.count("stale_gain_steps"), Some(0));
    let last = tr.t.len() - 1;
    let from = tr.t.iter().position(|t| *t >= tr.t[last] - 3.0).unwrap();
    // It comes to rest at the setpoint of the driven coordinates ...
    for k in from..=last {
        for i in (1..8).step_by(2) {
            assert!(
                tr.x[k][i].abs() < 5e-3,
                "t {}: rate {i} = {:e}",
                tr.t[k],
                tr.x[k][i]
            );
        }
        for i in [0, 2] {
            let e = (tr.x[k][i] - tr.x_d[k][i]).abs();
            assert!(e < 5e-3, "t {}: error of state {i} = {e:e}", tr.t[k]);
        }
    }
    // ... with the rope tilted by the steady wind: horizontal over vertical offset of the
    // payload from the trolley is F / (m g).
    let q = SVector::<f64, 4>::new(tr.x[last][0], tr.x[last][2], tr.x[last][4], tr.x[last][6]);
    let mut r = [[0.0; 3]; 2];
    TowerCrane::points(&TowerCraneParams::default(), &q, &mut r).unwrap();
    let d = [r[1][0] - r[0][0], r[1][1] - r[0][1], r[1][2] - r[0][2]];
    let tilt = d[0].hypot(d[1]) / -d[2];
    assert!(
        (tilt - f / (m * g)).abs() < 0.05 * f / (m * g),
        "tilt {tilt} vs F / (m g) = {}",
        f / (m * g)
    );
    // The channel is in force: the run differs from the paper's L = I.
    let identity = run(DisturbanceChannel::Fixed);
    assert!(identity.divergence.is_none());
    assert_ne!(identity.u, tr.u);
}

#[test]
fn rho_min_of_the_wind_channel_is_that_of_l_from_the_inverse_inertia() {
    let m = find("tower").unwrap();
    let tuned = |controller| {
        m.tune(
            &RunOptions {
                controller,
                ..RunOptions::default()
            },
            None,
            None,
        )
        .unwrap()
    };
    let identity = tuned(ControllerSpec::default());
    let t = tuned(wind_channel());
    // Independently: L = [0; M^-1 J'] by the explicit inverse of M at the operating point.
    type P = <Tower as CraneModel<4, 8, 2>>::Params;
    let p = P::default();
    let x = SVector::<f64, 8>::from_column_slice(&t.x);
    let u = SVector::<f64, 2>::from_column_slice(&t.u);
    let q = SVector::<f64, 4>::new(x[0], x[2], x[4], x[6]);
    let minv = Tower::mass_matrix(&p, &q).unwrap().try_inverse().unwrap();
    let payload = Tower::info()
        .points
        .iter()
        .position(|n| *n == "payload")
        .unwrap();
    let mut jac = vec![[[0.0; 4]; 3]; Tower::info().points.len()];
    Tower::point_jacobian(&p, &q, &mut jac).unwrap();
    let mut l = SMatrix::<f64, 8, 8>::zeros();
    for a in 0..3 {
        let col = minv * SVector::<f64, 4>::from(jac[payload][a]);
        for c in 0..4 {
            l[(2 * c + 1, a)] = col[c];
        }
    }
    let lin = Tower::linearize(&p, &x, &u).unwrap();
    let qm =
        SMatrix::<f64, 8, 8>::from_diagonal(&SVector::from_iterator(t.q.iter().map(|(_, v)| *v)));
    let want = rho_min(&lin.a, &lin.b, &qm, t.r, &l, &RhoMinParams::default()).unwrap();
    assert!(
        (t.rho_min - want).abs() <= 2e-3 * want,
        "tune: {} vs {want}",
        t.rho_min
    );
    // A force on the payload is not a disturbance on every state: another level.
    assert!(
        (t.rho_min - identity.rho_min).abs() > 0.1 * identity.rho_min,
        "wind {} vs L = I {}",
        t.rho_min,
        identity.rho_min
    );
}

#[test]
fn a_delayed_measurement_and_a_mismatched_payload_and_rope_still_converge() {
    let m = find("tower").unwrap();
    let mut plant = UniqueMap::new();
    plant.insert("m".into(), 1.3);
    plant.insert("L".into(), 1.2);
    for options in [
        RunOptions {
            delay: 3,
            ..RunOptions::default()
        },
        RunOptions {
            plant_params: plant,
            ..RunOptions::default()
        },
    ] {
        let run = m.simulate(1, &options).unwrap();
        assert!(run.divergence.is_none());
        let s = &run.summary;
        assert!(
            s.settle_time.iter().all(Option::is_some),
            "{:?}",
            s.settle_time
        );
        assert!(
            s.final_error.iter().all(|e| *e < 2e-3),
            "{:?}",
            s.final_error
        );
    }
    // The delay changes the run.
    let plain = m.simulate(1, &RunOptions::default()).unwrap();
    let delayed = m
        .simulate(
            1,
            &RunOptions {
                delay: 3,
                ..RunOptions::default()
            },
        )
        .unwrap();
    assert_ne!(
        plain.summary.estimation_rmse,
        delayed.summary.estimation_rmse
    );
}

/// The tower study with `fields` written into its first test.
fn study_with(fields: &str) -> StudySource {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/model/tower_crane.study.ron");
    let text = std::fs::read_to_string(path).unwrap();
    let at = text.find("tests:").unwrap();
    let open = at + text[at..].find('(').unwrap() + 1;
    StudySource {
        path: "tower.study.ron".into(),
        text: format!("{}{fields}{}", &text[..open], &text[open..]),
    }
}

#[test]
fn a_study_test_reaches_every_kind_of_disturbance() {
    let m = find("tower").unwrap();
    let run = |fields: &str| {
        m.simulate(
            1,
            &RunOptions {
                study: Some(study_with(fields)),
                ..RunOptions::default()
            },
        )
        .unwrap()
        .summary
    };
    let plain = run("");
    for fields in [
        "load: {\"tau1\": 0.5}, ",
        "sensor_fault: (output: \"eta\", kind: \"spike\", start: 2.0, size: 0.5), ",
        "wind: (steady: [0.3, 0.0, 0.0], gusts: [(start: 1.0, duration: 1.0, peak: [1.0, 0.0, 0.0])], \
         turbulence: (intensity: [0.2, 0.2, 0.0], time_constant: 1.0, seed: 4)), ",
        "delay: 2, ",
        "disturbances: [(start: 1.0, duration: 0.5, force: {\"phi\": 1.0})], ",
    ] {
        let s = run(fields);
        assert_ne!(s.rmse, plain.rmse, "{fields}: no effect");
    }
    // The spike is seen and refused by the filter's gate.
    let spiked = run("sensor_fault: (output: \"eta\", kind: \"spike\", start: 2.0, size: 0.5), ");
    assert!(spiked.count("rejected_measurements").unwrap() >= 1);
}

#[test]
fn wind_and_delay_arguments_are_checked() {
    let crane = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_crane"))
            .args(["simulate", "--model", "tower", "--test", "1"])
            .args(args)
            .output()
            .unwrap()
    };
    for (args, says) in [
        (
            vec!["--wind", r#"{"point": "hook"}"#],
            "unknown point `hook`",
        ),
        (vec!["--wind", r#"{"steady": [1, 2]}"#], "three components"),
        (
            vec![
                "--wind",
                r#"{"gusts": [{"start": 1, "duration": -1, "peak": [1, 0, 0]}]}"#,
            ],
            "duration",
        ),
        (
            vec![
                "--wind",
                r#"{"turbulence": {"intensity": [1, 1, 0], "time_constant": 0}}"#,
            ],
            "time constant",
        ),
        (vec!["--wind", r#"{"stedy": [1, 0, 0]}"#], "stedy"),
        (vec!["--delay=-1"], "delay"),
        (vec!["--delay", "100001"], "at most"),
    ] {
        let o = crane(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}
