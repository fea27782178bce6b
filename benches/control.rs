//! The control loop's costs along the closed-loop trajectory of tower test 1 (generated model,
//! the study's tuning): `cargo bench --bench control`.
//!
//! Ids (read by tooling): `control/riccati/cold`, `control/riccati/warm` (warm-started from
//! the previous sampling instant's P), `control/filter_step` (measurement + time update),
//! `control/step` (one control period as the closed loop runs it: the filter's measurement
//! update, the controller's step with the filter's input-disturbance estimate, and the
//! filter's time update, with the study's filter including its disturbance estimate) and
//! `control/simulate_test1` (the whole 30 s closed-loop test 1: 3000 periods of plant, filter
//! and controller).
//!
//! The parts of `control/step`, each on the same inputs as in the step:
//! `control/step/filter_update` (the measurement update alone, each followed by an untimed
//! time update so that the covariance evolves as in the loop), `control/step/controller`
//! (linearize + Riccati + gain + reference input), `control/step/linearize` (at the estimate
//! and the previous input) and `control/step/reference_input` (the feedforward input of the
//! setpoint).

/// The measurements, compiled where `model/` has the model `tower`.
#[cfg(model = "tower")]
mod measured {

    use crane::models::Tower as TowerCrane;
    use crane::study::{
        tower_controller_params, tower_disturbance_model, tower_filter_params, tower_study,
        StudyOptions,
    };

    type TowerOptionsFor<M> =
        StudyOptions<<M as crane_runtime::CraneModel<4, 8, 2>>::Params, 8, 2, 4>;

    fn run_test_with<M: crane_runtime::CraneModel<4, 8, 2>>(
        n: usize,
        o: &TowerOptionsFor<M>,
    ) -> Result<crane_runtime::simulate::Trajectory<8, 2>, crane::study::StudyError> {
        tower_study::<M>().run_test::<M>(n, o)
    }
    use crane_runtime::control::{reference_input, Controller, NonlinearHinfController};
    use crane_runtime::estimate::{Estimator, HinfKalmanFilter};
    use crane_runtime::linalg::{hinf_quadratic_term, solve_care, RiccatiWorkspace};
    use crane_runtime::CraneModel;
    use criterion::{black_box, criterion_group, Criterion};
    use nalgebra::{SMatrix, SVector};
    use std::time::{Duration, Instant as Clock};

    type M8 = SMatrix<f64, 8, 8>;
    type Params = <TowerCrane as CraneModel<4, 8, 2>>::Params;

    /// One sampling instant of the recorded run.
    struct Instant {
        x_hat: SVector<f64, 8>,
        x_d: SVector<f64, 8>,
        y: SVector<f64, 4>,
        u: SVector<f64, 2>,
        a: M8,
        s: M8,
    }

    fn recorded_test1() -> Vec<Instant> {
        let traj = run_test_with::<TowerCrane>(1, &TowerOptionsFor::<TowerCrane>::default())
            .expect("test 1 runs");
        let c = tower_controller_params();
        let p = Params::default();
        let mut u_prev = SVector::<f64, 2>::zeros();
        (0..traj.t.len())
            .map(|k| {
                let x_hat = SVector::from(traj.x_hat[k]);
                let x = traj.x[k];
                let lin = TowerCrane::linearize(&p, &x_hat, &u_prev).expect("linearizes");
                let u = SVector::from(traj.u[k]);
                let inst = Instant {
                    x_hat,
                    x_d: SVector::from(traj.x_d[k]),
                    y: SVector::from([x[0], x[2], x[4], x[6]]),
                    u,
                    a: lin.a,
                    s: hinf_quadratic_term(&lin.b, c.r, &c.l, c.rho),
                };
                u_prev = u;
                inst
            })
            .collect()
    }

