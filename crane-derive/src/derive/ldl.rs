//! Unrolled LDL' factorization and solve, generic over the scalar.
//!
//! `M = L D L'` with unit lower-triangular `L` and diagonal `D` (no square roots, so every
//! entry stays a rational function of `M`). The pivots `D_j` are what the generated code
//! checks (`D_j > 0` for all `j` iff `M` is positive definite). Run on [`Sym`](crate::ir::Sym)
//! it produces the straight-line factorization; on `f64` it is the reference for tests.

use crane_math::rules::RuleScalar;

/// The factors of `M = L D L'`.
#[derive(Clone, Debug)]
pub struct Ldl<T> {
    /// Strictly lower part of `L`: `l[i][j]` for `j < i` (other entries unused).
    pub l: Vec<Vec<T>>,
    /// The pivots `D_j`.
    pub d: Vec<T>,
    /// `1 / D_j`, computed once so the solves only multiply.
    pub inv_d: Vec<T>,
}

/// Factors the symmetric `m` (only the lower triangle is read).
pub fn factor<T: RuleScalar>(m: &[Vec<T>]) -> Ldl<T> {
    let n = m.len();
    let zero = T::constant(0.0);
    let mut l = vec![vec![zero.clone(); n]; n];
    // ld[i][k] = L_ik D_k, shared by every entry of row i.
    let mut ld = vec![vec![zero.clone(); n]; n];
    let mut d = Vec::with_capacity(n);
    let mut inv_d = Vec::with_capacity(n);
    for j in 0..n {
        let mut dj = m[j][j].clone();
        for k in 0..j {
            dj = dj.sub(&l[j][k].mul(&ld[j][k]));
        }
        let inv = T::constant(1.0).div(&dj);
        for i in j + 1..n {
            let mut s = m[i][j].clone();
            for k in 0..j {
                s = s.sub(&ld[i][k].mul(&l[j][k]));
            }
            ld[i][j] = s.clone();
            l[i][j] = s.mul(&inv);
        }
        d.push(dj);
        inv_d.push(inv);
    }
    Ldl { l, d, inv_d }
}

/// Solves `L D L' x = b`.
pub fn solve<T: RuleScalar>(f: &Ldl<T>, b: &[T]) -> Vec<T> {
    let n = b.len();
    let mut z: Vec<T> = Vec::with_capacity(n);
    for (i, bi) in b.iter().enumerate() {
        let mut s = bi.clone();
        for (j, zj) in z.iter().enumerate() {
            s = s.sub(&f.l[i][j].mul(zj));
        }
        z.push(s);
    }
    let mut x: Vec<T> = z
        .iter()
        .zip(&f.inv_d)
        .map(|(zi, inv)| zi.mul(inv))
        .collect();
    for i in (0..n).rev() {
        for j in i + 1..n {
            x[i] = x[i].sub(&f.l[j][i].mul(&x[j]));
        }
    }
    x
}
