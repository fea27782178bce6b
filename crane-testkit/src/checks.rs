//! The checks of the battery. Errors are norm-wise relative:
//! `max|a - b| / max(max|b|, floor)` over one quantity at one point, so that entries that are
//! exactly zero in the reference do not make the ratio meaningless.

use super::cases::Case;
use super::dual_path::jacobian_vs_dual;
pub use super::measure::Worst;
use super::measure::{rel_err, rows};
use super::rng::{random_state, SplitMix64};
use crane_runtime::model::{split_state, CraneModel, DynamicsError, GenericLagrangian, Parameters};
use nalgebra::{SMatrix, SVector};

fn flat(rows: &[Vec<f64>]) -> Vec<f64> {
    rows.iter().flatten().copied().collect()
}

/// Worst errors of a model against the reference cases, per quantity.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CaseComparison {
    pub mass_matrix: Worst,
    pub coriolis_qd: Worst,
    pub gravity: Worst,
    pub f: Worst,
    pub g: Worst,
    pub xdot: Worst,
    pub a: Worst,
    pub b: Worst,
}

impl CaseComparison {
    /// The largest of all errors.
    pub fn max(&self) -> f64 {
        [
            &self.mass_matrix,
            &self.coriolis_qd,
            &self.gravity,
            &self.f,
            &self.g,
            &self.xdot,
            &self.a,
            &self.b,
        ]
        .iter()
        .fold(0.0, |m, w| f64::max(m, w.value))
    }
}

fn params_of<P: Parameters>(case: &Case) -> Result<P, String> {
    let mut p = P::default();
    for (name, value) in &case.params {
        p.set(name, *value).map_err(|e| e.to_string())?;
    }
    Ok(p)
}

/// Compares every quantity of model `Mdl` with the reference cases.
pub fn compare_with_cases<Mdl, const NQ: usize, const NX: usize, const NU: usize>(
    cases: &[Case],
) -> Result<CaseComparison, String>
where
    Mdl: CraneModel<NQ, NX, NU>,
{
    let mut out = CaseComparison::default();
    for (k, case) in cases.iter().enumerate() {
        let at = || format!("case {k}");
        let p: Mdl::Params = params_of(case)?;
        if case.x.len() != NX || case.u.len() != NU {
            return Err(format!("case {k}: wrong dimensions"));
        }
        let x = SVector::<f64, NX>::from_column_slice(&case.x);
        let u = SVector::<f64, NU>::from_column_slice(&case.u);
        let (q, qd) = split_state::<NQ, NX>(&x);
        let err = |e: DynamicsError| format!("case {k}: {e}");
        out.mass_matrix.update(
            rel_err(
                &rows(&Mdl::mass_matrix(&p, &q).map_err(err)?),
                &flat(&case.M),
            ),
            at,
        );
        out.coriolis_qd.update(
            rel_err(
                Mdl::coriolis_qd(&p, &q, &qd).map_err(err)?.as_slice(),
                &case.Cqd,
            ),
            at,
        );
        out.gravity.update(
            rel_err(Mdl::gravity(&p, &q).map_err(err)?.as_slice(), &case.G),
            at,
        );
        out.f.update(
            rel_err(Mdl::f(&p, &x).map_err(err)?.as_slice(), &case.f),
            at,
        );
        out.g.update(
            rel_err(&rows(&Mdl::g(&p, &x).map_err(err)?), &flat(&case.g)),
            at,
        );
        out.xdot.update(
            rel_err(Mdl::xdot(&p, &x, &u).map_err(err)?.as_slice(), &case.xdot),
            at,
        );
        let lin = Mdl::linearize(&p, &x, &u).map_err(err)?;
        out.a.update(rel_err(&rows(&lin.a), &flat(&case.A)), at);
        out.b.update(rel_err(&rows(&lin.b), &flat(&case.B)), at);
        out.xdot
            .update(rel_err(lin.xdot.as_slice(), &case.xdot), at);
    }
    Ok(out)
}

