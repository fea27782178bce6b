//! Literals as the generated code writes them: numbers exactly as Rust's `{:?}` prints them
//! (the shortest text that reads back as the same `f64`), indices without a type suffix.

use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// A finite, non-negative `f64` as a literal token, `{:?}`-printed (`0.5`, `1e-7`).
fn unsigned(c: f64) -> Literal {
    debug_assert!(c.is_finite() && c.is_sign_positive());
    format!("{c:?}")
        .parse()
        .unwrap_or_else(|_| Literal::f64_unsuffixed(c))
}

/// `c` as a constant expression of type `f64`: `2.0`, `-2.0` (a negation of a literal),
/// `f64::NAN`, `f64::INFINITY`, `f64::NEG_INFINITY`.
pub fn number(c: f64) -> TokenStream {
    if c.is_nan() {
        quote!(f64::NAN)
    } else if c.is_infinite() {
        if c > 0.0 {
            quote!(f64::INFINITY)
        } else {
            quote!(f64::NEG_INFINITY)
        }
    } else if c.is_sign_negative() {
        let m = unsigned(-c);
        quote!(-#m)
    } else {
        let m = unsigned(c);
        quote!(#m)
    }
}

/// An index or size without a type suffix (`3`, not `3usize`).
pub fn index(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

/// An `i32` exponent without a type suffix; a negative one as the negation of a literal.
pub fn exponent(n: i32) -> TokenStream {
    let m = Literal::u32_unsuffixed(n.unsigned_abs());
    if n < 0 {
        quote!(-#m)
    } else {
        quote!(#m)
    }
}
