//! Riccati solver against the reference data (`tests/data/are_reference.json`), against an
//! independent matrix-sign-function solver on random systems, and its error contract.

use crane_runtime::linalg::{
    hinf_quadratic_term, rho_min, solve_care, NoSolutionReason, RhoMinParams, RiccatiError,
    RiccatiParams, RiccatiWorkspace,
};
use nalgebra::{DMatrix, SMatrix};
use serde_json::Value;

use crate::counting_allocator;

type M8 = SMatrix<f64, 8, 8>;

fn reference() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/are_reference.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).expect("reference file")).expect("json")
}

fn mat<const R: usize, const C: usize>(v: &Value) -> SMatrix<f64, R, C> {
    let rows = v.as_array().expect("rows");
    assert_eq!(rows.len(), R);
    SMatrix::from_fn(|i, j| rows[i][j].as_f64().expect("number"))
}

fn num(v: &Value) -> f64 {
    v.as_f64().expect("number")
}

/// The relative residual, recomputed here from its definition.
fn rel_residual<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    p: &SMatrix<f64, N, N>,
) -> f64 {
    let (ap, pa, psp) = (a.transpose() * p, p * a, p * s * p);
    (ap + pa + q - psp).norm() / (ap.norm() + pa.norm() + q.norm() + psp.norm())
}

fn sorted_eigs(m: &M8) -> Vec<(f64, f64)> {
    let mut e: Vec<(f64, f64)> = m
        .complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    e.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
    e
}

#[test]
fn reference_cases_match_to_1e9_with_tiny_residual() {
    let d = reference();
    let a: M8 = mat(&d["A"]);
    let b: SMatrix<f64, 8, 2> = mat(&d["B"]);
    let l: M8 = mat(&d["L"]);
    let cases = d["cases"].as_object().expect("cases");
    assert_eq!(cases.len(), 3);
    for (name, case) in cases {
        let (s, q, p_ref): (M8, M8, M8) = (mat(&case["S"]), mat(&case["Q"]), mat(&case["P"]));
        // Our S formula reproduces the stored S (which the reference P solves exactly).
        let s_ours = hinf_quadratic_term(&b, num(&case["r"]), &l, num(&case["rho"]));
        assert!((s_ours - s).norm() <= 1e-14 * s.norm(), "{name}: S differs");
        let mut ws = RiccatiWorkspace::<8>::new();
        let mut p = M8::zeros();
        let info = solve_care(&a, &s, &q, &RiccatiParams::default(), &mut ws, &mut p)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!info.warm_started);
        let err = (p - p_ref).norm() / p_ref.norm();
        let worst_entry = (p - p_ref).amax() / p_ref.amax();
        assert!(
            err <= 1e-9 && worst_entry <= 1e-9,
            "{name}: relative error {err:e}"
        );
        let res = rel_residual(&a, &s, &q, &p);
        assert!(
            res <= 1e-12 && info.residual <= 1e-12,
            "{name}: residual {res:e}"
        );
        assert!(
            (res - info.residual).abs() <= 1e-14,
            "{name}: reported residual"
        );
        assert_eq!(p, p.transpose(), "{name}: P symmetric");
        // Minimum eigenvalue of P.
        let min_eig = p.symmetric_eigenvalues().min();
        let min_ref = num(&case["P_min_eig"]);
        assert!(
            (min_eig - min_ref).abs() <= 1e-9 * min_ref,
            "{name}: min eig {min_eig} vs {min_ref}"
        );
        // Closed-loop eigenvalues and spectral abscissa.
        let eig = sorted_eigs(&(a - s * p));
        let re_ref = case["closed_loop_eigs_re"].as_array().expect("re");
        let im_ref = case["closed_loop_eigs_im"].as_array().expect("im");
        let mut eig_ref: Vec<(f64, f64)> = re_ref
            .iter()
            .zip(im_ref)
            .map(|(r, i)| (num(r), num(i)))
            .collect();
        eig_ref.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
        for (e, r) in eig.iter().zip(&eig_ref) {
            assert!(
                (e.0 - r.0).abs() <= 1e-8 && (e.1 - r.1).abs() <= 1e-8,
                "{name}: {e:?} vs {r:?}"
            );
        }
        let abscissa_ref = num(&case["closed_loop_max_re"]);
        assert!(
            (info.spectral_abscissa - abscissa_ref).abs() <= 1e-9,
            "{name}: abscissa"
        );
    }
}

