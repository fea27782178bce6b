//! The control step (filter update + linearize + Riccati + gain) and the filter's time update
//! perform no heap allocation: a counting global allocator proves it.

use crane::study::{tower_controller_params, tower_filter_params};
use crane_runtime::control::nmpc::{NmpcMode, NmpcParams};
use crane_runtime::control::{
    ControlError, Controller, NmpcController, NonlinearHinfController, SetpointPreview,
};
use crane_runtime::estimate::HinfKalmanFilter;
use crane_runtime::simulate::Plant;
use crane_testkit::counting_allocator::{allocations, Counting};
use crane_testkit::handwritten::{TowerCrane, TowerCraneParams};
use nalgebra::{SVector, Vector4};

// Per thread, so the test harness's own threads cannot disturb the count.
#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn control_and_filter_steps_do_not_allocate() {
    let model = TowerCraneParams::default();
    let x0 = SVector::<f64, 8>::from([0.0, 0.1, 1.0, -0.1, 0.1, 0.0, -0.05, 0.0]);
    let x_d = SVector::<f64, 8>::from([0.5, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let xdot_d = SVector::<f64, 8>::zeros();
    let mut plant = Plant::<TowerCrane, 4, 8, 2>::new(model, x0, 5);
    let mut filter =
        HinfKalmanFilter::<TowerCrane, 4, 8, 2, 4>::new(tower_filter_params(), x0).unwrap();
    let mut controller =
        NonlinearHinfController::<TowerCrane, 4, 8, 2>::new(tower_controller_params()).unwrap();
    let c = *filter.output_matrix();

    // Sanity check of the counter itself.
    let before = allocations();
    let v = vec![1u8; 16];
    assert!(
        allocations() > before,
        "the counting allocator does not count"
    );
    drop(v);

    let mut cold_seen = false;
    let mut warm_seen = false;
    for k in 0..300 {
        let y = c * plant.state();
        let before = allocations();
        filter.update(&y).unwrap();
        let step = controller
            .step(&model, filter.estimate(), &x_d, &xdot_d)
            .unwrap();
        let after_control = allocations();
        filter.predict(&model, &step.u, 0.01).unwrap();
        let after_filter = allocations();
        assert_eq!(after_control, before, "control step {k} allocated");
        assert_eq!(
            after_filter, after_control,
            "filter time update {k} allocated"
        );
        match controller.last_solve() {
            Some(info) if info.warm_started => warm_seen = true,
            Some(_) => cold_seen = true,
            None => {}
        }
        plant.step(&step.u, &Vector4::zeros(), 0.01).unwrap();
    }
    // Both solver paths were exercised allocation-free.
    assert!(cold_seen, "no cold solve happened");
    assert!(warm_seen, "no warm-started solve happened");
}

/// A slew `phi = 0.5 sin t` as a previewed setpoint.
struct Slew;

impl SetpointPreview<8> for Slew {
    fn at(&mut self, t: f64) -> Result<(SVector<f64, 8>, SVector<f64, 8>), ControlError> {
        let (x, v, a) = (0.5 * t.sin(), 0.5 * t.cos(), -0.5 * t.sin());
        let x_d = SVector::<f64, 8>::from([x, v, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let xdot_d = SVector::<f64, 8>::from([v, a, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        Ok((x_d, xdot_d))
    }
}

#[test]
fn nmpc_steps_do_not_allocate() {
    let model = TowerCraneParams::default();
    let x0 = SVector::<f64, 8>::from([0.0, 0.1, 1.0, -0.1, 0.1, 0.0, -0.05, 0.0]);
    let x_d = SVector::<f64, 8>::from([0.5, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let xdot_d = SVector::<f64, 8>::zeros();
    let mut plant = Plant::<TowerCrane, 4, 8, 2>::new(model, x0, 5);
    let c = tower_controller_params();
    for mode in [NmpcMode::Rti, NmpcMode::Sqp] {
        let params = NmpcParams {
            q: c.q,
            r: c.r,
            limits: c.limits,
            ts: c.ts,
            mode,
            ..NmpcParams::default()
        };
        let mut controller = NmpcController::<TowerCrane, 4, 8, 2>::new(params).unwrap();
        controller.reset(&SVector::zeros());
        let mut saturated = false;
        for k in 0..100 {
            let x = *plant.state();
            let before = allocations();
            // The first step solves cold (terminal Riccati solve and full SQP), the
            // others warm; a setpoint change at k = 50 recomputes the terminal weight, and
            // from k = 75 the law previews a moving setpoint.
            let t = k as f64 * 0.01;
            let step = if k < 75 {
                let target = if k < 50 { x_d } else { x_d * 0.5 };
                controller.step(&model, &x, &target, &xdot_d).unwrap()
            } else {
                controller.preview(&model, t, &mut Slew).unwrap();
                let (target, rate) = Slew.at(t).unwrap();
                controller.step(&model, &x, &target, &rate).unwrap()
            };
            assert_eq!(allocations(), before, "{mode:?} step {k} allocated");
            saturated |= step.saturated;
            plant.step(&step.u, &Vector4::zeros(), 0.01).unwrap();
        }
        assert!(saturated, "{mode:?}: the limits were never active");
        assert_eq!(controller.nmpc_stats().failures, 0);
        assert!(controller.nmpc_stats().terminal_solves >= 2);
    }
}
