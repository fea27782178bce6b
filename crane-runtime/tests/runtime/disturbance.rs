//! Disturbances against independent references: the static deflection of a pendulum under a
//! steady wind, the virtual work of the wind's generalized force, the impulse of a 1-cosine
//! gust, the variance and correlation time of the turbulence, the delay's shift, and the
//! physical disturbance channel of the H-infinity design against finite differences.

use crane_runtime::control::point_force_channel;
use crane_runtime::integrate::xdot_disturbed;
use crane_runtime::model::CraneModel;
use crane_runtime::simulate::disturbance::{gust_mean, point_generalized_force};
use crane_runtime::simulate::{
    Disturbance, Gust, MeasurementDelay, Plant, PlantLoad, SensorFault, SensorFaultKind,
    Turbulence, Wind,
};
use crane_testkit::handwritten::{TowerCrane, TowerCraneParams};

use crate::frictionless;
use nalgebra::{SVector, Vector2, Vector4};

type Tower = TowerCrane;
const PAYLOAD: usize = 1;

fn steady_wind(f: [f64; 3]) -> Wind<4> {
    Wind::new::<Tower, 8, 2>("payload", f, vec![], None).unwrap()
}

/// The plant load of `wind` over one period at state `x`.
fn load_of(wind: &mut Wind<4>, p: &TowerCraneParams, x: &SVector<f64, 8>) -> PlantLoad<4, 2> {
    let mut load = PlantLoad::zero();
    Disturbance::<Tower, 4, 8, 2, 4>::reset(wind, 0.01);
    Disturbance::<Tower, 4, 8, 2, 4>::plant(wind, 0.0, 0.01, x, p, &mut load).unwrap();
    load
}

#[test]
fn a_steady_wind_deflects_the_payload_by_atan_f_over_mg() {
    // Jib along x (phi = 0), wind along x: the payload hangs at tan(delta1) = F / (m g) in the
    // jib plane; the trolley carries the horizontal force F, which its drive holds (tau2 = -F).
    let p = frictionless();
    let f = 3.0;
    let angle = (f / (p.m * p.g)).atan();
    let mut wind = steady_wind([f, 0.0, 0.0]);
    let u = Vector2::new(0.0, -f);
    let x_eq = SVector::<f64, 8>::from([0.0, 0.0, 1.0, 0.0, angle, 0.0, 0.0, 0.0]);
    let mut plant = Plant::<Tower, 4, 8, 2>::new(p, x_eq, 8);
    for k in 0..300 {
        let x = *plant.state();
        let load = load_of(&mut wind, &p, &x);
        plant.step(&(u + load.du), &load.tau, 0.01).unwrap();
        let dev = (plant.state() - x_eq).amax();
        assert!(dev < 1e-9, "step {k}: left the equilibrium by {dev:e}");
    }
    // Anywhere else at rest the payload accelerates, back towards that angle from either side
    // (a stable equilibrium): the deflection is that one angle.
    let mut swing_acceleration = |other: f64| {
        let x = SVector::<f64, 8>::from([0.0, 0.0, 1.0, 0.0, other, 0.0, 0.0, 0.0]);
        let load = load_of(&mut wind, &p, &x);
        xdot_disturbed::<Tower, 4, 8, 2>(&p, &x, &(u + load.du), &load.tau).unwrap()[5]
    };
    for (below, above) in [(0.0, 2.0 * angle), (0.9 * angle, 1.1 * angle)] {
        let (a, b) = (swing_acceleration(below), swing_acceleration(above));
        assert!(a > 1e-4 && b < -1e-4, "{below}: {a}, {above}: {b}");
    }
}