#[test]
fn warm_start_gives_the_cold_solution() {
    let d = reference();
    let a: M8 = mat(&d["A"]);
    for (name, case) in d["cases"].as_object().expect("cases") {
        let (s, q): (M8, M8) = (mat(&case["S"]), mat(&case["Q"]));
        let mut ws = RiccatiWorkspace::<8>::new();
        let mut p = M8::zeros();
        solve_care(&a, &s, &q, &RiccatiParams::default(), &mut ws, &mut p).expect("first");
        // A nearby linearization, 1e-3 relative.
        let a2 = M8::from_fn(|i, j| {
            a[(i, j)] * (1.0 + 1e-3 * (((i * 7 + j * 3) % 5) as f64 - 2.0) / 2.0)
        });
        let mut p_warm = M8::zeros();
        let warm =
            solve_care(&a2, &s, &q, &RiccatiParams::default(), &mut ws, &mut p_warm).expect("warm");
        assert!(warm.warm_started, "{name}: warm path not taken: {warm:?}");
        let mut p_cold = M8::zeros();
        let cold = solve_care(
            &a2,
            &s,
            &q,
            &RiccatiParams::default(),
            &mut RiccatiWorkspace::new(),
            &mut p_cold,
        )
        .expect("cold");
        assert!(!cold.warm_started);
        assert!(
            (p_warm - p_cold).norm() <= 1e-11 * p_cold.norm(),
            "{name}: warm != cold"
        );
        assert!(
            (p_warm - p).norm() > 1e-6 * p.norm(),
            "{name}: the perturbation must matter"
        );
        assert!(warm.residual <= 1e-12 && rel_residual(&a2, &s, &q, &p_warm) <= 1e-12);
        // After a reset the solve is cold again.
        ws.reset();
        let again = solve_care(&a2, &s, &q, &RiccatiParams::default(), &mut ws, &mut p_warm)
            .expect("reset");
        assert!(!again.warm_started);
    }
}

#[test]
fn warm_start_tracks_a_drifting_linearization() {
    // 60 consecutive, slowly drifting problems (as along a trajectory): every warm solve must
    // equal the cold solve of the same problem.
    let d = reference();
    let a0: M8 = mat(&d["A"]);
    let b: SMatrix<f64, 8, 2> = mat(&d["B"]);
    let l: M8 = mat(&d["L"]);
    let q = M8::identity();
    let drift = M8::from_fn(|i, j| 0.02 * (((i * 5 + j * 11) % 7) as f64 - 3.0) / 3.0);
    let mut ws = RiccatiWorkspace::<8>::new();
    let mut warm_count = 0;
    for k in 0..60 {
        let tk = k as f64 / 59.0;
        let a = a0 + drift * tk;
        let s = hinf_quadratic_term(&b, 0.01, &l, 5.0 - 2.0 * tk);
        let mut p_warm = M8::zeros();
        let info = solve_care(&a, &s, &q, &RiccatiParams::default(), &mut ws, &mut p_warm)
            .unwrap_or_else(|e| panic!("step {k}: {e}"));
        warm_count += usize::from(info.warm_started);
        let mut p_cold = M8::zeros();
        solve_care(
            &a,
            &s,
            &q,
            &RiccatiParams::default(),
            &mut RiccatiWorkspace::new(),
            &mut p_cold,
        )
        .expect("cold");
        assert!(
            (p_warm - p_cold).norm() <= 1e-11 * p_cold.norm(),
            "step {k}"
        );
        assert!(info.residual <= 1e-12);
    }
    assert_eq!(warm_count, 59, "every solve after the first is warm");
}

