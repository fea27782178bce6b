//! Model-language expressions -> any [`RuleScalar`] (symbolic, dual or `f64`).

use crate::ir::Var;
use crate::parse::ast::{BinOp, Expr, Func, Symbol};
use crane_math::rules::RuleScalar;

/// The leaf a resolved symbol stands for.
pub fn var_of(s: Symbol) -> Var {
    match s {
        Symbol::Param(i) => Var::Param(i),
        Symbol::Coord(i) => Var::Coord(i),
        Symbol::Velocity(i) => Var::Vel(i),
    }
}

/// The value of `e` if it contains no symbol (for exponents).
pub fn constant_value(e: &Expr) -> Option<f64> {
    Some(match e {
        Expr::Num(v, _) => *v,
        Expr::Sym(..) => return None,
        Expr::Neg(a, _) => -constant_value(a)?,
        Expr::Call(f, a, _) => f.eval(constant_value(a)?),
        Expr::Bin(op, a, b, _) => {
            let (a, b) = (constant_value(a)?, constant_value(b)?);
            match op {
                BinOp::Add => a + b,
                BinOp::Sub => a - b,
                BinOp::Mul => a * b,
                BinOp::Div => a / b,
                BinOp::Pow => a.powf(b),
            }
        }
    })
}

/// Builds `e` over `T`, with leaves from `leaf`.
///
/// `a^n` with a constant integer `n` becomes `powi`, `a^0.5` becomes `sqrt`, any other power
/// `exp(b ln a)` (defined for `a > 0` only, as in the model language).
pub fn lower<T: RuleScalar>(e: &Expr, leaf: &mut impl FnMut(Var) -> T) -> T {
    match e {
        Expr::Num(v, _) => T::constant(*v),
        Expr::Sym(s, _) => leaf(var_of(*s)),
        Expr::Neg(a, _) => lower(a, leaf).neg(),
        Expr::Call(f, a, _) => lower(a, leaf).apply(*f),
        Expr::Bin(op, a, b, _) => {
            let la = lower(a, leaf);
            if *op == BinOp::Pow {
                return match constant_value(b) {
                    Some(n) if n.fract() == 0.0 && n.abs() <= 64.0 => la.powi(n as i32),
                    Some(0.5) => la.apply(Func::Sqrt),
                    _ => lower(b, leaf).mul(&la.apply(Func::Ln)).apply(Func::Exp),
                };
            }
            let lb = lower(b, leaf);
            match op {
                BinOp::Add => la.add(&lb),
                BinOp::Sub => la.sub(&lb),
                BinOp::Mul => la.mul(&lb),
                BinOp::Div => la.div(&lb),
                BinOp::Pow => unreachable!("handled above"),
            }
        }
    }
}
