//! Gauss-Jordan elimination with partial pivoting: `M [X1 X2] = [B1 B2]` for a fixed-size
//! `M` and two `N x N` right-hand sides at once: the solves of SDA ([`super::sda`]), at its
//! start and in every doubling step; and the inverse of a matrix in place
//! ([`invert_in_place`]: the explicit Lyapunov operator's, [`super::LyapunovInverse`]).
//!
//! The pivots are those of the LU factorization ([`super::lu`]): the elimination below the
//! diagonal is the same, so a matrix is refused exactly when [`Lu::new`](super::Lu::new)
//! refuses it. What differs is the order of the work: at step `k` every column (of `M` to
//! the right of `k`, and all `2N` of the right-hand sides) takes one full-length update
//! `col -= col_k l`, with `l` the pivot column (its pivot entry zeroed), instead of a
//! factorization followed by triangular sweeps whose lengths shrink with `k`. With `N` a
//! constant every update is a fixed-length loop the compiler unrolls and vectorizes. The
//! flops are about the same (`N^3/2 + 2N^3` multiply-adds against `N^3/3 + 2N^3`).
//! Gauss-Jordan with partial pivoting is forward stable (Peters and Wilkinson, 1975), as
//! the triangular solves are; the results agree with them to rounding. On x86-64 with AVX2
//! and FMA the updates are fused 4-wide multiply-adds ([`super::kernels`]).

#[cfg(feature = "alloc")]
use super::lu::pivot_and_interchange;
use super::lu::{pivot_row, SingularMatrix};
use nalgebra::SMatrix;

/// `col -= f l` on the contiguous `col`.
#[inline(always)]
fn axpy_neg<const N: usize>(col: &mut [f64], f: f64, l: &[f64; N]) {
    for (c, li) in col.iter_mut().zip(l) {
        *c -= li * f;
    }
}

/// Overwrites `b1` and `b2` with `M^-1 b1` and `M^-1 b2`. Fails (with `b1` and `b2` then
/// partly eliminated) if a pivot is not finite or not above `rel_pivot * max|m_ij|`, exactly
/// when [`Lu::new(m, rel_pivot)`](super::Lu::new) fails.
pub(crate) fn solve_pair_in_place<const N: usize>(
    m: &SMatrix<f64, N, N>,
    rel_pivot: f64,
    b1: &mut SMatrix<f64, N, N>,
    b2: &mut SMatrix<f64, N, N>,
) -> Result<(), SingularMatrix> {
    let scale = super::kernels::abs_max(m);
    if !scale.is_finite() || scale == 0.0 {
        return Err(SingularMatrix);
    }
    let tiny = rel_pivot * scale;
    let mut a = *m;
    #[cfg(target_arch = "x86_64")]
    if super::kernels::simd_in_use() {
        // SAFETY: AVX2 and FMA are present; every slice is `N x N`.
        let regular = unsafe {
            super::kernels::x86::gauss_jordan_pair::<N>(
                a.as_mut_slice(),
                b1.as_mut_slice(),
                b2.as_mut_slice(),
                tiny,
            )
        };
        return if regular { Ok(()) } else { Err(SingularMatrix) };
    }
    if eliminate_portable(&mut a, b1, b2, tiny) {
        Ok(())
    } else {
        Err(SingularMatrix)
    }
}

/// The portable elimination of [`solve_pair_in_place`] (`a` overwritten); false if a pivot
/// is not finite or not above `tiny`.
#[inline(always)]
fn eliminate_portable<const N: usize>(
    a: &mut SMatrix<f64, N, N>,
    b1: &mut SMatrix<f64, N, N>,
    b2: &mut SMatrix<f64, N, N>,
    tiny: f64,
) -> bool {
    for k in 0..N {
        let Some(p) = pivot_row(&a.as_slice()[k * N..(k + 1) * N], k, tiny) else {
            return false;
        };
        if p != k {
            // Columns left of `k` (earlier pivot columns, kept as they were) are not read
            // again: only the columns from `k` on need the interchange.
            for j in k..N {
                a.swap((k, j), (p, j));
            }
            b1.swap_rows(k, p);
            b2.swap_rows(k, p);
        }
        let inv = 1.0 / a[(k, k)];
        let mut l = [0.0; N];
        for (i, li) in l.iter_mut().enumerate() {
            *li = a[(i, k)];
        }
        l[k] = 0.0;
        // Row `k` is scaled after each column's update, which leaves it alone (`l[k] = 0`):
        // a store just before the update's wide loads of the column would stall them.
        for j in k + 1..N {
            let f = a[(k, j)] * inv;
            axpy_neg(a.column_mut(j).as_mut_slice(), f, &l);
            a[(k, j)] = f;
        }
        for b in [&mut *b1, &mut *b2] {
            for col in b.as_mut_slice().chunks_exact_mut(N) {
                let f = col[k] * inv;
                axpy_neg(col, f, &l);
                col[k] = f;
            }
        }
    }
    true
}

