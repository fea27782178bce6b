use super::*;
use crate::ir::{eval, Graph, Point};
use crate::parse::load_model;

const TOWER: &str = include_str!("../../../model/tower_crane.ron");

fn values(ctx: &Ctx, syms: &[Sym], p: &Point) -> Vec<f64> {
    let roots: Vec<_> = syms.iter().map(|s| s.id(ctx)).collect();
    eval(ctx, &roots, p)
}

fn rel_close(a: f64, b: f64, scale: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * scale.max(1e-300)
}

/// A small deterministic generator for test points.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

#[test]
fn ldl_solve_matches_a_dense_solve() {
    let mut rng = Lcg(7);
    for n in 1..=6 {
        // SPD: B B' + n I.
        let b: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..n).map(|_| rng.range(-1.0, 1.0)).collect())
            .collect();
        let m: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        (0..n).map(|k| b[i][k] * b[j][k]).sum::<f64>()
                            + if i == j { n as f64 } else { 0.0 }
                    })
                    .collect()
            })
            .collect();
        let rhs: Vec<f64> = (0..n).map(|_| rng.range(-2.0, 2.0)).collect();
        let x = ldl::solve(&ldl::factor(&m), &rhs);
        // Dense Gaussian elimination with partial pivoting.
        let mut aug: Vec<Vec<f64>> = m
            .iter()
            .zip(&rhs)
            .map(|(r, v)| r.iter().copied().chain([*v]).collect())
            .collect();
        #[allow(clippy::needless_range_loop)]
        for c in 0..n {
            let p = (c..n)
                .max_by(|&i, &j| aug[i][c].abs().total_cmp(&aug[j][c].abs()))
                .unwrap();
            aug.swap(c, p);
            for r in 0..n {
                if r != c {
                    let f = aug[r][c] / aug[c][c];
                    for k in c..=n {
                        aug[r][k] -= f * aug[c][k];
                    }
                }
            }
        }
        for i in 0..n {
            let y = aug[i][n] / aug[i][i];
            assert!((x[i] - y).abs() < 1e-12 * (1.0 + y.abs()), "n={n} {x:?}");
        }
    }
}

#[test]
fn ldl_pivots_detect_indefinite_matrices() {
    let m = vec![vec![1.0, 2.0], vec![2.0, 1.0]];
    let f = ldl::factor(&m);
    assert_eq!(f.d[0], 1.0);
    assert!(f.d[1] < 0.0);
}

const CART_PENDULUM: &str = r#"Crane(
    name: "cart_pendulum",
    parameters: [
        (name: "M", default: 2.0), (name: "m", default: 0.5), (name: "l", default: 0.7),
        (name: "g", default: 9.81),
    ],
    coordinates: [(name: "x"), (name: "th")],
    inputs: [(name: "F", drives: "x")],
    inertia: { "m11": "M + m", "m12": "m*l*cos(th)", "m22": "m*l^2" },
    coriolis: Derive,
    gravity: FromPotential,
    potential: "-m*g*l*cos(th)",
)"#;

#[test]
fn christoffel_of_the_cart_pendulum_is_the_textbook_one() {
    let model = load_model("cart.ron", CART_PENDULUM).expect("loads");
    let ctx = Ctx::new(Graph::new());
    let dy = derive(&ctx, &model);
    let c = christoffel::christoffel_matrix(&dy.dm, &dy.qd);
    let mut rng = Lcg(3);
    for _ in 0..20 {
        let (th, xd, thd) = (
            rng.range(-3.0, 3.0),
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
        );
        let p = Point {
            params: vec![2.0, 0.5, 0.7, 9.81],
            q: vec![0.3, th],
            qd: vec![xd, thd],
            u: vec![0.0],
        };
        let (m, l, g) = (0.5, 0.7, 9.81);
        // C = [[0, -m l sin(th) th'], [0, 0]], G = [0, m g l sin(th)].
        let cqd = values(&ctx, &dy.cqd, &p);
        let cm: Vec<f64> = values(&ctx, &c.concat(), &p);
        let gv = values(&ctx, &dy.gravity, &p);
        let want_c = [0.0, -m * l * th.sin() * thd, 0.0, 0.0];
        for (a, b) in cm.iter().zip(want_c) {
            assert!((a - b).abs() < 1e-14);
        }
        assert!((cqd[0] + m * l * th.sin() * thd * thd).abs() < 1e-13);
        assert!(cqd[1].abs() < 1e-14);
        assert!(gv[0] == 0.0 && (gv[1] - m * g * l * th.sin()).abs() < 1e-13);
    }
}

