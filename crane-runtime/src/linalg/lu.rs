//! LU factorization with partial pivoting of a fixed-size square matrix, in place.
//!
//! Written here rather than taken from nalgebra because nalgebra's `LU` on a generic
//! `Const<N>` needs `ToTypenum` bounds that would leak into every caller's signature.

use nalgebra::SMatrix;

/// `P M = L U` stored in place (unit lower `L` below the diagonal, `U` on and above it).
#[derive(Clone, Copy, Debug)]
pub struct Lu<const N: usize> {
    lu: SMatrix<f64, N, N>,
    perm: [usize; N],
}

/// Returned when a pivot is zero or negligible (relative to the largest entry), or non-finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingularMatrix;

impl<const N: usize> Lu<N> {
    /// Factors `m`; fails if some pivot is below `rel_pivot * max|m_ij|` or not finite.
    pub fn new(m: &SMatrix<f64, N, N>, rel_pivot: f64) -> Result<Self, SingularMatrix> {
        let mut lu = *m;
        let mut perm = [0usize; N];
        let scale = m.amax();
        if !scale.is_finite() || scale == 0.0 {
            return Err(SingularMatrix);
        }
        let tiny = rel_pivot * scale;
        for k in 0..N {
            let mut p = k;
            let mut best = lu[(k, k)].abs();
            for i in k + 1..N {
                let v = lu[(i, k)].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            // `!(best > tiny)` also rejects NaN.
            if !(best > tiny) {
                return Err(SingularMatrix);
            }
            perm[k] = p;
            if p != k {
                lu.swap_rows(k, p);
            }
            let inv = 1.0 / lu[(k, k)];
            for i in k + 1..N {
                lu[(i, k)] *= inv;
            }
            for j in k + 1..N {
                let ukj = lu[(k, j)];
                if ukj != 0.0 {
                    for i in k + 1..N {
                        lu[(i, j)] -= lu[(i, k)] * ukj;
                    }
                }
            }
        }
        Ok(Self { lu, perm })
    }

    /// Overwrites `b` with `M^-1 b`.
    pub fn solve_in_place<const C: usize>(&self, b: &mut SMatrix<f64, N, C>) {
        if N == 0 {
            return;
        }
        for k in 0..N {
            if self.perm[k] != k {
                b.swap_rows(k, self.perm[k]);
            }
        }
        // k outermost: the columns of b are independent, so interleaving them hides the
        // latency of the substitution chains (one column at a time is latency bound).
        let lu = self.lu.as_slice();
        let bs = b.as_mut_slice();
        for k in 0..N {
            let lk = &lu[k * N + k + 1..(k + 1) * N];
            for col in bs.chunks_exact_mut(N) {
                let (head, tail) = col.split_at_mut(k + 1);
                let bk = head[k];
                for (ci, li) in tail.iter_mut().zip(lk) {
                    *ci -= li * bk;
                }
            }
        }
        for k in (0..N).rev() {
            let inv = 1.0 / lu[k * N + k];
            let uk = &lu[k * N..k * N + k];
            for col in bs.chunks_exact_mut(N) {
                let (head, tail) = col.split_at_mut(k);
                let bk = tail[0] * inv;
                tail[0] = bk;
                for (ci, ui) in head.iter_mut().zip(uk) {
                    *ci -= ui * bk;
                }
            }
        }
    }

    /// Overwrites `b` with `M^-T b`.
    pub fn solve_transpose_in_place<const C: usize>(&self, b: &mut SMatrix<f64, N, C>) {
        if N == 0 {
            return;
        }
        let lu = self.lu.as_slice();
        for col in b.as_mut_slice().chunks_exact_mut(N) {
            // U' y = b (U' lower triangular): dot products with the columns of U.
            for k in 0..N {
                let uk = &lu[k * N..k * N + k];
                let dot: f64 = uk.iter().zip(&col[..k]).map(|(u, y)| u * y).sum();
                col[k] = (col[k] - dot) / lu[k * N + k];
            }
            // L' z = y (L' unit upper triangular).
            for k in (0..N).rev() {
                let lk = &lu[k * N + k + 1..(k + 1) * N];
                let dot: f64 = lk.iter().zip(&col[k + 1..]).map(|(l, z)| l * z).sum();
                col[k] -= dot;
            }
        }
        for k in (0..N).rev() {
            if self.perm[k] != k {
                b.swap_rows(k, self.perm[k]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
    }

    #[test]
    fn rejects_singular_and_nan() {
        let m = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0);
        assert_eq!(Lu::new(&m, 1e-14).err(), Some(SingularMatrix));
        let mut n = Matrix3::identity();
        n[(1, 1)] = f64::NAN;
        assert_eq!(Lu::new(&n, 1e-14).err(), Some(SingularMatrix));
    }
}
