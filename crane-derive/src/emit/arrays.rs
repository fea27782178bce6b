//! `impl X { *_array }`: the public plain-array API (matrices row-major, `m[i][j]`), thin
//! wrappers around the checked cores.

use crate::derive::Dynamics;
use std::fmt::Write;

/// One public function: `doc`, signature after `pub fn`, returned type and body lines.
struct Function<'a> {
    doc: &'a str,
    sig: String,
    ret: String,
    body: String,
}

/// `impl {ty} { mass_matrix_array, ..., linearize_array }`.
pub fn emit(w: &mut String, dy: &Dynamics, ty: &str, params: &str) {
    let (nq, nu) = (dy.nq, dy.nu);
    let nx = 2 * nq;
    let err = "::crane_runtime::DynamicsError";
    let res = |t: String| format!("::core::result::Result<{t}, {err}>");
    let arr = |n: usize| format!("[f64; {n}]");
    let mat = |r: usize, c: usize| format!("[[f64; {c}]; {r}]");
    let qa = format!("q: &[f64; {nq}]");
    let qqd = format!("{qa}, qd: &[f64; {nq}]");
    let xa = format!("x: &[f64; {nx}]");
    let xu = format!("{xa}, u: &[f64; {nu}]");

    let mut s_entries = String::new();
    for (i, row) in dy.input_map.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            if *v != 0.0 {
                let _ = writeln!(s_entries, "s[{i}][{j}] = {v:?};");
            }
        }
    }
    let potential = if dy.potential.is_some() {
        "let mut v = 0.0;\nSelf::core_potential(p, q, |_, x| v = x)?;\nOk(Some(v))"
    } else {
        "Ok(None)"
    };
    let np = dy.points.len();
    let points_body = if np == 0 {
        "Ok([])".to_string()
    } else {
        format!("let mut r = [[0.0; 3]; {np}];\nSelf::core_points(p, q, |i, a, v| r[i][a] = v)?;\nOk(r)")
    };
    let jacobian_body = if np == 0 {
        "Ok([])".to_string()
    } else {
        format!("let mut j = [[[0.0; {nq}]; 3]; {np}];\nSelf::core_point_jacobian(p, q, |i, a, k, v| j[i][a][k] = v)?;\nOk(j)")
    };
    let functions = [
        Function {
            doc: "`M(q)`, row-major.",
            sig: format!("mass_matrix_array(p: &{params}, {qa})"),
            ret: res(mat(nq, nq)),
            body: format!("let mut m = [[0.0; {nq}]; {nq}];\nSelf::core_mass_matrix(p, q, |i, j, v| m[i][j] = v)?;\nOk(m)"),
        },
        Function {
            doc: "`C(q, q') q'`.",
            sig: format!("coriolis_qd_array(p: &{params}, {qqd})"),
            ret: res(arr(nq)),
            body: format!("let mut c = [0.0; {nq}];\nSelf::core_coriolis_qd(p, q, qd, |i, v| c[i] = v)?;\nOk(c)"),
        },
        Function {
            doc: "`G(q)`.",
            sig: format!("gravity_array(p: &{params}, {qa})"),
            ret: res(arr(nq)),
            body: format!("let mut g = [0.0; {nq}];\nSelf::core_gravity(p, q, |i, v| g[i] = v)?;\nOk(g)"),
        },
        Function {
            doc: "`d(q, q')`.",
            sig: format!("dissipation_array(p: &{params}, {qqd})"),
            ret: res(arr(nq)),
            body: format!("let mut d = [0.0; {nq}];\nSelf::core_dissipation(p, q, qd, |i, v| d[i] = v)?;\nOk(d)"),
        },
        Function {
            doc: "`V(q)`: `Ok(None)` if the model declares no potential.",
            sig: format!("potential_value(p: &{params}, {qa})"),
            ret: res("::core::option::Option<f64>".into()),
            body: potential.into(),
        },
        Function {
            doc: "`S`, the map from inputs to generalized forces.",
            sig: "input_map_array()".into(),
            ret: mat(nq, nu),
            body: format!("let mut s = [[0.0; {nu}]; {nq}];\n{s_entries}s"),
        },
        Function {
            doc: "`f(x)`.",
            sig: format!("f_array(p: &{params}, {xa})"),
            ret: res(arr(nx)),
            body: format!("let mut f = [0.0; {nx}];\nSelf::core_f(p, x, |i, v| f[i] = v)?;\nOk(f)"),
        },
        Function {
            doc: "`g(x)`, row-major.",
            sig: format!("g_array(p: &{params}, {xa})"),
            ret: res(mat(nx, nu)),
            body: format!("let mut g = [[0.0; {nu}]; {nx}];\nSelf::core_g(p, x, |i, j, v| g[i][j] = v)?;\nOk(g)"),
        },
        Function {
            doc: "`x' = f(x) + g(x) u`.",
            sig: format!("xdot_array(p: &{params}, {xu})"),
            ret: res(arr(nx)),
            body: format!("let mut xd = [0.0; {nx}];\nSelf::core_xdot(p, x, u, |i, v| xd[i] = v)?;\nOk(xd)"),
        },
        Function {
            doc: "`(x', A, B)` at `(x, u)`, matrices row-major (paper eqs. 18-19).",
            sig: format!("linearize_array(p: &{params}, {xu})"),
            ret: res(format!("({}, {}, {})", arr(nx), mat(nx, nx), mat(nx, nu))),
            body: format!("let mut xd = [0.0; {nx}];\nlet mut a = [[0.0; {nx}]; {nx}];\nlet mut b = [[0.0; {nu}]; {nx}];\nSelf::core_linearize(p, x, u, |i, v| xd[i] = v, |i, j, v| a[i][j] = v, |i, j, v| b[i][j] = v)?;\nOk((xd, a, b))"),
        },
        Function {
            doc: "The named points `r_i(q) = [x, y, z]`, world frame, z up (`ModelInfo::points` names them).",
            sig: format!("points_array(p: &{params}, {qa})"),
            ret: res(format!("[[f64; 3]; {np}]")),
            body: points_body,
        },
        Function {
            doc: "The points' position Jacobians, `j[i][a][k] = d r_{i,a} / d q_k`.",
            sig: format!("point_jacobian_array(p: &{params}, {qa})"),
            ret: res(format!("[[[f64; {nq}]; 3]; {np}]")),
            body: jacobian_body,
        },
    ];

    let _ = writeln!(
        w,
        "#[allow(non_snake_case, unused_variables, clippy::all, clippy::pedantic)]"
    );
    let _ = writeln!(w, "impl {ty} {{");
    for (k, f) in functions.iter().enumerate() {
        if k > 0 {
            w.push('\n');
        }
        let _ = writeln!(w, "    /// {}", f.doc);
        let _ = writeln!(w, "    #[inline]");
        let _ = writeln!(w, "    pub fn {} -> {} {{", f.sig, f.ret);
        for l in f.body.lines() {
            let _ = writeln!(w, "        {l}");
        }
        let _ = writeln!(w, "    }}");
    }
    let _ = writeln!(w, "}}\n");
}