#[test]
fn the_wind_generalized_force_is_the_virtual_work_of_the_force() {
    // tau_j = F . d r_p / d q_j, by central differences of the payload position.
    let p = TowerCraneParams::default();
    let f = [1.5, -0.7, 2.3];
    let h = 1e-6;
    for q in [
        [0.3, 1.2, 0.2, -0.1],
        [-1.0, 0.5, -0.4, 0.3],
        [2.0, 2.5, 0.05, 0.6],
    ] {
        let q = Vector4::from(q);
        let mut jac = [[[0.0; 4]; 3]; 2];
        let tau = point_generalized_force::<Tower, 4, 8, 2>(&p, &q, PAYLOAD, &f, &mut jac).unwrap();
        for j in 0..4 {
            let mut r = [[[0.0; 3]; 2]; 2];
            for (s, sign) in [1.0, -1.0].iter().enumerate() {
                let mut qs = q;
                qs[j] += sign * h;
                Tower::points(&p, &qs, &mut r[s]).unwrap();
            }
            let work: f64 = (0..3)
                .map(|a| f[a] * (r[0][PAYLOAD][a] - r[1][PAYLOAD][a]) / (2.0 * h))
                .sum();
            assert!(
                (tau[j] - work).abs() < 1e-7 * (1.0 + work.abs()),
                "q = {q:?}, coordinate {j}: J'F = {}, virtual work {work}",
                tau[j]
            );
        }
    }
}

#[test]
fn a_one_minus_cosine_gust_gives_the_impulse_peak_times_duration_over_two() {
    let g = Gust {
        start: 0.1234,
        duration: 0.537,
        peak: [4.0, -2.0, 0.5],
    };
    for ts in [0.01, 0.003, 0.07] {
        let mut impulse = [0.0; 3];
        let mut t = 0.0;
        while t < 2.0 {
            for (i, m) in impulse.iter_mut().zip(gust_mean(&g, t, ts)) {
                *i += m * ts;
            }
            t += ts;
        }
        for (i, peak) in impulse.iter().zip(g.peak) {
            let want = peak * g.duration / 2.0;
            assert!((i - want).abs() < 1e-12, "ts {ts}: impulse {i} vs {want}");
        }
    }
    // The peak is reached in the middle, and nothing acts outside the gust.
    let mid = gust_mean(&g, g.start + g.duration / 2.0 - 5e-7, 1e-6);
    assert!((mid[0] - 4.0).abs() < 1e-9, "{mid:?}");
    assert_eq!(gust_mean(&g, 0.0, 0.1), [0.0; 3]);
    assert_eq!(gust_mean(&g, 0.7, 0.1), [0.0; 3]);
}

#[test]
fn turbulence_has_the_stated_variance_and_correlation_time() {
    let (ts, t_c) = (0.01, 0.5);
    let sigma = [2.0, 0.5, 0.0];
    let mut wind = Wind::<4>::new::<Tower, 8, 2>(
        "payload",
        [0.0; 3],
        vec![],
        Some(Turbulence {
            intensity: sigma,
            time_constant: t_c,
            seed: 11,
        }),
    )
    .unwrap();
    wind.restart(ts);
    let n = 400_000;
    let mut w = Vec::with_capacity(n);
    for _ in 0..n {
        w.push(wind.force(0.0, ts));
        wind.advance();
    }
    let lag = (t_c / ts).round() as usize;
    for a in 0..2 {
        let mean = w.iter().map(|v| v[a]).sum::<f64>() / n as f64;
        let var = w.iter().map(|v| (v[a] - mean).powi(2)).sum::<f64>() / n as f64;
        let cov = (0..n - lag)
            .map(|k| (w[k][a] - mean) * (w[k + lag][a] - mean))
            .sum::<f64>()
            / (n - lag) as f64;
        let s2 = sigma[a] * sigma[a];
        // ~4000 correlation times: the variance to a few percent, rho(T) = 1/e to ~0.03.
        assert!(
            (var - s2).abs() < 0.08 * s2,
            "axis {a}: variance {var} vs {s2}"
        );
        let rho = cov / var;
        assert!(
            (rho - (-1.0f64).exp()).abs() < 0.04,
            "axis {a}: correlation at T is {rho}, not 1/e"
        );
        assert!(mean.abs() < 0.05 * sigma[a], "axis {a}: mean {mean}");
    }
    assert!(w.iter().all(|v| v[2] == 0.0), "zero intensity, zero force");
    // The sequence is the seed's: a restart replays it.
    wind.restart(ts);
    assert_eq!(wind.force(0.0, ts), w[0]);
}

