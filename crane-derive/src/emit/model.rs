//! The items generated for one model: the parameter struct, inherent array functions, the
//! `CraneModel` implementation and the `GenericLagrangian` implementation (M, C q', G, d over
//! any `T: Real`, for an independent dual-number Jacobian in the tests).
//!
//! Every computation lives in one private `#[inline(always)]` core function per quantity that
//! writes its non-zero outputs through a sink closure (`out_a(i, j, value)`); the plain-array
//! functions and the nalgebra trait methods are thin wrappers around it, so the straight-line
//! code exists once while both layouts get it with no copy.

use super::function::{render, Body};
use super::names;
use crate::derive::Dynamics;
use crate::ir::{NodeId, Sym, Var};
use crate::parse::ast::Model;
use std::fmt::Write;

/// The generated code.
pub struct Emitted {
    /// Everything except the `ModelInfo` static: shown to users as the generated source.
    pub code: String,
    /// The `ModelInfo` static (which embeds `code`).
    pub info: String,
    /// Number of lines of `code` (reported by the tests).
    #[cfg(test)]
    pub lines: usize,
}

/// Where the leaves of a function come from.
#[derive(Clone, Copy)]
enum Args {
    /// `q` (and `qd`) arrays.
    Coordinates,
    /// The interleaved state `x` (and `u`).
    State,
    /// `q` (and `qd`) arrays of the generic scalar `T`; parameters converted by `T::from`.
    Generic,
}

struct Ctx<'a> {
    model: &'a Model,
    dy: &'a Dynamics<'a>,
}

impl Ctx<'_> {
    fn id(&self, s: &Sym) -> NodeId {
        s.id(self.dy.ctx)
    }

    fn body(
        &self,
        args: Args,
        outputs: Vec<(String, NodeId)>,
        checked: bool,
        with_u: bool,
        tail: Option<&str>,
        indent: usize,
    ) -> String {
        let model = self.model;
        let leaf = move |v: Var| match (v, args) {
            (Var::Param(i), Args::Generic) => {
                format!("T::from(p.{})", names::field(&model.params[i].name))
            }
            (Var::Param(i), _) => format!("p.{}", names::field(&model.params[i].name)),
            (Var::Coord(i), Args::Coordinates | Args::Generic) => format!("q[{i}]"),
            (Var::Vel(i), Args::Coordinates | Args::Generic) => format!("qd[{i}]"),
            (Var::Coord(i), Args::State) => format!("x[{}]", 2 * i),
            (Var::Vel(i), Args::State) => format!("x[{}]", 2 * i + 1),
            (Var::Input(i), _) => format!("u[{i}]"),
        };
        let leaf_name = move |v: Var| names::leaf_name(model, v);
        let pivots = if checked {
            self.dy
                .ldl
                .d
                .iter()
                .enumerate()
                .filter(|(_, d)| d.as_const().is_none())
                .map(|(j, d)| (j, self.id(d)))
                .collect()
        } else {
            Vec::new()
        };
        let graph = self.dy.ctx.borrow();
        // Only check the pivots this function actually depends on.
        let needed = graph.reachable(&outputs.iter().map(|o| o.1).collect::<Vec<_>>());
        let pivots: Vec<(usize, NodeId)> = pivots
            .into_iter()
            .filter(|&(_, id): &(usize, NodeId)| needed.get(id as usize).copied().unwrap_or(false))
            .collect();
        let finite = if checked {
            let nx = 2 * self.dy.nq;
            let mut f: Vec<String> = (0..nx).map(|i| format!("x[{i}]")).collect();
            if with_u {
                f.extend((0..self.dy.nu).map(|j| format!("u[{j}]")));
            }
            f
        } else {
            Vec::new()
        };
        render(
            &graph,
            &Body {
                leaf: &leaf,
                leaf_name: &leaf_name,
                outputs,
                pivots,
                finite,
                tail: tail.map(str::to_string),
                generic: matches!(args, Args::Generic),
            },
            indent,
        )
    }

    fn vector(&self, sink: &str, v: &[Sym]) -> Vec<(String, NodeId)> {
        v.iter()
            .enumerate()
            .filter(|(_, s)| !s.is_zero())
            .map(|(i, s)| (format!("{sink}({i}, {{}});"), self.id(s)))
            .collect()
    }

    fn matrix(&self, sink: &str, m: &[Vec<Sym>]) -> Vec<(String, NodeId)> {
        let mut out = Vec::new();
        for (i, row) in m.iter().enumerate() {
            for (j, s) in row.iter().enumerate() {
                if !s.is_zero() {
                    out.push((format!("{sink}({i}, {j}, {{}});"), self.id(s)));
                }
            }
        }
        out
    }
}

