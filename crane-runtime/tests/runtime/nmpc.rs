//! The NMPC against independent references: central finite differences of the RK4 step, the
//! `clarabel` solver on the same QPs, a finite-horizon discrete LQR written out here, and the
//! first-order optimality conditions of the NLP. On the hand-written tower crane.

use crane_runtime::control::nmpc::shooting::rk4_with_sensitivities;
#[cfg(feature = "clarabel")]
use crane_runtime::control::nmpc::{
    coordinate_ranges, qp::riccati::RiccatiIpm, OcpQp, QpParams, QpSolution, QpSolver,
};
use crane_runtime::control::nmpc::{NmpcMode, NmpcParams, OcpProblem, OcpSolver, QpSolverKind};
use crane_runtime::control::{equilibrium_input, Controller, NmpcController};
use crane_runtime::integrate::rk4_step;
use crane_runtime::random::Xoshiro256StarStar;
use crane_testkit::handwritten::{TowerCrane, TowerCraneParams};
use nalgebra::{SMatrix, SVector};

type X = SVector<f64, 8>;
type U = SVector<f64, 2>;

/// The tower study's weights and lab limits.
fn tower_params(mode: NmpcMode) -> NmpcParams<8, 2> {
    NmpcParams {
        q: SMatrix::from_diagonal(&X::from([20.0, 2.0, 20.0, 2.0, 40.0, 5.0, 40.0, 5.0])),
        r: 0.02,
        limits: Some([(-10.0, 10.0), (-10.0, 10.0)]),
        mode,
        ..NmpcParams::default()
    }
}

fn uniform(rng: &mut Xoshiro256StarStar, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.uniform_open()
}

#[test]
fn rk4_sensitivities_match_central_differences() {
    let p = TowerCraneParams::default();
    let mut rng = Xoshiro256StarStar::seed_from_u64(3);
    let h = 0.1;
    let mut worst: f64 = 0.0;
    for _ in 0..20 {
        let x = X::from_fn(|i, _| {
            if i % 2 == 0 {
                uniform(&mut rng, -0.6, 0.6) + if i == 2 { 1.2 } else { 0.0 }
            } else {
                uniform(&mut rng, -0.5, 0.5)
            }
        });
        let u = U::from_fn(|_, _| uniform(&mut rng, -8.0, 8.0));
        let st = rk4_with_sensitivities::<TowerCrane, 4, 8, 2>(&p, &x, &u, h).unwrap();
        // The independent integrator of the closed loop.
        let f =
            |x: &X, u: &U| rk4_step::<TowerCrane, 4, 8, 2>(&p, x, u, &SVector::zeros(), h).unwrap();
        assert!((st.next - f(&x, &u)).amax() < 1e-13);
        let e = 1e-6;
        for j in 0..8 {
            let mut dx = X::zeros();
            dx[j] = e;
            let col = (f(&(x + dx), &u) - f(&(x - dx), &u)) / (2.0 * e);
            worst = worst.max((col - st.a.column(j)).amax() / (1.0 + col.amax()));
        }
        for j in 0..2 {
            let mut du = U::zeros();
            du[j] = e;
            let col = (f(&x, &(u + du)) - f(&x, &(u - du))) / (2.0 * e);
            worst = worst.max((col - st.b.column(j)).amax() / (1.0 + col.amax()));
        }
    }
    // Central differences with e = 1e-6 are good to ~1e-9; a wrong chain-rule term is O(h).
    assert!(worst < 1e-8, "worst relative error {worst:e}");
}

