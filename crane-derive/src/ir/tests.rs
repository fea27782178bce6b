use super::*;
use crate::parse::ast::Func;
use crane_math::rules::RuleScalar;

fn ctx() -> Ctx {
    Ctx::new(Graph::new())
}

fn point(q: &[f64]) -> Point {
    Point {
        q: q.to_vec(),
        ..Point::default()
    }
}

fn value(ctx: &Ctx, s: Sym, q: &[f64]) -> f64 {
    eval(ctx, &[s.id(ctx)], &point(q))[0]
}

#[test]
fn equal_expressions_share_one_node() {
    let c = ctx();
    let x = Sym::var(&c, Var::Coord(0));
    let y = Sym::var(&c, Var::Coord(1));
    let e1 = x.mul(&y).apply(Func::Sin).add(&x);
    let n = c.borrow().len();
    let e2 = x.mul(&y).apply(Func::Sin).add(&x);
    assert!(e1.same(&e2));
    assert_eq!(c.borrow().len(), n, "rebuilding added nodes");
}

#[test]
fn commutative_operands_are_ordered() {
    let c = ctx();
    let x = Sym::var(&c, Var::Coord(0));
    let y = Sym::var(&c, Var::Param(3));
    assert!(x.add(&y).same(&y.add(&x)));
    assert!(x.mul(&y).same(&y.mul(&x)));
    assert!(!x.sub(&y).same(&y.sub(&x)));
}

#[test]
fn algebraic_identities_simplify() {
    let c = ctx();
    let x = Sym::var(&c, Var::Coord(0));
    let zero = Sym::Const(0.0);
    let one = Sym::Const(1.0);
    assert!(x.mul(&zero).is_zero());
    assert!(zero.mul(&x).is_zero());
    assert!(x.mul(&one).same(&x));
    assert!(x.add(&zero).same(&x));
    assert!(x.neg().neg().same(&x));
    assert!(x.sub(&x).is_zero());
    assert!(x.div(&x).as_const() == Some(1.0));
    assert!(x.mul(&x).same(&x.powi(2)));
    assert!(x.powi(2).powi(3).same(&x.powi(6)));
    assert!(x.powi(2).mul(&x).same(&x.powi(3)));
    assert!(x.neg().powi(2).same(&x.powi(2)));
    assert!(x.neg().apply(Func::Cos).same(&x.apply(Func::Cos)));
    assert!(x.neg().apply(Func::Sin).same(&x.apply(Func::Sin).neg()));
    assert!(x.add(&x.neg()).is_zero());
    // Constant folding, also through nodes placed in the graph.
    let k = Sym::Const(2.0).mul(&Sym::Const(3.0)).add(&x.sub(&x));
    assert_eq!(k.as_const(), Some(6.0));
    assert!(Sym::Const(2.0)
        .mul(&Sym::Const(3.0).mul(&x))
        .same(&Sym::Const(6.0).mul(&x)));
    // Numerically the simplified forms keep their value.
    let e = x.powi(2).mul(&x).div(&Sym::Const(4.0)).sub(&x.neg());
    let v = value(&c, e, &[1.7]);
    assert!((v - (1.7f64.powi(3) / 4.0 + 1.7)).abs() < 1e-14);
}

/// Central difference of `build` at `x0` vs the dual tangent, relative.
fn check_derivative(build: impl for<'a, 'g> Fn(&'a SymDual<'g>) -> SymDual<'g>, x0: f64) {
    let c = ctx();
    let x = SymDual::seed(Sym::var(&c, Var::Coord(0)), 0);
    let y = build(&x);
    let dy = value(&c, y.tangent(0), &[x0]);
    let f = |v: f64| value(&c, y.value, &[v]);
    let h = 1e-5 * (1.0 + x0.abs());
    let fd = (f(x0 + h) - f(x0 - h)) / (2.0 * h);
    let err = (dy - fd).abs() / (1.0 + fd.abs());
    assert!(
        err < 1e-8,
        "derivative {dy} vs central difference {fd} at {x0}"
    );
}

#[test]
fn every_rule_matches_central_differences() {
    for f in Func::ALL {
        for &x0 in &[0.37, 1.3, -0.8] {
            if matches!(f, Func::Sqrt | Func::Ln) && x0 < 0.0 {
                continue;
            }
            check_derivative(|x| x.apply(f), x0);
        }
    }
    for n in [-3, -1, 0, 1, 2, 5] {
        check_derivative(|x| x.powi(n), 0.9);
    }
}

#[test]
fn chain_product_and_quotient_rules() {
    check_derivative(|x| x.mul(x).apply(Func::Sin).apply(Func::Exp), 0.6);
    check_derivative(|x| x.apply(Func::Sin).mul(&x.apply(Func::Cos).powi(3)), 1.1);
    check_derivative(
        |x| {
            x.apply(Func::Tan)
                .div(&SymDual::constant(1.0).add(&x.powi(2)))
        },
        -0.4,
    );
    check_derivative(
        |x| {
            SymDual::constant(1.0)
                .div(x)
                .sub(&x.apply(Func::Sqrt).apply(Func::Ln))
        },
        2.3,
    );
    check_derivative(|x| x.neg().apply(Func::Abs).mul(x), -0.7);
}

#[test]
fn sparse_tangents_prune_structural_zeros() {
    let c = ctx();
    let x = SymDual::seed(Sym::var(&c, Var::Coord(0)), 0);
    let y = SymDual::seed(Sym::var(&c, Var::Coord(1)), 1);
    let p = SymDual::constant_sym(Sym::var(&c, Var::Param(0)));
    let e = x.apply(Func::Sin).mul(&p);
    assert_eq!(e.tangents.len(), 1);
    assert_eq!(e.tangents[0].0, 0);
    assert!(x.sub(&x).tangents.is_empty());
    assert!(p.mul(&p).apply(Func::Cos).tangents.is_empty());
    assert!(x.add(&y).sub(&y).tangents.iter().all(|(k, _)| *k == 0));
    // A derivative-free operand adds no derivative nodes.
    let n = c.borrow().len();
    let _ = p.apply(Func::Exp);
    assert_eq!(c.borrow().len(), n + 1);
}

#[test]
fn map_with_duals_differentiates_built_graphs() {
    let c = ctx();
    let x = Sym::var(&c, Var::Coord(0));
    let y = Sym::var(&c, Var::Coord(1));
    let e = x.mul(&y).apply(Func::Sin).div(&y.powi(2));
    let d = map(&c, &[e.id(&c)], |v| match v {
        Var::Coord(i) => SymDual::seed(Sym::var(&c, v), i),
        _ => SymDual::constant_sym(Sym::var(&c, v)),
    });
    let (x0, y0) = (0.4, 1.3);
    let dx = value(&c, d[0].tangent(0), &[x0, y0]);
    let dy = value(&c, d[0].tangent(1), &[x0, y0]);
    let ex = y0 * (x0 * y0).cos() / (y0 * y0);
    let ey = x0 * (x0 * y0).cos() / (y0 * y0) - 2.0 * (x0 * y0).sin() / y0.powi(3);
    assert!((dx - ex).abs() < 1e-14 && (dy - ey).abs() < 1e-14);
}