/// Compares two implementations of one crane (e.g. generated and hand-written) at random
/// states and inputs; parameters are copied by name from `p1`.
pub fn compare_models<M1, M2, const NQ: usize, const NX: usize, const NU: usize>(
    p1: &M1::Params,
    points: usize,
    seed: u64,
) -> Result<CaseComparison, String>
where
    M1: CraneModel<NQ, NX, NU>,
    M2: CraneModel<NQ, NX, NU>,
{
    let mut p2 = M2::Params::default();
    for (i, info) in M1::info().params.iter().enumerate() {
        let value = p1.value(i).unwrap_or(f64::NAN);
        p2.set(info.name, value).map_err(|e| e.to_string())?;
    }
    let mut rng = SplitMix64(seed);
    let mut out = CaseComparison::default();
    for k in 0..points {
        let x: SVector<f64, NX> = random_state(M1::info(), &mut rng);
        let u = SVector::<f64, NU>::from_fn(|_, _| rng.range(-5.0, 5.0));
        let at = || format!("point {k}, x = {:?}", x.as_slice());
        let (q, qd) = split_state::<NQ, NX>(&x);
        let err = |e: DynamicsError| format!("point {k}: {e}");
        out.mass_matrix.update(
            rel_err(
                &rows(&M1::mass_matrix(p1, &q).map_err(err)?),
                &rows(&M2::mass_matrix(&p2, &q).map_err(err)?),
            ),
            at,
        );
        out.coriolis_qd.update(
            rel_err(
                M1::coriolis_qd(p1, &q, &qd).map_err(err)?.as_slice(),
                M2::coriolis_qd(&p2, &q, &qd).map_err(err)?.as_slice(),
            ),
            at,
        );
        out.gravity.update(
            rel_err(
                M1::gravity(p1, &q).map_err(err)?.as_slice(),
                M2::gravity(&p2, &q).map_err(err)?.as_slice(),
            ),
            at,
        );
        let (f1, f2) = (M1::f(p1, &x).map_err(err)?, M2::f(&p2, &x).map_err(err)?);
        out.f.update(rel_err(f1.as_slice(), f2.as_slice()), at);
        let (g1, g2) = (M1::g(p1, &x).map_err(err)?, M2::g(&p2, &x).map_err(err)?);
        out.g.update(rel_err(&rows(&g1), &rows(&g2)), at);
        let l1 = M1::linearize(p1, &x, &u).map_err(err)?;
        let l2 = M2::linearize(&p2, &x, &u).map_err(err)?;
        out.xdot
            .update(rel_err(l1.xdot.as_slice(), l2.xdot.as_slice()), at);
        out.a.update(rel_err(&rows(&l1.a), &rows(&l2.a)), at);
        out.b.update(rel_err(&rows(&l1.b), &rows(&l2.b)), at);
    }
    Ok(out)
}

