//! The battery on the hand-written tower crane: reference data, finite differences, identities.

use crane_testkit::handwritten::{TowerCrane, TowerCraneParams};
use crane_testkit::{battery, compare_with_cases, load_cases};
use nalgebra::SVector;

const CASES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../tests/data/tower_crane_cases.json"
);

#[test]
fn handwritten_matches_all_reference_cases() {
    let cases = load_cases(CASES).unwrap();
    assert_eq!(cases.len(), 250);
    let cmp = compare_with_cases::<TowerCrane, 4, 8, 2>(&cases).unwrap();
    assert!(cmp.max() <= 1e-10, "{cmp:#?}");
}

#[test]
fn handwritten_passes_the_battery() {
    let p = TowerCraneParams::default();
    let x0 = SVector::<f64, 8>::from([0.0, 0.3, 1.2, -0.2, 0.4, 0.0, -0.3, 0.5]);
    let mut frictionless = p;
    (
        frictionless.w1,
        frictionless.w2,
        frictionless.w3,
        frictionless.w4,
    ) = (0.0, 0.0, 0.0, 0.0);
    let r = battery::<TowerCrane, 4, 8, 2>(&frictionless, 200, &x0).unwrap();
    assert!(r.jacobian_a_fd.value < 1e-7, "{r:#?}");
    assert!(r.jacobian_b_fd.value < 1e-7, "{r:#?}");
    assert!(r.mass_asymmetry.value == 0.0, "{r:#?}");
    assert!(r.mass_min_eigen_ratio > 0.0, "{r:#?}");
    assert!(r.skew_symmetry.value < 1e-7, "{r:#?}");
    assert!(r.energy_drift < 1e-8, "{r:#?}");
}

#[test]
fn singular_inertia_and_nan_are_typed_errors() {
    use crane_runtime::{CraneModel, DynamicsError};
    let mut p = TowerCraneParams::default();
    let x = SVector::<f64, 8>::from([0.0, 0.0, 1.0, 0.0, 0.1, 0.0, 0.1, 0.0]);
    let u = SVector::<f64, 2>::zeros();
    (p.m, p.M, p.J) = (0.0, 0.0, 0.0);
    assert!(matches!(
        TowerCrane::xdot(&p, &x, &u),
        Err(DynamicsError::SingularInertia { .. })
    ));
    let mut bad = x;
    bad[3] = f64::NAN;
    assert_eq!(
        TowerCrane::xdot(&TowerCraneParams::default(), &bad, &u),
        Err(DynamicsError::NonFiniteInput)
    );
}
