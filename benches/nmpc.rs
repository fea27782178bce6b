//! The NMPC's cost per sampling period on the generated tower crane with the study's weights
//! and limits (horizon 2.5 s, 25 intervals): `cargo bench --bench nmpc`.
//!
//! Ids: `nmpc/rti_step` (one control period of the real-time iteration: shift, 25 RK4 steps
//! with sensitivities, one QP by the Riccati interior-point method), timed along the closed
//! loop of test 1 (exact state feedback, the plant advanced untimed between calls);
//! `nmpc/qp_riccati` and `nmpc/qp_clarabel` (one QP of that loop, at a saturated instant,
//! by each solver); `nmpc/sqp_cold` (the whole problem of test 1's start solved to
//! convergence from a cold start, as `crane ocp` does).

#[cfg(model = "tower")]
mod measured {
    use crane::models::Tower;
    use crane::study::tower_controller_params;
    use crane_runtime::control::nmpc::qp::clarabel::ClarabelQp;
    use crane_runtime::control::nmpc::qp::riccati::RiccatiIpm;
    use crane_runtime::control::nmpc::{
        NmpcController, NmpcMode, NmpcParams, OcpProblem, OcpSolver, QpSolution, QpSolver,
    };
    use crane_runtime::control::Controller;
    use crane_runtime::integrate::rk4_period;
    use criterion::{black_box, criterion_group, Criterion};
    use nalgebra::SVector;
    use std::time::{Duration, Instant};

    type X = SVector<f64, 8>;

    fn params(mode: NmpcMode) -> NmpcParams<8, 2> {
        let c = tower_controller_params();
        NmpcParams {
            q: c.q,
            r: c.r,
            limits: c.limits,
            ts: c.ts,
            mode,
            ..NmpcParams::default()
        }
    }

    fn bench(c: &mut Criterion) {
        let p = Default::default();
        let x_start = X::from([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let x_d = X::from([0.5, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let zero = X::zeros();
        let mut group = c.benchmark_group("nmpc");
        group.bench_function("rti_step", |b| {
            let mut ctrl = NmpcController::<Tower, 4, 8, 2>::new(params(NmpcMode::Rti)).unwrap();
            let mut x = x_start;
            let mut k = 0usize;
            ctrl.reset(&SVector::zeros());
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    if k.is_multiple_of(1000) {
                        // Back to the start of the manoeuvre (untimed cold step).
                        x = x_start;
                        ctrl.reset(&SVector::zeros());
                        let s = ctrl.step(&p, &x, &x_d, &zero).unwrap();
                        x = rk4_period::<Tower, 4, 8, 2>(&p, &x, &s.u, &SVector::zeros(), 0.01, 2)
                            .unwrap();
                    }
                    k += 1;
                    let t = Instant::now();
                    let s = black_box(ctrl.step(&p, black_box(&x), &x_d, &zero).unwrap());
                    total += t.elapsed();
                    x = rk4_period::<Tower, 4, 8, 2>(&p, &x, &s.u, &SVector::zeros(), 0.01, 2)
                        .unwrap();
                }
                total
            })
        });
        // A QP of the loop at a saturated instant: two SQP iterations into test 1's start.
        let prob = OcpProblem {
            x0: x_start,
            x_d,
            u_d: SVector::zeros(),
            d: SVector::zeros(),
        };
        let mut solver = OcpSolver::<Tower, 4, 8, 2>::new(params(NmpcMode::Sqp)).unwrap();
        solver.update_terminal(&p, &prob).unwrap();
        solver.initialize(&p, &prob).unwrap();
        solver.solve(&p, &prob, 2).unwrap();
        solver.kkt_residual(&p, &prob).unwrap();
        let qp = solver.qp().clone();
        let qp_params = params(NmpcMode::Sqp).qp;
        group.bench_function("qp_riccati", |b| {
            let mut ipm = RiccatiIpm::<8, 2>::new(qp.intervals());
            let mut sol = QpSolution::new(qp.intervals());
            b.iter(|| black_box(ipm.solve(black_box(&qp), &qp_params, &mut sol).unwrap()))
        });
        group.bench_function("qp_clarabel", |b| {
            let mut sol = QpSolution::new(qp.intervals());
            b.iter(|| {
                black_box(
                    ClarabelQp
                        .solve(black_box(&qp), &qp_params, &mut sol)
                        .unwrap(),
                )
            })
        });
        group.sample_size(20);
        group.bench_function("sqp_cold", |b| {
            let mut solver = OcpSolver::<Tower, 4, 8, 2>::new(params(NmpcMode::Sqp)).unwrap();
            b.iter(|| {
                solver.reset();
                black_box(solver.solve_cold(&p, &prob).unwrap())
            })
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