/// `A` and `B` of `linearize` against central differences of `xdot` at random states.
///
/// Steps `h = 1e-5 max(1, |x_j|)`: truncation `O(h^2)` and round-off `O(eps/h)` both stay
/// near `1e-9` relative for these smooth models.
pub fn jacobian_vs_finite_differences<Mdl, const NQ: usize, const NX: usize, const NU: usize>(
    p: &Mdl::Params,
    points: usize,
    seed: u64,
) -> Result<(Worst, Worst), String>
where
    Mdl: CraneModel<NQ, NX, NU>,
{
    let mut rng = SplitMix64(seed);
    let (mut wa, mut wb) = (Worst::default(), Worst::default());
    for k in 0..points {
        let x: SVector<f64, NX> = random_state(Mdl::info(), &mut rng);
        let u = SVector::<f64, NU>::from_fn(|_, _| rng.range(-5.0, 5.0));
        let err = |e: DynamicsError| format!("point {k}: {e}");
        let lin = Mdl::linearize(p, &x, &u).map_err(err)?;
        let mut fd_a = SMatrix::<f64, NX, NX>::zeros();
        for j in 0..NX {
            let h = 1e-5 * x[j].abs().max(1.0);
            let (mut xp, mut xm) = (x, x);
            xp[j] += h;
            xm[j] -= h;
            let col = (Mdl::xdot(p, &xp, &u).map_err(err)? - Mdl::xdot(p, &xm, &u).map_err(err)?)
                / (2.0 * h);
            fd_a.set_column(j, &col);
        }
        let mut fd_b = SMatrix::<f64, NX, NU>::zeros();
        for j in 0..NU {
            let h = 1e-5 * u[j].abs().max(1.0);
            let (mut up, mut um) = (u, u);
            up[j] += h;
            um[j] -= h;
            let col = (Mdl::xdot(p, &x, &up).map_err(err)? - Mdl::xdot(p, &x, &um).map_err(err)?)
                / (2.0 * h);
            fd_b.set_column(j, &col);
        }
        let at = || format!("point {k}, x = {:?}", x.as_slice());
        wa.update(rel_err(&rows(&lin.a), &rows(&fd_a)), at);
        wb.update(rel_err(&rows(&lin.b), &rows(&fd_b)), at);
    }
    Ok((wa, wb))
}

/// The point Jacobian ([`CraneModel::point_jacobian`]) against central differences of the
/// points ([`CraneModel::points`]) at random states, steps as for `A`. Also checks that both
/// fill exactly one entry per name of [`ModelInfo::points`](crane_runtime::ModelInfo::points)
/// (a buffer one longer is refused). A model without named points has nothing to compare:
/// the result is then 0.
pub fn point_jacobian_vs_finite_differences<
    Mdl,
    const NQ: usize,
    const NX: usize,
    const NU: usize,
>(
    p: &Mdl::Params,
    points: usize,
    seed: u64,
) -> Result<Worst, String>
where
    Mdl: CraneModel<NQ, NX, NU>,
{
    let np = Mdl::info().points.len();
    let mut rng = SplitMix64(seed);
    let mut worst = Worst::default();
    let position = |q: &SVector<f64, NQ>| -> Result<Vec<[f64; 3]>, DynamicsError> {
        let mut r = vec![[0.0; 3]; np];
        Mdl::points(p, q, &mut r)?;
        Ok(r)
    };
    let longer = Mdl::points(p, &SVector::zeros(), &mut vec![[0.0; 3]; np + 1]);
    if longer.is_ok() {
        return Err(format!(
            "points: a buffer of {} entries was accepted for {np} named points",
            np + 1
        ));
    }
    for k in 0..points {
        let x: SVector<f64, NX> = random_state(Mdl::info(), &mut rng);
        let (q, _) = split_state::<NQ, NX>(&x);
        let err = |e: DynamicsError| format!("point {k}: {e}");
        let mut jac = vec![[[0.0; NQ]; 3]; np];
        Mdl::point_jacobian(p, &q, &mut jac).map_err(err)?;
        let mut fd = vec![[[0.0; NQ]; 3]; np];
        for j in 0..NQ {
            let h = 1e-5 * q[j].abs().max(1.0);
            let (mut qp, mut qm) = (q, q);
            qp[j] += h;
            qm[j] -= h;
            let (rp, rm) = (position(&qp).map_err(err)?, position(&qm).map_err(err)?);
            for i in 0..np {
                for a in 0..3 {
                    fd[i][a][j] = (rp[i][a] - rm[i][a]) / (2.0 * h);
                }
            }
        }
        let flat =
            |j: &[[[f64; NQ]; 3]]| -> Vec<f64> { j.iter().flatten().flatten().copied().collect() };
        worst.update(rel_err(&flat(&jac), &flat(&fd)), || {
            format!("point {k}, q = {:?}", q.as_slice())
        });
    }
    Ok(worst)
}

