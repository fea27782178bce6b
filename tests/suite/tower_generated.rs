//! The generated tower crane against the independent references: the 250 ground-truth cases,
//! central finite differences, the hand-written model with dual numbers, and the identities.
//! Compiled where `model/` has the model `tower`.

#![cfg(model = "tower")]

use crane::models::Tower as TowerCrane;
use crane_runtime::{CraneModel, DynamicsError};
use crane_testkit::handwritten::TowerCrane as Handwritten;
use crane_testkit::{
    battery, compare_models, compare_with_cases, jacobian_vs_finite_differences, load_cases,
};
use nalgebra::SVector;

type Params = <TowerCrane as CraneModel<4, 8, 2>>::Params;

const CASES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/tower_crane_cases.json"
);

#[test]
fn matches_all_250_reference_cases() {
    let cases = load_cases(CASES).unwrap();
    assert_eq!(cases.len(), 250);
    let cmp = compare_with_cases::<TowerCrane, 4, 8, 2>(&cases).unwrap();
    assert!(cmp.max() <= 1e-10, "{cmp:#?}");
}

#[test]
fn jacobian_matches_central_differences_at_1000_states() {
    let (a, b) =
        jacobian_vs_finite_differences::<TowerCrane, 4, 8, 2>(&Params::default(), 1000, 42)
            .unwrap();
    // Central differences with h = 1e-5 are good to ~1e-9 here; a wrong entry is O(1).
    assert!(a.value < 1e-7, "A: {a}");
    assert!(b.value < 1e-7, "B: {b}");
}

#[test]
fn agrees_with_the_handwritten_dual_number_model() {
    let cmp =
        compare_models::<TowerCrane, Handwritten, 4, 8, 2>(&Params::default(), 1000, 7).unwrap();
    assert!(cmp.max() <= 1e-12, "{cmp:#?}");
}

#[test]
fn passes_the_battery() {
    let mut p = Params::default();
    for w in ["w1", "w2", "w3", "w4"] {
        crane_runtime::Parameters::set(&mut p, w, 0.0).unwrap();
    }
    let x0 = SVector::<f64, 8>::from([0.0, 0.3, 1.2, -0.2, 0.4, 0.0, -0.3, 0.5]);
    let r = battery::<TowerCrane, 4, 8, 2>(&p, 300, &x0).unwrap();
    assert!(r.mass_asymmetry.value == 0.0, "{r:#?}");
    assert!(r.mass_min_eigen_ratio > 0.0, "{r:#?}");
    assert!(r.skew_symmetry.value < 1e-6, "{r:#?}");
    assert!(r.energy_drift < 1e-8, "{r:#?}");
}

#[test]
fn singular_inertia_and_non_finite_state_are_typed_errors() {
    let x = SVector::<f64, 8>::from([0.0, 0.0, 1.0, 0.0, 0.1, 0.0, 0.1, 0.0]);
    let u = SVector::<f64, 2>::zeros();
    let mut p = Params::default();
    // `set` refuses a zero mass (inadmissible); the fields themselves are plain data.
    assert!(crane_runtime::Parameters::set(&mut p, "M", 0.0).is_err());
    (p.M, p.m, p.J) = (0.0, 0.0, 0.0);
    assert!(matches!(
        TowerCrane::xdot(&p, &x, &u),
        Err(DynamicsError::SingularInertia { .. })
    ));
    assert!(matches!(
        TowerCrane::linearize(&p, &x, &u),
        Err(DynamicsError::SingularInertia { .. })
    ));
    let mut bad = x;
    bad[5] = f64::NAN;
    assert_eq!(
        TowerCrane::xdot(&Params::default(), &bad, &u),
        Err(DynamicsError::NonFiniteInput)
    );
    assert_eq!(
        TowerCrane::linearize(&Params::default(), &bad, &u).map(|l| l.xdot),
        Err(DynamicsError::NonFiniteInput)
    );
}
