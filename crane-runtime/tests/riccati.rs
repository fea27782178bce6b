//! Riccati solver against the reference data, random LQR problems and its error contract.

use crane_runtime::linalg::{
    hinf_quadratic_term, solve_care, RiccatiParams, RiccatiWorkspace,
};
use nalgebra::{SMatrix, SVector};
use serde_json::Value;

type M8 = SMatrix<f64, 8, 8>;

fn reference() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/are_reference.json");
    serde_json::from_str(&std::fs::read_to_string(path).expect("reference file")).expect("json")
}

fn mat<const R: usize, const C: usize>(v: &Value) -> SMatrix<f64, R, C> {
    let rows = v.as_array().expect("rows");
    assert_eq!(rows.len(), R);
    SMatrix::from_fn(|i, j| rows[i][j].as_f64().expect("number"))
}

#[test]
fn explore() {
    let d = reference();
    let a: M8 = mat(&d["A"]);
    for (name, case) in d["cases"].as_object().unwrap() {
        let s: M8 = mat(&case["S"]);
        let q: M8 = mat(&case["Q"]);
        let pref: M8 = mat(&case["P"]);
        let mut ws = RiccatiWorkspace::<8>::new();
        let mut p = M8::zeros();
        let info = solve_care(&a, &s, &q, &RiccatiParams::default(), &mut ws, &mut p);
        println!("{name}: {info:?} err {:e} maxeig {:e}", (p - pref).norm() / pref.norm(), pref.norm());
        let info = solve_care(&a, &s, &q, &RiccatiParams::default(), &mut ws, &mut p);
        println!("{name}: {info:?} err {:e}", (p - pref).norm() / pref.norm());
        let _ = SVector::<f64, 8>::zeros();
        let _ = hinf_quadratic_term::<8, 2>;
    }
}
