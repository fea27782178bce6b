//! Riccati solver timings at the reference operating point (N = 8):
//! `cargo bench -p crane-runtime --bench riccati -- --warm-up-time 1 --measurement-time 3`.
//!
//! - `riccati/cold/*`: empty workspace every call.
//! - `riccati/warm/*`: alternates between the reference `A` and `A` perturbed by 1e-3
//!   relative (entrywise), each solve warm-started from the other's solution, as between
//!   consecutive linearizations.
//! - `riccati/warm/drift/*`: a slowly drifting sequence (each entry of `A` follows its own
//!   sinusoid of relative amplitude 1e-2, 1e-4 relative change per solve), as along a
//!   trajectory: the chord operator is reused and rebuilt as the drift accumulates.

use crane_runtime::linalg::{solve_care, RiccatiParams, RiccatiWorkspace};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::SMatrix;
use serde_json::Value;

type M8 = SMatrix<f64, 8, 8>;

fn mat(v: &Value) -> M8 {
    M8::from_fn(|i, j| v[i][j].as_f64().expect("number"))
}

fn bench(c: &mut Criterion) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/are_reference.json"
    );
    let d: Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("reference")).expect("json");
    let a = mat(&d["A"]);
    // Deterministic +-1e-3 relative perturbation pattern.
    let a2 = M8::from_fn(|i, j| {
        a[(i, j)] * (1.0 + 1e-3 * if (3 * i + 5 * j) % 4 < 2 { 1.0 } else { -1.0 })
    });
    let params = RiccatiParams::default();
    for (label, key) in [("main", "Q=I, rho=5"), ("hard", "Q=I, rho=1.01*rho*")] {
        let case = &d["cases"][key];
        let (s, q) = (mat(&case["S"]), mat(&case["Q"]));
        c.bench_function(&format!("riccati/cold/{label}"), |bn| {
            let mut p = M8::zeros();
            bn.iter(|| {
                let mut ws = RiccatiWorkspace::<8>::new();
                solve_care(black_box(&a), &s, &q, &params, &mut ws, &mut p).expect("cold solve")
            })
        });
        c.bench_function(&format!("riccati/warm/{label}"), |bn| {
            let mut p = M8::zeros();
            let mut ws = RiccatiWorkspace::<8>::new();
            solve_care(&a, &s, &q, &params, &mut ws, &mut p).expect("first solve");
            let mut flip = false;
            bn.iter(|| {
                flip = !flip;
                let am = if flip { &a2 } else { &a };
                let info = solve_care(black_box(am), &s, &q, &params, &mut ws, &mut p)
                    .expect("warm solve");
                debug_assert!(info.warm_started);
                info
            })
        });
        let drift: Vec<M8> = (0..400)
            .map(|k| {
                let t = 2.0 * std::f64::consts::PI * k as f64 / 400.0;
                M8::from_fn(|i, j| {
                    a[(i, j)] * (1.0 + 1e-2 * (t + 0.7 * (3 * i + 5 * j) as f64).sin())
                })
            })
            .collect();
        c.bench_function(&format!("riccati/warm/drift/{label}"), |bn| {
            let mut p = M8::zeros();
            let mut ws = RiccatiWorkspace::<8>::new();
            solve_care(&drift[0], &s, &q, &params, &mut ws, &mut p).expect("first solve");
            let mut k = 0;
            bn.iter(|| {
                k = (k + 1) % drift.len();
                solve_care(black_box(&drift[k]), &s, &q, &params, &mut ws, &mut p)
                    .expect("warm solve")
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