fn matrix(v: &serde_json::Value) -> Vec<f64> {
    match v {
        serde_json::Value::Array(a) => a.iter().flat_map(matrix).collect(),
        serde_json::Value::Number(n) => vec![n.as_f64().unwrap()],
        _ => panic!("not a number"),
    }
}

#[test]
fn tower_crane_matches_the_reference_cases() {
    for form in [CoriolisForm::Declared, CoriolisForm::Christoffel] {
        reference_cases(form);
    }
}

fn reference_cases(form: CoriolisForm) {
    let model = load_model("model/tower_crane.ron", TOWER).expect("tower crane loads");
    let ctx = Ctx::new(Graph::new());
    let dy = derive_with(&ctx, &model, form);
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/tower_crane_cases.json"
    ))
    .unwrap();
    let data: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cases = data["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 250);
    let mut worst = 0.0f64;
    for case in cases {
        let params: Vec<f64> = model
            .params
            .iter()
            .map(|p| case["params"][&p.name].as_f64().unwrap())
            .collect();
        let x = matrix(&case["x"]);
        let p = Point {
            params,
            q: x.iter().step_by(2).copied().collect(),
            qd: x.iter().skip(1).step_by(2).copied().collect(),
            u: matrix(&case["u"]),
        };
        let checks: [(&str, Vec<Sym>); 8] = [
            ("M", dy.mass.concat()),
            ("Cqd", dy.cqd.clone()),
            ("G", dy.gravity.clone()),
            ("f", dy.f.clone()),
            ("g", dy.g.concat()),
            ("xdot", dy.xdot.clone()),
            ("A", dy.a.concat()),
            ("B", dy.g.concat()),
        ];
        for (key, syms) in checks {
            let got = values(&ctx, &syms, &p);
            let want = matrix(&case[key]);
            assert_eq!(got.len(), want.len(), "{key}");
            let scale = want.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            for (i, (a, b)) in got.iter().zip(&want).enumerate() {
                let e = (a - b).abs() / scale.max(1e-300);
                worst = worst.max(e);
                assert!(rel_close(*a, *b, scale, 1e-10), "{key}[{i}]: {a} vs {b}");
            }
        }
    }
    assert!(worst < 1e-10);
}

#[test]
fn solve_rule_equals_duals_through_the_whole_factorization() {
    // The Jacobian uses dq'' = M^-1 (dr - dM q''); propagating duals naively through every
    // operation of the LDL' solve must give the same numbers.
    let model = load_model("model/tower_crane.ron", TOWER).unwrap();
    let ctx = Ctx::new(Graph::new());
    let dy = derive(&ctx, &model);
    let roots: Vec<_> = dy.xdot.iter().map(|s| s.id(&ctx)).collect();
    let naive = map(&ctx, &roots, |v| jacobian::state_dual(&ctx, v));
    let mut rng = Lcg(11);
    for _ in 0..50 {
        let p = Point {
            params: model.params.iter().map(|p| p.default).collect(),
            q: model
                .coordinates
                .iter()
                .map(|c| rng.range(c.range.0, c.range.1))
                .collect(),
            qd: (0..4).map(|_| rng.range(-2.0, 2.0)).collect(),
            u: vec![rng.range(-5.0, 5.0), rng.range(-5.0, 5.0)],
        };
        let a = values(&ctx, &dy.a.concat(), &p);
        for (r, d) in naive.iter().enumerate() {
            let row: Vec<Sym> = (0..8).map(|k| d.tangent(k)).collect();
            let b = values(&ctx, &row, &p);
            for k in 0..8 {
                let x = a[r * 8 + k];
                assert!((x - b[k]).abs() <= 1e-11 * (1.0 + x.abs()), "A[{r}][{k}]");
            }
        }
    }
}

