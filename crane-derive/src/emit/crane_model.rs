//! `impl crane_runtime::CraneModel<NQ, NX, NU> for X`: the trait methods on nalgebra types,
//! thin wrappers around the checked cores (`&q.data.0[0]` views a column vector as an array).

use crate::derive::Dynamics;
use std::fmt::Write;

/// `impl CraneModel for {ty}`.
pub fn emit(w: &mut String, dy: &Dynamics, ty: &str, params: &str, info_static: &str) {
    let (nq, nu) = (dy.nq, dy.nu);
    let nx = 2 * nq;
    let na = "::crane_runtime::nalgebra";
    let err = "::crane_runtime::DynamicsError";
    let res = |t: String| format!("::core::result::Result<{t}, {err}>");
    let sv = |n: usize| format!("{na}::SVector<f64, {n}>");
    let sm = |r: usize, c: usize| format!("{na}::SMatrix<f64, {r}, {c}>");
    let q = format!("q: &{}", sv(nq));
    let qqd = format!("{q}, qd: &{}", sv(nq));
    let x = format!("x: &{}", sv(nx));
    let xu = format!("{x}, u: &{}", sv(nu));

    let methods: [(String, String); 11] = [
        (
            "info() -> &'static ::crane_runtime::ModelInfo".into(),
            format!("&{info_static}"),
        ),
        (
            format!("mass_matrix(p: &{params}, {q}) -> {}", res(sm(nq, nq))),
            format!("let mut m = <{}>::zeros();\nSelf::core_mass_matrix(p, &q.data.0[0], |i, j, v| m[(i, j)] = v)?;\nOk(m)", sm(nq, nq)),
        ),
        (
            format!("coriolis_qd(p: &{params}, {qqd}) -> {}", res(sv(nq))),
            format!("let mut c = <{}>::zeros();\nSelf::core_coriolis_qd(p, &q.data.0[0], &qd.data.0[0], |i, v| c[i] = v)?;\nOk(c)", sv(nq)),
        ),
        (
            format!("gravity(p: &{params}, {q}) -> {}", res(sv(nq))),
            format!("let mut g = <{}>::zeros();\nSelf::core_gravity(p, &q.data.0[0], |i, v| g[i] = v)?;\nOk(g)", sv(nq)),
        ),
        (
            format!("dissipation(p: &{params}, {qqd}) -> {}", res(sv(nq))),
            format!("let mut d = <{}>::zeros();\nSelf::core_dissipation(p, &q.data.0[0], &qd.data.0[0], |i, v| d[i] = v)?;\nOk(d)", sv(nq)),
        ),
        (
            format!("potential(p: &{params}, {q}) -> {}", res("::core::option::Option<f64>".into())),
            "Self::potential_value(p, &q.data.0[0])".into(),
        ),
        (
            format!("input_map() -> {}", sm(nq, nu)),
            format!("let s = Self::input_map_array();\n<{}>::from_fn(|i, j| s[i][j])", sm(nq, nu)),
        ),
        (
            format!("f(p: &{params}, {x}) -> {}", res(sv(nx))),
            format!("let mut f = <{}>::zeros();\nSelf::core_f(p, &x.data.0[0], |i, v| f[i] = v)?;\nOk(f)", sv(nx)),
        ),
        (
            format!("g(p: &{params}, {x}) -> {}", res(sm(nx, nu))),
            format!("let mut g = <{}>::zeros();\nSelf::core_g(p, &x.data.0[0], |i, j, v| g[(i, j)] = v)?;\nOk(g)", sm(nx, nu)),
        ),
        (
            format!("xdot(p: &{params}, {xu}) -> {}", res(sv(nx))),
            format!("let mut xd = <{}>::zeros();\nSelf::core_xdot(p, &x.data.0[0], &u.data.0[0], |i, v| xd[i] = v)?;\nOk(xd)", sv(nx)),
        ),
        (
            format!("linearize(p: &{params}, {xu}) -> {}", res(format!("::crane_runtime::Linearization<{nx}, {nu}>"))),
            format!("let mut l = ::crane_runtime::Linearization {{\n    xdot: <{}>::zeros(),\n    a: <{}>::zeros(),\n    b: <{}>::zeros(),\n}};\nlet (xd, a, b) = (&mut l.xdot, &mut l.a, &mut l.b);\nSelf::core_linearize(\n    p,\n    &x.data.0[0],\n    &u.data.0[0],\n    |i, v| xd[i] = v,\n    |i, j, v| a[(i, j)] = v,\n    |i, j, v| b[(i, j)] = v,\n)?;\nOk(l)", sv(nx), sm(nx, nx), sm(nx, nu)),
        ),
    ];

    let _ = writeln!(
        w,
        "impl ::crane_runtime::CraneModel<{nq}, {nx}, {nu}> for {ty} {{"
    );
    let _ = writeln!(w, "    type Params = {params};");
    for (sig, body) in &methods {
        let _ = writeln!(w, "\n    #[inline]");
        let _ = writeln!(w, "    fn {sig} {{");
        for l in body.lines() {
            let _ = writeln!(w, "        {l}");
        }
        let _ = writeln!(w, "    }}");
    }
    if !dy.points.is_empty() {
        let np = dy.points.len();
        // Written into a local array first: on an error `out` is left as it was.
        let copy = |what: &str, ty: String| {
            format!(
                "if out.len() != {np} {{\n    return Err({err}::OutputLength {{ expected: {np}, got: out.len() }});\n}}\nlet v: {ty} = Self::{what}(p, &q.data.0[0])?;\nout.copy_from_slice(&v);\nOk(())"
            )
        };
        let point_methods = [
            (
                format!(
                    "points(p: &{params}, {q}, out: &mut [[f64; 3]]) -> {}",
                    res("()".into())
                ),
                copy("points_array", format!("[[f64; 3]; {np}]")),
            ),
            (
                format!(
                    "point_jacobian(p: &{params}, {q}, out: &mut [[[f64; {nq}]; 3]]) -> {}",
                    res("()".into())
                ),
                copy("point_jacobian_array", format!("[[[f64; {nq}]; 3]; {np}]")),
            ),
        ];
        for (sig, body) in &point_methods {
            let _ = writeln!(w, "\n    #[inline]");
            let _ = writeln!(w, "    fn {sig} {{");
            for l in body.lines() {
                let _ = writeln!(w, "        {l}");
            }
            let _ = writeln!(w, "    }}");
        }
    }
    let _ = writeln!(w, "}}\n");
}
