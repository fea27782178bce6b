//! LU factorization with partial pivoting, `P M = L U`, in place: the one elimination kernel
//! of `linalg`.
//!
//! The kernel works on a column-major slice of runtime size `n`, so that it also serves the
//! matrices whose size stable Rust cannot name from `N` (the `2N x 2N` Hamiltonian of the
//! SDA shift, the `m x m`, `m = N(N+1)/2`, Lyapunov operator); [`Lu`] wraps it for
//! `SMatrix<f64, N, N>`. The kernels are `#[inline(always)]`, so with a constant `n` they
//! compile to the same code as a const-generic version.
//!
//! Written here rather than taken from nalgebra because nalgebra's `LU` on a generic
//! `Const<N>` needs `ToTypenum` bounds that would leak into every caller's signature.

use core::fmt;
use nalgebra::SMatrix;

/// Returned when a pivot is zero or negligible (below the threshold), or non-finite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SingularMatrix;

impl fmt::Display for SingularMatrix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("the matrix is numerically singular (a negligible or non-finite LU pivot)")
    }
}

impl core::error::Error for SingularMatrix {}

/// From this size on the kernels take the fused 4-wide path when the processor has it (the
/// Hamiltonian of the shift selection for models of twelve or more coordinates); below it the
/// portable loops, inlined with a constant `n`, are faster than the run-time-length fused
/// ones.
const LARGE: usize = 24;

/// Partial pivoting at step `k`: the row `p >= k` of the largest `|col[p]|` (the first if
/// several tie), where `col` is column `k`; `None` if that modulus is not finite or not above
/// `tiny` (`tiny = 0` refuses only zeros and NaN). The one pivot rule of the LU, the
/// Gauss-Jordan elimination and the exponential's Pade solve.
#[inline(always)]
pub(crate) fn pivot_row(col: &[f64], k: usize, tiny: f64) -> Option<usize> {
    let mut p = k;
    let mut best = col[k].abs();
    for (i, v) in col.iter().enumerate().skip(k + 1) {
        if v.abs() > best {
            best = v.abs();
            p = i;
        }
    }
    // `!(best > tiny)` also rejects NaN.
    (best > tiny && best.is_finite()).then_some(p)
}

/// Step `k` of partial pivoting with full row interchanges on the column-major `n x n` `a`:
/// the pivot row `p` of [`pivot_row`] recorded in `perm[k]`, rows `k` and `p` interchanged in
/// every column. False (and nothing changed) where [`pivot_row`] refuses. Shared by the LU
/// factorization and the in-place Gauss-Jordan inverse, portable and fused.
#[inline(always)]
pub(crate) fn pivot_and_interchange(
    a: &mut [f64],
    n: usize,
    k: usize,
    perm: &mut [usize],
    tiny: f64,
) -> bool {
    let Some(p) = pivot_row(&a[k * n..(k + 1) * n], k, tiny) else {
        return false;
    };
    perm[k] = p;
    if p != k {
        // Both rows within every column, checked once rather than per column.
        assert!(k < n && p < n && a.len() >= n * n);
        for col in a[..n * n].chunks_exact_mut(n) {
            col.swap(k, p);
        }
    }
    true
}

/// Factors the column-major `n x n` matrix `a` (`a[i + j n]`) in place into `P A = L U`:
/// unit lower `L` below the diagonal, `U` on and above it, `perm[k]` the row swapped with row
/// `k` at step `k` (LAPACK's `ipiv`; `perm` has at least `n` entries). Fails if a pivot is not
/// finite or not above `tiny` in modulus (`tiny = 0` rejects only exact zeros and NaN).
#[inline(always)]
pub(crate) fn factor_in_place(
    a: &mut [f64],
    n: usize,
    perm: &mut [usize],
    tiny: f64,
) -> Result<(), SingularMatrix> {
    #[cfg(target_arch = "x86_64")]
    if n >= LARGE && super::kernels::simd_in_use() {
        // SAFETY: AVX2 and FMA are present.
        return if unsafe { super::kernels::x86::lu_factor(a, n, perm, tiny) } {
            Ok(())
        } else {
            Err(SingularMatrix)
        };
    }
    let a = &mut a[..n * n];
    for k in 0..n {
        if !pivot_and_interchange(a, n, k, perm, tiny) {
            return Err(SingularMatrix);
        }
        let inv = 1.0 / a[k + k * n];
        for v in &mut a[k * n + k + 1..(k + 1) * n] {
            *v *= inv;
        }
        // Rank-1 update of the trailing columns, one contiguous axpy each.
        let (head, tail) = a.split_at_mut((k + 1) * n);
        let lk = &head[k * n + k + 1..(k + 1) * n];
        for col in tail.chunks_exact_mut(n) {
            let ukj = col[k];
            if ukj != 0.0 {
                for (ci, li) in col[k + 1..].iter_mut().zip(lk) {
                    *ci -= li * ukj;
                }
            }
        }
    }
    Ok(())
}