#[test]
fn jacobian_matches_central_differences_of_xdot() {
    let model = load_model("model/tower_crane.ron", TOWER).unwrap();
    let ctx = Ctx::new(Graph::new());
    let dy = derive(&ctx, &model);
    let mut rng = Lcg(5);
    for _ in 0..30 {
        let mut x: Vec<f64> = (0..8).map(|_| rng.range(-1.0, 1.0)).collect();
        x[2] += 1.5;
        let u = vec![rng.range(-5.0, 5.0), rng.range(-5.0, 5.0)];
        let point = |x: &[f64]| Point {
            params: model.params.iter().map(|p| p.default).collect(),
            q: x.iter().step_by(2).copied().collect(),
            qd: x.iter().skip(1).step_by(2).copied().collect(),
            u: u.clone(),
        };
        let a = values(&ctx, &dy.a.concat(), &point(&x));
        for k in 0..8 {
            let h = 1e-6;
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[k] += h;
            xm[k] -= h;
            let fp = values(&ctx, &dy.xdot, &point(&xp));
            let fm = values(&ctx, &dy.xdot, &point(&xm));
            for r in 0..8 {
                let fd = (fp[r] - fm[r]) / (2.0 * h);
                let v = a[r * 8 + k];
                assert!(
                    (v - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                    "A[{r}][{k}] {v} vs {fd}"
                );
            }
        }
    }
}

/// The tower crane by its geometry: jib frame turning by phi, trolley at
/// (eta, 0, 0), payload at (eta + L sin d1 cos d2, L sin d2, -L cos d1 cos d2).
fn tower_geometry() -> String {
    let head = TOWER.split("    // Upper triangle").next().unwrap();
    format!(
        r#"{head}
    energy: (
        bodies: [
            (name: "trolley", mass: "M", position: ("eta", "0", "0"), frame: RotatingZ("phi")),
            (name: "payload", mass: "m",
             position: ("eta + L*sin(delta1)*cos(delta2)", "L*sin(delta2)", "-L*cos(delta1)*cos(delta2)"),
             frame: RotatingZ("phi")),
        ],
        kinetic: "J*dphi^2/2",
        gravity: "g",
    ),
    dissipation: {{ "phi": "w1*dphi", "eta": "w2*deta", "delta1": "w3*ddelta1", "delta2": "w4*ddelta2" }},
)"#
    )
}

fn pick<'g>(d: &Dynamics<'g>) -> Vec<Vec<Sym<'g>>> {
    vec![
        d.mass.concat(),
        d.cqd.clone(),
        d.gravity.clone(),
        d.f.clone(),
        d.g.concat(),
        d.xdot.clone(),
        d.a.concat(),
    ]
}

#[test]
fn geometry_form_gives_the_same_dynamics_as_the_entries() {
    let geo_src = tower_geometry();
    let geo = load_model("tower_geometry.ron", &geo_src).expect("geometry model loads");
    assert!(geo.energy.is_some());
    let ent = load_model("model/tower_crane.ron", TOWER).unwrap();
    let (c1, c2) = (Ctx::new(Graph::new()), Ctx::new(Graph::new()));
    let (dg, de) = (derive(&c1, &geo), derive(&c2, &ent));
    assert!(crate::check::run(&geo, &dg).is_empty());
    let mut rng = Lcg(17);
    for _ in 0..100 {
        let p = Point {
            params: ent
                .params
                .iter()
                .map(|p| p.default * rng.range(0.5, 1.5))
                .collect(),
            q: ent
                .coordinates
                .iter()
                .map(|c| rng.range(c.range.0, c.range.1))
                .collect(),
            qd: (0..4).map(|_| rng.range(-2.0, 2.0)).collect(),
            u: vec![rng.range(-5.0, 5.0), rng.range(-5.0, 5.0)],
        };
        for (k, (a, b)) in pick(&dg).iter().zip(pick(&de)).enumerate() {
            let va = values(&c1, a, &p);
            let vb = values(&c2, &b, &p);
            let scale = vb.iter().fold(1e-300f64, |s, v| s.max(v.abs()));
            for (x, y) in va.iter().zip(&vb) {
                assert!((x - y).abs() <= 1e-12 * scale, "quantity {k}: {x} vs {y}");
            }
        }
    }
}