#[test]
fn below_rho_min_is_a_typed_error_and_p_is_untouched() {
    let d = reference();
    let a: M8 = mat(&d["A"]);
    let b: SMatrix<f64, 8, 2> = mat(&d["B"]);
    let l: M8 = mat(&d["L"]);
    for case in d["cases"].as_object().expect("cases").values() {
        let q: M8 = mat(&case["Q"]);
        let r = num(&case["r"]);
        let rho_min_ref = num(&case["rho_min_bisection"]);
        // A workspace holding a valid solution, so the warm path is tried too.
        let mut ws = RiccatiWorkspace::<8>::new();
        let mut p_ok = M8::zeros();
        let s_ok = hinf_quadratic_term(&b, r, &l, 1.05 * rho_min_ref);
        solve_care(&a, &s_ok, &q, &RiccatiParams::default(), &mut ws, &mut p_ok).expect("feasible");
        for factor in [0.999, 0.9, 0.5, 0.1] {
            let s = hinf_quadratic_term(&b, r, &l, factor * rho_min_ref);
            for warm in [true, false] {
                let params = RiccatiParams {
                    warm_start: warm,
                    ..Default::default()
                };
                let mut p = M8::from_element(42.0);
                let mut w = ws.clone();
                let res = solve_care(&a, &s, &q, &params, &mut w, &mut p);
                match res {
                    Err(RiccatiError::NoStabilizingSolution { reason }) => {
                        if let NoSolutionReason::NotPositiveDefinite { min_eigenvalue } = reason {
                            assert!(min_eigenvalue < 0.0);
                        }
                    }
                    other => panic!(
                        "rho = {factor} rho_min: expected NoStabilizingSolution, got {other:?}"
                    ),
                }
                assert_eq!(p, M8::from_element(42.0), "P must be untouched on failure");
                // The workspace still holds the last good solution.
                assert_eq!(w.last_solution(), Some(&p_ok));
            }
        }
    }
}

#[test]
fn rho_min_bisection_reproduces_the_reference() {
    let d = reference();
    let a: M8 = mat(&d["A"]);
    let b: SMatrix<f64, 8, 2> = mat(&d["B"]);
    let l: M8 = mat(&d["L"]);
    let mut seen = 0;
    for (name, case) in d["cases"].as_object().expect("cases") {
        let q: M8 = mat(&case["Q"]);
        let reference = num(&case["rho_min_bisection"]);
        let params = RhoMinParams {
            lower: 1.0,
            upper: 10.0,
            ..Default::default()
        };
        let found = rho_min(&a, &b, &q, num(&case["r"]), &l, &params).expect("rho_min");
        // Near rho_min, ||P|| ~ 1/(rho - rho_min) limits the resolution of the test to ~1e-6.
        assert!(
            (found / reference - 1.0).abs() <= 1e-6,
            "{name}: {found} vs {reference}"
        );
        seen += 1;
    }
    assert_eq!(seen, 3);
    // The main-case value is also stored at the top level.
    assert_eq!(
        num(&d["rho_min"]),
        num(&d["cases"]["Q=I, rho=5"]["rho_min_bisection"])
    );
}

#[test]
fn rho_min_rejects_bad_arguments() {
    let d = reference();
    let a: M8 = mat(&d["A"]);
    let b: SMatrix<f64, 8, 2> = mat(&d["B"]);
    let l = M8::identity();
    let q = M8::identity();
    let bad = RhoMinParams {
        lower: 3.0,
        upper: 2.0,
        ..Default::default()
    };
    assert!(matches!(
        rho_min(&a, &b, &q, 0.01, &l, &bad),
        Err(RiccatiError::InvalidArgument(_))
    ));
    let ok = RhoMinParams::default();
    assert!(matches!(
        rho_min(&a, &b, &q, -1.0, &l, &ok),
        Err(RiccatiError::InvalidArgument(_))
    ));
    // Upper end below rho_min: a typed no-solution error, not a number.
    let low = RhoMinParams {
        lower: 0.5,
        upper: 1.5,
        ..Default::default()
    };
    assert!(matches!(
        rho_min(&a, &b, &q, 0.01, &l, &low),
        Err(RiccatiError::NoStabilizingSolution { .. })
    ));
    let mut a_nan = a;
    a_nan[(3, 4)] = f64::NAN;
    assert_eq!(
        rho_min(&a_nan, &b, &q, 0.01, &l, &ok),
        Err(RiccatiError::NonFinite)
    );
}

#[test]
fn non_finite_input_is_rejected() {
    let d = reference();
    let a: M8 = mat(&d["A"]);
    let case = &d["cases"]["Q=I, rho=5"];
    let (s, q): (M8, M8) = (mat(&case["S"]), mat(&case["Q"]));
    for which in 0..3 {
        for bad in [f64::NAN, f64::INFINITY] {
            let (mut a1, mut s1, mut q1) = (a, s, q);
            match which {
                0 => a1[(2, 5)] = bad,
                1 => s1[(1, 1)] = bad,
                _ => q1[(7, 0)] = bad,
            }
            let mut p = M8::from_element(7.0);
            let res = solve_care(
                &a1,
                &s1,
                &q1,
                &RiccatiParams::default(),
                &mut RiccatiWorkspace::new(),
                &mut p,
            );
            assert_eq!(res, Err(RiccatiError::NonFinite));
            assert_eq!(p, M8::from_element(7.0));
        }
    }
}

