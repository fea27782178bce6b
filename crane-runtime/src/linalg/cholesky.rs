//! Cholesky factorization `M = L L'` of a fixed-size symmetric matrix, and the
//! positive-definiteness test built on it: the one Cholesky of `linalg`.
//!
//! Only the lower triangle of `M` is read. A pivot counts as positive if it is above
//! `rel_tol * max_i m_ii`, so "positive definite" means numerically so, with a margin the
//! caller chooses (the Riccati acceptance test and the Lyapunov certificates use different
//! ones).

use core::fmt;
use nalgebra::SMatrix;

/// Returned when a Cholesky pivot is not above the threshold (or is NaN): the matrix is not
/// numerically positive definite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NotPositiveDefinite;

impl fmt::Display for NotPositiveDefinite {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(
            "the matrix is not numerically positive definite (a Cholesky pivot is too small)",
        )
    }
}

impl core::error::Error for NotPositiveDefinite {}

/// `M = L L'` with `L` lower triangular (stored with zeros above the diagonal).
#[derive(Clone, Copy, Debug)]
pub struct Cholesky<const N: usize> {
    l: SMatrix<f64, N, N>,
}

impl<const N: usize> Cholesky<N> {
    /// Factors the symmetric `m` (lower triangle read); fails unless every pivot `l_jj^2` is
    /// above `rel_tol * max_i m_ii` (and that maximum is positive and finite).
    #[inline]
    pub fn new(m: &SMatrix<f64, N, N>, rel_tol: f64) -> Result<Self, NotPositiveDefinite> {
        let mut l = *m;
        factor_lower_in_place(&mut l, rel_tol)?;
        for j in 1..N {
            for i in 0..j {
                l[(i, j)] = 0.0;
            }
        }
        Ok(Self { l })
    }

    /// The factor `L`.
    pub fn l(&self) -> &SMatrix<f64, N, N> {
        &self.l
    }

    /// Overwrites `b` with `M^-1 b` (`L y = b`, then `L' x = y`).
    pub fn solve_in_place<const C: usize>(&self, b: &mut SMatrix<f64, N, C>) {
        let l = &self.l;
        for c in 0..C {
            for i in 0..N {
                let mut s = b[(i, c)];
                for k in 0..i {
                    s -= l[(i, k)] * b[(k, c)];
                }
                b[(i, c)] = s / l[(i, i)];
            }
            for i in (0..N).rev() {
                let mut s = b[(i, c)];
                for k in i + 1..N {
                    s -= l[(k, i)] * b[(k, c)];
                }
                b[(i, c)] = s / l[(i, i)];
            }
        }
    }
}

/// `rel_tol * max_i m_ii`, the threshold a pivot must exceed, or `None` if that maximum is not
/// positive and finite (`c[k][i]` is entry `(i, k)`).
#[inline(always)]
fn pivot_floor<const N: usize>(c: &[[f64; N]; N], rel_tol: f64) -> Option<f64> {
    let mut dmax = 0.0f64;
    for (i, col) in c.iter().enumerate() {
        dmax = dmax.max(col[i]);
    }
    // `!(dmax > 0)` also catches NaN.
    (dmax > 0.0 && dmax.is_finite()).then_some(rel_tol * dmax)
}

