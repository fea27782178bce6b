//! [`SymDual`]: a forward-mode dual number over symbolic values, with sparse tangents.
//!
//! `x = v + sum_k t_k e_k`, where `v` and every `t_k` are graph nodes and only the
//! structurally non-zero `t_k` are stored (sorted by `k`). A product with an operand that has
//! no tangent therefore costs no derivative work at all, which is what keeps the Jacobian of
//! the tower crane small. Every elementary derivative comes from `rules.rs`.

use super::sym::Sym;
use crate::parse::ast::Func;
use crane_math::rules::{self, RuleScalar};

/// The sign the second operand's tangents enter a combination with.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Sign {
    Plus,
    Minus,
}

/// A dual number `value + sum tangent_k e_k` with symbolic parts.
#[derive(Clone, Debug)]
pub struct SymDual<'g> {
    /// The value.
    pub value: Sym<'g>,
    /// The non-zero tangents `(k, t_k)`, sorted by `k`.
    pub tangents: Vec<(usize, Sym<'g>)>,
}

impl<'g> SymDual<'g> {
    /// A value with no tangent.
    pub fn constant_sym(value: Sym<'g>) -> Self {
        SymDual {
            value,
            tangents: Vec::new(),
        }
    }

    /// The seed `value + e_k`.
    pub fn seed(value: Sym<'g>, k: usize) -> Self {
        SymDual {
            value,
            tangents: vec![(k, Sym::Const(1.0))],
        }
    }

    /// Tangent `k` (zero when not stored).
    pub fn tangent(&self, k: usize) -> Sym<'g> {
        self.tangents
            .iter()
            .find(|(i, _)| *i == k)
            .map_or(Sym::Const(0.0), |(_, t)| *t)
    }

    /// `sum` of `a_k * ta +- b_k * tb` over the union of the two sparsity patterns, pruning
    /// zeros; `None` factors mean 1.
    fn combine(
        ta: &[(usize, Sym<'g>)],
        fa: Option<&Sym<'g>>,
        tb: &[(usize, Sym<'g>)],
        fb: Option<&Sym<'g>>,
        b_sign: Sign,
    ) -> Vec<(usize, Sym<'g>)> {
        let scale = |t: &Sym<'g>, f: Option<&Sym<'g>>| match f {
            Some(f) => t.mul(f),
            None => *t,
        };
        let mut out = Vec::with_capacity(ta.len().max(tb.len()));
        let (mut i, mut j) = (0, 0);
        while i < ta.len() || j < tb.len() {
            let ka = ta.get(i).map_or(usize::MAX, |t| t.0);
            let kb = tb.get(j).map_or(usize::MAX, |t| t.0);
            let (k, t) = if ka < kb {
                i += 1;
                (ka, scale(&ta[i - 1].1, fa))
            } else if kb < ka {
                j += 1;
                let t = scale(&tb[j - 1].1, fb);
                (kb, if b_sign == Sign::Minus { t.neg() } else { t })
            } else {
                i += 1;
                j += 1;
                let a = scale(&ta[i - 1].1, fa);
                let b = scale(&tb[j - 1].1, fb);
                (
                    ka,
                    if b_sign == Sign::Minus {
                        a.sub(&b)
                    } else {
                        a.add(&b)
                    },
                )
            };
            if !t.is_zero() {
                out.push((k, t));
            }
        }
        out
    }

    fn scaled(&self, f: &Sym<'g>, value: Sym<'g>) -> Self {
        SymDual {
            value,
            tangents: Self::combine(&self.tangents, Some(f), &[], None, Sign::Plus),
        }
    }
}

impl RuleScalar for SymDual<'_> {
    fn constant(c: f64) -> Self {
        SymDual::constant_sym(Sym::Const(c))
    }
    fn add(&self, rhs: &Self) -> Self {
        SymDual {
            value: self.value.add(&rhs.value),
            tangents: Self::combine(&self.tangents, None, &rhs.tangents, None, Sign::Plus),
        }
    }
    fn sub(&self, rhs: &Self) -> Self {
        SymDual {
            value: self.value.sub(&rhs.value),
            tangents: Self::combine(&self.tangents, None, &rhs.tangents, None, Sign::Minus),
        }
    }
    fn mul(&self, rhs: &Self) -> Self {
        SymDual {
            value: self.value.mul(&rhs.value),
            tangents: Self::combine(
                &self.tangents,
                Some(&rhs.value),
                &rhs.tangents,
                Some(&self.value),
                Sign::Plus,
            ),
        }
    }
    fn div(&self, rhs: &Self) -> Self {
        let q = self.value.div(&rhs.value);
        if rhs.tangents.is_empty() {
            let inv = Sym::Const(1.0).div(&rhs.value);
            return self.scaled(&inv, q);
        }
        let (da, db) = rules::div_partials(&rhs.value, &q);
        SymDual {
            value: q,
            tangents: Self::combine(
                &self.tangents,
                Some(&da),
                &rhs.tangents,
                Some(&db),
                Sign::Plus,
            ),
        }
    }
    fn neg(&self) -> Self {
        SymDual {
            value: self.value.neg(),
            tangents: self.tangents.iter().map(|(k, t)| (*k, t.neg())).collect(),
        }
    }
    fn apply(&self, f: Func) -> Self {
        let v = self.value.apply(f);
        if self.tangents.is_empty() {
            return SymDual::constant_sym(v);
        }
        let d = rules::derivative(f, &self.value, &v);
        self.scaled(&d, v)
    }
    fn powi(&self, n: i32) -> Self {
        let v = self.value.powi(n);
        if self.tangents.is_empty() {
            return SymDual::constant_sym(v);
        }
        let d = rules::powi_derivative(&self.value, n);
        self.scaled(&d, v)
    }
    fn signum(&self) -> Self {
        // Piecewise constant: zero derivative wherever it is defined.
        SymDual::constant_sym(self.value.signum())
    }
}
