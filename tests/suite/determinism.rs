//! Runs are deterministic for a seed, and the seed matters.

use crane::study::tower::{run_test, TowerOptions};

#[test]
fn same_seed_gives_an_identical_trajectory() {
    let opts = TowerOptions {
        seed: 7,
        duration: Some(5.0),
        ..Default::default()
    };
    let a = run_test(8, &opts).unwrap();
    let b = run_test(8, &opts).unwrap();
    // Bit-for-bit equality of every recorded sample (timings aside).
    assert_eq!(a.t, b.t);
    assert_eq!(a.x, b.x);
    assert_eq!(a.x_hat, b.x_hat);
    assert_eq!(a.x_d, b.x_d);
    assert_eq!(a.u, b.u);
    assert_eq!(
        a.controller_stats.count("riccati_solves").unwrap(),
        b.controller_stats.count("riccati_solves").unwrap()
    );
    assert_eq!(
        a.controller_stats.count("riccati_failures").unwrap(),
        b.controller_stats.count("riccati_failures").unwrap()
    );
    assert_eq!(
        a.controller_stats.get("mean_iterations").unwrap().as_f64(),
        b.controller_stats.get("mean_iterations").unwrap().as_f64()
    );

    let c = run_test(
        8,
        &TowerOptions {
            seed: 8,
            ..opts.clone()
        },
    )
    .unwrap();
    assert_ne!(a.x_hat, c.x_hat, "a different seed gave the same noise");
    // Without noise the seed is irrelevant.
    let quiet = TowerOptions {
        noise: false,
        ..opts.clone()
    };
    let d = run_test(
        8,
        &TowerOptions {
            seed: 1,
            ..quiet.clone()
        },
    )
    .unwrap();
    let e = run_test(8, &TowerOptions { seed: 2, ..quiet }).unwrap();
    assert_eq!(d.x, e.x);
}
