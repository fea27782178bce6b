//! The derivative rules of every elementary function of the model language, written once.
//!
//! Used by `crane-runtime` (for the runtime `Dual` number) and by `crane-derive` (for the
//! symbolic forward-mode differentiator that runs at generation time). Both instantiate the
//! same generic rules with their own scalar type, so a rule can never disagree between the two
//! paths. The rules only see the [`RuleScalar`] trait below.

/// Elementary functions of the model language (`sin(x)` etc. in model files).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func {
    Sin,
    Cos,
    Tan,
    Sqrt,
    Exp,
    Ln,
    Abs,
}

impl Func {
    /// Every function, in a fixed order.
    pub const ALL: [Func; 7] = [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Sqrt,
        Func::Exp,
        Func::Ln,
        Func::Abs,
    ];

    /// The name used in model files and in emitted Rust (`f64::sin` etc.).
    pub const fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Sqrt => "sqrt",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Abs => "abs",
        }
    }

    /// Looks a function up by its model-file name.
    pub fn from_name(name: &str) -> Option<Func> {
        Func::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Evaluates the function on `f64`.
    pub fn eval(self, x: f64) -> f64 {
        match self {
            Func::Sin => crate::sin(x),
            Func::Cos => crate::cos(x),
            Func::Tan => crate::tan(x),
            Func::Sqrt => crate::sqrt(x),
            Func::Exp => crate::exp(x),
            Func::Ln => crate::ln(x),
            Func::Abs => crate::abs(x),
        }
    }
}

/// What a scalar type must offer for the rules to be written over it.
///
/// Implemented by `f64`, by the runtime dual number, and by the generator's symbolic
/// expression handle.
pub trait RuleScalar: Clone {
    /// A constant of this type.
    fn constant(c: f64) -> Self;
    /// `self + rhs`.
    fn add(&self, rhs: &Self) -> Self;
    /// `self - rhs`.
    fn sub(&self, rhs: &Self) -> Self;
    /// `self * rhs`.
    fn mul(&self, rhs: &Self) -> Self;
    /// `self / rhs`.
    fn div(&self, rhs: &Self) -> Self;
    /// `-self`.
    fn neg(&self) -> Self;
    /// `f(self)` for an elementary function.
    fn apply(&self, f: Func) -> Self;
    /// `self^n` for an integer power.
    fn powi(&self, n: i32) -> Self;
    /// The sign of `self` (`-1`, `0` or `1`); the derivative of `abs`.
    fn signum(&self) -> Self;
}

/// `f'(x)`, given `x` and the already computed value `fx = f(x)` (reused where the rule allows).
pub fn derivative<T: RuleScalar>(f: Func, x: &T, fx: &T) -> T {
    match f {
        Func::Sin => x.apply(Func::Cos),
        Func::Cos => x.apply(Func::Sin).neg(),
        // d tan = 1 + tan^2: reuses the value instead of computing cos^-2.
        Func::Tan => T::constant(1.0).add(&fx.mul(fx)),
        Func::Sqrt => T::constant(0.5).div(fx),
        Func::Exp => fx.clone(),
        Func::Ln => T::constant(1.0).div(x),
        Func::Abs => x.signum(),
    }
}

/// `d(x^n)/dx = n x^(n-1)` for an integer power.
pub fn powi_derivative<T: RuleScalar>(x: &T, n: i32) -> T {
    match n {
        0 => T::constant(0.0),
        1 => T::constant(1.0),
        2 => T::constant(2.0).mul(x),
        _ => T::constant(n as f64).mul(&x.powi(n - 1)),
    }
}

/// Partial derivatives `(d/da, d/db)` of `a / b`, given `q = a / b`.
pub fn div_partials<T: RuleScalar>(b: &T, q: &T) -> (T, T) {
    let inv_b = T::constant(1.0).div(b);
    let dq_db = q.mul(&inv_b).neg();
    (inv_b, dq_db)
}

impl RuleScalar for f64 {
    fn constant(c: f64) -> Self {
        c
    }
    fn add(&self, rhs: &Self) -> Self {
        self + rhs
    }
    fn sub(&self, rhs: &Self) -> Self {
        self - rhs
    }
    fn mul(&self, rhs: &Self) -> Self {
        self * rhs
    }
    fn div(&self, rhs: &Self) -> Self {
        self / rhs
    }
    fn neg(&self) -> Self {
        -self
    }
    fn apply(&self, f: Func) -> Self {
        f.eval(*self)
    }
    fn powi(&self, n: i32) -> Self {
        crate::powi(*self, n)
    }
    fn signum(&self) -> Self {
        if *self == 0.0 {
            0.0
        } else {
            f64::signum(*self)
        }
    }
}