#[test]
fn imaginary_axis_hamiltonian_is_diagnosed() {
    // Undamped oscillator with no input and no cost: Ham has eigenvalues +-i.
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, 0.0);
    let z = SMatrix::<f64, 2, 2>::zeros();
    let mut p = z;
    let res = solve_care(
        &a,
        &z,
        &z,
        &RiccatiParams::default(),
        &mut RiccatiWorkspace::new(),
        &mut p,
    );
    match res {
        Err(RiccatiError::NoStabilizingSolution {
            reason: NoSolutionReason::ImaginaryAxisEigenvalue { re, im },
        }) => {
            assert!(re.abs() < 1e-10 && (im.abs() - 1.0).abs() < 1e-10);
        }
        other => panic!("expected an imaginary-axis error, got {other:?}"),
    }
    // Pure disturbance (S negative definite) on a stable system with weak damping: the
    // Hamiltonian reaches the axis for a large enough disturbance gain.
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, -0.01);
    let s = -SMatrix::<f64, 2, 2>::identity() * 4.0;
    let q = SMatrix::<f64, 2, 2>::identity();
    let res = solve_care(
        &a,
        &s,
        &q,
        &RiccatiParams::default(),
        &mut RiccatiWorkspace::new(),
        &mut p,
    );
    assert!(
        matches!(res, Err(RiccatiError::NoStabilizingSolution { .. })),
        "{res:?}"
    );
}

/// Seeded xorshift-style generator, uniform in [-0.5, 0.5).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// Independent reference: Newton's matrix sign iteration on the 2N x 2N Hamiltonian with
/// determinant scaling (dynamic matrices, allocation is fine in a test), then
/// `P` from `[W12; W22 + I] P = -[W11 + I; W21]` by least squares (Roberts 1971).
fn sign_function_care(a: &M8, s: &M8, q: &M8) -> Option<M8> {
    let n = 8;
    let mut z = DMatrix::<f64>::zeros(2 * n, 2 * n);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-s));
    z.view_mut((n, 0), (n, n)).copy_from(&(-q));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    for _ in 0..100 {
        let lu = z.clone().lu();
        let det = lu.determinant().abs();
        let inv = lu.try_inverse()?;
        let c = det.powf(1.0 / (2 * n) as f64);
        let next = (&z / c + &inv * c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if change < 1e-14 {
            break;
        }
    }
    let w11 = z.view((0, 0), (n, n)).clone_owned();
    let w12 = z.view((0, n), (n, n)).clone_owned();
    let w21 = z.view((n, 0), (n, n)).clone_owned();
    let w22 = z.view((n, n), (n, n)).clone_owned();
    let id = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w12);
    lhs.view_mut((n, 0), (n, n)).copy_from(&(&w22 + &id));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(&w11 + &id)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-&w21));
    let p = lhs.svd(true, true).solve(&rhs, 1e-14).ok()?;
    let p = M8::from_fn(|i, j| 0.5 * (p[(i, j)] + p[(j, i)]));
    Some(p)
}

#[test]
fn random_lqr_problems_match_the_sign_function_and_are_stabilizing() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut ws = RiccatiWorkspace::<8>::new();
    for trial in 0..200 {
        let scale = 0.5 + 3.0 * (rng.next() + 0.5);
        let a = M8::from_fn(|_, _| scale * rng.next());
        let b = SMatrix::<f64, 8, 2>::from_fn(|_, _| 2.0 * rng.next());
        let c = M8::from_fn(|_, _| rng.next());
        let q = c.transpose() * c + M8::identity() * 1e-2;
        let r_inv = 1.0 / (0.1 + rng.next() + 0.5);
        // LQR: S = B R^-1 B' is positive semidefinite (rank 2).
        let s = b * b.transpose() * r_inv;
        let mut p = M8::zeros();
        // Alternate cold and warm (from an unrelated previous system: exercises the fallback).
        let params = RiccatiParams {
            warm_start: trial % 2 == 1,
            ..Default::default()
        };
        let info = solve_care(&a, &s, &q, &params, &mut ws, &mut p)
            .unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        let res = rel_residual(&a, &s, &q, &p);
        assert!(res <= 1e-12, "trial {trial}: residual {res:e}");
        assert_eq!(p, p.transpose());
        let abscissa = sorted_eigs(&(a - s * p)).last().expect("eig").0;
        assert!(
            abscissa < 0.0
                && (abscissa - info.spectral_abscissa).abs() <= 1e-9 * (1.0 + abscissa.abs())
        );
        assert!(
            p.symmetric_eigenvalues().min() > 0.0,
            "trial {trial}: P not > 0"
        );
        let p_ref = sign_function_care(&a, &s, &q).expect("sign function");
        let err = (p - p_ref).norm() / p_ref.norm();
        assert!(
            err <= 1e-8,
            "trial {trial}: differs from the sign function by {err:e}"
        );
    }
}

