//! [`Dual`]: a forward-mode dual number with `N` tangent directions.

use super::rules::{self, Func, RuleScalar};
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// `re + sum_k eps[k] e_k` with `e_j e_k = 0`: the value and gradient of a function of `N`
/// seeded variables, carried through arithmetic.
///
/// Every elementary function's derivative comes from [`rules::derivative`], the table the
/// code generator uses too.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const N: usize> {
    /// The value.
    pub re: f64,
    /// The derivatives with respect to the `N` seeded variables.
    pub eps: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// A constant (all derivatives zero).
    pub const fn constant(re: f64) -> Self {
        Dual { re, eps: [0.0; N] }
    }

    /// Variable number `k` with value `re`: its derivative is the unit vector `e_k`.
    ///
    /// Caveat: `k >= N` gives a constant.
    pub fn variable(re: f64, k: usize) -> Self {
        let mut d = Self::constant(re);
        if let Some(e) = d.eps.get_mut(k) {
            *e = 1.0;
        }
        d
    }

    /// The chain rule: `f(self)` given `f(re)` and `f'(re)`.
    #[inline]
    fn chain(self, value: f64, slope: f64) -> Self {
        let mut eps = self.eps;
        for e in &mut eps {
            *e *= slope;
        }
        Dual { re: value, eps }
    }
}

impl<const N: usize> Default for Dual<N> {
    fn default() -> Self {
        Self::constant(0.0)
    }
}

impl<const N: usize> From<f64> for Dual<N> {
    fn from(re: f64) -> Self {
        Self::constant(re)
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(mut self, rhs: Self) -> Self {
        self.re += rhs.re;
        for (a, b) in self.eps.iter_mut().zip(rhs.eps) {
            *a += b;
        }
        self
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, rhs: Self) -> Self {
        self.re -= rhs.re;
        for (a, b) in self.eps.iter_mut().zip(rhs.eps) {
            *a -= b;
        }
        self
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(self, rhs: Self) -> Self {
        let mut eps = [0.0; N];
        for (k, e) in eps.iter_mut().enumerate() {
            *e = self.eps[k] * rhs.re + self.re * rhs.eps[k];
        }
        Dual {
            re: self.re * rhs.re,
            eps,
        }
    }
}

impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline]
    fn div(self, rhs: Self) -> Self {
        let q = self.re / rhs.re;
        let (da, db) = rules::div_partials(&rhs.re, &q);
        let mut eps = [0.0; N];
        for (k, e) in eps.iter_mut().enumerate() {
            *e = da * self.eps[k] + db * rhs.eps[k];
        }
        Dual { re: q, eps }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.chain(-self.re, -1.0)
    }
}

impl<const N: usize> AddAssign for Dual<N> {
    fn add_assign(&mut self, rhs: Self) {
        *self = *self + rhs;
    }
}

impl<const N: usize> SubAssign for Dual<N> {
    fn sub_assign(&mut self, rhs: Self) {
        *self = *self - rhs;
    }
}

impl<const N: usize> MulAssign for Dual<N> {
    fn mul_assign(&mut self, rhs: Self) {
        *self = *self * rhs;
    }
}

impl<const N: usize> RuleScalar for Dual<N> {
    fn constant(c: f64) -> Self {
        Dual::constant(c)
    }
    fn add(&self, rhs: &Self) -> Self {
        *self + *rhs
    }
    fn sub(&self, rhs: &Self) -> Self {
        *self - *rhs
    }
    fn mul(&self, rhs: &Self) -> Self {
        *self * *rhs
    }
    fn div(&self, rhs: &Self) -> Self {
        *self / *rhs
    }
    fn neg(&self) -> Self {
        -*self
    }
    fn apply(&self, f: Func) -> Self {
        let value = f.eval(self.re);
        self.chain(value, rules::derivative(f, &self.re, &value))
    }
    fn powi(&self, n: i32) -> Self {
        self.chain(self.re.powi(n), rules::powi_derivative(&self.re, n))
    }
    fn signum(&self) -> Self {
        Dual::constant(RuleScalar::signum(&self.re))
    }
}
