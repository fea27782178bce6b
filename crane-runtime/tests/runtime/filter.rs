//! The H-infinity Kalman filter against an independent plain Kalman filter, its existence
//! back-off, its typed errors, and velocity reconstruction on the tower crane.

use crane_runtime::estimate::{FilterError, HinfFilterParams, HinfKalmanFilter};
use crane_testkit::fixtures::{oscillator_zoh, OscParams, Oscillator};
use nalgebra::{Matrix1, Matrix2, SMatrix, SVector, Vector1, Vector2};

type OscFilter = HinfKalmanFilter<Oscillator, 1, 2, 1, 1>;

fn osc_params(theta: f64) -> HinfFilterParams<2, 1> {
    HinfFilterParams {
        q_f: Matrix2::new(1e-6, 0.0, 0.0, 1e-4),
        r: Matrix1::new(1e-4),
        w: Matrix2::identity(),
        theta,
        p0: Matrix2::new(0.1, 0.01, 0.01, 0.5),
        existence_margin: 0.1,
        theta_backoff: 0.5,
        max_backoffs: 30,
        substeps: 8,
        innovation_gate: None,
    }
}

/// Measurements of a driven oscillator from a deterministic pseudo-noise sequence.
fn measurements(n: usize, ts: f64) -> (Vec<f64>, Vec<f64>) {
    let (phi, gamma) = oscillator_zoh(2.0, ts);
    let mut x = Vector2::new(0.3, -0.2);
    let mut ys = Vec::new();
    let mut us = Vec::new();
    for k in 0..n {
        let u = (0.7 * k as f64 * ts).sin();
        let v = 0.01 * ((k * 7919 % 101) as f64 / 50.0 - 1.0);
        ys.push(x[0] + v);
        us.push(u);
        x = phi * x + gamma * u;
    }
    (ys, us)
}

#[test]
fn theta_zero_equals_the_ordinary_kalman_filter() {
    let ts = 0.01;
    let params = osc_params(0.0);
    let model = OscParams::default();
    let x0 = Vector2::new(0.0, 0.0);
    let mut hinf = OscFilter::new(params, x0).unwrap();

    // Independent textbook Kalman filter (gain form, exact ZOH transition).
    let (phi, gamma) = oscillator_zoh(model.w, ts);
    let c = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
    let mut x = x0;
    let mut p = params.p0;
    let (ys, us) = measurements(400, ts);
    for (k, (&y, &u)) in ys.iter().zip(&us).enumerate() {
        let s = c * p * c.transpose() + params.r;
        let gain = p * c.transpose() / s[(0, 0)];
        x += gain * (y - (c * x)[0]);
        p = (Matrix2::identity() - gain * c) * p;

        let info = hinf.update(&Vector1::new(y)).unwrap();
        assert_eq!(info.theta, 0.0);
        let ex = (hinf.estimate() - x).norm() / x.norm().max(1e-3);
        let ep = (hinf.covariance() - p).norm() / p.norm();
        assert!(ex < 1e-9, "step {k}: estimate differs by {ex:e}");
        assert!(ep < 1e-9, "step {k}: covariance differs by {ep:e}");

        x = phi * x + gamma * u;
        p = phi * p * phi.transpose() + params.q_f;
        hinf.predict(&model, &Vector1::new(u), ts).unwrap();
        let ex = (hinf.estimate() - x).norm() / x.norm().max(1e-3);
        assert!(ex < 1e-9, "step {k}: prediction differs by {ex:e}");
    }
}

#[test]
fn posterior_covariance_is_p_minus_times_d_as_printed() {
    // D = [I - theta W P^- + C'R^-1 C P^-]^-1 formed literally (eq. 120).
    let params = osc_params(1.0);
    let mut f = OscFilter::new(params, Vector2::zeros()).unwrap();
    let p_minus = *f.covariance();
    let info = f.update(&Vector1::new(0.1)).unwrap();
    assert_eq!(info.backoffs, 0);
    let c = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
    let rinv = params.r.try_inverse().unwrap();
    let d = (Matrix2::identity() - params.w * p_minus * params.theta
        + c.transpose() * rinv * c * p_minus)
        .try_inverse()
        .unwrap();
    let literal = p_minus * d;
    let rel = (f.covariance() - literal).norm() / literal.norm();
    assert!(rel < 1e-12, "P^- D differs by {rel:e}");
    // Gain K = P^- D C' R^-1 applied to the innovation.
    let k = literal * c.transpose() * rinv;
    let expected = k * info.innovation;
    assert!((f.estimate() - expected).norm() < 1e-12);
}