#[cfg(feature = "clarabel")]
/// A random convex LQ problem with box bounds on `u` and soft bounds on some states.
fn random_qp(rng: &mut Xoshiro256StarStar, n: usize) -> OcpQp<4, 2> {
    let mut qp = OcpQp::<4, 2>::new(n);
    qp.x0 = SVector::from_fn(|_, _| uniform(rng, -1.0, 1.0));
    for k in 0..n {
        qp.a[k] =
            SMatrix::<f64, 4, 4>::identity() + SMatrix::from_fn(|_, _| uniform(rng, -0.3, 0.3));
        qp.b[k] = SMatrix::from_fn(|_, _| uniform(rng, -1.0, 1.0));
        qp.c[k] = SVector::from_fn(|_, _| uniform(rng, -0.1, 0.1));
        let m = SMatrix::<f64, 2, 2>::from_fn(|_, _| uniform(rng, -1.0, 1.0));
        qp.r[k] = m * m.transpose() + SMatrix::identity() * 0.1;
        qp.rv[k] = SVector::from_fn(|_, _| uniform(rng, -1.0, 1.0));
        for i in 0..2 {
            qp.u_lo[k][i] = uniform(rng, -0.6, -0.1);
            qp.u_hi[k][i] = if i == 1 && k % 3 == 0 {
                f64::INFINITY
            } else {
                uniform(rng, 0.1, 0.6)
            };
        }
    }
    for k in 0..=n {
        let m = SMatrix::<f64, 4, 4>::from_fn(|_, _| uniform(rng, -1.0, 1.0));
        qp.q[k] = m * m.transpose() + SMatrix::identity() * 0.01;
        qp.qv[k] = SVector::from_fn(|_, _| uniform(rng, -1.0, 1.0));
        if k >= 1 {
            qp.x_lo[k][0] = uniform(rng, -0.5, 0.0);
            qp.x_hi[k][0] = uniform(rng, 0.0, 0.5);
            qp.x_hi[k][2] = uniform(rng, -0.2, 0.3);
        }
    }
    qp.soft_l1 = 0.5;
    qp.soft_l2 = 2.0;
    qp
}

#[cfg(feature = "clarabel")]
fn solution_distance<const NX: usize, const NU: usize>(
    a: &QpSolution<NX, NU>,
    b: &QpSolution<NX, NU>,
) -> (f64, f64) {
    let mut primal: f64 = 0.0;
    let mut dual: f64 = 0.0;
    for k in 0..a.u.len() {
        primal = primal.max((a.u[k] - b.u[k]).amax());
        primal = primal.max((a.x[k + 1] - b.x[k + 1]).amax());
        primal = primal.max((a.s_lo[k + 1] - b.s_lo[k + 1]).amax());
        primal = primal.max((a.s_hi[k + 1] - b.s_hi[k + 1]).amax());
        dual = dual.max((a.pi[k] - b.pi[k]).amax());
        dual = dual.max((a.lam_u_lo[k] - b.lam_u_lo[k]).amax());
        dual = dual.max((a.lam_u_hi[k] - b.lam_u_hi[k]).amax());
        dual = dual.max((a.lam_x_hi[k + 1] - b.lam_x_hi[k + 1]).amax());
    }
    (primal, dual)
}

#[cfg(feature = "clarabel")]
#[test]
fn riccati_qp_equals_clarabel_on_random_box_constrained_lq_problems() {
    let mut rng = Xoshiro256StarStar::seed_from_u64(11);
    let params = QpParams::default();
    let mut active_seen = 0;
    let mut soft_seen = 0;
    for trial in 0..20 {
        let n = 3 + trial % 10;
        let qp = random_qp(&mut rng, n);
        let mut ours = QpSolution::new(n);
        let info = RiccatiIpm::<4, 2>::new(n)
            .solve(&qp, &params, &mut ours)
            .unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        let mut theirs = QpSolution::new(n);
        crane_runtime::control::nmpc::qp::clarabel::ClarabelQp
            .solve(&qp, &params, &mut theirs)
            .unwrap_or_else(|e| panic!("trial {trial}: clarabel: {e}"));
        let (primal, dual) = solution_distance(&ours, &theirs);
        assert!(
            primal < 1e-6 && dual < 1e-6,
            "trial {trial}: primal {primal:e}, dual {dual:e}"
        );
        assert!(info.residual < 1e-9, "trial {trial}: {info:?}");
        let obj = (qp.objective(&ours) - qp.objective(&theirs)).abs();
        assert!(
            obj < 1e-7 * (1.0 + qp.objective(&theirs).abs()),
            "trial {trial}: {obj:e}"
        );
        active_seen += ours
            .lam_u_lo
            .iter()
            .chain(&ours.lam_u_hi)
            .filter(|l| l.amax() > 1e-3)
            .count();
        soft_seen += ours.s_hi.iter().filter(|s| s.amax() > 1e-3).count();
    }
    // The problems do exercise the bounds and the slacks.
    assert!(
        active_seen > 20 && soft_seen > 5,
        "{active_seen} {soft_seen}"
    );
}

