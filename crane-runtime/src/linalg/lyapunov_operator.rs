//! Explicit inverse of the Lyapunov operator `L(Y) = Ac'Y + Y Ac` on symmetric `N x N`
//! matrices, for the warm chord steps of the Riccati solver.
//!
//! A symmetric `Y` is packed as its lower triangle (`Y_ij` with `i >= j`, column by column),
//! so `L` is an `m x m` matrix, `m = N(N+1)/2` (36 x 36 at `N = 8`). It is inverted in place
//! by Gauss-Jordan elimination with the LU's pivots ([`super::gauss_jordan`]), `2m^3` flops in
//! full-length column updates, but
//! applying the inverse is then a single dependency-free matrix-vector product (`m^2` flops),
//! cheaper than the two triangular sweeps of the factors (whose lengths are only known at run
//! time) and much cheaper than Bartels-Stewart's serial block substitution plus the two basis
//! changes. The chord method needs the same operator for many right-hand sides across
//! consecutive solves, which amortizes the inversion.
//!
//! The `m^2` entries of the inverse and of the factors live on the heap (`alloc`), allocated
//! once by [`LyapunovInverse::new`] and reused by every [`build`](LyapunovInverse::build):
//! inline they would need `N^4` arrays (stable Rust cannot name `m^2` from `N`), 1.3 MB each
//! at `N = 20`.

use super::gauss_jordan::invert_in_place;
use super::kernels::all_finite;
use super::lyapunov::SingularLyapunov;
use alloc::vec;
use alloc::vec::Vec;
use nalgebra::SMatrix;

/// `L^-1` for `L(Y) = Ac'Y + Y Ac` on packed symmetric matrices.
#[derive(Clone)]
pub struct LyapunovInverse<const N: usize> {
    /// `L^-1` (heap, allocated once), in blocks of [`APPLY_ROWS`] rows (the last block may
    /// be shorter): block `b` holds rows `b * APPLY_ROWS..` of every column in turn, column
    /// by column, so that [`LyapunovInverse::apply`] reads it in storage order.
    inv: Vec<f64>,
    /// `L`, column-major `m x m`, inverted in place (heap, allocated once; scratch of `build`).
    lu: Vec<f64>,
    /// Row interchanges of the elimination (the first `m` of the `N^2 >= m` entries).
    perm: [[usize; N]; N],
    valid: bool,
}

impl<const N: usize> core::fmt::Debug for LyapunovInverse<N> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("LyapunovInverse")
            .field("n", &N)
            .field("valid", &self.valid)
            .finish_non_exhaustive()
    }
}