/// Overwrites the column-major `n x c` block `b` (`c = b.len() / n` columns) with `A^-1 b`,
/// for the factors of [`factor_in_place`].
#[inline(always)]
pub(crate) fn solve_factored_in_place(lu: &[f64], n: usize, perm: &[usize], b: &mut [f64]) {
    if n == 0 {
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if n >= LARGE && super::kernels::simd_in_use() {
        // SAFETY: AVX2 and FMA are present.
        unsafe { super::kernels::x86::lu_solve(lu, n, perm, b) };
        return;
    }
    for col in b.chunks_exact_mut(n) {
        for k in 0..n {
            if perm[k] != k {
                col.swap(k, perm[k]);
            }
        }
    }
    // k outermost: the columns of b are independent, so interleaving them hides the
    // latency of the substitution chains (one column at a time is latency bound).
    for k in 0..n {
        let lk = &lu[k * n + k + 1..(k + 1) * n];
        for col in b.chunks_exact_mut(n) {
            let (head, tail) = col.split_at_mut(k + 1);
            let bk = head[k];
            for (ci, li) in tail.iter_mut().zip(lk) {
                *ci -= li * bk;
            }
        }
    }
    for k in (0..n).rev() {
        let inv = 1.0 / lu[k * n + k];
        let uk = &lu[k * n..k * n + k];
        for col in b.chunks_exact_mut(n) {
            let (head, tail) = col.split_at_mut(k);
            let bk = tail[0] * inv;
            tail[0] = bk;
            for (ci, ui) in head.iter_mut().zip(uk) {
                *ci -= ui * bk;
            }
        }
    }
}

/// Overwrites the column-major `n x c` block `b` with `A^-T b`, for the factors of
/// [`factor_in_place`].
#[inline(always)]
pub(crate) fn solve_transpose_factored_in_place(
    lu: &[f64],
    n: usize,
    perm: &[usize],
    b: &mut [f64],
) {
    if n == 0 {
        return;
    }
    for col in b.chunks_exact_mut(n) {
        // U' y = b (U' lower triangular): dot products with the columns of U.
        for k in 0..n {
            let uk = &lu[k * n..k * n + k];
            let dot: f64 = uk.iter().zip(&col[..k]).map(|(u, y)| u * y).sum();
            col[k] = (col[k] - dot) / lu[k * n + k];
        }
        // L' z = y (L' unit upper triangular).
        for k in (0..n).rev() {
            let lk = &lu[k * n + k + 1..(k + 1) * n];
            let dot: f64 = lk.iter().zip(&col[k + 1..]).map(|(l, z)| l * z).sum();
            col[k] -= dot;
        }
        for k in (0..n).rev() {
            if perm[k] != k {
                col.swap(k, perm[k]);
            }
        }
    }
}

/// `ln |det A|` from the factors of [`factor_in_place`] (the sum of `ln |u_kk|`).
pub(crate) fn log_abs_det_factored(lu: &[f64], n: usize) -> f64 {
    (0..n).map(|k| crane_math::ln(lu[k * n + k].abs())).sum()
}

/// `P M = L U` of a fixed-size matrix, stored in place (unit lower `L` below the diagonal,
/// `U` on and above it).
#[derive(Clone, Copy, Debug)]
pub struct Lu<const N: usize> {
    lu: SMatrix<f64, N, N>,
    perm: [usize; N],
}

impl<const N: usize> Lu<N> {
    /// Factors `m`; fails if some pivot is below `rel_pivot * max|m_ij|` or not finite (so
    /// `rel_pivot = 0` rejects only exactly singular and non-finite matrices).
    #[inline]
    pub fn new(m: &SMatrix<f64, N, N>, rel_pivot: f64) -> Result<Self, SingularMatrix> {
        let scale = super::kernels::abs_max(m);
        if !scale.is_finite() || scale == 0.0 {
            return Err(SingularMatrix);
        }
        let mut lu = *m;
        let mut perm = [0usize; N];
        factor_in_place(lu.as_mut_slice(), N, &mut perm, rel_pivot * scale)?;
        Ok(Self { lu, perm })
    }

    /// Overwrites `b` with `M^-1 b`.
    #[inline]
    pub fn solve_in_place<const C: usize>(&self, b: &mut SMatrix<f64, N, C>) {
        solve_factored_in_place(self.lu.as_slice(), N, &self.perm, b.as_mut_slice());
    }

    /// Overwrites `b` with `M^-T b`.
    #[inline]
    pub fn solve_transpose_in_place<const C: usize>(&self, b: &mut SMatrix<f64, N, C>) {
        solve_transpose_factored_in_place(self.lu.as_slice(), N, &self.perm, b.as_mut_slice());
    }

    /// `ln |det M|`.
    pub fn log_abs_det(&self) -> f64 {
        log_abs_det_factored(self.lu.as_slice(), N)
    }
}

/// Solves `a x = b` (returns `x`), or `None` if `a` is exactly singular or not finite.
pub(crate) fn solve_partial_pivoting<const N: usize, const C: usize>(
    a: SMatrix<f64, N, N>,
    mut b: SMatrix<f64, N, C>,
) -> Option<SMatrix<f64, N, C>> {
    Lu::new(&a, 0.0).ok()?.solve_in_place(&mut b);
    Some(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::test_uniform as uniform;
    use nalgebra::{Matrix3, Matrix3x2};

    #[test]
    fn solves_and_transposed_solves_match_the_definition() {
        let m = Matrix3::new(0.0, 2.0, 1.0, 1.0, -1.0, 4.0, 3.0, 0.5, -2.0);
        let b = Matrix3x2::new(1.0, -2.0, 0.5, 3.0, -1.0, 0.25);
        let lu = Lu::new(&m, 1e-14).unwrap();
        let mut x = b;
        lu.solve_in_place(&mut x);
        assert!((m * x - b).norm() < 1e-14);
        let mut y = b;
        lu.solve_transpose_in_place(&mut y);
        assert!((m.transpose() * y - b).norm() < 1e-14);
        // det = 0(2 - 2) - 2(-2 - 12) + 1(0.5 + 3) = 31.5 (rows as given).
        assert!((lu.log_abs_det() - 31.5f64.ln()).abs() < 1e-14);
    }

    #[test]
    fn random_systems_agree_with_nalgebra() {
        let mut seed = 5u64;
        for _ in 0..50 {
            let m = SMatrix::<f64, 7, 7>::from_fn(|_, _| uniform(&mut seed));
            let b = SMatrix::<f64, 7, 3>::from_fn(|_, _| uniform(&mut seed));
            let x = solve_partial_pivoting(m, b).unwrap();
            let reference = m.lu().solve(&b).unwrap();
            assert!((x - reference).norm() <= 1e-10 * reference.norm());
            let det = Lu::new(&m, 0.0).unwrap().log_abs_det();
            assert!((det - m.determinant().abs().ln()).abs() < 1e-10);
        }
    }

    #[test]
    fn rejects_singular_and_nan() {
        let m = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0);
        assert_eq!(Lu::new(&m, 1e-14).err(), Some(SingularMatrix));
        let mut n = Matrix3::identity();
        n[(1, 1)] = f64::NAN;
        assert_eq!(Lu::new(&n, 1e-14).err(), Some(SingularMatrix));
        assert!(solve_partial_pivoting(Matrix3::zeros(), Matrix3x2::zeros()).is_none());
        // The slice kernel on its own: an exactly singular column is refused even at tiny = 0.
        let mut s = [1.0, 2.0, 2.0, 4.0];
        let mut perm = [0usize; 2];
        assert_eq!(
            factor_in_place(&mut s, 2, &mut perm, 0.0),
            Err(SingularMatrix)
        );
    }
}
