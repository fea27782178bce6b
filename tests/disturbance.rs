//! The input-disturbance estimate of the H-infinity filter: its covariance blocks against the
//! augmented filter written out in full, and the estimate finding a constant load.

use crane_runtime::estimate::{HinfFilterParams, HinfKalmanFilter, InputDisturbanceModel};
use crane_runtime::integrate::rk4_period;
use crane_runtime::linalg::expm;
use crane_runtime::model::CraneModel;
use crane_testkit::fixtures::{ArmPendulum, OscParams};
use nalgebra::{Matrix1, Matrix2, Matrix3, SVector, Vector1, Vector2};

#[test]
fn the_blocks_match_the_augmented_filter_and_the_estimate_finds_the_load() {
    let p = OscParams { w: 2.0, c: 0.3 };
    let ts = 0.01;
    let theta = 5.0;
    let params = HinfFilterParams::<2, 1> {
        q_f: Matrix2::new(1e-8, 0.0, 0.0, 1e-6),
        r: Matrix1::new(1e-6),
        theta,
        p0: Matrix2::new(1e-4, 0.0, 0.0, 1e-2),
        substeps: 4,
        ..HinfFilterParams::default()
    };
    let model = InputDisturbanceModel::from_rates([0.1], [1.0], ts);
    let mut f = HinfKalmanFilter::<ArmPendulum, 1, 2, 1, 1>::new(params, Vector2::zeros())
        .unwrap()
        .with_input_disturbance(model)
        .unwrap();
    // The augmented filter on z = (q, dq, d), written out: C_a = [1 0 0], W_a = diag(1, 1, 0).
    let mut pa = Matrix3::from_diagonal(&nalgebra::Vector3::new(1e-4, 1e-2, 1.0));
    let ca = nalgebra::RowVector3::new(1.0, 0.0, 0.0);
    let wa = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, 0.0));
    let qa = Matrix3::from_diagonal(&nalgebra::Vector3::new(1e-8, 1e-6, model.q_d[0]));
    let (u, d_true) = (Vector1::new(0.5), Vector1::new(0.8));
    let mut x = Vector2::new(0.2, 0.0);
    let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-9 * scale;
    for k in 0..1500 {
        let noise = (((k * 7919) % 1000) as f64 / 1000.0 - 0.5) * 2e-3;
        let info = f.update(&Vector1::new(x[0] + noise)).unwrap();
        let info_a = pa.try_inverse().unwrap() - wa * info.theta + ca.transpose() * ca * 1e6;
        pa = info_a.try_inverse().unwrap();
        let dist = f.disturbance_state().unwrap();
        let scale = pa.amax();
        for i in 0..2 {
            for j in 0..2 {
                assert!(close(f.covariance()[(i, j)], pa[(i, j)], scale), "k {k}");
            }
            assert!(close(dist.pxd[(i, 0)], pa[(i, 2)], scale), "k {k}");
        }
        assert!(close(dist.pdd[(0, 0)], pa[(2, 2)], scale), "k {k}");
        // Time update of the augmented linearization [A B; 0 0] at the input the plant sees.
        let lin = ArmPendulum::linearize(&p, f.estimate(), &(u + dist.d)).unwrap();
        let mut aa = Matrix3::zeros();
        aa.fixed_view_mut::<2, 2>(0, 0).copy_from(&lin.a);
        aa.fixed_view_mut::<2, 1>(0, 2).copy_from(&lin.b);
        let phi_a = expm(&(aa * ts)).unwrap();
        pa = phi_a * pa * phi_a.transpose() + qa;
        f.predict(&p, &u, ts).unwrap();
        x = rk4_period::<ArmPendulum, 1, 2, 1>(&p, &x, &(u + d_true), &SVector::zeros(), ts, 4)
            .unwrap();
    }
    // 15 s after the start the load is found within three of its own standard deviations
    // (and 6 %), and the state estimate is unbiased.
    let dist = f.disturbance_state().unwrap();
    let (d, sd) = (dist.d[0], dist.pdd[(0, 0)].sqrt());
    assert!(
        (d - d_true[0]).abs() < 3.0 * sd && (d - d_true[0]).abs() < 0.05,
        "d = {d} +- {sd}"
    );
    let e = f.estimate() - x;
    assert!(e[0].abs() < 1e-3 && e[1].abs() < 5e-3, "{e}");
    assert!(theta > 0.0);
}