    fn bench(c: &mut Criterion) {
        let run = recorded_test1();
        let ctrl = tower_controller_params();
        let p = Params::default();
        let mut group = c.benchmark_group("control");

        group.bench_function("riccati/cold", |b| {
            let mut k = 0;
            let mut out = M8::zeros();
            b.iter(|| {
                let i = &run[k % run.len()];
                k += 37; // stride through the run: a different operating point each call
                let mut ws = RiccatiWorkspace::<8>::new();
                black_box(solve_care(
                    &i.a,
                    &i.s,
                    &ctrl.q,
                    &ctrl.riccati,
                    &mut ws,
                    &mut out,
                ))
            })
        });

        group.bench_function("riccati/warm", |b| {
            let mut k = 0;
            let mut out = M8::zeros();
            let mut ws = RiccatiWorkspace::<8>::new();
            b.iter(|| {
                let i = &run[k % run.len()];
                k += 1; // consecutive instants: warm start from the previous P
                if k % run.len() == 1 {
                    ws.reset();
                }
                black_box(solve_care(
                    &i.a,
                    &i.s,
                    &ctrl.q,
                    &ctrl.riccati,
                    &mut ws,
                    &mut out,
                ))
            })
        });

        // The study's filter: its settings and its input-disturbance estimate.
        let study_filter = |x0| {
            let f = HinfKalmanFilter::<TowerCrane, 4, 8, 2, 4>::new(tower_filter_params(), x0)
                .expect("filter");
            match tower_disturbance_model() {
                Some(d) => f.with_input_disturbance(d).expect("disturbance model"),
                None => f,
            }
        };

        group.bench_function("filter_step", |b| {
            let mut filter = study_filter(run[0].x_hat);
            let mut k = 0;
            b.iter(|| {
                let i = &run[k % run.len()];
                k += 1;
                let upd = filter.update(black_box(&i.y));
                let pred = filter.predict(&p, &i.u, ctrl.ts);
                black_box((upd.is_ok(), pred.is_ok()))
            })
        });

        group.bench_function("step", |b| {
            let mut filter = study_filter(run[0].x_hat);
            let mut controller = NonlinearHinfController::<TowerCrane, 4, 8, 2>::new(ctrl.clone())
                .expect("controller");
            let zero = SVector::<f64, 8>::zeros();
            let mut k = 0;
            b.iter(|| {
                let i = &run[k % run.len()];
                k += 1;
                if k % run.len() == 1 {
                    filter.reset(i.x_hat);
                }
                let upd = filter.update(black_box(&i.y)).is_ok();
                if let Some(d) = Estimator::input_disturbance(&filter) {
                    Controller::set_input_disturbance(&mut controller, d);
                }
                // The recorded estimate keeps the controller on the run's trajectory.
                let u = controller.step(&p, &i.x_hat, &i.x_d, &zero).map(|s| s.u);
                let pred = filter.predict(&p, &i.u, ctrl.ts).is_ok();
                black_box((upd, u, pred))
            })
        });

        // The parts of `control/step`, each on the same inputs as the step.
        group.bench_function("step/filter_update", |b| {
            let mut filter = study_filter(run[0].x_hat);
            let mut k = 0;
            b.iter_custom(|iters| {
                let mut timed = Duration::ZERO;
                for _ in 0..iters {
                    let i = &run[k % run.len()];
                    k += 1;
                    let start = Clock::now();
                    black_box(filter.update(black_box(&i.y)).is_ok());
                    timed += start.elapsed();
                    // Untimed: the covariance evolves as in the loop.
                    let _ = filter.predict(&p, &i.u, ctrl.ts);
                }
                timed
            })
        });

        group.bench_function("step/controller", |b| {
            let mut controller = NonlinearHinfController::<TowerCrane, 4, 8, 2>::new(ctrl.clone())
                .expect("controller");
            let zero = SVector::<f64, 8>::zeros();
            let mut k = 0;
            b.iter(|| {
                let i = &run[k % run.len()];
                k += 1;
                black_box(controller.step(&p, &i.x_hat, &i.x_d, &zero).map(|s| s.u))
            })
        });

        group.bench_function("step/linearize", |b| {
            let mut k = 0;
            b.iter(|| {
                let i = &run[k % run.len()];
                let u_prev = run[(k + run.len() - 1) % run.len()].u;
                k += 1;
                black_box(TowerCrane::linearize(&p, black_box(&i.x_hat), &u_prev))
            })
        });

        group.bench_function("step/reference_input", |b| {
            let zero = SVector::<f64, 8>::zeros();
            let mut k = 0;
            b.iter(|| {
                let i = &run[k % run.len()];
                k += 1;
                black_box(reference_input::<TowerCrane, 4, 8, 2>(
                    &p,
                    black_box(&i.x_d),
                    &zero,
                ))
            })
        });

        group.sample_size(20);
        group.bench_function("simulate_test1", |b| {
            let opts = TowerOptionsFor::<TowerCrane>::default();
            b.iter(|| black_box(run_test_with::<TowerCrane>(1, &opts).map(|t| t.t.len())))
        });
        group.finish();
    }

    criterion_group!(benches, bench);
}

#[cfg(model = "tower")]
criterion::criterion_main!(measured::benches);

#[cfg(not(model = "tower"))]
fn main() {
    eprintln!("model/ has no model with the key `tower`: there is nothing to measure.");
}