#[test]
fn random_hinf_problems_match_the_sign_function() {
    // Indefinite S = B B' - rho^-2 I with a moderate rho; the solver either returns the
    // sign-function solution or a typed error (then the sign function's P is not > 0 or
    // does not stabilize).
    let mut rng = Rng(12345);
    let mut solved = 0;
    for trial in 0..100 {
        let a = M8::from_fn(|_, _| 2.0 * rng.next());
        let b = SMatrix::<f64, 8, 2>::from_fn(|_, _| 2.0 * rng.next());
        let q = M8::identity();
        let rho = 2.0 + 20.0 * (rng.next() + 0.5);
        let s = b * b.transpose() - M8::identity() / (rho * rho);
        let mut p = M8::zeros();
        match solve_care(
            &a,
            &s,
            &q,
            &RiccatiParams::default(),
            &mut RiccatiWorkspace::new(),
            &mut p,
        ) {
            Ok(info) => {
                solved += 1;
                assert!(info.residual <= 1e-12 && rel_residual(&a, &s, &q, &p) <= 1e-12);
                let p_ref = sign_function_care(&a, &s, &q).expect("sign function");
                let err = (p - p_ref).norm() / p_ref.norm();
                assert!(
                    err <= 1e-8,
                    "trial {trial}: differs from the sign function by {err:e}"
                );
            }
            Err(RiccatiError::NoStabilizingSolution { .. }) => {
                if let Some(p_ref) = sign_function_care(&a, &s, &q) {
                    let stable = sorted_eigs(&(a - s * p_ref)).last().expect("eig").0 < -1e-8;
                    let pd = p_ref.symmetric_eigenvalues().min() > 0.0;
                    let res = rel_residual(&a, &s, &q, &p_ref);
                    assert!(
                        !(stable && pd && res < 1e-10),
                        "trial {trial}: a valid solution was rejected"
                    );
                }
            }
            Err(e) => panic!("trial {trial}: unexpected {e}"),
        }
    }
    assert!(solved >= 50, "only {solved} of 100 solved");
}

#[test]
fn solver_paths_do_not_allocate() {
    let d = reference();
    let a: M8 = mat(&d["A"]);
    let b: SMatrix<f64, 8, 2> = mat(&d["B"]);
    let l: M8 = mat(&d["L"]);
    let case = &d["cases"]["Q=I, rho=1.01*rho*"];
    let (s, q): (M8, M8) = (mat(&case["S"]), mat(&case["Q"]));
    let a2 = a * (1.0 + 1e-3);
    let s_low = hinf_quadratic_term(&b, 0.01, &l, 1.0);
    let mut a_nan = a;
    a_nan[(0, 1)] = f64::NAN;
    let params = RiccatiParams::default();
    let rho_params = RhoMinParams {
        lower: 1.0,
        upper: 10.0,
        rel_tolerance: 1e-6,
        ..Default::default()
    };
    let mut ws = RiccatiWorkspace::<8>::new();
    let mut p = M8::zeros();
    let before = counting_allocator::allocations();
    let cold = solve_care(&a, &s, &q, &params, &mut ws, &mut p);
    let warm = solve_care(&a2, &s, &q, &params, &mut ws, &mut p);
    let infeasible = solve_care(&a, &s_low, &q, &params, &mut ws, &mut p);
    let nan = solve_care(&a_nan, &s, &q, &params, &mut ws, &mut p);
    let rho = rho_min(&a, &b, &q, 0.01, &l, &rho_params);
    let after = counting_allocator::allocations();
    assert_eq!(after - before, 0, "heap allocations in the solver");
    assert!(cold.is_ok() && warm.is_ok_and(|i| i.warm_started));
    assert!(infeasible.is_err() && nan.is_err() && rho.is_ok());
    // The counter does see allocations.
    let v = std::hint::black_box(vec![1u8; 3]);
    assert!(counting_allocator::allocations() > after && v.len() == 3);
}