/// Overwrites the lower triangle of the symmetric `l` with its Cholesky factor (the upper
/// triangle is left as it is). Inlined into its callers, so that the positive-definiteness
/// test compiles to a loop on a local copy, as fast as a dedicated test.
///
/// Right-looking: once column `j` of the factor is known, it is subtracted from the columns
/// after it, each a contiguous update that vectorizes. Every entry receives the same
/// subtractions in the same order (`k = 0, 1, ...`) and the same division by its pivot as in
/// the inner products of the left-looking form, so the factor is that form's, bit for bit.
///
/// The loops index the column arrays (`c[k][i]` is entry `(i, k)`), not the matrix: every
/// index is then plainly below `N`, the bounds checks fold away and the loops unroll fully in
/// whichever crate instantiates them (through nalgebra's `(i, j)` indexing, some instances kept
/// a check per access, and did not unroll).
#[inline(always)]
fn factor_lower_in_place<const N: usize>(
    l: &mut SMatrix<f64, N, N>,
    rel_tol: f64,
) -> Result<(), NotPositiveDefinite> {
    let c = &mut l.data.0;
    let tiny = pivot_floor(c, rel_tol).ok_or(NotPositiveDefinite)?;
    for j in 0..N {
        // m_jj - sum_{k<j} l_jk^2: the earlier columns have been subtracted.
        let d = c[j][j];
        if !(d > tiny) {
            return Err(NotPositiveDefinite);
        }
        let d = crane_math::sqrt(d);
        c[j][j] = d;
        for i in j + 1..N {
            c[j][i] /= d;
        }
        for k in j + 1..N {
            let f = c[j][k];
            for i in k..N {
                c[k][i] -= c[j][i] * f;
            }
        }
    }
    Ok(())
}

/// `M^-1` of the symmetric `m` (lower triangle read) from its Cholesky factor, if every pivot
/// `l_jj^2` is above `rel_tol * max_i m_ii` (as [`Cholesky::new`]): `W = L^-1` by forward
/// substitution, then `M^-1 = W'W` (its lower triangle, mirrored: exactly symmetric). About
/// `N^3` flops in all, with every loop over the triangles only.
pub fn spd_inverse<const N: usize>(
    m: &SMatrix<f64, N, N>,
    rel_tol: f64,
) -> Result<SMatrix<f64, N, N>, NotPositiveDefinite> {
    #[cfg(target_arch = "x86_64")]
    if super::kernels::simd_in_use() {
        // SAFETY: AVX2 and FMA are present.
        return unsafe { spd_inverse_avx2(m, rel_tol) };
    }
    spd_inverse_steps(m, rel_tol)
}

/// [`spd_inverse_steps`] compiled for AVX2: the column updates run 4 wide. Rust never fuses a
/// multiplication and an addition, so the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn spd_inverse_avx2<const N: usize>(
    m: &SMatrix<f64, N, N>,
    rel_tol: f64,
) -> Result<SMatrix<f64, N, N>, NotPositiveDefinite> {
    spd_inverse_steps(m, rel_tol)
}

/// The body of [`spd_inverse`].
#[inline(always)]
fn spd_inverse_steps<const N: usize>(
    m: &SMatrix<f64, N, N>,
    rel_tol: f64,
) -> Result<SMatrix<f64, N, N>, NotPositiveDefinite> {
    let mut l = *m;
    factor_lower_in_place(&mut l, rel_tol)?;
    let l = &l.data.0;
    // W = L^-1, lower triangular, column by column (`w[j][i]` is entry `(i, j)`).
    let mut w = [[0.0f64; N]; N];
    for j in 0..N {
        w[j][j] = 1.0 / l[j][j];
        for i in j + 1..N {
            let mut s = 0.0;
            for k in j..i {
                s += l[k][i] * w[j][k];
            }
            w[j][i] = -s / l[i][i];
        }
    }
    // (W'W)_ij = sum_{k >= max(i, j)} w_ki w_kj.
    let mut inv = SMatrix::<f64, N, N>::zeros();
    let out = &mut inv.data.0;
    for j in 0..N {
        for i in j..N {
            let mut s = 0.0;
            for k in i..N {
                s += w[i][k] * w[j][k];
            }
            out[j][i] = s;
            out[i][j] = s;
        }
    }
    Ok(inv)
}