#[test]
fn the_delay_shifts_the_measurements_by_exactly_n_periods() {
    for n in [0usize, 1, 3, 7] {
        let mut d = MeasurementDelay::<2>::new(n).unwrap();
        Disturbance::<Tower, 4, 8, 2, 2>::reset(&mut d, 0.01);
        for k in 0..50usize {
            let mut y = SVector::<f64, 2>::new(k as f64, -(k as f64));
            Disturbance::<Tower, 4, 8, 2, 2>::measure(&mut d, k as f64 * 0.01, 0.01, &mut y);
            let want = k.saturating_sub(n) as f64;
            assert_eq!(y, SVector::<f64, 2>::new(want, -want), "n {n}, k {k}");
        }
        // A reset starts over.
        Disturbance::<Tower, 4, 8, 2, 2>::reset(&mut d, 0.01);
        let mut y = SVector::<f64, 2>::new(100.0, 0.0);
        Disturbance::<Tower, 4, 8, 2, 2>::measure(&mut d, 0.0, 0.01, &mut y);
        assert_eq!(y[0], 100.0);
    }
}

#[test]
fn a_stuck_sensor_holds_its_first_faulty_value() {
    let mut f = SensorFault::new(1, 0.05, SensorFaultKind::Stuck);
    Disturbance::<Tower, 4, 8, 2, 2>::reset(&mut f, 0.01);
    let mut seen = Vec::new();
    for k in 0..10 {
        let mut y = SVector::<f64, 2>::new(k as f64, 10.0 + k as f64);
        Disturbance::<Tower, 4, 8, 2, 2>::measure(&mut f, k as f64 * 0.01, 0.01, &mut y);
        assert_eq!(y[0], k as f64);
        seen.push(y[1]);
    }
    assert_eq!(&seen[..5], &[10.0, 11.0, 12.0, 13.0, 14.0]);
    assert!(seen[5..].iter().all(|v| *v == 15.0), "{seen:?}");
}

#[test]
fn the_wind_channel_is_the_state_derivative_of_a_unit_force() {
    // L F = x'(x, u, J_p' F) - x'(x, u, 0), exactly linear in the generalized force.
    let p = TowerCraneParams::default();
    let x = SVector::<f64, 8>::from([0.4, 0.1, 1.3, -0.2, 0.15, 0.3, -0.1, 0.05]);
    let u = Vector2::new(0.7, -1.1);
    let l = point_force_channel::<Tower, 4, 8, 2>(&p, &x, PAYLOAD).unwrap();
    let q = Vector4::new(x[0], x[2], x[4], x[6]);
    let base = xdot_disturbed::<Tower, 4, 8, 2>(&p, &x, &u, &Vector4::zeros()).unwrap();
    for a in 0..3 {
        let mut f = [0.0; 3];
        f[a] = 1.0;
        let mut jac = [[[0.0; 4]; 3]; 2];
        let tau = point_generalized_force::<Tower, 4, 8, 2>(&p, &q, PAYLOAD, &f, &mut jac).unwrap();
        let pushed = xdot_disturbed::<Tower, 4, 8, 2>(&p, &x, &u, &tau).unwrap();
        for i in 0..8 {
            let want = pushed[i] - base[i];
            assert!(
                (l[(i, a)] - want).abs() < 1e-10 * (1.0 + want.abs()),
                "L[{i}, {a}] = {} vs {want}",
                l[(i, a)]
            );
        }
    }
    // Padded: the columns past the three force directions are zero, and so are the rows of
    // the positions.
    assert!(l.columns(3, 5).iter().all(|v| *v == 0.0));
    assert!((0..8)
        .step_by(2)
        .all(|i| l.row(i).iter().all(|v| *v == 0.0)));
}

#[test]
fn wind_settings_are_checked() {
    let bad = |steady: [f64; 3], gusts: Vec<Gust>, turbulence: Option<Turbulence>| {
        Wind::<4>::new::<Tower, 8, 2>("payload", steady, gusts, turbulence).is_err()
    };
    assert!(bad([f64::NAN, 0.0, 0.0], vec![], None));
    let gust = Gust {
        start: 1.0,
        duration: -1.0,
        peak: [1.0; 3],
    };
    assert!(bad([0.0; 3], vec![gust], None));
    let turb = Turbulence {
        intensity: [1.0; 3],
        time_constant: 0.0,
        seed: 1,
    };
    assert!(bad([0.0; 3], vec![], Some(turb)));
    let e = Wind::<4>::new::<Tower, 8, 2>("hook", [0.0; 3], vec![], None).unwrap_err();
    assert!(e.to_string().contains("trolley, payload"), "{e}");
}
