//! Explicit inverse of the Lyapunov operator `L(Y) = Ac'Y + Y Ac` on symmetric `N x N`
//! matrices, for the warm chord steps of the Riccati solver.
//!
//! A symmetric `Y` is packed as its lower triangle (`m = N(N+1)/2` entries, `Y_ij` with
//! `i >= j`), so `L` is an `m x m` matrix (36 x 36 at `N = 8`). Inverting it costs `m^3`
//! flops (~45k at `N = 8`), but applying the inverse is a single dependency-free
//! matrix-vector product (`m^2` flops), much cheaper than Bartels-Stewart's serial
//! block substitution plus the two basis changes. The chord method needs the same operator for
//! many right-hand sides across consecutive solves, which amortizes the inversion.
//!
//! Storage is an `N^4` array (stable Rust cannot name `m^2` from `N`; `m^2 <= N^4`).

use super::lyapunov::SingularLyapunov;
use nalgebra::SMatrix;

/// `L^-1` for `L(Y) = Ac'Y + Y Ac`, column-major in the first `m^2` entries.
#[derive(Clone)]
pub struct LyapunovInverse<const N: usize> {
    inv: [[[[f64; N]; N]; N]; N],
    valid: bool,
}

impl<const N: usize> std::fmt::Debug for LyapunovInverse<N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LyapunovInverse")
            .field("n", &N)
            .field("valid", &self.valid)
            .finish_non_exhaustive()
    }
}

/// Packed index of `(i, j)`, `i >= j` (lower triangle, column by column).
#[inline(always)]
fn packed<const N: usize>(i: usize, j: usize) -> usize {
    let (i, j) = if i >= j { (i, j) } else { (j, i) };
    // Columns 0..j hold N + (N-1) + ... + (N-j+1) entries.
    j * N - j * j.saturating_sub(1) / 2 + (i - j)
}

/// The same index without clever arithmetic, for the tests.
#[cfg(test)]
fn packed_ref<const N: usize>(i: usize, j: usize) -> usize {
    let (i, j) = if i >= j { (i, j) } else { (j, i) };
    (0..j).map(|c| N - c).sum::<usize>() + (i - j)
}

impl<const N: usize> LyapunovInverse<N> {
    const M: usize = N * (N + 1) / 2;

    /// An empty (invalid) operator.
    pub fn new() -> Self {
        Self {
            inv: [[[[0.0; N]; N]; N]; N],
            valid: false,
        }
    }

    /// True after a successful [`build`](Self::build).
    pub fn is_valid(&self) -> bool {
        self.valid
    }

    /// Forgets the operator.
    pub fn invalidate(&mut self) {
        self.valid = false;
    }

    fn store(&mut self) -> &mut [f64] {
        self.inv
            .as_flattened_mut()
            .as_flattened_mut()
            .as_flattened_mut()
    }

    /// Forms and inverts `L` for `ac` (Gauss-Jordan with partial pivoting). Fails (and leaves
    /// the operator invalid) if `L` is numerically singular (`ac` has eigenvalues
    /// `l1 + l2 ~ 0`).
    pub fn build(&mut self, ac: &SMatrix<f64, N, N>) -> Result<(), SingularLyapunov> {
        self.valid = false;
        let m = Self::M;
        let a = &mut self.store()[..m * m];
        a.fill(0.0);
        // Row-major storage of L' (= column-major L): a[c * m + r] = L[r, c]. The inverse of
        // L' computed in place is then inv(L) column-major, which `apply` reads as axpys.
        // Column c = (k, l) of L is L(E_kl), E_kl = e_k e_l' + e_l e_k' (or e_k e_k'); with
        // G = Ac' E_kl, the packed L(E)_(a,b) = G_ab + G_ba.
        for l in 0..N {
            for k in l..N {
                let c = packed::<N>(k, l);
                let row = &mut a[c * m..(c + 1) * m];
                for i in 0..N {
                    // G_(i,l) = Ac_(k,i); and, if k != l, G_(i,k) = Ac_(l,i).
                    let v = ac[(k, i)];
                    row[packed::<N>(i, l)] += if i == l { 2.0 * v } else { v };
                    if k != l {
                        let w = ac[(l, i)];
                        row[packed::<N>(i, k)] += if i == k { 2.0 * w } else { w };
                    }
                }
            }
        }
        let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        if !(scale > 0.0) || !scale.is_finite() {
            return Err(SingularLyapunov);
        }
        let tiny = f64::EPSILON * scale * m as f64;
        let mut perm = [[0usize; N]; N];
        let perm = perm.as_flattened_mut();
        for k in 0..m {
            let mut p = k;
            for i in k + 1..m {
                if a[i * m + k].abs() > a[p * m + k].abs() {
                    p = i;
                }
            }
            if !(a[p * m + k].abs() > tiny) {
                return Err(SingularLyapunov);
            }
            perm[k] = p;
            if p != k {
                for j in 0..m {
                    a.swap(k * m + j, p * m + j);
                }
            }
            let inv = 1.0 / a[k * m + k];
            a[k * m + k] = 1.0;
            for v in &mut a[k * m..(k + 1) * m] {
                *v *= inv;
            }
            let (before, rest) = a.split_at_mut(k * m);
            let (pivot_row, after) = rest.split_at_mut(m);
            for row in before.chunks_exact_mut(m).chain(after.chunks_exact_mut(m)) {
                let f = row[k];
                if f != 0.0 {
                    row[k] = 0.0;
                    for (x, y) in row.iter_mut().zip(pivot_row.iter()) {
                        *x -= f * y;
                    }
                }
            }
        }
        // Row interchanges of the matrix are column interchanges of its inverse.
        for k in (0..m).rev() {
            let p = perm[k];
            if p != k {
                for i in 0..m {
                    a.swap(i * m + k, i * m + p);
                }
            }
        }
        if a.iter().any(|v| !v.is_finite()) {
            return Err(SingularLyapunov);
        }
        self.valid = true;
        Ok(())
    }