/// `M(q)` symmetric and positive definite at random states: returns the worst asymmetry
/// (relative) and the smallest `lambda_min / lambda_max` seen.
pub fn mass_matrix_spd<Mdl, const NQ: usize, const NX: usize, const NU: usize>(
    p: &Mdl::Params,
    points: usize,
    seed: u64,
) -> (Worst, f64)
where
    Mdl: CraneModel<NQ, NX, NU>,
{
    let mut rng = SplitMix64(seed);
    let mut asym = Worst::default();
    let mut min_ratio = f64::INFINITY;
    for k in 0..points {
        let x: SVector<f64, NX> = random_state(Mdl::info(), &mut rng);
        let (q, _) = split_state::<NQ, NX>(&x);
        let Ok(m) = Mdl::mass_matrix(p, &q) else {
            // An evaluation error at a sampled state is a failure of the check.
            min_ratio = f64::NEG_INFINITY;
            continue;
        };
        asym.update(rel_err(&rows(&m.transpose()), &rows(&m)), || {
            format!("point {k}")
        });
        // Dynamic storage: generic static-size eigen needs dimension bounds; tests may allocate.
        let eig =
            nalgebra::DMatrix::from_column_slice(NQ, NQ, m.as_slice()).symmetric_eigenvalues();
        let ratio = eig.min() / eig.max();
        min_ratio = if ratio.is_nan() {
            f64::NEG_INFINITY
        } else {
            min_ratio.min(ratio)
        };
    }
    (asym, min_ratio)
}

/// The passivity identity `q' (M' - 2C) q' = 0` (what skew-symmetry of `M' - 2C` means for
/// the Coriolis forces `C q'` a model exposes), with `M' = dM/dt` by central differences
/// along `q'`. Returns the worst `|q' M' q' - 2 q' C q'| / (|q' M' q'| + 2 |q' C q'| + tiny)`.
pub fn skew_symmetry<Mdl, const NQ: usize, const NX: usize, const NU: usize>(
    p: &Mdl::Params,
    points: usize,
    seed: u64,
) -> Worst
where
    Mdl: CraneModel<NQ, NX, NU>,
{
    let mut rng = SplitMix64(seed);
    let mut worst = Worst::default();
    for k in 0..points {
        let x: SVector<f64, NX> = random_state(Mdl::info(), &mut rng);
        let (q, qd) = split_state::<NQ, NX>(&x);
        let h = 1e-5;
        let at = || format!("point {k}, x = {:?}", x.as_slice());
        let (Ok(mp), Ok(mm), Ok(m), Ok(cqd)) = (
            Mdl::mass_matrix(p, &(q + qd * h)),
            Mdl::mass_matrix(p, &(q - qd * h)),
            Mdl::mass_matrix(p, &q),
            Mdl::coriolis_qd(p, &q, &qd),
        ) else {
            // An evaluation error at a sampled state is a failure of the check.
            worst.update(f64::INFINITY, at);
            continue;
        };
        let mdot = (mp - mm) / (2.0 * h);
        let a = qd.dot(&(mdot * qd));
        let b = 2.0 * qd.dot(&cqd);
        let scale = a.abs() + b.abs() + 1e-9 * m.norm() * qd.norm_squared();
        worst.update((a - b).abs() / scale, at);
    }
    worst
}