/// Runs `f` on a thread with a 2 MiB stack (the default of test threads), so that a
/// workspace or solver frame that grows like `N^4` overflows here instead of passing on a
/// larger main-thread stack.
fn on_small_stack(f: impl FnOnce() + Send + 'static) {
    std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(f)
        .expect("spawn")
        .join()
        .expect("solver thread panicked (or overflowed its stack)");
}

/// Cold and warm solves of a random stabilizable `N`-state H-infinity problem
/// (`S = (2/r) BB' - rho^-2 LL'`, `Q = I`): residual, stability of `A - SP`, `P > 0`, warm
/// agreement with a cold solve of the perturbed data; with and without the chord operator.
fn random_problem_cold_and_warm<const N: usize, const NU: usize>(seed: u64) {
    let mut rng = Rng(seed);
    let a = SMatrix::<f64, N, N>::from_fn(|_, _| rng.next());
    let b = SMatrix::<f64, N, NU>::from_fn(|_, _| rng.next());
    let l = SMatrix::<f64, N, N>::from_fn(|_, _| 0.1 * rng.next());
    let s = hinf_quadratic_term(&b, 0.5, &l, 10.0);
    let q = SMatrix::<f64, N, N>::identity();
    let a2 = a.map(|v| v * (1.0 + 1e-3));
    let params = RiccatiParams::default();
    let check = |a: &SMatrix<f64, N, N>, p: &SMatrix<f64, N, N>| {
        assert!(rel_residual(a, &s, &q, p) < 1e-10, "residual");
        let ac = DMatrix::from_column_slice(N, N, (a - s * p).as_slice());
        let abscissa = ac
            .complex_eigenvalues()
            .iter()
            .map(|z| z.re)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(abscissa < 0.0, "A - SP unstable: {abscissa}");
        let pd = DMatrix::from_column_slice(N, N, p.as_slice());
        assert!(
            pd.symmetric_eigenvalues().min() > 0.0,
            "P not positive definite"
        );
    };
    let mut reference = SMatrix::<f64, N, N>::zeros();
    let cold2 = solve_care(
        &a2,
        &s,
        &q,
        &params,
        &mut RiccatiWorkspace::new(),
        &mut reference,
    )
    .expect("cold solve of the perturbed data");
    assert!(!cold2.warm_started);
    check(&a2, &reference);
    for mut ws in [
        RiccatiWorkspace::<N>::new(),
        RiccatiWorkspace::<N>::without_operator(),
    ] {
        let mut p = SMatrix::<f64, N, N>::zeros();
        let cold = solve_care(&a, &s, &q, &params, &mut ws, &mut p).expect("cold solve");
        assert!(!cold.warm_started && !cold.abscissa_is_bound);
        check(&a, &p);
        let warm = solve_care(&a2, &s, &q, &params, &mut ws, &mut p).expect("warm solve");
        assert!(warm.warm_started, "{warm:?}");
        check(&a2, &p);
        assert!(
            (p - reference).norm() <= 1e-8 * reference.norm(),
            "warm and cold disagree: {}",
            (p - reference).norm() / reference.norm()
        );
        // And back: a second warm solve (the operator, if any, is now in service).
        let back = solve_care(&a, &s, &q, &params, &mut ws, &mut p).expect("second warm solve");
        assert!(back.warm_started);
        check(&a, &p);
    }
}

#[test]
fn twenty_states_solve_cold_and_warm_on_a_2_mib_stack() {
    // The workspace itself is small: only the chord operator's m^2 entries are on the heap.
    assert!(std::mem::size_of::<RiccatiWorkspace<20>>() < 64 << 10);
    on_small_stack(|| random_problem_cold_and_warm::<20, 4>(2024));
}

