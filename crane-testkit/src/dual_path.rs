//! The independent evaluation path of the battery: `x'`, `A` and `B` from a model's generic
//! Lagrangian terms ([`GenericLagrangian`]) by a run-time Cholesky solve and forward-mode
//! [`Dual`] numbers, compared with the model's own [`CraneModel::linearize`].
//!
//! For a generated model this shares only the expressions of `M`, `C q'`, `G` and `d` with
//! the generated code: the derivative (run-time duals instead of the generator's symbolic
//! forward mode), the solve (Cholesky instead of the unrolled LDL') and, for explicit Coriolis
//! entries, the form of `C q'` (declared instead of possibly Christoffel) are all different.

use super::measure::{rel_err, rows, Worst};
use super::rng::{random_state, SplitMix64};
use crate::handwritten::cholesky_solve;
use crane_runtime::dual::{seed, unseed, Dual};
use crane_runtime::model::{
    check_inputs, finite_output, split_state, DynamicsError, GenericLagrangian, Linearization,
};
use nalgebra::{SMatrix, SVector};

/// `x'`, `A = d(f + g u)/dx` and `B = g(x)` at `(x, u)` through the generic path.
///
/// `q'' = M^-1 (S u - C q' - G - d)` by [`cholesky_solve`] over `Dual<NX>` seeded with `x`
/// (paper eq. 18 by forward mode), and `B` from solving `M b_j = S e_j` in `f64` (eq. 19).
/// Errors: [`DynamicsError::NonFiniteInput`] for a non-finite `x` or `u`,
/// [`DynamicsError::SingularInertia`] when `M` is not positive definite,
/// [`DynamicsError::NonFiniteOutput`] when a result overflows.
pub fn dual_linearize<Mdl, const NQ: usize, const NX: usize, const NU: usize>(
    p: &Mdl::Params,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
) -> Result<Linearization<NX, NU>, DynamicsError>
where
    Mdl: GenericLagrangian<NQ, NX, NU>,
{
    check_inputs(x.as_slice())?;
    check_inputs(u.as_slice())?;
    let s = Mdl::input_map();
    let xs = seed(x);
    let q: [Dual<NX>; NQ] = std::array::from_fn(|i| xs[2 * i]);
    let qd: [Dual<NX>; NQ] = std::array::from_fn(|i| xs[2 * i + 1]);
    let m = Mdl::mass_matrix_generic(p, &q);
    let (c, g, d) = (
        Mdl::coriolis_qd_generic(p, &q, &qd),
        Mdl::gravity_generic(p, &q),
        Mdl::dissipation_generic(p, &q, &qd),
    );
    let forces = SVector::<Dual<NX>, NQ>::from_fn(|i, _| {
        let su: f64 = (0..NU).map(|j| s[(i, j)] * u[j]).sum();
        Dual::constant(su) - c[i] - g[i] - d[i]
    });
    let qdd = cholesky_solve(&SMatrix::from_fn(|i, j| m[i][j]), &forces)?;
    let out: [Dual<NX>; NX] =
        std::array::from_fn(|i| if i % 2 == 0 { qd[i / 2] } else { qdd[i / 2] });
    let (xdot, a) = unseed(&out);

    let (q0, _) = split_state::<NQ, NX>(x);
    let m0 = Mdl::mass_matrix_generic::<f64>(p, &q0.into());
    let m0 = SMatrix::<f64, NQ, NQ>::from_fn(|i, j| m0[i][j]);
    let mut b = SMatrix::<f64, NX, NU>::zeros();
    for j in 0..NU {
        let col = cholesky_solve(&m0, &s.column(j).into_owned())?;
        for i in 0..NQ {
            b[(2 * i + 1, j)] = col[i];
        }
    }
    Ok(Linearization {
        xdot: finite_output("x'", xdot)?,
        a: finite_output("A", a)?,
        b: finite_output("B", b)?,
    })
}