/// Overwrites the column-major `n x n` matrix `a` (`a[i + j n]`) with its inverse, in place
/// (Gauss-Jordan with the row interchanges of the LU, undone on the columns at the end, as in
/// Numerical Recipes' `gaussj` with partial pivoting). `perm` and `l` are scratch of at least
/// `n` entries. Fails (with `a` then partly eliminated) if a pivot is not finite or not above
/// `tiny` in modulus, exactly when [`factor_in_place`](super::lu::factor_in_place) fails.
///
/// Step `k` scales row `k` by the pivot's reciprocal and takes one full-length update
/// `col -= l f` of every column (`l` the pivot column with its pivot entry zeroed), the
/// pivot column becoming the inverse's: `n^3` multiply-adds in `n^2` updates of length `n`,
/// where the factorization and the triangular sweeps of an LU inverse take as many in
/// updates whose lengths shrink with `k`.
#[cfg(feature = "alloc")]
pub(crate) fn invert_in_place(
    a: &mut [f64],
    n: usize,
    perm: &mut [usize],
    l: &mut [f64],
    tiny: f64,
) -> Result<(), SingularMatrix> {
    let (a, perm, l) = (&mut a[..n * n], &mut perm[..n], &mut l[..n]);
    #[cfg(target_arch = "x86_64")]
    if super::kernels::simd_in_use() {
        use super::kernels::x86::{gauss_jordan_invert, gauss_jordan_invert_fixed as fixed};
        // SAFETY: AVX2 and FMA are present; the slices have `n x n` and `n` entries. The sizes
        // of the Lyapunov operators of 4 to 12 states, `n = N (N + 1) / 2`, get their own copy.
        let regular = unsafe {
            match n {
                10 => fixed::<10>(a, perm, l, tiny),
                21 => fixed::<21>(a, perm, l, tiny),
                36 => fixed::<36>(a, perm, l, tiny),
                55 => fixed::<55>(a, perm, l, tiny),
                78 => fixed::<78>(a, perm, l, tiny),
                _ => gauss_jordan_invert(a, n, perm, l, tiny),
            }
        };
        return if regular { Ok(()) } else { Err(SingularMatrix) };
    }
    if invert_portable(a, n, perm, l, tiny) {
        Ok(())
    } else {
        Err(SingularMatrix)
    }
}

/// The portable loops of [`invert_in_place`]; false if a pivot is not finite or not above
/// `tiny`.
#[cfg(feature = "alloc")]
fn invert_portable(a: &mut [f64], n: usize, perm: &mut [usize], l: &mut [f64], tiny: f64) -> bool {
    for k in 0..n {
        if !pivot_and_interchange(a, n, k, perm, tiny) {
            return false;
        }
        let inv = 1.0 / a[k + k * n];
        l.copy_from_slice(&a[k * n..(k + 1) * n]);
        l[k] = 0.0;
        for (j, col) in a.chunks_exact_mut(n).enumerate() {
            if j == k {
                // The pivot column becomes the inverse's: e_k - l / pivot.
                for (c, li) in col.iter_mut().zip(l.iter()) {
                    *c = -(li * inv);
                }
                col[k] = inv;
            } else {
                let f = col[k] * inv;
                for (c, li) in col.iter_mut().zip(l.iter()) {
                    *c -= li * f;
                }
                col[k] = f;
            }
        }
    }
    unscramble_columns(a, n, perm);
    true
}

