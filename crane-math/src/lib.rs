//! The elementary functions of crane's model language, written once and shared by the code
//! generator (`crane-derive`, which differentiates with them symbolically at generation time)
//! and the runtime (`crane-runtime`, whose dual numbers differentiate with them at run time).
//!
//! - [`rules`]: the table of derivative rules, generic over a scalar ([`rules::RuleScalar`]);
//! - [`random`]: the one pseudo-random generator (SplitMix64), for sampling and seeding;
//! - [`f64`-valued functions](sqrt) that work with and without `std`: with the `std` feature
//!   (default) they are `f64`'s own methods; without it they come from the pure-Rust `libm`
//!   crate, so the same code builds for embedded targets.
//!
//! Dependency-free apart from `libm`, and `#![no_std]` without the `std` feature.

#![cfg_attr(not(feature = "std"), no_std)]

pub mod random;
pub mod rules;

macro_rules! unary {
    ($($(#[$doc:meta])* $name:ident;)*) => {$(
        $(#[$doc])*
        #[inline(always)]
        pub fn $name(x: f64) -> f64 {
            #[cfg(feature = "std")]
            {
                f64::$name(x)
            }
            #[cfg(not(feature = "std"))]
            {
                libm::$name(x)
            }
        }
    )*};
}

unary! {
    /// `sin x`.
    sin;
    /// `cos x`.
    cos;
    /// `tan x`.
    tan;
    /// `sqrt x`.
    sqrt;
    /// `e^x`.
    exp;
    /// `cbrt x`.
    cbrt;
    /// `x` rounded to the nearest integer, half away from zero.
    round;
    /// The largest integer `<= x`.
    floor;
    /// The smallest integer `>= x`.
    ceil;
}

/// The natural logarithm `ln x`.
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        f64::ln(x)
    }
    #[cfg(not(feature = "std"))]
    {
        libm::log(x)
    }
}

/// `log2 x`.
#[inline(always)]
pub fn log2(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        f64::log2(x)
    }
    #[cfg(not(feature = "std"))]
    {
        libm::log2(x)
    }
}

/// `(sin x, cos x)` in one call: one argument reduction for both (the pure-Rust `libm`
/// crate's `sincos`, FreeBSD's kernels, error below one ulp), with and without `std`.
/// `f64::sin_cos` calls the platform's `sin` and `cos` one after the other.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// `x^n` for an integer power.
#[inline(always)]
pub fn powi(x: f64, n: i32) -> f64 {
    #[cfg(feature = "std")]
    {
        f64::powi(x, n)
    }
    #[cfg(not(feature = "std"))]
    {
        // Binary powering, as the `std` intrinsic does.
        let mut base = if n < 0 { 1.0 / x } else { x };
        let mut e = n.unsigned_abs();
        let mut acc = 1.0;
        while e > 0 {
            if e & 1 == 1 {
                acc *= base;
            }
            base *= base;
            e >>= 1;
        }
        acc
    }
}

/// `x^y`.
#[inline(always)]
pub fn powf(x: f64, y: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        f64::powf(x, y)
    }
    #[cfg(not(feature = "std"))]
    {
        libm::pow(x, y)
    }
}

/// `atan2(y, x)`.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        f64::atan2(y, x)
    }
    #[cfg(not(feature = "std"))]
    {
        libm::atan2(y, x)
    }
}

/// `|x|` (in `core`).
#[inline(always)]
pub fn abs(x: f64) -> f64 {
    f64::abs(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The std path and the pure-Rust path agree to a few ulps on the functions the models use.
    #[test]
    fn std_and_libm_agree() {
        for i in 0..200 {
            let x = -3.0 + 0.031 * i as f64;
            let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(1.0);
            assert!(close(sin(x), libm::sin(x)));
            assert!(close(cos(x), libm::cos(x)));
            let (s, c) = sin_cos(x);
            assert!(close(s, sin(x)) && close(c, cos(x)));
            assert!(close(exp(x), libm::exp(x)));
            assert!(close(powi(x, 3), x * x * x));
            if x > 0.0 {
                assert!(close(sqrt(x), libm::sqrt(x)));
                assert!(close(ln(x), libm::log(x)));
            }
        }
    }
}
