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
        for k in 0..N {
            if self.perm[k] != k {
                b.swap_rows(k, self.perm[k]);
            }
        }
        for c in 0..C {
            for k in 0..N {
                let bk = b[(k, c)];
                if bk != 0.0 {
                    for i in k + 1..N {
                        b[(i, c)] -= self.lu[(i, k)] * bk;
                    }
                }
            }
            for k in (0..N).rev() {
                let bk = b[(k, c)] / self.lu[(k, k)];
                b[(k, c)] = bk;
                for i in 0..k {
                    b[(i, c)] -= self.lu[(i, k)] * bk;
                }
            }
        }
    }

    /// Overwrites `b` with `M^-T b`.
    pub fn solve_transpose_in_place<const C: usize>(&self, b: &mut SMatrix<f64, N, C>) {
        for c in 0..C {
            // U' y = b (U' lower triangular).
            for k in 0..N {
                let mut s = b[(k, c)];
                for i in 0..k {
                    s -= self.lu[(i, k)] * b[(i, c)];
                }
                b[(k, c)] = s / self.lu[(k, k)];
            }
            // L' z = y (L' unit upper triangular).
            for k in (0..N).rev() {
                let mut s = b[(k, c)];
                for i in k + 1..N {
                    s -= self.lu[(i, k)] * b[(i, c)];
                }
                b[(k, c)] = s;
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