/// `M::linearize` against [`dual_linearize`] at `points` random states and inputs.
///
/// Returns `(jacobian, xdot)`: the worst norm-wise relative error of `A` and `B` (the larger
/// of the two at each point), and that of `x'`.
pub fn jacobian_vs_dual<Mdl, const NQ: usize, const NX: usize, const NU: usize>(
    p: &Mdl::Params,
    points: usize,
    seed: u64,
) -> Result<(Worst, Worst), String>
where
    Mdl: GenericLagrangian<NQ, NX, NU>,
{
    let mut rng = SplitMix64(seed);
    let (mut jac, mut xd) = (Worst::default(), Worst::default());
    for k in 0..points {
        let x: SVector<f64, NX> = random_state(Mdl::info(), &mut rng);
        let u = SVector::<f64, NU>::from_fn(|_, _| rng.range(-5.0, 5.0));
        let err = |e: DynamicsError| format!("point {k}: {e}");
        let lin = Mdl::linearize(p, &x, &u).map_err(err)?;
        let dual = dual_linearize::<Mdl, NQ, NX, NU>(p, &x, &u).map_err(err)?;
        let ea = rel_err(&rows(&lin.a), &rows(&dual.a));
        let eb = rel_err(&rows(&lin.b), &rows(&dual.b));
        let (which, e) = if eb.is_nan() || eb > ea {
            ("B", eb)
        } else {
            ("A", ea)
        };
        jac.update(e, || format!("{which}, point {k}, x = {:?}", x.as_slice()));
        xd.update(rel_err(lin.xdot.as_slice(), dual.xdot.as_slice()), || {
            format!("point {k}, x = {:?}", x.as_slice())
        });
    }
    Ok((jac, xd))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::handwritten::{TowerCrane, TowerCraneParams};
    use crate::load_cases;
    use crane_runtime::model::CraneModel;

    const CASES: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/tower_crane_cases.json"
    );

    /// The dual path of the hand-written crane against the reference data (independent truth).
    #[test]
    fn dual_path_matches_the_reference_cases() {
        let cases = load_cases(CASES).unwrap();
        assert!(cases.len() >= 100);
        for (k, case) in cases.iter().enumerate() {
            let mut p = TowerCraneParams::default();
            for (name, v) in &case.params {
                crane_runtime::Parameters::set(&mut p, name, *v).unwrap();
            }
            let x = SVector::<f64, 8>::from_column_slice(&case.x);
            let u = SVector::<f64, 2>::from_column_slice(&case.u);
            let l = dual_linearize::<TowerCrane, 4, 8, 2>(&p, &x, &u).unwrap();
            let flat = |m: &[Vec<f64>]| m.iter().flatten().copied().collect::<Vec<_>>();
            assert!(rel_err(&rows(&l.a), &flat(&case.A)) < 1e-12, "A, case {k}");
            assert!(rel_err(&rows(&l.b), &flat(&case.B)) < 1e-12, "B, case {k}");
            assert!(
                rel_err(l.xdot.as_slice(), &case.xdot) < 1e-12,
                "xdot, case {k}"
            );
        }
    }

    #[test]
    fn bad_states_are_typed_errors() {
        let p = TowerCraneParams::default();
        let u = SVector::<f64, 2>::zeros();
        let mut x = SVector::<f64, 8>::zeros();
        x[3] = f64::NAN;
        let e = dual_linearize::<TowerCrane, 4, 8, 2>(&p, &x, &u).unwrap_err();
        assert_eq!(e, DynamicsError::NonFiniteInput);
        // No payload: the swing rows of M vanish.
        let p = TowerCraneParams { m: 0.0, ..p };
        let x = SVector::<f64, 8>::from_fn(|i, _| if i == 2 { 1.0 } else { 0.0 });
        let e = dual_linearize::<TowerCrane, 4, 8, 2>(&p, &x, &u).unwrap_err();
        assert!(matches!(e, DynamicsError::SingularInertia { .. }), "{e:?}");
    }

    /// A model whose `linearize` is off by a relative 1e-9 in one entry of `A` (and one of
    /// `B` when asked): the check must see it.
    #[derive(Clone, Copy, Debug, Default)]
    struct Perturbed<const IN_B: bool>;

    impl<const IN_B: bool> CraneModel<4, 8, 2> for Perturbed<IN_B> {
        type Params = TowerCraneParams;
        fn info() -> &'static crane_runtime::ModelInfo {
            TowerCrane::info()
        }
        fn mass_matrix(
            p: &Self::Params,
            q: &SVector<f64, 4>,
        ) -> Result<SMatrix<f64, 4, 4>, DynamicsError> {
            TowerCrane::mass_matrix(p, q)
        }
        fn coriolis_qd(
            p: &Self::Params,
            q: &SVector<f64, 4>,
            qd: &SVector<f64, 4>,
        ) -> Result<SVector<f64, 4>, DynamicsError> {
            TowerCrane::coriolis_qd(p, q, qd)
        }
        fn gravity(
            p: &Self::Params,
            q: &SVector<f64, 4>,
        ) -> Result<SVector<f64, 4>, DynamicsError> {
            TowerCrane::gravity(p, q)
        }
        fn dissipation(
            p: &Self::Params,
            q: &SVector<f64, 4>,
            qd: &SVector<f64, 4>,
        ) -> Result<SVector<f64, 4>, DynamicsError> {
            TowerCrane::dissipation(p, q, qd)
        }
        fn potential(p: &Self::Params, q: &SVector<f64, 4>) -> Result<Option<f64>, DynamicsError> {
            TowerCrane::potential(p, q)
        }
        fn input_map() -> SMatrix<f64, 4, 2> {
            TowerCrane::input_map()
        }
        fn f(p: &Self::Params, x: &SVector<f64, 8>) -> Result<SVector<f64, 8>, DynamicsError> {
            TowerCrane::f(p, x)
        }
        fn g(p: &Self::Params, x: &SVector<f64, 8>) -> Result<SMatrix<f64, 8, 2>, DynamicsError> {
            TowerCrane::g(p, x)
        }
        fn xdot(
            p: &Self::Params,
            x: &SVector<f64, 8>,
            u: &SVector<f64, 2>,
        ) -> Result<SVector<f64, 8>, DynamicsError> {
            TowerCrane::xdot(p, x, u)
        }
        fn linearize(
            p: &Self::Params,
            x: &SVector<f64, 8>,
            u: &SVector<f64, 2>,
        ) -> Result<Linearization<8, 2>, DynamicsError> {
            let mut l = TowerCrane::linearize(p, x, u)?;
            if IN_B {
                l.b[(3, 1)] += 1e-9 * l.b.amax();
            } else {
                l.a[(5, 4)] += 1e-9 * l.a.amax();
            }
            Ok(l)
        }
    }

    impl<const IN_B: bool> GenericLagrangian<4, 8, 2> for Perturbed<IN_B> {
        fn mass_matrix_generic<T: crane_runtime::dual::Real>(
            p: &TowerCraneParams,
            q: &[T; 4],
        ) -> [[T; 4]; 4] {
            TowerCrane::mass_matrix_generic(p, q)
        }
        fn coriolis_qd_generic<T: crane_runtime::dual::Real>(
            p: &TowerCraneParams,
            q: &[T; 4],
            qd: &[T; 4],
        ) -> [T; 4] {
            TowerCrane::coriolis_qd_generic(p, q, qd)
        }
        fn gravity_generic<T: crane_runtime::dual::Real>(
            p: &TowerCraneParams,
            q: &[T; 4],
        ) -> [T; 4] {
            TowerCrane::gravity_generic(p, q)
        }
        fn dissipation_generic<T: crane_runtime::dual::Real>(
            p: &TowerCraneParams,
            q: &[T; 4],
            qd: &[T; 4],
        ) -> [T; 4] {
            TowerCrane::dissipation_generic(p, q, qd)
        }
    }

    #[test]
    fn the_check_passes_a_consistent_model_and_catches_a_1e9_error() {
        let p = TowerCraneParams::default();
        let (jac, xd) = jacobian_vs_dual::<TowerCrane, 4, 8, 2>(&p, 200, 3).unwrap();
        assert!(jac.value <= 1e-13 && xd.value <= 1e-13, "{jac} {xd}");
        let (jac, xd) = jacobian_vs_dual::<Perturbed<false>, 4, 8, 2>(&p, 20, 3).unwrap();
        assert!(jac.value > 5e-10 && jac.at.starts_with("A,"), "{jac}");
        assert!(xd.value <= 1e-13, "{xd}");
        let (jac, _) = jacobian_vs_dual::<Perturbed<true>, 4, 8, 2>(&p, 20, 3).unwrap();
        assert!(jac.value > 5e-10 && jac.at.starts_with("B,"), "{jac}");
    }
}
