//! The whole battery on every registered model: every file in `model/` is covered here.
//!
//! Per model: generated Jacobian against central finite differences, M symmetric positive
//! definite at random states, the identity q'(M' - 2C)q' = 0, energy conservation of the
//! frictionless unforced motion, and, where an independent implementation exists, agreement
//! with it (dual-number Jacobian of the hand-written model).

#[cfg(all(model = "tower", model = "tower-geometry"))]
use {
    crane::models::{Tower, TowerGeometry},
    crane_runtime::CraneModel,
    crane_testkit::compare_models,
};

#[test]
fn every_registered_model_passes_the_battery() {
    let models = crane::registry::models();
    assert!(!models.is_empty(), "model/ has models");
    for m in models {
        let r = m
            .battery(300)
            .unwrap_or_else(|e| panic!("{}: {e}", m.key()));
        let key = m.key();
        assert!(
            r.jacobian_a_fd.value < 1e-7,
            "{key}: A vs FD {}",
            r.jacobian_a_fd
        );
        assert!(
            r.jacobian_b_fd.value < 1e-7,
            "{key}: B vs FD {}",
            r.jacobian_b_fd
        );
        // Every crane names at least its trolley (or boom tip) and its payload.
        assert!(m.info().points.len() >= 2, "{key}: {:?}", m.info().points);
        assert!(
            r.point_jacobian_fd.value < 1e-7,
            "{key}: point Jacobian vs FD {}",
            r.point_jacobian_fd
        );
        assert!(
            r.jacobian_vs_dual.value <= 1e-12 && r.xdot_vs_dual.value <= 1e-12,
            "{key}: vs the dual generic path: A, B {}, x' {}",
            r.jacobian_vs_dual,
            r.xdot_vs_dual
        );
        assert!(
            r.mass_asymmetry.value < 1e-14,
            "{key}: M asymmetric {}",
            r.mass_asymmetry
        );
        assert!(
            r.mass_min_eigen_ratio > 0.0,
            "{key}: M not positive definite"
        );
        assert!(
            r.skew_symmetry.value < 1e-6,
            "{key}: M' - 2C {}",
            r.skew_symmetry
        );
        assert!(
            r.energy_drift < 1e-8,
            "{key}: energy drift {:e}",
            r.energy_drift
        );
        if let Some(cmp) = m.compare_with_reference(300) {
            let cmp = cmp.unwrap();
            assert!(
                cmp.max() <= 1e-12,
                "{key}: vs independent implementation {cmp:#?}"
            );
        }
    }
}

#[test]
#[cfg(all(model = "tower", model = "tower-geometry"))]
fn geometry_and_entry_declared_tower_cranes_are_identical() {
    let p = <Tower as CraneModel<4, 8, 2>>::Params::default();
    let cmp = compare_models::<Tower, TowerGeometry, 4, 8, 2>(&p, 1000, 5).unwrap();
    assert!(cmp.max() <= 1e-12, "{cmp:#?}");
}

/// Every test of every registered model's study converges in closed loop (the H-infinity
/// controller with the H-infinity Kalman filter on the nonlinear plant, with measurement
/// noise), by the command line's own verdict: `crane simulate` exits 0 exactly when
/// [`RunOutcome::divergence`](crane::registry::RunOutcome) is `None` (no divergence, and every
/// coordinate settled in its band).
#[test]
fn every_registered_models_tests_converge() {
    let options = crane::registry::RunOptions {
        seed: 1,
        ..Default::default()
    };
    for m in crane::registry::models() {
        for (n, (name, _)) in m.tests(&options).unwrap().iter().enumerate() {
            let outcome = m
                .simulate(n + 1, &options)
                .unwrap_or_else(|e| panic!("{} {name}: {e}", m.key()));
            let at = format!("{} {name}", m.key());
            if let Some(why) = &outcome.divergence {
                panic!("{at}: {why}");
            }
            assert!(outcome.summary.count("riccati_solves").unwrap() > 0, "{at}");
        }
    }
}