/// Relative drift of `T + V` of the unforced, frictionless motion `M q'' + C q' + G = 0`
/// over `duration` seconds of RK4 with step `dt`, from `x0`.
///
/// Integrates with the model's `M`, `C q'` and `G` only (not `xdot`), so a `C` inconsistent
/// with `M`, or a `G` that is not the gradient of `V`, shows up as drift.
/// Errors if the model has no potential or `M` is singular on the way.
pub fn energy_drift<Mdl, const NQ: usize, const NX: usize, const NU: usize>(
    p: &Mdl::Params,
    x0: &SVector<f64, NX>,
    duration: f64,
    dt: f64,
) -> Result<f64, String>
where
    Mdl: CraneModel<NQ, NX, NU>,
{
    let rhs = |x: &SVector<f64, NX>| -> Result<SVector<f64, NX>, String> {
        let (q, qd) = split_state::<NQ, NX>(x);
        let err = |e: DynamicsError| e.to_string();
        let m = Mdl::mass_matrix(p, &q).map_err(err)?;
        let force =
            -Mdl::coriolis_qd(p, &q, &qd).map_err(err)? - Mdl::gravity(p, &q).map_err(err)?;
        let qdd = m
            .cholesky()
            .ok_or_else(|| "mass matrix not positive definite".to_string())?
            .solve(&force);
        Ok(SVector::from_fn(|i, _| {
            if i % 2 == 0 {
                qd[i / 2]
            } else {
                qdd[i / 2]
            }
        }))
    };
    let energy = |x: &SVector<f64, NX>| -> Result<f64, String> {
        let (q, qd) = split_state::<NQ, NX>(x);
        let err = |e: DynamicsError| e.to_string();
        let v = Mdl::potential(p, &q)
            .map_err(err)?
            .ok_or("the model declares no potential energy")?;
        Ok(0.5 * qd.dot(&(Mdl::mass_matrix(p, &q).map_err(err)? * qd)) + v)
    };
    let e0 = energy(x0)?;
    let mut x = *x0;
    let steps = (duration / dt).round() as usize;
    let mut worst = 0.0f64;
    for _ in 0..steps {
        let k1 = rhs(&x)?;
        let k2 = rhs(&(x + k1 * (dt / 2.0)))?;
        let k3 = rhs(&(x + k2 * (dt / 2.0)))?;
        let k4 = rhs(&(x + k3 * dt))?;
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        worst = worst.max((energy(&x)? - e0).abs());
    }
    // Relative to the energy scale of the motion (|V| alone can be ~0 at some states).
    let (q0, qd0) = split_state::<NQ, NX>(x0);
    let m0 = Mdl::mass_matrix(p, &q0).map_err(|e| e.to_string())?;
    let kinetic = 0.5 * qd0.dot(&(m0 * qd0));
    let scale = e0.abs().max(kinetic).max(1e-12);
    Ok(worst / scale)
}

/// The results of [`battery`] for one model.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BatteryReport {
    /// `A` against central differences.
    pub jacobian_a_fd: Worst,
    /// `B` against central differences.
    pub jacobian_b_fd: Worst,
    /// The named points' Jacobian against central differences of the points.
    pub point_jacobian_fd: Worst,
    /// `A` and `B` against the dual-number Jacobian of the generic path
    /// ([`dual_linearize`](super::dual_linearize)).
    pub jacobian_vs_dual: Worst,
    /// `x'` against the generic path.
    pub xdot_vs_dual: Worst,
    /// Worst asymmetry of `M`.
    pub mass_asymmetry: Worst,
    /// Smallest `lambda_min / lambda_max` of `M`.
    pub mass_min_eigen_ratio: f64,
    /// The passivity identity of `M' - 2C`.
    pub skew_symmetry: Worst,
    /// Relative energy drift of the frictionless unforced motion (10 s, RK4 with dt = 1e-4:
    /// the boom crane's stiffer swing needs it, RK4's own drift at 1e-3 is ~4e-5 there).
    pub energy_drift: f64,
}