    /// `y = L^-1(r)`: the symmetric solution of `Ac'Y + Y Ac = R` for the `Ac` of the last
    /// [`build`](Self::build) (only the lower triangle of `r` is read). The operator must be
    /// valid.
    #[inline]
    pub fn apply(&self, r: &SMatrix<f64, N, N>, y: &mut SMatrix<f64, N, N>) {
        debug_assert!(self.valid);
        let m = Self::M;
        let a = &self.inv.as_flattened().as_flattened().as_flattened()[..m * m];
        let mut out = [[0.0f64; N]; N];
        let out = &mut out.as_flattened_mut()[..m];
        let mut c = 0;
        for l in 0..N {
            for k in l..N {
                let v = r[(k, l)];
                for (o, x) in out.iter_mut().zip(&a[c * m..(c + 1) * m]) {
                    *o += v * x;
                }
                c += 1;
            }
        }
        let mut c = 0;
        for l in 0..N {
            for k in l..N {
                y[(k, l)] = out[c];
                y[(l, k)] = out[c];
                c += 1;
            }
        }
    }
}

impl<const N: usize> Default for LyapunovInverse<N> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::linalg::test_lcg as lcg;

    #[test]
    fn packed_index_is_the_lower_triangle_by_columns() {
        let mut expected = 0;
        for j in 0..6 {
            for i in j..6 {
                assert_eq!(packed::<6>(i, j), expected);
                assert_eq!(packed::<6>(j, i), expected);
                assert_eq!(packed_ref::<6>(i, j), expected);
                expected += 1;
            }
        }
    }

    #[test]
    fn inverse_solves_the_lyapunov_equation() {
        let mut seed = 11u64;
        let mut op = LyapunovInverse::<6>::new();
        for _ in 0..100 {
            let ac = SMatrix::<f64, 6, 6>::from_fn(|_, _| lcg(&mut seed) * 3.0)
                - SMatrix::<f64, 6, 6>::identity() * 2.0;
            let g = SMatrix::<f64, 6, 6>::from_fn(|_, _| lcg(&mut seed));
            let r = g + g.transpose();
            op.build(&ac).unwrap();
            let mut y = SMatrix::<f64, 6, 6>::zeros();
            op.apply(&r, &mut y);
            let res = ac.transpose() * y + y * ac - r;
            assert!(
                res.norm() <= 1e-12 * (r.norm() + ac.norm() * y.norm()),
                "{}",
                res.norm()
            );
            assert_eq!(y, y.transpose());
        }
    }

    #[test]
    fn singular_operator_is_reported() {
        // Eigenvalues 1 and -1 sum to zero.
        let ac = SMatrix::<f64, 2, 2>::new(1.0, 0.5, 0.0, -1.0);
        let mut op = LyapunovInverse::<2>::new();
        assert_eq!(op.build(&ac), Err(SingularLyapunov));
        assert!(!op.is_valid());
    }
}