/// True if the symmetric `m` has a Cholesky factor with all pivots above
/// `rel_tol * max_i m_ii` (so `m` is numerically positive definite).
///
/// This is the elimination of [`Cholesky::new`] without its square roots. Column `j`
/// is not scaled by `sqrt(d_j)`; its multipliers `m_kj / d_j` scale the subtraction instead, so
/// the trailing matrix is the same Schur complement and the pivots `d_j` the same `l_jj^2` (up
/// to rounding). The chain from one pivot to the next is then a division, a multiplication and
/// a subtraction instead of a square root, a division, a multiplication and a subtraction. (Its
/// loops start at the pivot and stay scalar, so there is no AVX2 copy of it.)
pub fn is_positive_definite<const N: usize>(m: &SMatrix<f64, N, N>, rel_tol: f64) -> bool {
    let mut l = *m;
    let c = &mut l.data.0;
    let Some(tiny) = pivot_floor(c, rel_tol) else {
        return false;
    };
    for j in 0..N {
        let d = c[j][j];
        if !(d > tiny) {
            return false;
        }
        let r = 1.0 / d;
        for k in j + 1..N {
            let f = c[j][k] * r;
            for i in k..N {
                c[k][i] -= c[j][i] * f;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::test_uniform as uniform;
    use nalgebra::{Matrix2, Matrix3};

    #[test]
    fn factor_reconstructs_and_solves_random_spd_matrices() {
        let mut seed = 17u64;
        for _ in 0..50 {
            let g = SMatrix::<f64, 6, 6>::from_fn(|_, _| uniform(&mut seed));
            let m = g * g.transpose() + SMatrix::<f64, 6, 6>::identity() * 0.1;
            let ch = Cholesky::new(&m, 1e-14).unwrap();
            let l = ch.l();
            assert!((l * l.transpose() - m).norm() <= 1e-13 * m.norm());
            assert!((0..6).all(|i| l[(i, i)] > 0.0 && (i + 1..6).all(|j| l[(i, j)] == 0.0)));
            let b = SMatrix::<f64, 6, 2>::from_fn(|_, _| uniform(&mut seed));
            let mut x = b;
            ch.solve_in_place(&mut x);
            assert!((m * x - b).norm() <= 1e-10 * b.norm());
            assert!(is_positive_definite(&m, 1e-14));
            let inv = spd_inverse(&m, 1e-14).unwrap();
            assert_eq!(inv, inv.transpose());
            let id = SMatrix::<f64, 6, 6>::identity();
            assert!((inv * m - id).norm() <= 1e-10, "{}", (inv * m - id).norm());
        }
        assert!(spd_inverse(&Matrix2::new(1.0, 2.0, 2.0, 1.0), 0.0).is_err());
    }

    #[test]
    fn indefinite_semidefinite_and_nan_are_rejected() {
        // Eigenvalues 3 and -1.
        assert!(!is_positive_definite(
            &Matrix2::new(1.0, 2.0, 2.0, 1.0),
            1e-14
        ));
        // Rank one: the second pivot is zero (up to rounding).
        let v = nalgebra::Vector3::new(1.0, 2.0, 3.0);
        assert!(!is_positive_definite(&(v * v.transpose()), 1e-12));
        let mut m = Matrix3::<f64>::identity();
        m[(2, 1)] = f64::NAN;
        assert_eq!(Cholesky::new(&m, 1e-14).err(), Some(NotPositiveDefinite));
        assert!(!is_positive_definite(&m, 1e-14));
        // The margin is relative to the largest diagonal entry.
        let d = Matrix2::new(1.0, 0.0, 0.0, 1e-10);
        assert!(is_positive_definite(&d, 1e-12) && !is_positive_definite(&d, 1e-8));
    }

    /// The square-root-free test decides as the factorization does, and as the eigenvalues
    /// say, on matrices whose smallest eigenvalue is a little above or below zero.
    #[test]
    fn definiteness_test_agrees_with_the_factorization_and_the_eigenvalues() {
        let mut seed = 29u64;
        for trial in 0..200 {
            let g = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed));
            let spd = g * g.transpose();
            let eig = spd.symmetric_eigenvalues();
            let lo = eig.min();
            // Shift the smallest eigenvalue to +-1e-6 of the largest (one trial in two below).
            let offset = if trial % 2 == 0 { 1e-6 } else { -1e-6 } * eig.max();
            let m = spd - SMatrix::<f64, 8, 8>::identity() * (lo - offset);
            let expected = offset > 0.0;
            assert_eq!(is_positive_definite(&m, 0.0), expected, "trial {trial}");
            assert_eq!(Cholesky::new(&m, 0.0).is_ok(), expected, "trial {trial}");
        }
    }
}