/// Generates the items for `model`, derived as `dy`, on the unit struct `ty`.
///
/// `source_abs` is the absolute path of the model file (for `include_str!`, which also makes
/// cargo rebuild when the file changes); `source_path` is the path as the user wrote it.
///
/// `lin` is the same model, possibly with another (verified-equal) form of `C q'`, used for
/// the linearization only; `decl` is the model with `C q'` as declared, whose `M`, `C q'`,
/// `G` and `d` (and nothing derived from them) the generic-scalar functions evaluate.
pub fn emit(
    model: &Model,
    dy: &Dynamics,
    lin: &Dynamics,
    decl: &Dynamics,
    ty: &str,
    source_abs: &str,
    source_path: &str,
) -> Emitted {
    let c = Ctx { model, dy };
    let cl = Ctx { model, dy: lin };
    let (nq, nu) = (dy.nq, dy.nu);
    let nx = 2 * nq;
    let params = format!("{ty}Params");
    let mut s = String::new();
    let w = &mut s;

    let _ = writeln!(
        w,
        "// Generated by crane-derive from `{source_path}` (model `{}`): do not edit, edit the",
        model.name
    );
    let _ = writeln!(w, "// model file and rebuild. M(q) q'' + C(q, q') q' + G(q) + d(q, q') = S u, x = [q1, q1', ...].");
    let _ = writeln!(w, "// Each `core_*` function is straight-line code: `tN` are subexpressions shared by several");
    let _ = writeln!(
        w,
        "// outputs, `out(i, j, v)` writes a non-zero entry, the LDL' pivots of M are checked as"
    );
    let _ = writeln!(
        w,
        "// they are computed, and M is never inverted. The Jacobian A comes from forward-mode"
    );
    let _ = writeln!(
        w,
        "// duals at generation time (dq''/dx = M^-1 (dr/dx - dM/dx q''), r = S u - h)."
    );
    let _ = writeln!(
        w,
        "// `GenericLagrangian` evaluates only M, C q', G and d, over any scalar (tests' dual path).\n"
    );

    // --- parameters -------------------------------------------------------------------
    let _ = writeln!(
        w,
        "/// Parameters of the `{}` model (defaults from `{source_path}`).",
        model.name
    );
    let _ = writeln!(w, "#[derive(Clone, Copy, Debug, PartialEq)]");
    let _ = writeln!(w, "#[allow(non_snake_case, clippy::all)]");
    let _ = writeln!(w, "pub struct {params} {{");
    for p in &model.params {
        let _ = writeln!(w, "    /// {} [{}]", p.doc, p.unit);
        let _ = writeln!(w, "    pub {}: f64,", names::field(&p.name));
    }
    let _ = writeln!(w, "}}\n");
    let _ = writeln!(w, "impl ::core::default::Default for {params} {{");
    let _ = writeln!(w, "    fn default() -> Self {{");
    let _ = writeln!(w, "        {params} {{");
    for p in &model.params {
        let _ = writeln!(w, "            {}: {:?},", names::field(&p.name), p.default);
    }
    let _ = writeln!(w, "        }}\n    }}\n}}\n");
    let _ = writeln!(w, "#[allow(clippy::all)]");
    let _ = writeln!(w, "impl ::crane_runtime::Parameters for {params} {{");
    let _ = writeln!(w, "    fn values(&self) -> ::std::vec::Vec<f64> {{");
    let fields: Vec<String> = model
        .params
        .iter()
        .map(|p| format!("self.{}", names::field(&p.name)))
        .collect();
    let _ = writeln!(w, "        ::std::vec![{}]", fields.join(", "));
    let _ = writeln!(w, "    }}\n");
    let _ = writeln!(
        w,
        "    fn get(&self, name: &str) -> ::core::option::Option<f64> {{"
    );
    let _ = writeln!(w, "        match name {{");
    for p in &model.params {
        let _ = writeln!(
            w,
            "            {:?} => Some(self.{}),",
            p.name,
            names::field(&p.name)
        );
    }
    let _ = writeln!(w, "            _ => None,\n        }}\n    }}\n");
    let _ = writeln!(
        w,
        "    fn set(&mut self, name: &str, value: f64) -> ::core::result::Result<(), ::crane_runtime::UnknownParameter> {{"
    );
    let _ = writeln!(w, "        match name {{");
    for p in &model.params {
        let _ = writeln!(
            w,
            "            {:?} => self.{} = value,",
            p.name,
            names::field(&p.name)
        );
    }
    let known: Vec<String> = model
        .params
        .iter()
        .map(|p| format!("{:?}", p.name))
        .collect();
    let _ = writeln!(w, "            _ => {{");
    let _ = writeln!(
        w,
        "                return Err(::crane_runtime::UnknownParameter {{"
    );
    let _ = writeln!(w, "                    name: name.to_string(),");
    let _ = writeln!(
        w,
        "                    known: ::std::vec![{}],",
        known.join(", ")
    );
    let _ = writeln!(
        w,
        "                }})\n            }}\n        }}\n        Ok(())\n    }}\n}}\n"
    );

    // --- the unit struct's own traits ----------------------------------------------------
    let _ = writeln!(w, "impl ::core::clone::Clone for {ty} {{\n    fn clone(&self) -> Self {{\n        *self\n    }}\n}}\n");
    let _ = writeln!(w, "impl ::core::marker::Copy for {ty} {{}}\n");
    let _ = writeln!(w, "impl ::core::default::Default for {ty} {{\n    fn default() -> Self {{\n        {ty}\n    }}\n}}\n");
    let _ = writeln!(w, "impl ::core::fmt::Debug for {ty} {{\n    fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {{\n        f.write_str({ty:?})\n    }}\n}}\n");

    // --- straight-line cores and array functions --------------------------------------------
    let err = "::crane_runtime::DynamicsError";
    let _ = writeln!(
        w,
        "#[allow(non_snake_case, unused_variables, clippy::all, clippy::pedantic)]"
    );
    let _ = writeln!(w, "impl {ty} {{");
    let _ = writeln!(
        w,
        "    /// Number of generalized coordinates.\n    pub const NQ: usize = {nq};"
    );
    let _ = writeln!(
        w,
        "    /// Number of states (interleaved `[q1, q1', ...]`).\n    pub const NX: usize = {nx};"
    );
    let _ = writeln!(
        w,
        "    /// Number of inputs.\n    pub const NU: usize = {nu};\n"
    );

    let core = |w: &mut String,
                name: &str,
                doc: &str,
                args: &str,
                sinks: &str,
                ret: &str,
                body: String| {
        let _ = writeln!(w, "    /// {doc}");
        let _ = writeln!(w, "    #[inline(always)]");
        let _ = writeln!(w, "    fn {name}(p: &{params}, {args}, {sinks}){ret} {{");
        w.push_str(&body);
        let _ = writeln!(w, "    }}\n");
    };
    let vsink = |n: &str| format!("mut {n}: impl FnMut(usize, f64)");
    let msink = |n: &str| format!("mut {n}: impl FnMut(usize, usize, f64)");
    let qa = format!("q: &[f64; {nq}]");
    let qda = format!("qd: &[f64; {nq}]");
    let xa = format!("x: &[f64; {nx}]");
    let ua = format!("u: &[f64; {nu}]");
    let res = format!(" -> ::core::result::Result<(), {err}>");

    core(
        w,
        "core_mass_matrix",
        "`M(q)`: writes the non-zero entries.",
        &qa,
        &msink("out"),
        "",
        c.body(
            Args::Coordinates,
            c.matrix("out", &dy.mass),
            false,
            false,
            None,
            8,
        ),
    );
    core(
        w,
        "core_coriolis_qd",
        "`C(q, q') q'`: writes the non-zero entries.",
        &format!("{qa}, {qda}"),
        &vsink("out"),
        "",
        c.body(
            Args::Coordinates,
            c.vector("out", &dy.cqd),
            false,
            false,
            None,
            8,
        ),
    );
    core(
        w,
        "core_gravity",
        "`G(q)`: writes the non-zero entries.",
        &qa,
        &vsink("out"),
        "",
        c.body(
            Args::Coordinates,
            c.vector("out", &dy.gravity),
            false,
            false,
            None,
            8,
        ),
    );
    core(
        w,
        "core_dissipation",
        "`d(q, q')`: writes the non-zero entries.",
        &format!("{qa}, {qda}"),
        &vsink("out"),
        "",
        c.body(
            Args::Coordinates,
            c.vector("out", &dy.dissipation),
            false,
            false,
            None,
            8,
        ),
    );
    if let Some(v) = &dy.potential {
        core(
            w,
            "core_potential",
            "`V(q)`.",
            &qa,
            &vsink("out"),
            "",
            c.body(
                Args::Coordinates,
                c.vector("out", std::slice::from_ref(v)),
                false,
                false,
                None,
                8,
            ),
        );
    }
    core(
        w,
        "core_f",
        "`f(x)`: writes the non-zero entries; checks `x` and the LDL' pivots.",
        &xa,
        &vsink("out"),
        &res,
        c.body(
            Args::State,
            c.vector("out", &dy.f),
            true,
            false,
            Some("Ok(())"),
            8,
        ),
    );
    core(
        w,
        "core_g",
        "`g(x)`: writes the non-zero entries; checks `x` and the LDL' pivots.",
        &xa,
        &msink("out"),
        &res,
        c.body(
            Args::State,
            c.matrix("out", &dy.g),
            true,
            false,
            Some("Ok(())"),
            8,
        ),
    );
    core(
        w,
        "core_xdot",
        "`x' = f(x) + g(x) u` with one solve of `M q'' = S u - h`.",
        &format!("{xa}, {ua}"),
        &vsink("out"),
        &res,
        c.body(
            Args::State,
            c.vector("out", &dy.xdot),
            true,
            true,
            Some("Ok(())"),
            8,
        ),
    );
    let mut lin_out = cl.vector("out_x", &lin.xdot);
    lin_out.extend(cl.matrix("out_a", &lin.a));
    lin_out.extend(cl.matrix("out_b", &lin.g));
    core(
        w,
        "core_linearize",
        "`x'`, `A = d(f + g u)/dx` and `B = g(x)` in one pass.",
        &format!("{xa}, {ua}"),
        &format!("{}, {}, {}", vsink("out_x"), msink("out_a"), msink("out_b")),
        &res,
        cl.body(Args::State, lin_out, true, true, Some("Ok(())"), 8),
    );

    // Plain-array API.
    let arr = |n: usize| format!("[f64; {n}]");
    let mat = |r: usize, c: usize| format!("[[f64; {c}]; {r}]");
    let pub_fn = |w: &mut String, doc: &str, sig: String, body: &str| {
        let _ = writeln!(w, "    /// {doc}");
        let _ = writeln!(w, "    #[inline]");
        let _ = writeln!(w, "    pub fn {sig} {{");
        for l in body.lines() {
            let _ = writeln!(w, "        {l}");
        }
        let _ = writeln!(w, "    }}\n");
    };
    pub_fn(w, "`M(q)`, row-major.", format!("mass_matrix_array(p: &{params}, {qa}) -> {}", mat(nq, nq)),
        &format!("let mut m = [[0.0; {nq}]; {nq}];\nSelf::core_mass_matrix(p, q, |i, j, v| m[i][j] = v);\nm"));
    pub_fn(
        w,
        "`C(q, q') q'`.",
        format!(
            "coriolis_qd_array(p: &{params}, {qa}, {qda}) -> {}",
            arr(nq)
        ),
        &format!("let mut c = [0.0; {nq}];\nSelf::core_coriolis_qd(p, q, qd, |i, v| c[i] = v);\nc"),
    );
    pub_fn(
        w,
        "`G(q)`.",
        format!("gravity_array(p: &{params}, {qa}) -> {}", arr(nq)),
        &format!("let mut g = [0.0; {nq}];\nSelf::core_gravity(p, q, |i, v| g[i] = v);\ng"),
    );
    pub_fn(
        w,
        "`d(q, q')`.",
        format!(
            "dissipation_array(p: &{params}, {qa}, {qda}) -> {}",
            arr(nq)
        ),
        &format!("let mut d = [0.0; {nq}];\nSelf::core_dissipation(p, q, qd, |i, v| d[i] = v);\nd"),
    );
    pub_fn(
        w,
        "`V(q)`, if the model declares a potential.",
        format!("potential_value(p: &{params}, {qa}) -> ::core::option::Option<f64>"),
        &if dy.potential.is_some() {
            "let mut v = 0.0;\nSelf::core_potential(p, q, |_, x| v = x);\nSome(v)".to_string()
        } else {
            "None".to_string()
        },
    );
    let mut s_entries = String::new();
    for (i, row) in dy.input_map.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            if *v != 0.0 {
                let _ = writeln!(s_entries, "s[{i}][{j}] = {v:?};");
            }
        }
    }
    pub_fn(
        w,
        "`S`, the map from inputs to generalized forces.",
        format!("input_map_array() -> {}", mat(nq, nu)),
        &format!("let mut s = [[0.0; {nu}]; {nq}];\n{s_entries}s"),
    );
    pub_fn(
        w,
        "`f(x)`.",
        format!(
            "f_array(p: &{params}, {xa}) -> ::core::result::Result<{}, {err}>",
            arr(nx)
        ),
        &format!("let mut f = [0.0; {nx}];\nSelf::core_f(p, x, |i, v| f[i] = v)?;\nOk(f)"),
    );
    pub_fn(
        w,
        "`g(x)`, row-major.",
        format!(
            "g_array(p: &{params}, {xa}) -> ::core::result::Result<{}, {err}>",
            mat(nx, nu)
        ),
        &format!(
            "let mut g = [[0.0; {nu}]; {nx}];\nSelf::core_g(p, x, |i, j, v| g[i][j] = v)?;\nOk(g)"
        ),
    );
    pub_fn(
        w,
        "`x' = f(x) + g(x) u`.",
        format!(
            "xdot_array(p: &{params}, {xa}, {ua}) -> ::core::result::Result<{}, {err}>",
            arr(nx)
        ),
        &format!("let mut xd = [0.0; {nx}];\nSelf::core_xdot(p, x, u, |i, v| xd[i] = v)?;\nOk(xd)"),
    );
    pub_fn(w, "`(x', A, B)` at `(x, u)`, matrices row-major (paper eqs. 18-19).",
        format!("linearize_array(p: &{params}, {xa}, {ua}) -> ::core::result::Result<({}, {}, {}), {err}>", arr(nx), mat(nx, nx), mat(nx, nu)),
        &format!("let mut xd = [0.0; {nx}];\nlet mut a = [[0.0; {nx}]; {nx}];\nlet mut b = [[0.0; {nu}]; {nx}];\nSelf::core_linearize(p, x, u, |i, v| xd[i] = v, |i, j, v| a[i][j] = v, |i, j, v| b[i][j] = v)?;\nOk((xd, a, b))"));
    let _ = writeln!(w, "}}\n");

    // --- the trait ----------------------------------------------------------------------
    let na = "::crane_runtime::nalgebra";
    let sv = |n: usize| format!("{na}::SVector<f64, {n}>");
    let sm = |r: usize, c: usize| format!("{na}::SMatrix<f64, {r}, {c}>");
    let info_static = info_name(ty);
    let _ = writeln!(
        w,
        "impl ::crane_runtime::CraneModel<{nq}, {nx}, {nu}> for {ty} {{"
    );
    let _ = writeln!(w, "    type Params = {params};\n");
    let tr = |w: &mut String, sig: String, body: &str| {
        let _ = writeln!(w, "    #[inline]");
        let _ = writeln!(w, "    fn {sig} {{");
        for l in body.lines() {
            let _ = writeln!(w, "        {l}");
        }
        let _ = writeln!(w, "    }}\n");
    };
    tr(
        w,
        "info() -> &'static ::crane_runtime::ModelInfo".into(),
        &format!("&{info_static}"),
    );
    let q_nal = format!("q: &{}", sv(nq));
    let qd_nal = format!("qd: &{}", sv(nq));
    let x_nal = format!("x: &{}", sv(nx));
    let u_nal = format!("u: &{}", sv(nu));
    tr(w, format!("mass_matrix(p: &Self::Params, {q_nal}) -> {}", sm(nq, nq)),
        &format!("let mut m = <{}>::zeros();\nSelf::core_mass_matrix(p, &q.data.0[0], |i, j, v| m[(i, j)] = v);\nm", sm(nq, nq)));
    tr(w, format!("coriolis_qd(p: &Self::Params, {q_nal}, {qd_nal}) -> {}", sv(nq)),
        &format!("let mut c = <{}>::zeros();\nSelf::core_coriolis_qd(p, &q.data.0[0], &qd.data.0[0], |i, v| c[i] = v);\nc", sv(nq)));
    tr(
        w,
        format!("gravity(p: &Self::Params, {q_nal}) -> {}", sv(nq)),
        &format!(
            "let mut g = <{}>::zeros();\nSelf::core_gravity(p, &q.data.0[0], |i, v| g[i] = v);\ng",
            sv(nq)
        ),
    );
    tr(w, format!("dissipation(p: &Self::Params, {q_nal}, {qd_nal}) -> {}", sv(nq)),
        &format!("let mut d = <{}>::zeros();\nSelf::core_dissipation(p, &q.data.0[0], &qd.data.0[0], |i, v| d[i] = v);\nd", sv(nq)));
    tr(
        w,
        format!("potential(p: &Self::Params, {q_nal}) -> ::core::option::Option<f64>"),
        "Self::potential_value(p, &q.data.0[0])",
    );
    tr(
        w,
        format!("input_map() -> {}", sm(nq, nu)),
        &format!(
            "let s = Self::input_map_array();\n<{}>::from_fn(|i, j| s[i][j])",
            sm(nq, nu)
        ),
    );
    tr(
        w,
        format!(
            "f(p: &Self::Params, {x_nal}) -> ::core::result::Result<{}, {err}>",
            sv(nx)
        ),
        &format!(
            "let mut f = <{}>::zeros();\nSelf::core_f(p, &x.data.0[0], |i, v| f[i] = v)?;\nOk(f)",
            sv(nx)
        ),
    );
    tr(w, format!("g(p: &Self::Params, {x_nal}) -> ::core::result::Result<{}, {err}>", sm(nx, nu)),
        &format!("let mut g = <{}>::zeros();\nSelf::core_g(p, &x.data.0[0], |i, j, v| g[(i, j)] = v)?;\nOk(g)", sm(nx, nu)));
    tr(w, format!("xdot(p: &Self::Params, {x_nal}, {u_nal}) -> ::core::result::Result<{}, {err}>", sv(nx)),
        &format!("let mut xd = <{}>::zeros();\nSelf::core_xdot(p, &x.data.0[0], &u.data.0[0], |i, v| xd[i] = v)?;\nOk(xd)", sv(nx)));
    tr(w, format!("linearize(p: &Self::Params, {x_nal}, {u_nal}) -> ::core::result::Result<::crane_runtime::Linearization<{nx}, {nu}>, {err}>"),
        &format!("let mut l = ::crane_runtime::Linearization {{\n    xdot: <{}>::zeros(),\n    a: <{}>::zeros(),\n    b: <{}>::zeros(),\n}};\nlet (xd, a, b) = (&mut l.xdot, &mut l.a, &mut l.b);\nSelf::core_linearize(\n    p,\n    &x.data.0[0],\n    &u.data.0[0],\n    |i, v| xd[i] = v,\n    |i, j, v| a[(i, j)] = v,\n    |i, j, v| b[(i, j)] = v,\n)?;\nOk(l)", sv(nx), sm(nx, nx), sm(nx, nu)));
    let _ = writeln!(w, "}}\n");

    emit_generic(w, &Ctx { model, dy: decl }, ty, &params);

    let info = info_text(model, ty, &s, source_abs, source_path);
    Emitted {
        #[cfg(test)]
        lines: s.lines().count(),
        code: s,
        info,
    }
}