#[test]
fn two_states_solve_cold_and_warm_on_a_2_mib_stack() {
    on_small_stack(|| {
        random_problem_cold_and_warm::<2, 1>(7);
        // Double integrator with S = diag(0, s), Q = I: P = [s b c, b; b, c] with
        // b = 1/sqrt(s), c = sqrt((2b + 1)/s).
        let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, 0.0);
        let sv = 4.0;
        let s = SMatrix::<f64, 2, 2>::new(0.0, 0.0, 0.0, sv);
        let q = SMatrix::<f64, 2, 2>::identity();
        let bb = 1.0 / sv.sqrt();
        let c = ((2.0 * bb + 1.0) / sv).sqrt();
        let exact = SMatrix::<f64, 2, 2>::new(sv * bb * c, bb, bb, c);
        let mut ws = RiccatiWorkspace::new();
        let mut p = SMatrix::<f64, 2, 2>::zeros();
        solve_care(&a, &s, &q, &RiccatiParams::default(), &mut ws, &mut p).expect("cold");
        assert!((p - exact).norm() <= 1e-12 * exact.norm(), "{p}");
        // Warm from a different equation's solution: still the exact solution of this one.
        let s2 = s * 1.01;
        solve_care(&a, &s2, &q, &RiccatiParams::default(), &mut ws, &mut p).expect("other");
        let info =
            solve_care(&a, &s, &q, &RiccatiParams::default(), &mut ws, &mut p).expect("warm");
        assert!(info.warm_started);
        assert!((p - exact).norm() <= 1e-11 * exact.norm(), "{p}");
    });
}

#[test]
fn invalid_settings_are_refused_by_solve_care_and_rho_min() {
    let d = reference();
    let a: M8 = mat(&d["A"]);
    let b: SMatrix<f64, 8, 2> = mat(&d["B"]);
    let l: M8 = mat(&d["L"]);
    let case = &d["cases"]["Q=I, rho=5"];
    let (s, q): (M8, M8) = (mat(&case["S"]), mat(&case["Q"]));
    let ok = RiccatiParams::default();
    let bad_riccati = [
        RiccatiParams {
            tolerance: -1.0,
            ..ok
        },
        RiccatiParams {
            tolerance: f64::NAN,
            ..ok
        },
        RiccatiParams {
            tolerance: 0.0,
            ..ok
        },
        RiccatiParams {
            axis_tolerance: -1e-3,
            ..ok
        },
        RiccatiParams {
            definiteness_tolerance: 0.0,
            ..ok
        },
        RiccatiParams {
            max_iterations: 0,
            ..ok
        },
        RiccatiParams {
            max_refinements: 0,
            ..ok
        },
        RiccatiParams {
            shift: Some(-1.0),
            ..ok
        },
    ];
    let mut ws = RiccatiWorkspace::new();
    let mut p = M8::zeros();
    solve_care(&a, &s, &q, &ok, &mut ws, &mut p).expect("valid settings solve");
    let solved = p;
    for bad in bad_riccati {
        assert!(matches!(
            bad.validate(),
            Err(RiccatiError::InvalidParams { .. })
        ));
        let r = solve_care(&a, &s, &q, &bad, &mut ws, &mut p);
        assert!(
            matches!(r, Err(RiccatiError::InvalidParams { .. })),
            "{r:?}"
        );
        assert_eq!(p, solved, "p must be untouched");
        let rho = RhoMinParams {
            riccati: bad,
            ..Default::default()
        };
        assert!(matches!(
            rho_min(&a, &b, &q, 0.01, &l, &rho),
            Err(RiccatiError::InvalidParams { .. })
        ));
    }
    for rel_tolerance in [0.0, -1e-6, f64::NAN, f64::INFINITY] {
        let rho = RhoMinParams {
            rel_tolerance,
            ..Default::default()
        };
        assert!(matches!(
            rho.validate(),
            Err(RiccatiError::InvalidParams { .. })
        ));
        assert!(matches!(
            rho_min(&a, &b, &q, 0.01, &l, &rho),
            Err(RiccatiError::InvalidParams { .. })
        ));
    }
    // The bracket is the search's argument: InvalidArgument, as before.
    for (lower, upper) in [
        (0.0, 2.0),
        (3.0, 2.0),
        (1.0, f64::INFINITY),
        (f64::NAN, 2.0),
    ] {
        let rho = RhoMinParams {
            lower,
            upper,
            ..Default::default()
        };
        assert!(matches!(
            rho.validate(),
            Err(RiccatiError::InvalidArgument(_))
        ));
    }
    assert_eq!(RhoMinParams::default().validate(), Ok(()));
}