#[test]
fn positive_theta_gives_a_larger_covariance_than_kalman() {
    let ts = 0.01;
    let model = OscParams::default();
    let mut kf = OscFilter::new(osc_params(0.0), Vector2::zeros()).unwrap();
    let mut hf = OscFilter::new(osc_params(2.0), Vector2::zeros()).unwrap();
    let (ys, us) = measurements(300, ts);
    for (&y, &u) in ys.iter().zip(&us) {
        kf.update(&Vector1::new(y)).unwrap();
        hf.update(&Vector1::new(y)).unwrap();
        let diff = hf.covariance() - kf.covariance();
        let min_eig = diff.symmetric_eigenvalues().min();
        assert!(
            min_eig > -1e-14,
            "H-infinity covariance below Kalman: {min_eig:e}"
        );
        kf.predict(&model, &Vector1::new(u), ts).unwrap();
        hf.predict(&model, &Vector1::new(u), ts).unwrap();
    }
    assert!(hf.covariance()[(1, 1)] > kf.covariance()[(1, 1)] * 1.0001);
}

#[test]
fn theta_is_backed_off_until_the_filter_exists() {
    // P0^-1 has eigenvalues near 2 and 10: theta = 1e3 violates the existence condition.
    let mut params = osc_params(1e3);
    params.r = Matrix1::new(1.0);
    params.existence_margin = 0.0; // the bare condition of the paper
    let mut f = OscFilter::new(params, Vector2::zeros()).unwrap();
    let p_minus = *f.covariance();
    let info = f.update(&Vector1::new(0.05)).unwrap();
    assert!(info.backoffs > 0);
    assert!(info.theta < 1e3);
    // The theta used satisfies P^-^-1 - theta W + C'R^-1 C > 0 ...
    let c = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
    let m = p_minus.try_inverse().unwrap() - params.w * info.theta + c.transpose() * c;
    assert!(m.symmetric_eigenvalues().min() > 0.0);
    // ... and the one before the last halving did not.
    let m_prev = p_minus.try_inverse().unwrap() - params.w * (2.0 * info.theta) + c.transpose() * c;
    assert!(m_prev.symmetric_eigenvalues().min() <= 0.0);
    assert_eq!(f.stats().backed_off_updates, 1);
    assert!(f.estimate().iter().all(|v| v.is_finite()));
    assert!(f.covariance().cholesky().is_some());
}

#[test]
fn existence_margin_bounds_the_covariance_by_its_inverse() {
    // theta far too large: with margin mu the posterior stays below (1/mu) x the Kalman one.
    let ts = 0.01;
    let model = OscParams::default();
    let mu = 0.5;
    let mut hp = osc_params(1e6);
    hp.existence_margin = mu;
    let mut hf = OscFilter::new(hp, Vector2::zeros()).unwrap();
    let (ys, us) = measurements(200, ts);
    for (&y, &u) in ys.iter().zip(&us) {
        // Same prior for both, so the bound applies to this update.
        let prior = *hf.covariance();
        let mut kf = OscFilter::new(
            HinfFilterParams {
                p0: prior,
                ..osc_params(0.0)
            },
            *hf.estimate(),
        )
        .unwrap();
        kf.update(&Vector1::new(y)).unwrap();
        let info = hf.update(&Vector1::new(y)).unwrap();
        assert!(info.theta < 1e6 && info.backoffs > 0);
        let gap = kf.covariance() / mu - hf.covariance();
        assert!(gap.symmetric_eigenvalues().min() > -1e-12, "bound violated");
        hf.predict(&model, &Vector1::new(u), ts).unwrap();
    }
    assert!(hf.estimate().iter().all(|v| v.is_finite()));
}

#[test]
fn nan_measurement_is_a_typed_error() {
    let mut f = OscFilter::new(osc_params(0.1), Vector2::zeros()).unwrap();
    assert_eq!(
        f.update(&Vector1::new(f64::NAN)),
        Err(FilterError::NonFiniteMeasurement { index: 0 })
    );
    // The failed update left the filter usable.
    assert!(f.update(&Vector1::new(0.0)).is_ok());
    assert_eq!(
        f.predict(&OscParams::default(), &Vector1::new(f64::INFINITY), 0.01),
        Err(FilterError::NonFiniteInput)
    );
}

#[test]
fn bad_parameters_and_output_counts_are_typed_errors() {
    let mut p = osc_params(0.1);
    p.r = Matrix1::new(-1.0);
    assert!(matches!(
        OscFilter::new(p, Vector2::zeros()),
        Err(FilterError::InvalidParams { .. })
    ));
    let mut p = osc_params(0.1);
    p.theta = -1.0;
    assert!(matches!(
        OscFilter::new(p, Vector2::zeros()),
        Err(FilterError::InvalidParams { .. })
    ));
    // The oscillator declares one output; a two-output filter is refused.
    let p2 = HinfFilterParams::<2, 2>::default();
    assert_eq!(
        HinfKalmanFilter::<Oscillator, 1, 2, 1, 2>::new(p2, SVector::zeros()).err(),
        Some(FilterError::OutputCount {
            expected: 2,
            declared: 1
        })
    );
}