/// Rows of `L^-1` that [`LyapunovInverse::apply`] accumulates together (12 partial sums: six
/// SSE2 registers).
const APPLY_ROWS: usize = 12;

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

    /// An empty (invalid) operator; allocates its `2 m^2` entries.
    pub fn new() -> Self {
        Self {
            inv: vec![0.0; Self::M * Self::M],
            lu: vec![0.0; Self::M * Self::M],
            perm: [[0; N]; N],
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

    /// Forms `L` for `ac`, factors it (LU with partial pivoting) and inverts it from the
    /// factors. Fails (and leaves the operator invalid) if `L` is numerically singular (`ac`
    /// has eigenvalues `l1 + l2 ~ 0`).
    pub fn build(&mut self, ac: &SMatrix<f64, N, N>) -> Result<(), SingularLyapunov> {
        self.valid = false;
        let m = Self::M;
        let a = &mut self.lu[..m * m];
        // `index[j][i]` = packed index of (i, j), either order.
        let mut index = [[0usize; N]; N];
        for (j, row) in index.iter_mut().enumerate() {
            for (i, v) in row.iter_mut().enumerate() {
                *v = packed::<N>(i, j);
            }
        }
        // `acc[i][k]` = Ac_(k,i) (the column arrays).
        let acc = &ac.data.0;
        // Column-major L: a[c * m + r] = L[r, c]. Column c = (k, l) of L is L(E_kl),
        // E_kl = e_k e_l' + e_l e_k' (or e_k e_k'); with G = Ac' E_kl, the packed
        // L(E)_(a,b) = G_ab + G_ba: at most 2N entries of the column, the others zero. Only
        // entry (k, l) receives two terms, Ac_kk + Ac_ll, and a sum of two terms from zero does
        // not depend on their order.
        let mut scale = 0.0f64;
        for l in 0..N {
            for k in l..N {
                let c = index[l][k];
                let col = &mut a[c * m..(c + 1) * m];
                col.fill(0.0);
                for i in 0..N {
                    // G_(i,l) = Ac_(k,i); and, if k != l, G_(i,k) = Ac_(l,i).
                    let v = acc[i][k];
                    col[index[l][i]] += if i == l { 2.0 * v } else { v };
                    if k != l {
                        let w = acc[i][l];
                        col[index[k][i]] += if i == k { 2.0 * w } else { w };
                    }
                }
                // The largest entry of the column is among those just written.
                for i in 0..N {
                    scale = scale.max(col[index[l][i]].abs());
                    if k != l {
                        scale = scale.max(col[index[k][i]].abs());
                    }
                }
            }
        }
        if !(scale > 0.0) || !scale.is_finite() {
            return Err(SingularLyapunov);
        }
        let tiny = f64::EPSILON * scale * m as f64;
        let perm = self.perm.as_flattened_mut();
        // The pivot column of each elimination step (the first `m` of `N^2 >= m` entries).
        let mut pivot_column = [[0.0f64; N]; N];
        invert_in_place(a, m, perm, pivot_column.as_flattened_mut(), tiny)
            .map_err(|_| SingularLyapunov)?;
        if !all_finite(a) {
            return Err(SingularLyapunov);
        }
        // Repack the column-major inverse by row blocks.
        let inv = &self.lu[..m * m];
        let blocked = &mut self.inv[..m * m];
        for start in (0..m).step_by(APPLY_ROWS) {
            let rows = APPLY_ROWS.min(m - start);
            let block = &mut blocked[start * m..(start + rows) * m];
            for (c, dst) in block.chunks_exact_mut(rows).enumerate() {
                dst.copy_from_slice(&inv[c * m + start..c * m + start + rows]);
            }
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
        let mut packed = [[0.0f64; N]; N];
        let rp = &mut packed.as_flattened_mut()[..m];
        let mut c = 0;
        for l in 0..N {
            for k in l..N {
                rp[c] = r[(k, l)];
                c += 1;
            }
        }
        let mut buf = [[0.0f64; N]; N];
        let out = &mut buf.as_flattened_mut()[..m];
        self.product(rp, out);
        unpack(out, y);
    }

    /// [`apply`](Self::apply) without scratch arrays: `r` is overwritten (its first `m`
    /// entries become its packed lower triangle), and the packed product is written into `y`'s
    /// storage and unpacked there, both in place. The same bits.
    #[inline]
    pub(crate) fn apply_overwriting(&self, r: &mut SMatrix<f64, N, N>, y: &mut SMatrix<f64, N, N>) {
        debug_assert!(self.valid);
        let m = Self::M;
        let rs = r.as_mut_slice();
        // Forward: entry (k, l) sits at or after its packed index, and nothing read later has
        // been overwritten.
        let mut c = 0;
        for l in 0..N {
            for k in l..N {
                rs[c] = rs[k + l * N];
                c += 1;
            }
        }
        self.product(&rs[..m], &mut y.as_mut_slice()[..m]);
        // Backward: the entries written lie at or after the packed index being read, whose
        // own entries have all been read already.
        let ys = y.as_mut_slice();
        let mut c = m;
        for l in (0..N).rev() {
            for k in (l..N).rev() {
                c -= 1;
                let v = ys[c];
                ys[k + l * N] = v;
                ys[l + k * N] = v;
            }
        }
    }

    /// `out = L^-1 rp` on the packed vectors (`m` entries each).
    #[inline(always)]
    fn product(&self, rp: &[f64], out: &mut [f64]) {
        let m = Self::M;
        let a = &self.inv[..m * m];
        // out = sum over packed columns c of r_c * (column c of L^-1), `APPLY_ROWS` rows at a
        // time so that their partial sums stay in registers, reading the blocked storage in
        // order; every entry adds its terms in column order.
        #[cfg(target_arch = "x86_64")]
        if super::kernels::simd_in_use() {
            for (block, start) in out.chunks_mut(APPLY_ROWS).zip((0..m).step_by(APPLY_ROWS)) {
                let stored = &a[start * m..(start + block.len()) * m];
                use super::kernels::x86::{gemv_block, gemv_block_fixed as fixed};
                // SAFETY: AVX2 and FMA are present; `stored` holds `block.len()` rows of all
                // `m` columns. The operators of 4 to 12 states get a copy for their size.
                unsafe {
                    match Self::M {
                        10 => fixed::<10>(stored, rp, block),
                        21 => fixed::<21>(stored, rp, block),
                        36 => fixed::<36>(stored, rp, block),
                        55 => fixed::<55>(stored, rp, block),
                        78 => fixed::<78>(stored, rp, block),
                        _ => gemv_block(stored, rp, block),
                    }
                };
            }
            return;
        }
        for (block, start) in out.chunks_mut(APPLY_ROWS).zip((0..m).step_by(APPLY_ROWS)) {
            let stored = &a[start * m..(start + block.len()) * m];
            if block.len() == APPLY_ROWS {
                let mut acc = [0.0f64; APPLY_ROWS];
                for (col, &v) in stored.chunks_exact(APPLY_ROWS).zip(rp.iter()) {
                    for (o, x) in acc.iter_mut().zip(col) {
                        *o += v * x;
                    }
                }
                block.copy_from_slice(&acc);
            } else {
                block.fill(0.0);
                for (col, &v) in stored.chunks_exact(block.len()).zip(rp.iter()) {
                    for (o, x) in block.iter_mut().zip(col) {
                        *o += v * x;
                    }
                }
            }
        }
    }
}

/// The symmetric `y` from its packed lower triangle.
#[inline(always)]
fn unpack<const N: usize>(out: &[f64], y: &mut SMatrix<f64, N, N>) {
    let mut c = 0;
    for l in 0..N {
        for k in l..N {
            y[(k, l)] = out[c];
            y[(l, k)] = out[c];
            c += 1;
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

    use crate::linalg::test_uniform as uniform;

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
            let ac = SMatrix::<f64, 6, 6>::from_fn(|_, _| uniform(&mut seed) * 3.0)
                - SMatrix::<f64, 6, 6>::identity() * 2.0;
            let g = SMatrix::<f64, 6, 6>::from_fn(|_, _| uniform(&mut seed));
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

    fn overwriting_matches<const N: usize>(seed: &mut u64) {
        let mut op = LyapunovInverse::<N>::new();
        let ac = SMatrix::<f64, N, N>::from_fn(|_, _| uniform(seed) * 3.0)
            - SMatrix::<f64, N, N>::identity() * 2.0;
        // Not symmetric: only the lower triangle may be read.
        let r = SMatrix::<f64, N, N>::from_fn(|_, _| uniform(seed));
        op.build(&ac).unwrap();
        let mut y = SMatrix::<f64, N, N>::zeros();
        op.apply(&r, &mut y);
        let (mut scratch, mut y2) = (r, SMatrix::<f64, N, N>::from_element(f64::NAN));
        op.apply_overwriting(&mut scratch, &mut y2);
        crate::linalg::assert_same_bits(y.as_slice(), y2.as_slice());
    }

    #[test]
    fn applying_in_place_gives_the_same_bits() {
        let mut seed = 41u64;
        for _ in 0..10 {
            overwriting_matches::<2>(&mut seed);
            overwriting_matches::<5>(&mut seed);
            overwriting_matches::<8>(&mut seed);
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