/// The row interchanges of an in-place Gauss-Jordan inverse, undone as column interchanges
/// in reverse order.
#[cfg(feature = "alloc")]
#[inline(always)]
pub(crate) fn unscramble_columns(a: &mut [f64], n: usize, perm: &[usize]) {
    for k in (0..n).rev() {
        let p = perm[k];
        if p != k {
            for i in 0..n {
                a.swap(i + k * n, i + p * n);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::test_uniform as uniform;
    use crate::linalg::Lu;
    use nalgebra::Matrix3;

    #[test]
    fn agrees_with_the_lu_solve() {
        let mut seed = 11u64;
        for _ in 0..100 {
            let m = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed));
            let b1 = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed));
            let b2 = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed));
            let lu = Lu::new(&m, 1e-14).unwrap();
            let (mut r1, mut r2) = (b1, b2);
            lu.solve_in_place(&mut r1);
            lu.solve_in_place(&mut r2);
            let (mut x1, mut x2) = (b1, b2);
            solve_pair_in_place(&m, 1e-14, &mut x1, &mut x2).unwrap();
            // The portable loops too, where the dispatch above took the fused kernel.
            let (mut y1, mut y2) = (b1, b2);
            assert!(eliminate_portable(&mut m.clone(), &mut y1, &mut y2, 0.0));
            // Both are backward stable: the residuals are at rounding, the solutions agree
            // to the conditioning.
            for (x, b, r) in [(x1, b1, r1), (x2, b2, r2), (y1, b1, r1), (y2, b2, r2)] {
                assert!((m * x - b).norm() <= 1e-13 * m.norm() * x.norm());
                assert!((x - r).norm() <= 1e-11 * r.norm());
            }
        }
    }

    /// The in-place inverse of a column-major `n x n` matrix: dispatched (the fused kernel
    /// where the processor has it) or the portable loops.
    #[cfg(feature = "alloc")]
    fn inverse(
        m: &nalgebra::DMatrix<f64>,
        tiny: f64,
        portable: bool,
    ) -> Result<nalgebra::DMatrix<f64>, SingularMatrix> {
        let n = m.nrows();
        let mut a = m.clone();
        let (mut perm, mut l) = (vec![0; n], vec![0.0; n]);
        if portable {
            if !invert_portable(a.as_mut_slice(), n, &mut perm, &mut l, tiny) {
                return Err(SingularMatrix);
            }
        } else {
            invert_in_place(a.as_mut_slice(), n, &mut perm, &mut l, tiny)?;
        }
        Ok(a)
    }

    #[test]
    #[cfg(feature = "alloc")]
    fn the_inverse_in_place_inverts_and_refuses_as_the_lu() {
        let mut seed = 5u64;
        for portable in [false, true] {
            // Sizes with and without a remainder of the 4-wide updates.
            for n in [1, 3, 8, 13, 36] {
                for _ in 0..10 {
                    let m = nalgebra::DMatrix::<f64>::from_fn(n, n, |_, _| uniform(&mut seed));
                    let x = inverse(&m, 0.0, portable).unwrap();
                    let id = nalgebra::DMatrix::<f64>::identity(n, n);
                    let cond = m.norm() * x.norm();
                    assert!((&m * &x - &id).norm() <= 1e-14 * cond, "n {n}");
                    assert!((&x * &m - &id).norm() <= 1e-14 * cond, "n {n}");
                }
            }
            // A zero leading entry needs interchanges; a permutation is its own transpose.
            let mut perm = nalgebra::DMatrix::<f64>::zeros(4, 4);
            for (i, j) in [(0, 2), (1, 0), (2, 3), (3, 1)] {
                perm[(i, j)] = 1.0;
            }
            assert_eq!(inverse(&perm, 0.0, portable).unwrap(), perm.transpose());
            // Refused exactly when the LU refuses.
            let singular = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0);
            let mut nan = Matrix3::identity();
            nan[(1, 1)] = f64::NAN;
            let near = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0 + 1e-15, 6.0, 0.0, 1.0, 1.0);
            for bad in [singular, nan, Matrix3::zeros(), near] {
                let d = nalgebra::DMatrix::<f64>::from_column_slice(3, 3, bad.as_slice());
                let tiny = 1e-14 * crate::linalg::kernels::abs_max(&bad);
                let mut lu = bad;
                let mut p = [0; 3];
                let lu_ok =
                    crate::linalg::lu::factor_in_place(lu.as_mut_slice(), 3, &mut p, tiny).is_ok();
                assert_eq!(inverse(&d, tiny, portable).is_ok(), lu_ok, "{bad}");
            }
        }
    }

    #[test]
    fn pivots_and_refusals_are_those_of_the_lu() {
        // A zero leading entry needs a row interchange.
        let m = Matrix3::new(0.0, 2.0, 1.0, 1.0, -1.0, 4.0, 3.0, 0.5, -2.0);
        let (mut x, mut y) = (Matrix3::identity(), m);
        solve_pair_in_place(&m, 1e-14, &mut x, &mut y).unwrap();
        assert!((m * x - Matrix3::identity()).norm() < 1e-14);
        assert!((y - Matrix3::identity()).norm() < 1e-14);
        let singular = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0);
        let mut nan = Matrix3::identity();
        nan[(1, 1)] = f64::NAN;
        for bad in [singular, nan, Matrix3::zeros()] {
            let (mut x, mut y) = (Matrix3::identity(), Matrix3::identity());
            assert_eq!(
                solve_pair_in_place(&bad, 1e-14, &mut x, &mut y),
                Err(SingularMatrix)
            );
            assert_eq!(Lu::new(&bad, 1e-14).err(), Some(SingularMatrix));
        }
        // Nearly singular, refused by both at the same relative pivot.
        let near = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0 + 1e-15, 6.0, 0.0, 1.0, 1.0);
        for rel in [1e-14, 1e-17] {
            let (mut x, mut y) = (Matrix3::identity(), Matrix3::identity());
            assert_eq!(
                solve_pair_in_place(&near, rel, &mut x, &mut y).is_ok(),
                Lu::new(&near, rel).is_ok()
            );
        }
    }
}
