//! A driver for counting the control loop's instructions and checking its results: repeats
//! the loop of the `control/step` bench (`benches/control.rs`) along tower test 1, without
//! criterion, and optionally writes every result of every iteration.
//!
//! ```text
//! cargo build --profile bench --example control_loop
//! valgrind --tool=callgrind target/release/examples/control_loop step 6000
//! target/release/examples/control_loop step 12000 dump.bin   # results, for comparisons
//! target/release/examples/control_loop compare step a.bin b.bin   # per-field differences
//! ```
//!
//! Modes: `record` (only the recorded run, the baseline to subtract), `step N` (N periods of
//! `control/step`: filter update, controller step, filter time update), `filter N` (N periods
//! of `control/filter_step`), `warm N` (N warm Riccati solves of `control/riccati/warm`),
//! `cold N` (N cold solves of `control/riccati/cold`), `simulate N` (N runs of test 1),
//! `time-cold N ROUNDS` (the cold solves timed in rounds of N, as `scripts/slicot/harness.c`
//! times SLICOT), `export FILE` (`Q` and every instant's `A` and `S`, for that harness).

#[cfg(model = "tower")]
mod driver {
    use crane::models::Tower as TowerCrane;
    use crane::study::{
        tower_controller_params, tower_disturbance_model, tower_filter_params, tower_study,
        StudyOptions,
    };
    use crane_runtime::control::{Controller, NonlinearHinfController};
    use crane_runtime::estimate::{Estimator, HinfKalmanFilter};
    use crane_runtime::linalg::{hinf_quadratic_term, solve_care, RiccatiWorkspace};
    use crane_runtime::CraneModel;
    use nalgebra::{SMatrix, SVector};
    use std::hint::black_box;
    use std::io::Write;

    type M8 = SMatrix<f64, 8, 8>;
    type Params = <TowerCrane as CraneModel<4, 8, 2>>::Params;
    type Options = StudyOptions<Params, 8, 2, 4>;

    struct Instant {
        x_hat: SVector<f64, 8>,
        x_d: SVector<f64, 8>,
        y: SVector<f64, 4>,
        u: SVector<f64, 2>,
        a: M8,
        s: M8,
    }

    fn recorded_test1() -> Vec<Instant> {
        let traj = tower_study::<TowerCrane>()
            .run_test::<TowerCrane>(1, &Options::default())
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

    /// Every result, appended as little-endian f64.
    struct Dump(Option<Vec<f64>>);

    impl Dump {
        fn put(&mut self, v: &[f64]) {
            if let Some(d) = &mut self.0 {
                d.extend_from_slice(v);
            }
        }
    }

    fn study_filter(x0: SVector<f64, 8>) -> HinfKalmanFilter<TowerCrane, 4, 8, 2, 4> {
        let f = HinfKalmanFilter::<TowerCrane, 4, 8, 2, 4>::new(tower_filter_params(), x0)
            .expect("filter");
        match tower_disturbance_model() {
            Some(d) => f.with_input_disturbance(d).expect("disturbance model"),
            None => f,
        }
    }

    fn put_filter(dump: &mut Dump, f: &HinfKalmanFilter<TowerCrane, 4, 8, 2, 4>) {
        dump.put(f.estimate().as_slice());
        dump.put(f.covariance().as_slice());
        if let Some(d) = f.disturbance_state() {
            dump.put(d.d.as_slice());
            dump.put(d.pxd.as_slice());
            dump.put(d.pdd.as_slice());
        }
    }

    /// The fields of one iteration's record, per mode.
    fn layout(mode: &str) -> Vec<(&'static str, usize)> {
        let filter = [
            ("filter x", 8),
            ("filter P", 64),
            ("disturbance d", 2),
            ("disturbance Pxd", 16),
            ("disturbance Pdd", 4),
        ];
        match mode {
            "step" => {
                let mut l = filter.to_vec();
                l.extend([
                    ("u", 2),
                    ("rho", 1),
                    ("riccati residual", 1),
                    ("spectral abscissa", 1),
                    ("riccati P", 64),
                    ("gain K", 16),
                ]);
                l.extend(filter);
                l
            }
            "filter" => filter.to_vec(),
            "warm" | "cold" => vec![
                ("riccati residual", 1),
                ("spectral abscissa", 1),
                ("riccati P", 64),
            ],
            "simulate" => vec![("x", 8), ("x_hat", 8), ("u", 2)],
            other => panic!("unknown mode {other}"),
        }
    }

    /// Per field, the largest `||a - b||_inf / ||a||_inf` over the iterations (every Riccati
    /// solve must succeed for the records to line up).
    fn compare(mode: &str, a: &str, b: &str) {
        let read = |f: &str| -> Vec<f64> {
            std::fs::read(f)
                .expect("readable dump")
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect()
        };
        let (a, b) = (read(a), read(b));
        assert_eq!(a.len(), b.len(), "dumps of different lengths");
        let fields = layout(mode);
        let width: usize = fields.iter().map(|f| f.1).sum();
        assert_eq!(a.len() % width, 0, "records do not line up");
        let mut names: Vec<&str> = Vec::new();
        let mut worst: Vec<f64> = Vec::new();
        let equal = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x.to_bits() == y.to_bits())
            .count();
        for (ra, rb) in a.chunks_exact(width).zip(b.chunks_exact(width)) {
            let mut at = 0;
            for (name, len) in &fields {
                let (fa, fb) = (&ra[at..at + len], &rb[at..at + len]);
                at += len;
                let scale = fa.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let diff = fa
                    .iter()
                    .zip(fb)
                    .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
                let rel = if diff == 0.0 { 0.0 } else { diff / scale };
                match names.iter().position(|n| n == name) {
                    Some(k) => worst[k] = worst[k].max(rel),
                    None => {
                        names.push(name);
                        worst.push(rel);
                    }
                }
            }
        }
        println!(
            "{mode}: {} iterations, {} of {} values bit-equal",
            a.len() / width,
            equal,
            a.len()
        );
        for (n, w) in names.iter().zip(&worst) {
            println!("  {n:<20} largest relative difference {w:.2e}");
        }
    }

