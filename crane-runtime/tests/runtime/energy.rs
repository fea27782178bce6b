//! The plant integrator conserves energy on the frictionless, unforced tower crane, and is
//! fourth order.

use crane_runtime::model::{split_state, CraneModel};
use crane_runtime::simulate::Plant;
use crane_testkit::handwritten::{TowerCrane, TowerCraneParams};

use crate::frictionless;
use nalgebra::{SVector, Vector2, Vector4};

/// `(T, V)` with `T = 1/2 q'^T M(q) q'` and `V` from the model.
fn energies(p: &TowerCraneParams, x: &SVector<f64, 8>) -> (f64, f64) {
    let (q, qd) = split_state::<4, 8>(x);
    let m = TowerCrane::mass_matrix(p, &q).expect("M at a finite state");
    let t = 0.5 * (qd.transpose() * m * qd)[(0, 0)];
    let v = TowerCrane::potential(p, &q)
        .expect("V at a finite state")
        .expect("the tower crane declares V");
    (t, v)
}

const X0: [f64; 8] = [0.1, 0.5, 1.2, -0.3, 0.3, 0.4, -0.2, 0.6];

#[test]
fn frictionless_unforced_plant_conserves_energy() {
    let p = frictionless();
    let x0 = SVector::<f64, 8>::from(X0);
    let (t0, v0) = energies(&p, &x0);
    let scale = t0.abs() + v0.abs();
    let e0 = t0 + v0;
    // Ts = 0.01 s with 10 RK4 sub-steps: h = 1 ms, for 10 s.
    let mut plant = Plant::<TowerCrane, 4, 8, 2>::new(p, x0, 10);
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        plant
            .step(&Vector2::zeros(), &Vector4::zeros(), 0.01)
            .unwrap();
        let (t, v) = energies(&p, plant.state());
        worst = worst.max(((t + v) - e0).abs() / scale);
    }
    assert!((plant.time() - 10.0).abs() < 1e-9);
    eprintln!("relative energy drift over 10 s at h = 1 ms: {worst:e}");
    assert!(worst <= 1e-8, "relative energy drift {worst:e}");
    // The motion was not trivial: kinetic energy was exchanged with potential energy.
    let (t_end, _) = energies(&p, plant.state());
    assert!((t_end - t0).abs() > 1e-3);
}

#[test]
fn friction_dissipates_energy_monotonically() {
    let p = TowerCraneParams::default();
    let mut plant = Plant::<TowerCrane, 4, 8, 2>::new(p, SVector::from(X0), 10);
    let (t, v) = energies(&p, plant.state());
    let mut e_prev = t + v;
    for _ in 0..500 {
        plant
            .step(&Vector2::zeros(), &Vector4::zeros(), 0.01)
            .unwrap();
        let (t, v) = energies(&p, plant.state());
        assert!(t + v <= e_prev + 1e-10, "energy rose with friction on");
        e_prev = t + v;
    }
}

#[test]
fn rk4_is_fourth_order() {
    // Error against a fine reference solution shrinks ~16x per halving of the step.
    let p = TowerCraneParams::default();
    let u = Vector2::new(1.0, -0.5);
    let run = |substeps: usize| {
        let mut plant = Plant::<TowerCrane, 4, 8, 2>::new(p, SVector::from(X0), substeps);
        for _ in 0..20 {
            plant.step(&u, &Vector4::zeros(), 0.1).unwrap();
        }
        *plant.state()
    };
    let reference = run(256);
    let e1 = (run(4) - reference).norm();
    let e2 = (run(8) - reference).norm();
    let ratio = e1 / e2;
    assert!(
        ratio > 12.0 && ratio < 20.0,
        "error ratio {ratio} (e1 {e1:e}, e2 {e2:e})"
    );
}
