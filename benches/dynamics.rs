//! Generated vs hand-written dynamics of the tower crane, on one fixed set of random states.
//!
//! `cargo bench --bench dynamics`. Ids (read by tooling): `dynamics/generated/xdot`,
//! `dynamics/generated/linearize`, `dynamics/handwritten/xdot`,
//! `dynamics/handwritten_dual/linearize`, `dynamics/finite_difference/linearize`.

/// The measurements, compiled where `model/` has the model `tower`.
#[cfg(model = "tower")]
mod measured {

    use crane::models::Tower as Generated;
    use crane_runtime::{CraneModel, Linearization};
    use crane_testkit::handwritten::TowerCrane as Handwritten;
    use crane_testkit::{random_state, SplitMix64};
    use criterion::{black_box, criterion_group, Criterion};
    use nalgebra::{SMatrix, SVector};

    type X = SVector<f64, 8>;
    type U = SVector<f64, 2>;

    /// 64 random states and inputs, the same for every benchmark.
    fn points() -> Vec<(X, U)> {
        let mut rng = SplitMix64(2024);
        (0..64)
            .map(|_| {
                let x = random_state::<8>(<Generated as CraneModel<4, 8, 2>>::info(), &mut rng);
                let u = U::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0));
                (x, u)
            })
            .collect()
    }

    /// `A`, `B` by central differences of the generated `xdot` (what one would do without duals).
    fn finite_difference_linearize(
        p: &<Generated as CraneModel<4, 8, 2>>::Params,
        x: &X,
        u: &U,
    ) -> Linearization<8, 2> {
        let f = |x: &X, u: &U| Generated::xdot(p, x, u).unwrap_or_else(|_| X::zeros());
        let mut a = SMatrix::<f64, 8, 8>::zeros();
        for j in 0..8 {
            let h = 1e-6 * x[j].abs().max(1.0);
            let (mut xp, mut xm) = (*x, *x);
            xp[j] += h;
            xm[j] -= h;
            a.set_column(j, &((f(&xp, u) - f(&xm, u)) / (2.0 * h)));
        }
        let mut b = SMatrix::<f64, 8, 2>::zeros();
        for j in 0..2 {
            let h = 1e-6 * u[j].abs().max(1.0);
            let (mut up, mut um) = (*u, *u);
            up[j] += h;
            um[j] -= h;
            b.set_column(j, &((f(x, &up) - f(x, &um)) / (2.0 * h)));
        }
        Linearization {
            xdot: f(x, u),
            a,
            b,
        }
    }

    fn bench(c: &mut Criterion) {
        let pts = points();
        let pg = Default::default();
        let ph = Default::default();
        let mut group = c.benchmark_group("dynamics");
        macro_rules! cycle {
            ($id:expr, |$x:ident, $u:ident| $body:expr) => {
                group.bench_function($id, |bench| {
                    let mut k = 0usize;
                    bench.iter(|| {
                        let ($x, $u) = &pts[k % pts.len()];
                        k += 1;
                        black_box($body)
                    })
                });
            };
        }
        cycle!("generated/xdot", |x, u| Generated::xdot(
            &pg,
            black_box(x),
            black_box(u)
        ));
        cycle!("generated/linearize", |x, u| Generated::linearize(
            &pg,
            black_box(x),
            black_box(u)
        ));
        cycle!("handwritten/xdot", |x, u| Handwritten::xdot(
            &ph,
            black_box(x),
            black_box(u)
        ));
        cycle!("handwritten_dual/linearize", |x, u| Handwritten::linearize(
            &ph,
            black_box(x),
            black_box(u)
        ));
        cycle!("finite_difference/linearize", |x, u| {
            finite_difference_linearize(&pg, black_box(x), black_box(u))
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
