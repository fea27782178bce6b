//! `impl GenericLagrangian for X`: `M`, `C q'`, `G` and `d` as straight-line code over the
//! scalar `T: Real`, from the same graph nodes as the `f64` cores but without any of the
//! generator's derived quantities (no symbolic Jacobian, no LDL' solve) and unchecked.

use super::body::{Check, Ctx, Leaves, Spec};
use std::fmt::Write;

/// `impl GenericLagrangian for {ty}`, from `c`, the model with `C q'` as declared.
pub fn emit(w: &mut String, c: &Ctx, ty: &str, params: &str) {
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
    let qqd = format!("{qa}, qd: &[T; {nq}]");
    let vector = |v: &[crate::ir::Sym]| {
        c.entries(
            v.iter()
                .enumerate()
                .map(|(i, s)| (format!("out[{i}] = {{}};"), s)),
            "",
        )
    };
    let mass = c.entries(
        c.dy.mass.iter().enumerate().flat_map(|(i, row)| {
            row.iter()
                .enumerate()
                .map(move |(j, s)| (format!("out[{i}][{j}] = {{}};"), s))
        }),
        "",
    );
    let vec_t = format!("[T; {nq}]");
    let vec_zero = format!("[T::from(0.0); {nq}]");
    let functions = [
        (
            "mass_matrix_generic",
            &qa,
            format!("[[T; {nq}]; {nq}]"),
            format!("[[T::from(0.0); {nq}]; {nq}]"),
            mass,
        ),
        (
            "coriolis_qd_generic",
            &qqd,
            vec_t.clone(),
            vec_zero.clone(),
            vector(&c.dy.cqd),
        ),
        (
            "gravity_generic",
            &qa,
            vec_t.clone(),
            vec_zero.clone(),
            vector(&c.dy.gravity),
        ),
        (
            "dissipation_generic",
            &qqd,
            vec_t,
            vec_zero,
            vector(&c.dy.dissipation),
        ),
    ];
    let spec = Spec {
        leaves: Leaves::Generic,
        check: Check::Nothing,
        tail: Some("out"),
    };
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
        w.push_str(&c.body(spec, outputs));
        let _ = writeln!(w, "    }}");
    }
    let _ = writeln!(w, "}}");
}