#[cfg(feature = "clarabel")]
#[test]
fn riccati_qp_equals_clarabel_on_crane_qps() {
    let p = TowerCraneParams::default();
    for (x0, soft) in [
        // A large slew: the slew torque saturates.
        (X::from([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]), false),
        // A swinging start near the trolley's range, with the ranges as soft bounds.
        (X::from([0.3, 0.2, 2.9, 0.4, 0.4, 0.0, -0.3, 0.5]), true),
    ] {
        let mut params = tower_params(NmpcMode::Sqp);
        if soft {
            params.soft = Some(coordinate_ranges::<TowerCrane, 4, 8, 2>(10.0, 100.0));
        }
        let x_d = X::from([1.5, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let prob = OcpProblem {
            x0,
            x_d,
            u_d: equilibrium_input::<TowerCrane, 4, 8, 2>(&p, &x_d).unwrap(),
            d: U::zeros(),
        };
        let mut solver = OcpSolver::<TowerCrane, 4, 8, 2>::new(params.clone()).unwrap();
        solver.update_terminal(&p, &prob).unwrap();
        solver.initialize(&p, &prob).unwrap();
        // Two SQP iterations in, then the QP at that point.
        solver.solve(&p, &prob, 2).unwrap();
        solver.kkt_residual(&p, &prob).unwrap();
        let qp = solver.qp().clone();
        let n = qp.intervals();
        let mut ours = QpSolution::new(n);
        RiccatiIpm::<8, 2>::new(n)
            .solve(&qp, &params.qp, &mut ours)
            .unwrap();
        let mut theirs = QpSolution::new(n);
        crane_runtime::control::nmpc::qp::clarabel::ClarabelQp
            .solve(&qp, &params.qp, &mut theirs)
            .unwrap();
        let (primal, dual) = solution_distance(&ours, &theirs);
        let scale = 1.0 + ours.pi.iter().map(|v| v.amax()).fold(0.0, f64::max);
        assert!(
            primal < 1e-6 && dual < 1e-6 * scale,
            "soft {soft}: primal {primal:e}, dual {dual:e}"
        );
        let active = ours
            .lam_u_lo
            .iter()
            .chain(&ours.lam_u_hi)
            .filter(|l| l.amax() > 1e-4)
            .count();
        assert!(active > 0, "no active input bound");
    }
}

#[test]
fn sqp_converges_to_a_kkt_point_with_and_without_active_bounds() {
    let p = TowerCraneParams::default();
    let x_d = X::from([0.5, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let u_d = equilibrium_input::<TowerCrane, 4, 8, 2>(&p, &x_d).unwrap();
    for (x0, expect_active) in [
        // Far from the setpoint: the limits are active.
        (X::from([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]), true),
        (X::from([-1.0, 0.0, 2.5, 0.0, 0.3, 0.0, -0.2, 0.0]), true),
        // Close by: no bound is active.
        (
            x_d + X::from([0.01, 0.0, -0.01, 0.0, 0.005, 0.0, 0.0, 0.0]),
            false,
        ),
    ] {
        let prob = OcpProblem {
            x0,
            x_d,
            u_d,
            d: U::zeros(),
        };
        let params = tower_params(NmpcMode::Sqp);
        let tol = params.tolerance;
        let mut solver = OcpSolver::<TowerCrane, 4, 8, 2>::new(params).unwrap();
        let info = solver.solve_cold(&p, &prob).unwrap();
        assert!(info.converged, "{x0:?}: {info:?}");
        assert!(info.kkt.max() <= tol, "{info:?}");
        let saturated = solver
            .inputs()
            .iter()
            .any(|u| u.iter().any(|v| (v.abs() - 10.0).abs() < 1e-6));
        assert_eq!(saturated, expect_active, "{x0:?}");
        // Feasible: the dynamics hold along the returned trajectory.
        let x = solver.states();
        for k in 0..solver.inputs().len() {
            let next = rk4_step::<TowerCrane, 4, 8, 2>(
                &p,
                &x[k],
                &solver.inputs()[k],
                &SVector::zeros(),
                0.1,
            )
            .unwrap();
            assert!((next - x[k + 1]).amax() < 1e-8);
        }
        println!(
            "x0 {:?}: iterations {}, KKT {:e}, cost {}",
            x0.as_slice(),
            info.iterations,
            info.kkt.max(),
            info.cost
        );
    }
}

/// `(|u_nmpc - u_lqr|, |u_lqr - u_d|)` for the deviation `scale * e` from the setpoint.
fn lqr_gap(scale: f64) -> (f64, f64) {
    let p = TowerCraneParams::default();
    let x_d = X::from([0.5, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let u_d = equilibrium_input::<TowerCrane, 4, 8, 2>(&p, &x_d).unwrap();
    let inf = (f64::NEG_INFINITY, f64::INFINITY);
    let params = NmpcParams {
        limits: Some([inf, inf]),
        tolerance: 1e-12,
        ..tower_params(NmpcMode::Sqp)
    };
    let (h, n) = (params.interval(), params.intervals);
    let e0 = X::from([1.0, -2.0, 1.5, 1.0, -1.0, 2.0, 1.0, -1.0]) * scale;
    let prob = OcpProblem {
        x0: x_d + e0,
        x_d,
        u_d,
        d: U::zeros(),
    };
    let mut solver = OcpSolver::<TowerCrane, 4, 8, 2>::new(params.clone()).unwrap();
    let info = solver.solve_cold(&p, &prob).unwrap();
    assert!(info.converged, "{info:?}");
    // A_d, B_d by central differences of the closed loop's RK4 step at (x_d, u_d).
    let f = |x: &X, u: &U| rk4_step::<TowerCrane, 4, 8, 2>(&p, x, u, &SVector::zeros(), h).unwrap();
    let eps = 1e-6;
    let ad = SMatrix::<f64, 8, 8>::from_fn(|i, j| {
        let mut d = X::zeros();
        d[j] = eps;
        (f(&(x_d + d), &u_d)[i] - f(&(x_d - d), &u_d)[i]) / (2.0 * eps)
    });
    let bd = SMatrix::<f64, 8, 2>::from_fn(|i, j| {
        let mut d = U::zeros();
        d[j] = eps;
        (f(&x_d, &(u_d + d))[i] - f(&x_d, &(u_d - d))[i]) / (2.0 * eps)
    });
    // Backward Riccati recursion of sum h (e'Qe + r v'v) + e_N' P_f e_N.
    let mut pk = *solver.terminal_weight();
    let mut k0 = SMatrix::<f64, 2, 8>::zeros();
    for _ in 0..n {
        let re = SMatrix::<f64, 2, 2>::identity() * (h * params.r) + bd.transpose() * pk * bd;
        let k = re.try_inverse().unwrap() * bd.transpose() * pk * ad;
        pk = params.q * h + ad.transpose() * pk * (ad - bd * k);
        pk = (pk + pk.transpose()) * 0.5;
        k0 = k;
    }
    let u_lqr = u_d - k0 * e0;
    let u_nmpc = solver.inputs()[0];
    ((u_nmpc - u_lqr).amax(), (u_lqr - u_d).amax())
}

#[test]
fn near_the_setpoint_the_first_input_is_the_discrete_lqr_input() {
    // The gap is the nonlinearity: relative to the input it shrinks like the deviation.
    let (gap3, size3) = lqr_gap(1e-3);
    let (gap5, size5) = lqr_gap(1e-5);
    println!("deviation 1e-3: gap {gap3:e} of {size3:e}; 1e-5: gap {gap5:e} of {size5:e}");
    assert!(gap3 < 2e-3 * size3, "{gap3:e} vs {size3:e}");
    assert!(gap5 < 2e-5 * size5, "{gap5:e} vs {size5:e}");
}

#[test]
fn closed_loop_rti_settles_on_the_handwritten_tower_crane() {
    let p = TowerCraneParams::default();
    let x_d = X::from([0.5, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut x = X::from([0.0, 0.0, 1.0, 0.0, 0.1, 0.0, -0.1, 0.0]);
    let mut c = NmpcController::<TowerCrane, 4, 8, 2>::new(tower_params(NmpcMode::Rti)).unwrap();
    c.reset(&U::zeros());
    let mut settled_at = None;
    for k in 0..1500 {
        let step = c.step(&p, &x, &x_d, &X::zeros()).unwrap();
        assert!(step.u.iter().all(|v| v.abs() <= 10.0));
        x = crane_runtime::integrate::rk4_period::<TowerCrane, 4, 8, 2>(
            &p,
            &x,
            &step.u,
            &SVector::zeros(),
            0.01,
            2,
        )
        .unwrap();
        let err = (x - x_d).amax();
        if err < 1e-3 {
            settled_at.get_or_insert(k);
        } else {
            settled_at = None;
        }
    }
    let s = c.nmpc_stats();
    println!("settled at step {settled_at:?}; {s:?}");
    assert!(settled_at.is_some(), "{:?}", (x - x_d).as_slice());
    assert_eq!(s.failures, 0);
}

#[test]
fn invalid_settings_are_refused() {
    let bad = [
        NmpcParams {
            intervals: 0,
            ..tower_params(NmpcMode::Rti)
        },
        NmpcParams {
            horizon: f64::NAN,
            ..tower_params(NmpcMode::Rti)
        },
        NmpcParams {
            horizon: -1.0,
            ..tower_params(NmpcMode::Rti)
        },
        NmpcParams {
            r: 0.0,
            ..tower_params(NmpcMode::Rti)
        },
        NmpcParams {
            tolerance: 0.0,
            ..tower_params(NmpcMode::Rti)
        },
        NmpcParams {
            max_iterations: 0,
            ..tower_params(NmpcMode::Rti)
        },
        NmpcParams {
            limits: Some([(1.0, -1.0), (-1.0, 1.0)]),
            ..tower_params(NmpcMode::Rti)
        },
        NmpcParams {
            q: -SMatrix::identity(),
            ..tower_params(NmpcMode::Rti)
        },
    ];
    for params in bad {
        assert!(
            OcpSolver::<TowerCrane, 4, 8, 2>::new(params.clone()).is_err(),
            "{params:?}"
        );
    }
    assert_eq!(
        QpSolverKind::Clarabel.available(),
        cfg!(feature = "clarabel")
    );
}

#[cfg(feature = "clarabel")]
/// The tower study's NMPC from the hard test `limits` (a 3 rad slew with the trolley at
/// 2.5 m): the SQP iterated with clarabel, so that the QPs do not depend on our solver.
fn saturated_slew_solver(
    qp_solver: QpSolverKind,
) -> (OcpSolver<TowerCrane, 4, 8, 2>, OcpProblem<8, 2>) {
    let p = TowerCraneParams::default();
    let x_d = X::from([3.0, 0.0, 2.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let prob = OcpProblem {
        x0: X::from([0.0, 0.0, 2.5, 0.0, 0.0, 0.0, 0.0, 0.0]),
        x_d,
        u_d: equilibrium_input::<TowerCrane, 4, 8, 2>(&p, &x_d).unwrap(),
        d: U::zeros(),
    };
    let params = NmpcParams {
        qp_solver,
        ..tower_params(NmpcMode::Sqp)
    };
    let mut solver = OcpSolver::<TowerCrane, 4, 8, 2>::new(params).unwrap();
    solver.update_terminal(&p, &prob).unwrap();
    solver.initialize(&p, &prob).unwrap();
    (solver, prob)
}

#[cfg(feature = "clarabel")]
#[test]
fn riccati_qp_equals_clarabel_on_the_saturated_slew() {
    // The QPs of the first SQP iterations of the 3 rad slew: the slew torque saturated over
    // (nearly) the whole horizon, a bang-bang switch of the trolley force in between, and an
    // input weight small next to the state weights. Our solver used to stall on the second
    // (Mehrotra's corrector cycling, KKT 3e-2 after 100 iterations) and to call the sixth
    // not convex (a badly scaled Cholesky pivot).
    let p = TowerCraneParams::default();
    let (mut solver, prob) = saturated_slew_solver(QpSolverKind::Clarabel);
    let qp_params = QpParams::default();
    for it in 0..8 {
        solver.kkt_residual(&p, &prob).unwrap();
        let qp = solver.qp().clone();
        let n = qp.intervals();
        let mut ours = QpSolution::new(n);
        let info = RiccatiIpm::<8, 2>::new(n)
            .solve(&qp, &qp_params, &mut ours)
            .unwrap_or_else(|e| panic!("QP of SQP iteration {it}: {e}"));
        let mut theirs = QpSolution::new(n);
        crane_runtime::control::nmpc::qp::clarabel::ClarabelQp
            .solve(&qp, &qp_params, &mut theirs)
            .unwrap();
        let kkt = qp.kkt_residual(&ours).max();
        assert!(kkt < 1e-9, "iteration {it}: our KKT residual {kkt:e}");
        assert!(info.iterations <= 30, "iteration {it}: {info:?}");
        let (primal, dual) = solution_distance(&ours, &theirs);
        let scale = 1.0 + ours.pi.iter().map(|v| v.amax()).fold(0.0, f64::max);
        assert!(
            primal < 1e-5 && dual < 1e-5 * scale,
            "iteration {it}: primal {primal:e}, dual {dual:e}"
        );
        let (jo, jt) = (qp.objective(&ours), qp.objective(&theirs));
        assert!(
            (jo - jt).abs() < 1e-8 * (1.0 + jt.abs()),
            "iteration {it}: {jo} vs {jt}"
        );
        // Saturated: an input bound active at most stages.
        let active = (0..n)
            .filter(|&k| ours.lam_u_lo[k].amax().max(ours.lam_u_hi[k].amax()) > 1e-4)
            .count();
        assert!(
            active >= n / 2,
            "iteration {it}: {active} of {n} stages at a bound"
        );
        solver.iterate(&p, &prob).unwrap();
    }
}

#[cfg(feature = "clarabel")]
#[test]
fn full_sqp_on_the_saturated_slew_agrees_with_clarabel() {
    // The whole problem to convergence (what `crane ocp` does) with each QP solver.
    let p = TowerCraneParams::default();
    let mut costs = [0.0; 2];
    for (j, kind) in [QpSolverKind::Riccati, QpSolverKind::Clarabel]
        .into_iter()
        .enumerate()
    {
        let (mut solver, prob) = saturated_slew_solver(kind);
        let info = solver.solve(&p, &prob, 100).unwrap();
        assert!(info.converged, "{kind:?}: {info:?}");
        assert!(info.kkt.max() <= 1e-8, "{kind:?}: {info:?}");
        // The slew torque at its upper limit at the start of the horizon.
        assert!((solver.inputs()[0][0] - 10.0).abs() < 1e-6, "{kind:?}");
        costs[j] = info.cost;
    }
    assert!(
        (costs[0] - costs[1]).abs() < 1e-7 * costs[1],
        "riccati {} clarabel {}",
        costs[0],
        costs[1]
    );
}

#[test]
fn closed_loop_rti_settles_on_the_saturated_slew() {
    // The hard test `limits` without noise or filter: a slew of 3 rad at the torque limit
    // with the trolley far out. Every period's QP must solve (a failed one leaves the
    // previous plan in force) and the crane must settle.
    let p = TowerCraneParams::default();
    let x_d = X::from([3.0, 0.0, 2.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut x = X::from([0.0, 0.0, 2.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut c = NmpcController::<TowerCrane, 4, 8, 2>::new(tower_params(NmpcMode::Rti)).unwrap();
    c.reset(&U::zeros());
    let mut settled_at = None;
    for k in 0..2000 {
        let step = c.step(&p, &x, &x_d, &X::zeros()).unwrap();
        assert!(step.u.iter().all(|v| v.abs() <= 10.0));
        x = crane_runtime::integrate::rk4_period::<TowerCrane, 4, 8, 2>(
            &p,
            &x,
            &step.u,
            &SVector::zeros(),
            0.01,
            2,
        )
        .unwrap();
        if (x - x_d).amax() < 1e-3 {
            settled_at.get_or_insert(k);
        } else {
            settled_at = None;
        }
    }
    let s = c.nmpc_stats();
    println!("settled at step {settled_at:?}; {s:?}");
    assert_eq!(s.failures, 0, "{:?}", s.last_error);
    assert!(settled_at.is_some(), "{:?}", (x - x_d).as_slice());
}

/// `u_d - (1/r) B(x_d)' P (x - x_d)` clipped to the lab limits, with `P` checked against the
/// continuous-time Riccati equation at the setpoint (residual relative to `|Q|`).
fn terminal_lqr_input(
    p: &TowerCraneParams,
    params: &NmpcParams<8, 2>,
    pf: &SMatrix<f64, 8, 8>,
    x: &X,
    x_d: &X,
) -> U {
    use crane_runtime::CraneModel;
    let u_d = equilibrium_input::<TowerCrane, 4, 8, 2>(p, x_d).unwrap();
    let lin = TowerCrane::linearize(p, x_d, &u_d).unwrap();
    let care = lin.a.transpose() * pf + pf * lin.a + params.q
        - pf * lin.b * lin.b.transpose() * pf / params.r;
    assert!(
        care.amax() <= 1e-6 * params.q.amax(),
        "CARE residual {care}"
    );
    let u = u_d - lin.b.transpose() * pf * (x - x_d) / params.r;
    U::from([u[0].clamp(-10.0, 10.0), u[1].clamp(-10.0, 10.0)])
}

#[test]
fn with_every_qp_failing_the_terminal_lqr_steers_the_crane_then_the_law_gives_up() {
    use crane_runtime::control::{ControlError, StepStatus};
    let p = TowerCraneParams::default();
    let x_d = X::from([0.5, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut params = tower_params(NmpcMode::Rti);
    // One interior-point iteration never reaches the tolerance: every solve fails.
    params.qp.max_iterations = 1;
    params.max_consecutive_failures = 1_000_000;
    let mut c = NmpcController::<TowerCrane, 4, 8, 2>::new(params.clone()).unwrap();
    c.reset(&U::zeros());
    let mut x = X::from([0.0, 0.0, 1.0, 0.0, 0.1, 0.0, -0.1, 0.0]);
    let steps = 1500;
    for _ in 0..steps {
        let step = c.step(&p, &x, &x_d, &X::zeros()).unwrap();
        assert_eq!(step.status, StepStatus::Kept);
        let expected = terminal_lqr_input(&p, &params, c.solver().terminal_weight(), &x, &x_d);
        assert!((step.u - expected).amax() <= 1e-9, "{step:?} vs {expected}");
        x = crane_runtime::integrate::rk4_period::<TowerCrane, 4, 8, 2>(
            &p,
            &x,
            &step.u,
            &SVector::zeros(),
            0.01,
            2,
        )
        .unwrap();
    }
    let s = c.nmpc_stats();
    assert_eq!(
        (s.failures, s.lqr_fallbacks, s.kept_plans),
        (steps, steps, 0)
    );
    assert_eq!(s.max_consecutive_failures, steps);
    assert!((x - x_d).amax() < 1e-3, "{:?}", (x - x_d).as_slice());

    // With a bound on the failures in a row the law fails loudly at the bound.
    params.max_consecutive_failures = 50;
    let mut c = NmpcController::<TowerCrane, 4, 8, 2>::new(params).unwrap();
    c.reset(&U::zeros());
    let x0 = X::from([0.0, 0.0, 1.0, 0.0, 0.1, 0.0, -0.1, 0.0]);
    for k in 1..=50 {
        let r = c.step(&p, &x0, &x_d, &X::zeros());
        if k < 50 {
            assert_eq!(r.unwrap().status, StepStatus::Kept);
        } else {
            assert!(matches!(r, Err(ControlError::Failed { .. })), "{r:?}");
        }
    }
}

#[test]
fn a_failed_step_keeps_the_last_plan_for_a_horizon_then_takes_the_terminal_lqr() {
    use crane_runtime::control::StepStatus;
    let p = TowerCraneParams::default();
    let x_d = X::from([0.5, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut params = tower_params(NmpcMode::Rti);
    params.max_consecutive_failures = 1000;
    let (ts, h, periods) = (params.ts, params.interval(), params.plan_periods());
    assert_eq!(periods, 250);
    let mut c = NmpcController::<TowerCrane, 4, 8, 2>::new(params.clone()).unwrap();
    c.reset(&U::zeros());
    let x = X::from([0.0, 0.0, 1.0, 0.0, 0.1, 0.0, -0.1, 0.0]);
    let step = c.step(&p, &x, &x_d, &X::zeros()).unwrap();
    assert_eq!(step.status, StepStatus::Computed);
    let plan: Vec<U> = c.solver().inputs().to_vec();
    // A swing rate no RK4 step survives: every prediction from it overflows.
    let poisoned = X::from([0.0, 0.0, 1.0, 0.0, 0.1, 1e200, -0.1, 1e200]);
    for k in 1..=periods {
        let step = c.step(&p, &poisoned, &x_d, &X::zeros()).unwrap();
        assert_eq!(step.status, StepStatus::Kept);
        let j = ((k as f64 * ts / h) as usize).min(plan.len() - 1);
        assert_eq!(step.u_unclipped, plan[j], "period {k}");
    }
    let s = *c.nmpc_stats();
    assert_eq!(
        (s.failures, s.kept_plans, s.lqr_fallbacks),
        (periods, periods, 0)
    );
    // The plan is used up: the terminal LQR, which here pushes the inputs to their limits.
    let step = c.step(&p, &poisoned, &x_d, &X::zeros()).unwrap();
    assert_eq!(step.status, StepStatus::Kept);
    let expected = terminal_lqr_input(&p, &params, c.solver().terminal_weight(), &poisoned, &x_d);
    assert_eq!(step.u, expected);
    assert!(step.u.iter().all(|v| v.abs() == 10.0), "{step:?}");
    assert_eq!(c.nmpc_stats().lqr_fallbacks, 1);
    // A good estimate again: a cold start solves, and the failure count starts over.
    let step = c.step(&p, &x, &x_d, &X::zeros()).unwrap();
    assert_eq!(step.status, StepStatus::Computed);
    assert_eq!(c.nmpc_stats().max_consecutive_failures, periods + 1);
}
