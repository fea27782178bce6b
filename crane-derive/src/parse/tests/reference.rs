//! The loaded tower crane against the independent reference data.

use super::*;

/// One reference case (JSON objects are RON maps, so ron reads the file; values stay generic).
struct Case {
    params: std::collections::BTreeMap<String, f64>,
    x: Vec<f64>,
    m: Vec<Vec<f64>>,
    cqd: Vec<f64>,
    g: Vec<f64>,
    d: Vec<f64>,
}

fn reference_cases() -> Vec<Case> {
    use std::collections::BTreeMap;
    let json = include_str!("../../../../tests/data/tower_crane_cases.json");
    let top: BTreeMap<String, ron::Value> = ron::from_str(json).unwrap();
    let cases: Vec<BTreeMap<String, ron::Value>> = top["cases"].clone().into_rust().unwrap();
    fn get<T: serde::de::DeserializeOwned>(c: &BTreeMap<String, ron::Value>, k: &str) -> T {
        c[k].clone().into_rust().unwrap()
    }
    cases
        .iter()
        .map(|c| Case {
            params: get(c, "params"),
            x: get(c, "x"),
            m: get(c, "M"),
            cqd: get(c, "Cqd"),
            g: get(c, "G"),
            d: get(c, "d"),
        })
        .collect()
}

/// Worst relative errors of the evaluated `[M, C q', G, d]` of a loaded tower crane over the
/// 250 reference cases (each vector or matrix row scaled by its largest reference entry).
fn reference_errors(model: &Model) -> [f64; 4] {
    let cases = reference_cases();
    assert_eq!(cases.len(), 250);
    let Coriolis::Explicit(c) = &model.coriolis else {
        panic!("coriolis")
    };
    let Gravity::Explicit(g) = &model.gravity else {
        panic!("gravity")
    };
    let rel = |got: &[f64], want: &[f64]| {
        let scale = want.iter().fold(1e-300_f64, |s, v| s.max(v.abs()));
        got.iter()
            .zip(want)
            .map(|(a, b)| (a - b).abs() / scale)
            .fold(0.0, f64::max)
    };
    let mut worst = [0.0_f64; 4];
    for case in &cases {
        let sym = |s: Symbol| match s {
            Symbol::Param(i) => case.params[&model.params[i].name],
            Symbol::Coord(i) => case.x[2 * i],
            Symbol::Velocity(i) => case.x[2 * i + 1],
        };
        let mut m = [[0.0; 4]; 4];
        for e in &model.inertia {
            assert!(e.row <= e.col);
            m[e.row][e.col] = eval(&e.expr, &sym);
            m[e.col][e.row] = m[e.row][e.col];
        }
        let mut cqd = [0.0; 4];
        for e in c {
            cqd[e.row] += eval(&e.expr, &sym) * case.x[2 * e.col + 1];
        }
        let mut grav = [0.0; 4];
        for e in g {
            grav[e.row] = eval(&e.expr, &sym);
        }
        let d: Vec<f64> = model
            .dissipation
            .iter()
            .map(|e| eval(e.as_ref().unwrap(), &sym))
            .collect();
        for (row, want) in m.iter().zip(&case.m) {
            worst[0] = worst[0].max(rel(row, want));
        }
        worst[1] = worst[1].max(rel(&cqd, &case.cqd));
        worst[2] = worst[2].max(rel(&grav, &case.g));
        worst[3] = worst[3].max(rel(&d, &case.d));
    }
    worst
}

/// The loaded tower crane, evaluated, reproduces M, C q', G and d of all 250 reference cases.
#[test]
fn tower_crane_matches_reference_data() {
    let model = load_model("model/tower_crane.ron", TOWER).unwrap_or_else(|e| panic!("{e:?}"));
    let worst = reference_errors(&model);
    assert!(
        worst.iter().all(|w| *w < 1e-12),
        "worst relative errors {worst:?}"
    );
}

/// Negative control: the paper as printed is wrong in M, C q' and G (not in d).
#[test]
fn paper_as_printed_disagrees_with_reference_data() {
    let model = load_model("paper_as_printed.ron", PAPER).unwrap();
    let [m, cqd, g, d] = reference_errors(&model);
    assert!(m > 0.1 && cqd > 0.1 && g > 0.1, "{m:e} {cqd:e} {g:e}");
    assert!(d < 1e-12);
}