/// Runs every model-independent check on `Mdl` at `points` random states.
///
/// `energy_start` is the initial state of the energy test (for a crane: a swinging payload).
pub fn battery<Mdl, const NQ: usize, const NX: usize, const NU: usize>(
    p: &Mdl::Params,
    points: usize,
    energy_start: &SVector<f64, NX>,
) -> Result<BatteryReport, String>
where
    Mdl: GenericLagrangian<NQ, NX, NU>,
{
    let (jacobian_a_fd, jacobian_b_fd) =
        jacobian_vs_finite_differences::<Mdl, NQ, NX, NU>(p, points, 1)?;
    let (jacobian_vs_dual, xdot_vs_dual) = jacobian_vs_dual::<Mdl, NQ, NX, NU>(p, points, 4)?;
    let (mass_asymmetry, mass_min_eigen_ratio) = mass_matrix_spd::<Mdl, NQ, NX, NU>(p, points, 2);
    Ok(BatteryReport {
        jacobian_a_fd,
        jacobian_b_fd,
        point_jacobian_fd: point_jacobian_vs_finite_differences::<Mdl, NQ, NX, NU>(p, points, 5)?,
        jacobian_vs_dual,
        xdot_vs_dual,
        mass_asymmetry,
        mass_min_eigen_ratio,
        skew_symmetry: skew_symmetry::<Mdl, NQ, NX, NU>(p, points, 3),
        energy_drift: energy_drift::<Mdl, NQ, NX, NU>(p, energy_start, 10.0, 1e-4)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::handwritten::{TowerCrane, TowerCraneParams};
    use crane_runtime::model::Linearization;

    /// The hand-written tower crane with its points' Jacobian slipped (payload `dz/ddelta1`
    /// scaled by `1 + 1e-6`) when `SLIP`, and its points refused as the trait's provided
    /// methods refuse them (its info lists two) when `!POINTS`.
    struct Slipped<const SLIP: bool, const POINTS: bool>;

    impl<const SLIP: bool, const POINTS: bool> CraneModel<4, 8, 2> for Slipped<SLIP, POINTS> {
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
            TowerCrane::linearize(p, x, u)
        }
        fn points(
            p: &Self::Params,
            q: &SVector<f64, 4>,
            out: &mut [[f64; 3]],
        ) -> Result<(), DynamicsError> {
            match POINTS {
                true => TowerCrane::points(p, q, out),
                false => Err(DynamicsError::OutputLength {
                    expected: 0,
                    got: out.len(),
                }),
            }
        }
        fn point_jacobian(
            p: &Self::Params,
            q: &SVector<f64, 4>,
            out: &mut [[[f64; 4]; 3]],
        ) -> Result<(), DynamicsError> {
            TowerCrane::point_jacobian(p, q, out)?;
            if SLIP {
                out[1][2][2] *= 1.0 + 1e-6;
            }
            Ok(())
        }
    }

    #[test]
    fn the_point_jacobian_check_passes_the_hand_written_crane_and_sees_a_slip() {
        let p = TowerCraneParams::default();
        let w = point_jacobian_vs_finite_differences::<TowerCrane, 4, 8, 2>(&p, 100, 5).unwrap();
        assert!(w.value < 1e-8, "{w}");
        let w = point_jacobian_vs_finite_differences::<Slipped<true, true>, 4, 8, 2>(&p, 100, 5)
            .unwrap();
        assert!(w.value > 1e-7, "{w}");
        // A model that lists points but does not compute them fails the check.
        let e = point_jacobian_vs_finite_differences::<Slipped<false, false>, 4, 8, 2>(&p, 1, 5);
        assert!(e.is_err(), "{e:?}");
    }

    #[test]
    fn the_provided_point_methods_accept_only_an_empty_buffer() {
        let p = crate::fixtures::OscParams::default();
        let q = SVector::<f64, 1>::zeros();
        assert_eq!(crate::fixtures::Oscillator::points(&p, &q, &mut []), Ok(()));
        assert_eq!(
            crate::fixtures::Oscillator::point_jacobian(&p, &q, &mut [[[0.0; 1]; 3]]),
            Err(DynamicsError::OutputLength {
                expected: 0,
                got: 1
            })
        );
    }
}