    pub fn main() {
        let args: Vec<String> = std::env::args().collect();
        let mode = args.get(1).map(String::as_str).unwrap_or("step");
        if mode == "compare" {
            compare(&args[2], &args[3], &args[4]);
            return;
        }
        let n: usize = match mode {
            "export" => 0,
            _ => args.get(2).map_or(6000, |s| s.parse().expect("a count")),
        };
        let mut dump = Dump(args.get(3).map(|_| Vec::new()));
        if mode == "export" {
            dump.0 = Some(Vec::new());
        }
        let run = recorded_test1();
        let ctrl = tower_controller_params();
        let p = Params::default();
        match mode {
            "record" => {}
            "norms" => {
                let norm1 = |m: &M8| {
                    (0..8)
                        .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
                        .fold(0.0, f64::max)
                };
                let n: Vec<f64> = run.iter().map(|i| norm1(&(i.a * ctrl.ts))).collect();
                let max = n.iter().cloned().fold(0.0, f64::max);
                let min = n.iter().cloned().fold(f64::INFINITY, f64::min);
                println!(
                    "||A Ts||_1 over the run: {min:.3e} to {max:.3e} (Ts = {})",
                    ctrl.ts
                );
            }
            "step" => {
                let mut filter = study_filter(run[0].x_hat);
                let mut controller =
                    NonlinearHinfController::<TowerCrane, 4, 8, 2>::new(ctrl.clone())
                        .expect("controller");
                let zero = SVector::<f64, 8>::zeros();
                for k in 1..=n {
                    let i = &run[(k - 1) % run.len()];
                    if k % run.len() == 1 {
                        filter.reset(i.x_hat);
                    }
                    let upd = filter.update(black_box(&i.y)).is_ok();
                    put_filter(&mut dump, &filter);
                    if let Some(d) = Estimator::input_disturbance(&filter) {
                        Controller::set_input_disturbance(&mut controller, d);
                    }
                    let step = controller.step(&p, &i.x_hat, &i.x_d, &zero);
                    if let Ok(s) = &step {
                        dump.put(s.u.as_slice());
                        dump.put(&[controller.rho_applied()]);
                        if let Some(info) = controller.last_solve() {
                            dump.put(&[info.residual, info.spectral_abscissa]);
                        }
                    }
                    dump.put(controller.riccati_solution().as_slice());
                    dump.put(controller.gain().as_slice());
                    let pred = filter.predict(&p, &i.u, ctrl.ts).is_ok();
                    put_filter(&mut dump, &filter);
                    black_box((upd, step.is_ok(), pred));
                }
            }
            "filter" => {
                let mut filter = study_filter(run[0].x_hat);
                for k in 0..n {
                    let i = &run[k % run.len()];
                    let upd = filter.update(black_box(&i.y));
                    let pred = filter.predict(&p, &i.u, ctrl.ts);
                    put_filter(&mut dump, &filter);
                    black_box((upd.is_ok(), pred.is_ok()));
                }
            }
            "warmstats" => {
                // How the warm solves went: iterations and how stability was shown.
                let mut out = M8::zeros();
                let mut ws = RiccatiWorkspace::<8>::new();
                let mut hist = std::collections::BTreeMap::new();
                // Runs of consecutive instants whose solve was accepted through the Schur form.
                let mut exact_runs: Vec<(usize, usize)> = Vec::new();
                for k in 0..n {
                    if k % run.len() == 0 {
                        ws.reset();
                    }
                    let i = &run[k % run.len()];
                    let r = solve_care(&i.a, &i.s, &ctrl.q, &ctrl.riccati, &mut ws, &mut out);
                    let key = match &r {
                        Ok(info) => (info.warm_started, info.abscissa_is_bound, info.iterations),
                        Err(_) => (false, false, usize::MAX),
                    };
                    *hist.entry(key).or_insert(0usize) += 1;
                    if !key.1 {
                        match exact_runs.last_mut() {
                            Some((_, end)) if *end + 1 == k => *end = k,
                            _ => exact_runs.push((k, k)),
                        }
                    }
                }
                let runs: Vec<String> = exact_runs
                    .iter()
                    .map(|(a, b)| {
                        if a == b {
                            format!("{a}")
                        } else {
                            format!("{a}-{b}")
                        }
                    })
                    .collect();
                println!("accepted through the Schur form: {}", runs.join(" "));
                for ((warm, bound, it), count) in hist {
                    println!("warm {warm} bound {bound} iterations {it}: {count}");
                }
            }
            "export" => {
                // The cold solves' data for an outside solver (scripts/slicot): the count,
                // Q, then A and S of every instant, column-major little-endian f64.
                let mut data = vec![run.len() as f64];
                data.extend_from_slice(ctrl.q.as_slice());
                for i in &run {
                    data.extend_from_slice(i.a.as_slice());
                    data.extend_from_slice(i.s.as_slice());
                }
                dump.0 = Some(data);
            }
            "time-cold" => {
                // Nanoseconds per cold solve, timed as scripts/slicot/harness.c times SLICOT:
                // `n` solves per round, the median and the smallest round of `rounds`.
                let rounds: usize = args.get(3).map_or(21, |s| s.parse().expect("a count"));
                dump.0 = None;
                let mut out = M8::zeros();
                let mut per_call = Vec::with_capacity(rounds);
                let mut k = 0usize;
                for _ in 0..rounds {
                    let start = std::time::Instant::now();
                    for _ in 0..n {
                        let i = &run[(37 * k) % run.len()];
                        k += 1;
                        let mut ws = RiccatiWorkspace::<8>::new();
                        let r = solve_care(
                            black_box(&i.a),
                            &i.s,
                            &ctrl.q,
                            &ctrl.riccati,
                            &mut ws,
                            &mut out,
                        );
                        black_box(r.is_ok());
                    }
                    per_call.push(start.elapsed().as_nanos() as f64 / n as f64);
                }
                per_call.sort_by(f64::total_cmp);
                println!(
                    "median {:.1} min {:.1}",
                    per_call[per_call.len() / 2],
                    per_call[0]
                );
            }
            "warm" | "cold" => {
                let mut out = M8::zeros();
                let mut ws = RiccatiWorkspace::<8>::new();
                for k in 0..n {
                    let i = if mode == "warm" {
                        if k % run.len() == 0 {
                            ws.reset();
                        }
                        &run[k % run.len()]
                    } else {
                        ws = RiccatiWorkspace::<8>::new();
                        &run[(37 * k) % run.len()]
                    };
                    let r = solve_care(&i.a, &i.s, &ctrl.q, &ctrl.riccati, &mut ws, &mut out);
                    if let Ok(info) = &r {
                        dump.put(&[info.residual, info.spectral_abscissa]);
                    }
                    dump.put(out.as_slice());
                    black_box(r.is_ok());
                }
            }
            "simulate" => {
                let opts = Options::default();
                for _ in 0..n {
                    let t = tower_study::<TowerCrane>()
                        .run_test::<TowerCrane>(1, &opts)
                        .expect("test 1 runs");
                    for k in 0..t.t.len() {
                        dump.put(&t.x[k]);
                        dump.put(&t.x_hat[k]);
                        dump.put(&t.u[k]);
                    }
                    black_box(t.t.len());
                }
            }
            other => panic!("unknown mode {other}"),
        }
        let path = if mode == "export" {
            args.get(2)
        } else {
            args.get(3)
        };
        if let (Some(d), Some(path)) = (&dump.0, path) {
            let mut f = std::fs::File::create(path).expect("dump file");
            for v in d {
                f.write_all(&v.to_le_bytes()).expect("write");
            }
        }
    }
}

#[cfg(model = "tower")]
fn main() {
    driver::main();
}

#[cfg(not(model = "tower"))]
fn main() {
    eprintln!("model/ has no model with the key `tower`: there is nothing to drive.");
}