/// `impl GenericLagrangian for ty`: `M`, `C q'`, `G` and `d` as straight-line code over the
/// scalar `T: Real`, from the same graph nodes as the `f64` cores but without any of the
/// generator's derived quantities (no symbolic Jacobian, no LDL' solve).
fn emit_generic(w: &mut String, c: &Ctx, ty: &str, params: &str) {
    let (nq, nu) = (c.dy.nq, c.dy.nu);
    let nx = 2 * nq;
    let real = "::crane_runtime::dual::Real";
    let _ = writeln!(
        w,
        "#[allow(non_snake_case, unused_variables, unused_mut, clippy::all, clippy::pedantic)]"
    );
    let _ = writeln!(
        w,
        "impl ::crane_runtime::model::GenericLagrangian<{nq}, {nx}, {nu}> for {ty} {{"
    );
    let qa = format!("q: &[T; {nq}]");
    let qda = format!("qd: &[T; {nq}]");
    let vector = |v: &[Sym]| -> Vec<(String, NodeId)> {
        v.iter()
            .enumerate()
            .filter(|(_, s)| !s.is_zero())
            .map(|(i, s)| (format!("out[{i}] = {{}};"), c.id(s)))
            .collect()
    };
    let mut mass = Vec::new();
    for (i, row) in c.dy.mass.iter().enumerate() {
        for (j, s) in row.iter().enumerate() {
            if !s.is_zero() {
                mass.push((format!("out[{i}][{j}] = {{}};"), c.id(s)));
            }
        }
    }
    let functions = [
        (
            "mass_matrix_generic",
            qa.clone(),
            format!("[[T; {nq}]; {nq}]"),
            format!("[[T::from(0.0); {nq}]; {nq}]"),
            mass,
        ),
        (
            "coriolis_qd_generic",
            format!("{qa}, {qda}"),
            format!("[T; {nq}]"),
            format!("[T::from(0.0); {nq}]"),
            vector(&c.dy.cqd),
        ),
        (
            "gravity_generic",
            qa.clone(),
            format!("[T; {nq}]"),
            format!("[T::from(0.0); {nq}]"),
            vector(&c.dy.gravity),
        ),
        (
            "dissipation_generic",
            format!("{qa}, {qda}"),
            format!("[T; {nq}]"),
            format!("[T::from(0.0); {nq}]"),
            vector(&c.dy.dissipation),
        ),
    ];
    for (k, (name, args, ret, zero, outputs)) in functions.into_iter().enumerate() {
        if k > 0 {
            w.push('\n');
        }
        let _ = writeln!(w, "    #[inline]");
        let _ = writeln!(
            w,
            "    fn {name}<T: {real}>(p: &{params}, {args}) -> {ret} {{"
        );
        let _ = writeln!(w, "        let mut out = {zero};");
        w.push_str(&c.body(Args::Generic, outputs, false, false, Some("out"), 8));
        let _ = writeln!(w, "    }}");
    }
    let _ = writeln!(w, "}}");
}

