//! Every evaluation of every generated model of `model/` is total: at random states and inputs
//! with huge (1e150..1e308), tiny (down to subnormal), infinite and NaN entries mixed into
//! ordinary ones, each function returns `Ok` with finite values only, or a typed
//! `DynamicsError`; never a non-finite value inside `Ok`, never a panic.

#[cfg(model = "tower")]
use crane::models::Tower as TowerCrane;
use crane_runtime::{CraneModel, DynamicsError};
use crane_testkit::{random_state, SplitMix64};
use nalgebra::{SMatrix, SVector};

/// An entry: mostly ordinary, otherwise one of the extreme kinds, with a random sign.
fn entry(rng: &mut SplitMix64, ordinary: f64) -> f64 {
    let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
    match (rng.uniform() * 10.0) as u32 {
        0 => sign * 10f64.powf(rng.range(150.0, 308.0)),
        1 => sign * 10f64.powf(rng.range(-323.0, -150.0)),
        2 => sign * f64::INFINITY,
        3 => f64::NAN,
        4 => sign * f64::MAX,
        5 => 0.0,
        _ => ordinary,
    }
}

/// `Ok` values must be finite; errors must be one of the typed kinds (all are, by type: the
/// point is that `Ok` never carries NaN or infinity). Returns whether it was `Ok`.
fn finite<const R: usize, const C: usize>(
    what: &str,
    x: &[f64],
    r: Result<SMatrix<f64, R, C>, DynamicsError>,
) -> bool {
    match r {
        Ok(v) => {
            assert!(
                v.iter().all(|e| e.is_finite()),
                "{what} is Ok but not finite at x = {x:?}: {v}"
            );
            true
        }
        Err(DynamicsError::SingularInertia { index, .. }) => {
            assert!(index < 16, "{what}: pivot index {index}");
            false
        }
        Err(DynamicsError::NonFiniteInput) => {
            assert!(
                x.iter().any(|v| !v.is_finite()),
                "{what}: NonFiniteInput at a finite point {x:?}"
            );
            false
        }
        Err(DynamicsError::NonFiniteOutput { what: q }) => {
            assert!(!q.is_empty());
            false
        }
        // Every buffer here is sized from the model's own `ModelInfo`.
        Err(e @ DynamicsError::OutputLength { .. }) => panic!("{what}: {e}"),
    }
}

/// The largest magnitude among `values`, NaN if any is NaN.
fn largest<'a>(values: impl Iterator<Item = &'a f64>) -> f64 {
    values.fold(0.0, |m: f64, v| {
        if m.is_nan() || v.is_nan() {
            f64::NAN
        } else {
            m.max(v.abs())
        }
    })
}

