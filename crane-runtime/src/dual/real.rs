//! [`Real`]: the scalar interface of generic (hand-written) model code, for `f64` and [`Dual`].

use super::rules::{Func, RuleScalar};
use super::Dual;
use core::fmt::Debug;
use core::ops::{Add, Div, Mul, Neg, Sub};

/// A real scalar that generic model code can be written over; `f64` gives values, [`Dual`]
/// gives values and derivatives.
pub trait Real:
    RuleScalar
    + Copy
    + Debug
    + PartialEq
    + 'static
    + From<f64>
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The value part (the number itself for `f64`).
    fn re(&self) -> f64;
    /// `sin(self)`.
    fn sin(self) -> Self {
        self.apply(Func::Sin)
    }
    /// `cos(self)`.
    fn cos(self) -> Self {
        self.apply(Func::Cos)
    }
    /// `sqrt(self)`.
    fn sqrt(self) -> Self {
        self.apply(Func::Sqrt)
    }
    /// `self^2`.
    fn sq(self) -> Self {
        self * self
    }
}

impl Real for f64 {
    fn re(&self) -> f64 {
        *self
    }
}

impl<const N: usize> Real for Dual<N> {
    fn re(&self) -> f64 {
        self.re
    }
}
