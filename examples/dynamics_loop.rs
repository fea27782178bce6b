//! A driver for counting the instructions of the generated dynamics: calls the tower crane's
//! generated `xdot` or `linearize` N times over the 64 points of `benches/dynamics.rs`
//! (without criterion), for `valgrind --tool=callgrind` and `scripts/casadi/compare.sh`.
//! With ROUNDS it times ROUNDS rounds of N calls as `scripts/casadi/harness.c` times CasADi's
//! code and prints the median and the smallest nanoseconds per call.
//!
//! ```text
//! cargo build --profile bench --example dynamics_loop
//! valgrind --tool=callgrind target/release/examples/dynamics_loop linearize 20000
//! valgrind --tool=callgrind target/release/examples/dynamics_loop linearize 0   # the baseline
//! target/release/examples/dynamics_loop linearize 20000 51   # median and min ns per call
//! ```

#[cfg(model = "tower")]
fn main() {
    use crane::models::Tower as Generated;
    use crane_runtime::CraneModel;
    use crane_testkit::{random_state, SplitMix64};
    use nalgebra::SVector;
    use std::hint::black_box;

    let args: Vec<String> = std::env::args().collect();
    let (what, n) = match (
        args.get(1),
        args.get(2).and_then(|n| n.parse::<usize>().ok()),
    ) {
        (Some(w), Some(n)) if w == "xdot" || w == "linearize" => (w.clone(), n),
        _ => {
            eprintln!("usage: dynamics_loop xdot|linearize N [ROUNDS]");
            std::process::exit(2);
        }
    };
    // The points of benches/dynamics.rs.
    let mut rng = SplitMix64(2024);
    let pts: Vec<(SVector<f64, 8>, SVector<f64, 2>)> = (0..64)
        .map(|_| {
            let x = random_state::<8>(<Generated as CraneModel<4, 8, 2>>::info(), &mut rng);
            let u = SVector::<f64, 2>::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0));
            (x, u)
        })
        .collect();
    let p = Default::default();
    let run = || {
        for k in 0..n {
            let (x, u) = &pts[k % pts.len()];
            if what == "xdot" {
                let _ = black_box(Generated::xdot(&p, black_box(x), black_box(u)));
            } else {
                let _ = black_box(Generated::linearize(&p, black_box(x), black_box(u)));
            }
        }
    };
    match args.get(3).and_then(|r| r.parse::<usize>().ok()) {
        None => run(),
        Some(rounds) => {
            let mut ns: Vec<f64> = (0..rounds.max(1))
                .map(|_| {
                    let t = std::time::Instant::now();
                    run();
                    t.elapsed().as_secs_f64() * 1e9 / n.max(1) as f64
                })
                .collect();
            ns.sort_by(f64::total_cmp);
            println!("{:.3} {:.3}", ns[ns.len() / 2], ns[0]);
        }
    }
}

#[cfg(not(model = "tower"))]
fn main() {
    eprintln!("model/ has no model with the key `tower`: there is nothing to measure.");
}