/// Runs every function of `M` at `n` random points; returns how many `(ok, err)` results.
fn check_model<M, const NQ: usize, const NX: usize, const NU: usize>(
    n: usize,
    seed: u64,
) -> (usize, usize)
where
    M: CraneModel<NQ, NX, NU>,
{
    let p = M::Params::default();
    let mut rng = SplitMix64(seed);
    let (mut ok, mut err) = (0, 0);
    let mut count = |was_ok: bool| if was_ok { ok += 1 } else { err += 1 };
    for _ in 0..n {
        let base: SVector<f64, NX> = random_state(M::info(), &mut rng);
        let x = base.map(|v| entry(&mut rng, v));
        let u = SVector::<f64, NU>::from_fn(|_, _| {
            let v = rng.range(-5.0, 5.0);
            entry(&mut rng, v)
        });
        let q = SVector::<f64, NQ>::from_fn(|i, _| x[2 * i]);
        let qd = SVector::<f64, NQ>::from_fn(|i, _| x[2 * i + 1]);
        let (xs, qs, qqd, xu) = (
            x.as_slice().to_vec(),
            q.as_slice().to_vec(),
            [q.as_slice(), qd.as_slice()].concat(),
            [x.as_slice(), u.as_slice()].concat(),
        );
        count(finite("M", &qs, M::mass_matrix(&p, &q)));
        count(finite("C q'", &qqd, M::coriolis_qd(&p, &q, &qd)));
        count(finite("G", &qs, M::gravity(&p, &q)));
        count(finite("d", &qqd, M::dissipation(&p, &q, &qd)));
        let v = M::potential(&p, &q).map(|v| SVector::<f64, 1>::new(v.unwrap_or(0.0)));
        count(finite("V", &qs, v));
        count(finite("f", &xs, M::f(&p, &x)));
        count(finite("g", &xs, M::g(&p, &x)));
        count(finite("x'", &xu, M::xdot(&p, &x, &u)));
        match M::linearize(&p, &x, &u) {
            Ok(l) => {
                count(finite("lin x'", &xu, Ok(l.xdot)));
                count(finite("A", &xu, Ok(l.a)));
                count(finite("B", &xu, Ok(l.b)));
            }
            Err(e) => count(finite::<1, 1>("linearize", &xu, Err(e))),
        }
        let np = M::info().points.len();
        let mut r = vec![[0.0; 3]; np];
        // Through `finite` as their largest magnitude (NaN if any is NaN).
        let points = M::points(&p, &q, &mut r)
            .map(|()| SMatrix::<f64, 1, 1>::new(largest(r.iter().flatten())));
        count(finite("points", &qs, points));
        let mut j = vec![[[0.0; NQ]; 3]; np];
        let jac = M::point_jacobian(&p, &q, &mut j)
            .map(|()| SMatrix::<f64, 1, 1>::new(largest(j.iter().flatten().flatten())));
        count(finite("point Jacobian", &qs, jac));
    }
    (ok, err)
}

#[test]
fn every_generated_function_is_finite_or_a_typed_error() {
    let n = 3000;
    let mut results = Vec::new();
    macro_rules! each {
        ($key:literal, $ty:ty) => {
            let seed = results.len() as u64 + 1;
            let checked = check_model::<$ty, { <$ty>::NQ }, { <$ty>::NX }, { <$ty>::NU }>(n, seed);
            results.push(($key, checked));
        };
    }
    crane::for_each_model!(each);
    assert!(!results.is_empty(), "model/ has models");
    for (name, (ok, err)) in results {
        // Both outcomes occur: the sample is not all-finite nor all-broken.
        assert!(ok > n / 4 && err > n / 4, "{name}: {ok} Ok, {err} errors");
    }
}

/// The states that used to leak non-finite values: an overflowing trolley velocity gave NaN
/// in `A` and `f`, an overflowing trolley position an infinite `M[0][0]` (and an infinite
/// LDL' pivot that passed the `> 0` test).
#[test]
#[cfg(model = "tower")]
fn overflowing_states_are_typed_errors() {
    let p = <TowerCrane as CraneModel<4, 8, 2>>::Params::default();
    let u = SVector::<f64, 2>::zeros();
    let x = SVector::<f64, 8>::from([0.0, 1e308, 1.0, 0.0, 0.1, 0.0, 0.2, 0.0]);
    assert!(TowerCrane::f(&p, &x).is_err());
    assert!(TowerCrane::linearize(&p, &x, &u).is_err());
    assert!(TowerCrane::xdot(&p, &x, &u).is_err());

    let x = SVector::<f64, 8>::from([0.0, 0.0, 1e200, 0.0, 0.1, 0.0, 0.2, 0.0]);
    let q = SVector::<f64, 4>::from([0.0, 1e200, 0.1, 0.2]);
    assert_eq!(
        TowerCrane::mass_matrix(&p, &q),
        Err(DynamicsError::NonFiniteOutput { what: "M" })
    );
    assert!(matches!(
        TowerCrane::xdot(&p, &x, &u),
        Err(DynamicsError::SingularInertia { index: 0, pivot }) if pivot.is_infinite()
    ));
    assert!(TowerCrane::linearize(&p, &x, &u).is_err());
    // The plain-array API shares the checked cores.
    assert!(TowerCrane::mass_matrix_array(&p, &[0.0, 1e200, 0.1, 0.2]).is_err());
    assert_eq!(
        TowerCrane::gravity_array(&p, &[0.0, f64::NAN, 0.1, 0.2]),
        Err(DynamicsError::NonFiniteInput)
    );
}