fn info_name(ty: &str) -> String {
    format!("__CRANE_MODEL_INFO_{}", ty.to_uppercase())
}

fn info_text(model: &Model, ty: &str, code: &str, source_abs: &str, source_path: &str) -> String {
    let mut w = String::new();
    let _ = writeln!(w, "#[doc(hidden)]");
    let _ = writeln!(w, "#[allow(non_upper_case_globals, clippy::all)]");
    let _ = writeln!(
        w,
        "static {}: ::crane_runtime::ModelInfo = ::crane_runtime::ModelInfo {{",
        info_name(ty)
    );
    let _ = writeln!(w, "    name: {:?},", model.name);
    let _ = writeln!(w, "    doc: {:?},", model.doc);
    let _ = writeln!(w, "    coordinates: &[");
    for c in &model.coordinates {
        let _ = writeln!(
            w,
            "        ::crane_runtime::CoordinateInfo {{ name: {:?}, velocity: {:?}, unit: {:?}, doc: {:?}, range: ({:?}, {:?}) }},",
            c.name, c.velocity, c.unit, c.doc, c.range.0, c.range.1
        );
    }
    let _ = writeln!(w, "    ],");
    let states: Vec<String> = model
        .coordinates
        .iter()
        .flat_map(|c| [format!("{:?}", c.name), format!("{:?}", c.velocity)])
        .collect();
    let _ = writeln!(w, "    states: &[{}],", states.join(", "));
    let _ = writeln!(w, "    inputs: &[");
    for i in &model.inputs {
        let limits = match i.limits {
            Some((lo, hi)) => format!("Some(({lo:?}, {hi:?}))"),
            None => "None".into(),
        };
        let _ = writeln!(
            w,
            "        ::crane_runtime::InputInfo {{ name: {:?}, drives: {}, unit: {:?}, doc: {:?}, limits: {limits} }},",
            i.name, i.drives, i.unit, i.doc
        );
    }
    let _ = writeln!(w, "    ],");
    let _ = writeln!(w, "    params: &[");
    for p in &model.params {
        let _ = writeln!(
            w,
            "        ::crane_runtime::ParamInfo {{ name: {:?}, default: {:?}, unit: {:?}, doc: {:?} }},",
            p.name, p.default, p.unit, p.doc
        );
    }
    let _ = writeln!(w, "    ],");
    let outputs: Vec<String> = model.outputs.iter().map(|o| o.to_string()).collect();
    let _ = writeln!(w, "    outputs: &[{}],", outputs.join(", "));
    let _ = writeln!(w, "    source_path: {source_path:?},");
    let _ = writeln!(w, "    source: include_str!({source_abs:?}),");
    let _ = writeln!(w, "    generated: {code:?},");
    let _ = writeln!(w, "}};");
    // The bytes are what makes cargo re-run the macro when the model file changes.
    let _ = writeln!(w, "const _: &[u8] = include_bytes!({source_abs:?});");
    w
}
