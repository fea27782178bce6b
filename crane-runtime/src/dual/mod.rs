//! Forward-mode dual numbers for run-time Jacobians of generic (hand-written) code.
//!
//! The derivative of every elementary function comes from [`rules`] (the `crane-math` crate),
//! the same table the code generator differentiates with at generation time.

pub use crane_math::rules;

mod jacobian;
mod number;
mod real;

pub use jacobian::{seed, unseed};
pub use number::Dual;
pub use real::Real;

#[cfg(test)]
mod tests {
    use super::rules::{Func, RuleScalar};
    use super::*;

    /// Every rule against a central difference of `f64` evaluation.
    #[test]
    fn every_rule_matches_central_differences() {
        for f in Func::ALL {
            for &x in &[0.3, 0.7, 1.9, -0.4] {
                if matches!(f, Func::Sqrt | Func::Ln) && x <= 0.0 {
                    continue;
                }
                let d = Dual::<1>::variable(x, 0).apply(f);
                let h = 1e-6;
                let fd = (f.eval(x + h) - f.eval(x - h)) / (2.0 * h);
                assert!(
                    (d.eps[0] - fd).abs() <= 1e-8 * (1.0 + fd.abs()),
                    "{f:?} at {x}"
                );
                assert_eq!(d.re, f.eval(x));
            }
        }
    }

    #[test]
    fn product_quotient_and_power_rules() {
        let x = Dual::<2>::variable(1.3, 0);
        let y = Dual::<2>::variable(-0.7, 1);
        let z = x * y / (x + Dual::constant(2.0));
        // d/dx [xy/(x+2)] = 2y/(x+2)^2, d/dy = x/(x+2)
        assert!((z.eps[0] - 2.0 * -0.7 / 3.3f64.powi(2)).abs() < 1e-15);
        assert!((z.eps[1] - 1.3 / 3.3).abs() < 1e-15);
        let p = x.powi(3);
        assert!((p.eps[0] - 3.0 * 1.3f64.powi(2)).abs() < 1e-14);
        assert_eq!(p.eps[1], 0.0);
    }
}
