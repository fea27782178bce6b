//! Small dense kernels on fixed-size matrices for the per-period hot paths (the warm Riccati
//! residual, the matrix exponential, the filter's covariance propagation, the doubling steps
//! of the cold solve, the NMPC's Riccati QP and shooting sensitivities). They are
//! `#[inline(always)]` loops, so they stay fast in the dev profile too, where nalgebra's
//! product is a call per column.
//!
//! Two versions of each: a portable one (flat loops over the column-major storage with
//! constant trip counts, which the compiler unrolls and vectorizes with SSE2 on the baseline
//! x86-64 target) and, on x86-64 processors with AVX2 and FMA, one written with 4-wide fused
//! multiply-adds, chosen at run time ([`simd_in_use`]; with `std` by the processor's feature
//! flags, without `std` only when the build itself targets AVX2 and FMA). The portable
//! [`mul_to`] adds the terms of every entry in the same order as nalgebra's product
//! (`c_ij = ((a_i0 b_0j + a_i1 b_1j) + a_i2 b_2j) + ...`), so it gives the same bits; the
//! fused version adds them in the same order, each multiply-add rounded once (a relative
//! difference of a few units in the last place per entry).
use nalgebra::SMatrix;

/// Whether the fused kernels run, with `std` on x86-64: [`SIMD_UNKNOWN`] until the first
/// query detects the processor's features, then [`SIMD_ON`] or [`SIMD_OFF`] (or what
/// [`set_simd`] chose). One relaxed load per query: the hot paths ask before every product.
#[cfg(all(target_arch = "x86_64", feature = "std"))]
static SIMD_STATE: core::sync::atomic::AtomicU8 = core::sync::atomic::AtomicU8::new(SIMD_UNKNOWN);
#[cfg(all(target_arch = "x86_64", feature = "std"))]
const SIMD_UNKNOWN: u8 = 0;
#[cfg(all(target_arch = "x86_64", feature = "std"))]
const SIMD_OFF: u8 = 1;
#[cfg(all(target_arch = "x86_64", feature = "std"))]
const SIMD_ON: u8 = 2;

/// The processor has AVX2 and FMA (always, if the build targets them).
#[cfg(all(target_arch = "x86_64", feature = "std"))]
fn simd_supported() -> bool {
    cfg!(all(target_feature = "avx2", target_feature = "fma"))
        || (std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"))
}

/// The first query: detect, store, answer.
#[cfg(all(target_arch = "x86_64", feature = "std"))]
#[cold]
#[inline(never)]
fn simd_detect() -> bool {
    let on = simd_supported();
    let state = if on { SIMD_ON } else { SIMD_OFF };
    // A concurrent `set_simd` wins: only an unknown state is replaced.
    let _ = SIMD_STATE.compare_exchange(
        SIMD_UNKNOWN,
        state,
        core::sync::atomic::Ordering::Relaxed,
        core::sync::atomic::Ordering::Relaxed,
    );
    SIMD_STATE.load(core::sync::atomic::Ordering::Relaxed) == SIMD_ON
}

/// Whether the fused 4-wide kernels run (x86-64 with AVX2 and FMA, unless turned off by
/// [`set_simd`]).
#[inline(always)]
pub fn simd_in_use() -> bool {
    #[cfg(all(target_arch = "x86_64", feature = "std"))]
    {
        match SIMD_STATE.load(core::sync::atomic::Ordering::Relaxed) {
            SIMD_ON => true,
            SIMD_OFF => false,
            _ => simd_detect(),
        }
    }
    #[cfg(all(
        target_arch = "x86_64",
        not(feature = "std"),
        target_feature = "avx2",
        target_feature = "fma"
    ))]
    {
        true
    }
    #[cfg(not(any(
        all(target_arch = "x86_64", feature = "std"),
        all(
            target_arch = "x86_64",
            target_feature = "avx2",
            target_feature = "fma"
        )
    )))]
    {
        false
    }
}

/// Allows (the default) or forbids the fused kernels for the whole process (with `std`; a
/// no-op without it). For comparing the two versions' results; not needed otherwise.
pub fn set_simd(allowed: bool) {
    #[cfg(all(target_arch = "x86_64", feature = "std"))]
    SIMD_STATE.store(
        if allowed && simd_supported() {
            SIMD_ON
        } else {
            SIMD_OFF
        },
        core::sync::atomic::Ordering::Relaxed,
    );
    #[cfg(not(all(target_arch = "x86_64", feature = "std")))]
    let _ = allowed;
}

/// The fused 4-wide kernels (AVX2 and FMA). Every function here is `unsafe` only because the
/// processor must have those features ([`simd_in_use`] checked by the caller); the slices'
/// lengths are checked by the callers' fixed sizes.
#[cfg(target_arch = "x86_64")]
pub(crate) mod x86 {
    use crate::linalg::lu::{pivot_and_interchange, pivot_row};
    use core::arch::x86_64::*;

    #[inline(always)]
    unsafe fn fma1(a: f64, b: f64, c: f64) -> f64 {
        _mm_cvtsd_f64(_mm_fmadd_sd(_mm_set_sd(a), _mm_set_sd(b), _mm_set_sd(c)))
    }

    /// `c = a op(b)` for column-major `a` (`N x K`), `c` (`N x M`); `op(b) = b` (`K x M`,
    /// entry `(k, j)` at `k + j K`) or, with `TB`, `b'` (`b` is `M x K`, entry at `j + k M`).
    /// Each column of `c` is accumulated over `k` in order, 8 (then 4, then 1) rows at a time,
    /// four columns at a time (each load of `a` serving four of them), then one.
    /// Every entry of `c` is written and none is read: `c` may point to uninitialized memory
    /// of `N M` doubles.
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn gemm<const N: usize, const K: usize, const M: usize, const TB: bool>(
        a: &[f64],
        b: &[f64],
        cp: *mut f64,
    ) {
        debug_assert!(K > 0 && a.len() >= N * K && b.len() >= K * M);
        let a = a.as_ptr();
        let bp = b.as_ptr();
        let mut j = 0;
        while j + 4 <= M {
            let mut r = 0;
            while r + 8 <= N {
                let mut x = [[_mm256_setzero_pd(); 2]; 4];
                let (a0, a1) = (_mm256_loadu_pd(a.add(r)), _mm256_loadu_pd(a.add(r + 4)));
                for (c, xc) in x.iter_mut().enumerate() {
                    let b0 = _mm256_set1_pd(b_at::<K, M, TB>(bp, 0, j + c));
                    *xc = [_mm256_mul_pd(a0, b0), _mm256_mul_pd(a1, b0)];
                }
                for k in 1..K {
                    let ak0 = _mm256_loadu_pd(a.add(k * N + r));
                    let ak1 = _mm256_loadu_pd(a.add(k * N + r + 4));
                    for (c, xc) in x.iter_mut().enumerate() {
                        let bk = _mm256_set1_pd(b_at::<K, M, TB>(bp, k, j + c));
                        xc[0] = _mm256_fmadd_pd(ak0, bk, xc[0]);
                        xc[1] = _mm256_fmadd_pd(ak1, bk, xc[1]);
                    }
                }
                for (c, xc) in x.iter().enumerate() {
                    _mm256_storeu_pd(cp.add((j + c) * N + r), xc[0]);
                    _mm256_storeu_pd(cp.add((j + c) * N + r + 4), xc[1]);
                }
                r += 8;
            }
            if r + 4 <= N {
                let mut x = [_mm256_setzero_pd(); 4];
                let a0 = _mm256_loadu_pd(a.add(r));
                for (c, xc) in x.iter_mut().enumerate() {
                    *xc = _mm256_mul_pd(a0, _mm256_set1_pd(b_at::<K, M, TB>(bp, 0, j + c)));
                }
                for k in 1..K {
                    let ak = _mm256_loadu_pd(a.add(k * N + r));
                    for (c, xc) in x.iter_mut().enumerate() {
                        let bk = _mm256_set1_pd(b_at::<K, M, TB>(bp, k, j + c));
                        *xc = _mm256_fmadd_pd(ak, bk, *xc);
                    }
                }
                for (c, xc) in x.iter().enumerate() {
                    _mm256_storeu_pd(cp.add((j + c) * N + r), *xc);
                }
                r += 4;
            }
            for c in 0..4 {
                gemm_rows_scalar::<N, K, M, TB>(a, bp, cp, r, j + c);
            }
            j += 4;
        }
        while j < M {
            let mut r = 0;
            while r + 8 <= N {
                let b0 = _mm256_set1_pd(b_at::<K, M, TB>(bp, 0, j));
                let mut x0 = _mm256_mul_pd(_mm256_loadu_pd(a.add(r)), b0);
                let mut x1 = _mm256_mul_pd(_mm256_loadu_pd(a.add(r + 4)), b0);
                for k in 1..K {
                    let bk = _mm256_set1_pd(b_at::<K, M, TB>(bp, k, j));
                    x0 = _mm256_fmadd_pd(_mm256_loadu_pd(a.add(k * N + r)), bk, x0);
                    x1 = _mm256_fmadd_pd(_mm256_loadu_pd(a.add(k * N + r + 4)), bk, x1);
                }
                _mm256_storeu_pd(cp.add(j * N + r), x0);
                _mm256_storeu_pd(cp.add(j * N + r + 4), x1);
                r += 8;
            }
            if r + 4 <= N {
                let b0 = _mm256_set1_pd(b_at::<K, M, TB>(bp, 0, j));
                let mut x0 = _mm256_mul_pd(_mm256_loadu_pd(a.add(r)), b0);
                for k in 1..K {
                    let bk = _mm256_set1_pd(b_at::<K, M, TB>(bp, k, j));
                    x0 = _mm256_fmadd_pd(_mm256_loadu_pd(a.add(k * N + r)), bk, x0);
                }
                _mm256_storeu_pd(cp.add(j * N + r), x0);
                r += 4;
            }
            gemm_rows_scalar::<N, K, M, TB>(a, bp, cp, r, j);
            j += 1;
        }
    }

    /// Entry `(k, j)` of `op(b)` in [`gemm`].
    #[inline(always)]
    unsafe fn b_at<const K: usize, const M: usize, const TB: bool>(
        bp: *const f64,
        k: usize,
        j: usize,
    ) -> f64 {
        if TB {
            *bp.add(j + k * M)
        } else {
            *bp.add(k + j * K)
        }
    }

    /// Rows `r..N` of column `j` of [`gemm`], one at a time.
    #[inline(always)]
    unsafe fn gemm_rows_scalar<const N: usize, const K: usize, const M: usize, const TB: bool>(
        a: *const f64,
        bp: *const f64,
        cp: *mut f64,
        mut r: usize,
        j: usize,
    ) {
        while r < N {
            let mut s = *a.add(r) * b_at::<K, M, TB>(bp, 0, j);
            for k in 1..K {
                s = fma1(*a.add(k * N + r), b_at::<K, M, TB>(bp, k, j), s);
            }
            *cp.add(j * N + r) = s;
            r += 1;
        }
    }

    /// [`gauss_jordan::invert_in_place`](crate::linalg::gauss_jordan::invert_in_place) with
    /// 4-wide fused updates: the same pivots and interchanges, each multiply-add rounded once.
    #[cfg(feature = "alloc")]
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn gauss_jordan_invert(
        a: &mut [f64],
        n: usize,
        perm: &mut [usize],
        l: &mut [f64],
        tiny: f64,
    ) -> bool {
        gauss_jordan_steps(a, n, perm, l, tiny)
    }

    /// [`gauss_jordan_invert`] for `n = M` known at compile time (the column loops unroll).
    #[cfg(feature = "alloc")]
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn gauss_jordan_invert_fixed<const M: usize>(
        a: &mut [f64],
        perm: &mut [usize],
        l: &mut [f64],
        tiny: f64,
    ) -> bool {
        gauss_jordan_steps(a, M, perm, l, tiny)
    }

    /// The steps of [`gauss_jordan_invert`].
    #[cfg(feature = "alloc")]
    #[inline(always)]
    unsafe fn gauss_jordan_steps(
        a: &mut [f64],
        n: usize,
        perm: &mut [usize],
        l: &mut [f64],
        tiny: f64,
    ) -> bool {
        debug_assert!(a.len() >= n * n && perm.len() >= n && l.len() >= n);
        for k in 0..n {
            if !pivot_and_interchange(a, n, k, perm, tiny) {
                return false;
            }
            let inv = 1.0 / a[k + k * n];
            l[..n].copy_from_slice(&a[k * n..(k + 1) * n]);
            l[k] = 0.0;
            let (ap, lp) = (a.as_mut_ptr(), l.as_ptr());
            // The pivot column becomes the inverse's: e_k - l / pivot.
            let pivot = ap.add(k * n);
            let vinv = _mm256_set1_pd(-inv);
            let mut i = 0;
            while i + 4 <= n {
                _mm256_storeu_pd(
                    pivot.add(i),
                    _mm256_mul_pd(_mm256_loadu_pd(lp.add(i)), vinv),
                );
                i += 4;
            }
            while i < n {
                *pivot.add(i) = -(*lp.add(i) * inv);
                i += 1;
            }
            *pivot.add(k) = inv;
            // The other columns four at a time, each load of `l` serving four updates: the
            // groups of four consecutive columns, the one that holds `k` without it.
            let mut j = 0;
            while j + 4 <= n {
                if k < j || k >= j + 4 {
                    update_columns(ap, lp, n, k, inv, &[j, j + 1, j + 2, j + 3]);
                } else {
                    let mut others = [0usize; 3];
                    for (o, c) in others.iter_mut().zip((j..j + 4).filter(|&c| c != k)) {
                        *o = c;
                    }
                    update_columns(ap, lp, n, k, inv, &others);
                }
                j += 4;
            }
            for c in (j..n).filter(|&c| c != k) {
                update_columns(ap, lp, n, k, inv, &[c]);
            }
        }
        crate::linalg::gauss_jordan::unscramble_columns(a, n, perm);
        true
    }

    /// `col_j -= l f_j` with `f_j = a_kj / pivot` for each column `j` of `cols` (`f_j` stored in
    /// row `k` after the column's wide stores: a scalar store just before them would stall
    /// the next step's wide loads).
    #[cfg(feature = "alloc")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn update_columns<const C: usize>(
        ap: *mut f64,
        lp: *const f64,
        n: usize,
        k: usize,
        inv: f64,
        cols: &[usize; C],
    ) {
        let c = cols.map(|j| ap.add(j * n));
        let f = c.map(|c| *c.add(k) * inv);
        let vf = f.map(|f| _mm256_set1_pd(f));
        let mut i = 0;
        while i + 4 <= n {
            let li = _mm256_loadu_pd(lp.add(i));
            for t in 0..C {
                let x = _mm256_loadu_pd(c[t].add(i));
                _mm256_storeu_pd(c[t].add(i), _mm256_fnmadd_pd(li, vf[t], x));
            }
            i += 4;
        }
        while i < n {
            for t in 0..C {
                *c[t].add(i) = fma1(-*lp.add(i), f[t], *c[t].add(i));
            }
            i += 1;
        }
        for t in 0..C {
            *c[t].add(k) = f[t];
        }
    }

    /// `y -= a x` over `y.len()` entries (`x` at least as long), each entry rounded once.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(crate) unsafe fn axpy_sub(y: &mut [f64], x: &[f64], a: f64) {
        let n = y.len();
        debug_assert!(x.len() >= n);
        let (yp, xp) = (y.as_mut_ptr(), x.as_ptr());
        let av = _mm256_set1_pd(a);
        let mut i = 0;
        while i + 4 <= n {
            let v = _mm256_fnmadd_pd(_mm256_loadu_pd(xp.add(i)), av, _mm256_loadu_pd(yp.add(i)));
            _mm256_storeu_pd(yp.add(i), v);
            i += 4;
        }
        while i < n {
            *yp.add(i) = fma1(-*xp.add(i), a, *yp.add(i));
            i += 1;
        }
    }

    /// [`factor_in_place`](crate::linalg::lu::factor_in_place) with fused updates (the same
    /// pivots and operations, each update rounded once).
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn lu_factor(a: &mut [f64], n: usize, perm: &mut [usize], tiny: f64) -> bool {
        let a = &mut a[..n * n];
        for k in 0..n {
            if !pivot_and_interchange(a, n, k, perm, tiny) {
                return false;
            }
            let inv = 1.0 / a[k + k * n];
            for v in &mut a[k * n + k + 1..(k + 1) * n] {
                *v *= inv;
            }
            let (head, tail) = a.split_at_mut((k + 1) * n);
            let lk = &head[k * n + k + 1..(k + 1) * n];
            for col in tail.chunks_exact_mut(n) {
                let ukj = col[k];
                if ukj != 0.0 {
                    axpy_sub(&mut col[k + 1..], lk, ukj);
                }
            }
        }
        true
    }

    /// [`solve_pair_in_place`](crate::linalg::gauss_jordan::solve_pair_in_place) with fused
    /// updates (the same pivots and operations, each update rounded once) on column-major
    /// `N x N` slices: `a` is overwritten, `b1` and `b2` become `A^-1 b1` and `A^-1 b2`.
    /// False if a pivot is not finite or not above `tiny`.
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn gauss_jordan_pair<const N: usize>(
        a: &mut [f64],
        b1: &mut [f64],
        b2: &mut [f64],
        tiny: f64,
    ) -> bool {
        debug_assert!(a.len() == N * N && b1.len() == N * N && b2.len() == N * N);
        /// `col -= f l` over the `N` rows.
        #[inline(always)]
        unsafe fn update<const N: usize>(col: *mut f64, f: f64, l: &[f64; N]) {
            let fv = _mm256_set1_pd(f);
            let mut i = 0;
            while i + 4 <= N {
                let v = _mm256_fnmadd_pd(
                    _mm256_loadu_pd(l.as_ptr().add(i)),
                    fv,
                    _mm256_loadu_pd(col.add(i)),
                );
                _mm256_storeu_pd(col.add(i), v);
                i += 4;
            }
            while i < N {
                *col.add(i) = fma1(-l[i], f, *col.add(i));
                i += 1;
            }
        }
        for k in 0..N {
            let Some(p) = pivot_row(&a[k * N..(k + 1) * N], k, tiny) else {
                return false;
            };
            if p != k {
                for j in k..N {
                    a.swap(k + j * N, p + j * N);
                }
                for j in 0..N {
                    b1.swap(k + j * N, p + j * N);
                    b2.swap(k + j * N, p + j * N);
                }
            }
            let inv = 1.0 / a[k + k * N];
            let mut l = [0.0; N];
            l.copy_from_slice(&a[k * N..(k + 1) * N]);
            l[k] = 0.0;
            // Row `k` is scaled after each column's update (which leaves it alone, `l[k] = 0`):
            // a scalar store just before the update's wide loads of the same column would
            // stall their store forwarding.
            for j in k + 1..N {
                let f = a[k + j * N] * inv;
                update::<N>(a.as_mut_ptr().add(j * N), f, &l);
                a[k + j * N] = f;
            }
            for b in [&mut *b1, &mut *b2] {
                for j in 0..N {
                    let f = b[k + j * N] * inv;
                    update::<N>(b.as_mut_ptr().add(j * N), f, &l);
                    b[k + j * N] = f;
                }
            }
        }
        true
    }

    /// [`solve_factored_in_place`](crate::linalg::lu::solve_factored_in_place) with fused
    /// updates.
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn lu_solve(lu: &[f64], n: usize, perm: &[usize], b: &mut [f64]) {
        for col in b.chunks_exact_mut(n) {
            for k in 0..n {
                if perm[k] != k {
                    col.swap(k, perm[k]);
                }
            }
        }
        for k in 0..n {
            let lk = &lu[k * n + k + 1..(k + 1) * n];
            for col in b.chunks_exact_mut(n) {
                let (head, tail) = col.split_at_mut(k + 1);
                axpy_sub(tail, lk, head[k]);
            }
        }
        for k in (0..n).rev() {
            let inv = 1.0 / lu[k * n + k];
            let uk = &lu[k * n..k * n + k];
            for col in b.chunks_exact_mut(n) {
                let (head, tail) = col.split_at_mut(k);
                let bk = tail[0] * inv;
                tail[0] = bk;
                axpy_sub(head, uk, bk);
            }
        }
    }

    /// `out = sum_c v_c col_c` over the `v.len()` columns of the column-major block `stored`
    /// (`out.len()` rows), accumulated in order; `out.len() <= 12`.
    #[cfg(feature = "alloc")]
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn gemv_block(stored: &[f64], v: &[f64], out: &mut [f64]) {
        gemv_block_columns(stored, v, v.len(), out)
    }

    /// [`gemv_block`] for `v.len() = C` known at compile time (the column loop unrolls).
    #[cfg(feature = "alloc")]
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn gemv_block_fixed<const C: usize>(
        stored: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) {
        gemv_block_columns(stored, v, C, out)
    }

    /// The body of [`gemv_block`] over the first `cols` entries of `v`.
    #[cfg(feature = "alloc")]
    #[inline(always)]
    unsafe fn gemv_block_columns(stored: &[f64], v: &[f64], cols: usize, out: &mut [f64]) {
        let rows = out.len();
        let v = &v[..cols];
        debug_assert!(stored.len() >= rows * cols);
        let p = stored.as_ptr();
        if rows == 12 {
            let mut x0 = _mm256_setzero_pd();
            let mut x1 = _mm256_setzero_pd();
            let mut x2 = _mm256_setzero_pd();
            for (c, &vc) in v.iter().enumerate() {
                let b = _mm256_set1_pd(vc);
                let col = p.add(12 * c);
                x0 = _mm256_fmadd_pd(_mm256_loadu_pd(col), b, x0);
                x1 = _mm256_fmadd_pd(_mm256_loadu_pd(col.add(4)), b, x1);
                x2 = _mm256_fmadd_pd(_mm256_loadu_pd(col.add(8)), b, x2);
            }
            let o = out.as_mut_ptr();
            _mm256_storeu_pd(o, x0);
            _mm256_storeu_pd(o.add(4), x1);
            _mm256_storeu_pd(o.add(8), x2);
        } else {
            out.fill(0.0);
            for (c, &vc) in v.iter().enumerate() {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = fma1(*p.add(rows * c + i), vc, *o);
                }
            }
        }
    }

    /// [`norms_squared3`](super::norms_squared3) of three `N x N` matrices' storage (`N^2` a
    /// multiple of 4): the same four partial sums (one per lane), multiplied and added
    /// separately, so the same bits.
    #[cfg(feature = "alloc")]
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn norms_squared3<const N: usize>(
        a: &[f64],
        b: &[f64],
        c: &[f64],
    ) -> (f64, f64, f64) {
        let n = N * N;
        debug_assert!(n.is_multiple_of(4) && a.len() >= n && b.len() >= n && c.len() >= n);
        let (ap, bp, cp) = (a.as_ptr(), b.as_ptr(), c.as_ptr());
        let mut acc = [_mm256_setzero_pd(); 3];
        let mut i = 0;
        while i < n {
            for (s, p) in acc.iter_mut().zip([ap, bp, cp]) {
                let v = _mm256_loadu_pd(p.add(i));
                *s = _mm256_add_pd(*s, _mm256_mul_pd(v, v));
            }
            i += 4;
        }
        (lane_sum(acc[0]), lane_sum(acc[1]), lane_sum(acc[2]))
    }

    /// `(v_0 + v_1) + (v_2 + v_3)`.
    #[cfg(feature = "alloc")]
    #[inline(always)]
    unsafe fn lane_sum(v: __m256d) -> f64 {
        let mut l = [0.0f64; 4];
        _mm256_storeu_pd(l.as_mut_ptr(), v);
        (l[0] + l[1]) + (l[2] + l[3])
    }

    /// The 4 x 4 block of the `N x N` column-major `m` at rows `r..r + 4`, columns
    /// `c..c + 4`, as its four columns. (A plain function rather than a closure: closures in
    /// a `target_feature` function are not always inlined, and an intrinsic called out of
    /// line costs a call per load.)
    #[inline(always)]
    unsafe fn load_block<const N: usize>(m: *const f64, r: usize, c: usize) -> [__m256d; 4] {
        [
            _mm256_loadu_pd(m.add(c * N + r)),
            _mm256_loadu_pd(m.add((c + 1) * N + r)),
            _mm256_loadu_pd(m.add((c + 2) * N + r)),
            _mm256_loadu_pd(m.add((c + 3) * N + r)),
        ]
    }

    /// The transpose of the 4 x 4 block whose columns are `c`.
    #[inline(always)]
    unsafe fn transpose4(c: [__m256d; 4]) -> [__m256d; 4] {
        let t0 = _mm256_unpacklo_pd(c[0], c[1]);
        let t1 = _mm256_unpackhi_pd(c[0], c[1]);
        let t2 = _mm256_unpacklo_pd(c[2], c[3]);
        let t3 = _mm256_unpackhi_pd(c[2], c[3]);
        [
            _mm256_permute2f128_pd(t0, t2, 0x20),
            _mm256_permute2f128_pd(t1, t3, 0x20),
            _mm256_permute2f128_pd(t0, t2, 0x31),
            _mm256_permute2f128_pd(t1, t3, 0x31),
        ]
    }

    /// `out = -(m + m')` for `N x N` column-major `m` (`N` a multiple of 4), by 4 x 4 blocks:
    /// each entry `-(m_ji + m_ij)`, as the portable loop computes it.
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn negated_symmetric_sum<const N: usize>(m: &[f64], out: &mut [f64]) {
        debug_assert!(N.is_multiple_of(4) && m.len() >= N * N && out.len() >= N * N);
        let (m, o) = (m.as_ptr(), out.as_mut_ptr());
        let sign = _mm256_set1_pd(-0.0);
        let mut bj = 0;
        while bj < N {
            let mut bi = bj;
            while bi < N {
                let direct = load_block::<N>(m, bi, bj);
                let mirrored = transpose4(load_block::<N>(m, bj, bi));
                let mut w = direct;
                for c in 0..4 {
                    w[c] = _mm256_xor_pd(_mm256_add_pd(mirrored[c], direct[c]), sign);
                }
                for (c, v) in w.iter().enumerate() {
                    _mm256_storeu_pd(o.add((bj + c) * N + bi), *v);
                }
                if bi != bj {
                    for (c, v) in transpose4(w).iter().enumerate() {
                        _mm256_storeu_pd(o.add((bi + c) * N + bj), *v);
                    }
                }
                bi += 4;
            }
            bj += 4;
        }
    }

    /// `out = F`, the residual of
    /// [`care_residual_with_sp`](crate::linalg::newton::care_residual_with_sp) from `pa = PA`
    /// and `psp = PSP` (`N x N`, column-major, `N` a multiple of 4): the lower triangle
    /// `F_ij = ((PA)_ji + (PA)_ij) + Q_ij - (PSP)_ij` (`i >= j`), mirrored into the upper one;
    /// the same operations on each entry as the portable loop, so the same bits. By 4 x 4
    /// blocks, the transposed ones by register shuffles.
    #[cfg(feature = "alloc")]
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn care_residual_assemble<const N: usize>(
        pa: &[f64],
        q: &[f64],
        psp: &[f64],
        out: &mut [f64],
    ) {
        debug_assert!(N.is_multiple_of(4));
        debug_assert!(pa.len() >= N * N && q.len() >= N * N && psp.len() >= N * N);
        debug_assert!(out.len() >= N * N);
        let (pa, q, psp, o) = (pa.as_ptr(), q.as_ptr(), psp.as_ptr(), out.as_mut_ptr());
        let mut bj = 0;
        while bj < N {
            let mut bi = bj;
            while bi < N {
                // Block (bi, bj) of F: (PA)_ij from block (bi, bj), (PA)_ji from block (bj, bi).
                let direct = load_block::<N>(pa, bi, bj);
                let mirrored = transpose4(load_block::<N>(pa, bj, bi));
                let (qb, pspb) = (load_block::<N>(q, bi, bj), load_block::<N>(psp, bi, bj));
                let mut f = direct;
                for c in 0..4 {
                    let sum = _mm256_add_pd(mirrored[c], direct[c]);
                    f[c] = _mm256_sub_pd(_mm256_add_pd(sum, qb[c]), pspb[c]);
                }
                let ft = transpose4(f);
                if bi == bj {
                    // The block's upper entries (lanes above the diagonal) from its lower ones.
                    let col = [
                        f[0],
                        _mm256_blend_pd(f[1], ft[1], 0b0001),
                        _mm256_blend_pd(f[2], ft[2], 0b0011),
                        _mm256_blend_pd(f[3], ft[3], 0b0111),
                    ];
                    for (c, v) in col.into_iter().enumerate() {
                        _mm256_storeu_pd(o.add((bj + c) * N + bi), v);
                    }
                } else {
                    for c in 0..4 {
                        _mm256_storeu_pd(o.add((bj + c) * N + bi), f[c]);
                        _mm256_storeu_pd(o.add((bi + c) * N + bj), ft[c]);
                    }
                }
                bi += 4;
            }
            bj += 4;
        }
    }
}

/// Every value finite: one pass without early exit over a slice (the storage of a matrix or
/// vector), which the compiler vectorizes; nalgebra's iterators take a generic path per entry.
#[inline(always)]
pub(crate) fn all_finite(values: &[f64]) -> bool {
    values.iter().fold(true, |ok, v| ok & v.is_finite())
}

/// The Frobenius norm, summed over the storage in four interleaved partial sums (a plain loop
/// the compiler vectorizes; nalgebra's goes through a generic iterator).
#[inline(always)]
pub(crate) fn norm<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    let s = m.as_slice();
    let mut acc = [0.0f64; 4];
    let chunks = s.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v * v;
        }
    }
    let mut t = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for v in rest {
        t += v * v;
    }
    crane_math::sqrt(t)
}

/// `max |m_ij|` over the storage, NaN entries ignored as by nalgebra's `amax` (a plain loop:
/// nalgebra's walks the matrix through a generic iterator, about twenty instructions an entry).
#[inline(always)]
pub(crate) fn abs_max<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    m.as_slice().iter().fold(0.0f64, |s, v| s.max(v.abs()))
}

/// `c = a b`, each column of `c` accumulated in registers over the columns of `a` in order.
#[inline(always)]
pub(crate) fn mul_to<const N: usize, const K: usize, const M: usize>(
    a: &SMatrix<f64, N, K>,
    b: &SMatrix<f64, K, M>,
    c: &mut SMatrix<f64, N, M>,
) {
    if K == 0 {
        c.fill(0.0);
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if simd_in_use() {
        // SAFETY: AVX2 and FMA are present; the slices have the matrices' fixed sizes.
        unsafe { x86::gemm::<N, K, M, false>(a.as_slice(), b.as_slice(), c.as_mut_ptr()) };
        return;
    }
    mul_to_portable(a, b, c);
}

/// The portable [`mul_to`] (nalgebra's bits).
#[inline(always)]
pub(crate) fn mul_to_portable<const N: usize, const K: usize, const M: usize>(
    a: &SMatrix<f64, N, K>,
    b: &SMatrix<f64, K, M>,
    c: &mut SMatrix<f64, N, M>,
) {
    if K == 0 {
        c.fill(0.0);
        return;
    }
    let a = a.as_slice();
    let b = b.as_slice();
    let c = c.as_mut_slice();
    for j in 0..M {
        let bj = &b[j * K..(j + 1) * K];
        let mut acc = [0.0f64; N];
        let a0 = &a[..N];
        for i in 0..N {
            acc[i] = a0[i] * bj[0];
        }
        for k in 1..K {
            let ak = &a[k * N..(k + 1) * N];
            let bkj = bj[k];
            for i in 0..N {
                acc[i] += ak[i] * bkj;
            }
        }
        c[j * N..(j + 1) * N].copy_from_slice(&acc);
    }
}

/// `a b` (see [`mul_to`]).
#[inline(always)]
pub(crate) fn mul<const N: usize, const K: usize, const M: usize>(
    a: &SMatrix<f64, N, K>,
    b: &SMatrix<f64, K, M>,
) -> SMatrix<f64, N, M> {
    #[cfg(target_arch = "x86_64")]
    if K > 0 && simd_in_use() {
        // SAFETY: AVX2 and FMA are present; the fused kernel writes all `N M` entries.
        return unsafe {
            uninit_filled(|c| x86::gemm::<N, K, M, false>(a.as_slice(), b.as_slice(), c))
        };
    }
    let mut c = SMatrix::<f64, N, M>::zeros();
    mul_to_portable(a, b, &mut c);
    c
}

/// `a b` (see [`mul_to`]) written into `out` in place, every entry: no zeroing first, and no
/// copy of a returned matrix (which a caller's locals may otherwise receive).
#[cfg(feature = "alloc")]
#[inline(always)]
pub(crate) fn mul_into<'o, const N: usize, const K: usize, const M: usize>(
    a: &SMatrix<f64, N, K>,
    b: &SMatrix<f64, K, M>,
    out: &'o mut core::mem::MaybeUninit<SMatrix<f64, N, M>>,
) -> &'o SMatrix<f64, N, M> {
    const { assert!(core::mem::size_of::<SMatrix<f64, N, M>>() == N * M * 8) };
    #[cfg(target_arch = "x86_64")]
    if K > 0 && simd_in_use() {
        // SAFETY: AVX2 and FMA are present; the fused kernel writes all `N M` entries, and any
        // bits are an f64.
        unsafe {
            x86::gemm::<N, K, M, false>(a.as_slice(), b.as_slice(), out.as_mut_ptr().cast());
            return out.assume_init_ref();
        }
    }
    let c = out.write(SMatrix::zeros());
    mul_to_portable(a, b, c);
    c
}

/// A matrix whose every entry `fill` writes through the pointer to its column-major storage,
/// without zeroing it first (the products return their result this way: a zeroed matrix the
/// out-of-line kernel then overwrites costs a `memset` per product).
///
/// # Safety
/// `fill` must write all `R C` doubles behind the pointer.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn uninit_filled<const R: usize, const C: usize>(
    fill: impl FnOnce(*mut f64),
) -> SMatrix<f64, R, C> {
    // A fixed-size matrix is its array storage, `[[f64; R]; C]`, and nothing else.
    const { assert!(core::mem::size_of::<SMatrix<f64, R, C>>() == R * C * 8) };
    let mut c = core::mem::MaybeUninit::<SMatrix<f64, R, C>>::uninit();
    fill(c.as_mut_ptr().cast::<f64>());
    // SAFETY: every double was written (the caller's contract), and any bits are an f64.
    unsafe { c.assume_init() }
}

/// `a b'` (`c_ij = sum_k a_ik b_jk`, terms in the order of `k`).
#[inline(always)]
pub(crate) fn mul_tr<const N: usize, const K: usize, const M: usize>(
    a: &SMatrix<f64, N, K>,
    b: &SMatrix<f64, M, K>,
) -> SMatrix<f64, N, M> {
    #[cfg(target_arch = "x86_64")]
    if K > 0 && simd_in_use() {
        // SAFETY: AVX2 and FMA are present; the fused kernel writes all `N M` entries.
        return unsafe {
            uninit_filled(|c| x86::gemm::<N, K, M, true>(a.as_slice(), b.as_slice(), c))
        };
    }
    let mut c = SMatrix::<f64, N, M>::zeros();
    if K == 0 {
        return c;
    }
    mul_tr_portable_to(a, b, &mut c);
    c
}

/// `a'` into a new matrix (a plain copy loop: no call, whatever the optimisation level).
#[inline(always)]
pub(crate) fn transpose<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
) -> SMatrix<f64, C, R> {
    let mut t = SMatrix::<f64, C, R>::zeros();
    let (s, ts) = (a.as_slice(), t.as_mut_slice());
    for j in 0..C {
        for i in 0..R {
            ts[j + i * C] = s[i + j * R];
        }
    }
    t
}

/// `a' b` for `a` of `K x N` (`c_ij = sum_k a_ki b_kj`, terms in the order of `k`): `a'`
/// copied, then [`mul`].
#[inline(always)]
pub(crate) fn tr_mul<const N: usize, const K: usize, const M: usize>(
    a: &SMatrix<f64, K, N>,
    b: &SMatrix<f64, K, M>,
) -> SMatrix<f64, N, M> {
    mul(&transpose(a), b)
}

/// `a + b` entry by entry (a plain loop over the storage, with nalgebra's bits).
#[cfg(any(feature = "alloc", test))]
#[inline(always)]
pub(crate) fn add<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
) -> SMatrix<f64, R, C> {
    let mut c = *a;
    let (cs, bs) = (c.as_mut_slice(), b.as_slice());
    for i in 0..R * C {
        cs[i] += bs[i];
    }
    c
}

/// `a - b c` entry by entry, written once into the result (no copy of `a` first); `c = 1`
/// gives `a - b` with the same bits (`b * 1 = b`).
#[inline(always)]
pub(crate) fn sub_scaled<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, N>,
    c: f64,
) -> SMatrix<f64, N, N> {
    let (x, y) = (&a.data.0, &b.data.0);
    let mut out = [[0.0; N]; N];
    for j in 0..N {
        for i in 0..N {
            out[j][i] = x[j][i] - y[j][i] * c;
        }
    }
    SMatrix::from_data(nalgebra::ArrayStorage(out))
}

/// `m = (m + m') / 2` in place: each pair of off-diagonal entries set to its mean (the same
/// bits as nalgebra's `(m + m.transpose()) * 0.5`).
pub(crate) fn symmetrize<const N: usize>(m: &mut SMatrix<f64, N, N>) {
    // On the column arrays (`c[j][i]` is entry `(i, j)`): every index plainly below `N`, so no
    // bounds checks remain.
    let c = &mut m.data.0;
    for j in 0..N {
        for i in j + 1..N {
            let v = 0.5 * (c[j][i] + c[i][j]);
            c[j][i] = v;
            c[i][j] = v;
        }
    }
}

/// [`symmetrize`] of a copy of `m`, written once into the result (no copy of `m` first).
pub(crate) fn symmetrized<const N: usize>(m: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    let c = &m.data.0;
    let mut out = [[0.0; N]; N];
    for j in 0..N {
        out[j][j] = c[j][j];
        for i in j + 1..N {
            let v = 0.5 * (c[j][i] + c[i][j]);
            out[j][i] = v;
            out[i][j] = v;
        }
    }
    SMatrix::from_data(nalgebra::ArrayStorage(out))
}

/// The portable [`mul_tr`].
#[inline(always)]
fn mul_tr_portable_to<const N: usize, const K: usize, const M: usize>(
    a: &SMatrix<f64, N, K>,
    b: &SMatrix<f64, M, K>,
    c: &mut SMatrix<f64, N, M>,
) {
    if K == 0 {
        c.fill(0.0);
        return;
    }
    let a = a.as_slice();
    let bs = b.as_slice();
    let cs = c.as_mut_slice();
    for j in 0..M {
        let mut acc = [0.0f64; N];
        for i in 0..N {
            acc[i] = a[i] * bs[j];
        }
        for k in 1..K {
            let ak = &a[k * N..(k + 1) * N];
            let bjk = bs[j + k * M];
            for i in 0..N {
                acc[i] += ak[i] * bjk;
            }
        }
        cs[j * N..(j + 1) * N].copy_from_slice(&acc);
    }
}

/// The squared Frobenius norms of three matrices in one pass, each summed in four interleaved
/// partial sums like [`norm`] (a single running sum would be a chain of dependent additions,
/// which neither vectorizes nor overlaps).
#[cfg(any(feature = "alloc", test))]
#[inline(always)]
pub(crate) fn norms_squared3<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, M>,
    b: &SMatrix<f64, N, M>,
    c: &SMatrix<f64, N, M>,
) -> (f64, f64, f64) {
    let mut acc = [[0.0f64; 4]; 3];
    let (ca, cb, cc) = (
        a.as_slice().chunks_exact(4),
        b.as_slice().chunks_exact(4),
        c.as_slice().chunks_exact(4),
    );
    let rest = (ca.remainder(), cb.remainder(), cc.remainder());
    for ((u, v), w) in ca.zip(cb).zip(cc) {
        for l in 0..4 {
            acc[0][l] += u[l] * u[l];
            acc[1][l] += v[l] * v[l];
            acc[2][l] += w[l] * w[l];
        }
    }
    let sum = |v: &[f64; 4]| (v[0] + v[1]) + (v[2] + v[3]);
    let (mut x, mut y, mut z) = (sum(&acc[0]), sum(&acc[1]), sum(&acc[2]));
    for ((u, v), w) in rest.0.iter().zip(rest.1).zip(rest.2) {
        x += u * u;
        y += v * v;
        z += w * w;
    }
    (x, y, z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::test_uniform as uniform;

    fn portable_mul<const N: usize, const K: usize, const M: usize>(
        a: &SMatrix<f64, N, K>,
        b: &SMatrix<f64, K, M>,
    ) -> SMatrix<f64, N, M> {
        let mut c = SMatrix::zeros();
        mul_to_portable(a, b, &mut c);
        c
    }

    fn portable_mul_tr<const N: usize, const K: usize, const M: usize>(
        a: &SMatrix<f64, N, K>,
        b: &SMatrix<f64, M, K>,
    ) -> SMatrix<f64, N, M> {
        let mut c = SMatrix::zeros();
        mul_tr_portable_to(a, b, &mut c);
        c
    }

    /// `|x - y| <= tol * (|a| |b|)_ij` entrywise: the rounding bound of a product.
    fn close_to_product<const N: usize, const M: usize>(
        x: &SMatrix<f64, N, M>,
        y: &SMatrix<f64, N, M>,
        bound: &SMatrix<f64, N, M>,
    ) {
        for ((u, v), w) in x.iter().zip(y.iter()).zip(bound.iter()) {
            assert!((u - v).abs() <= 16.0 * f64::EPSILON * w, "{u} {v}");
        }
    }

    #[test]
    fn products_give_nalgebras_bits() {
        let mut seed = 5u64;
        for _ in 0..20 {
            let a = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed));
            let b = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed));
            let g = SMatrix::<f64, 8, 2>::from_fn(|_, _| uniform(&mut seed));
            assert_eq!(portable_mul(&a, &b), a * b);
            assert_eq!(portable_mul(&a, &g), a * g);
            assert_eq!(portable_mul_tr(&a, &b), a * b.transpose());
            assert_eq!(portable_mul_tr(&g, &g), g * g.transpose());
            let (x, y, z) = norms_squared3(&a, &b, &(a + b));
            for (v, m) in [(x, a), (y, b), (z, a + b)] {
                assert!((v - m.norm_squared()).abs() <= 1e-14 * v);
            }
        }
    }

    #[test]
    fn transposed_products_are_within_rounding_of_nalgebras() {
        let mut seed = 11u64;
        for _ in 0..20 {
            let a = SMatrix::<f64, 8, 3>::from_fn(|_, _| uniform(&mut seed));
            let b = SMatrix::<f64, 8, 5>::from_fn(|_, _| uniform(&mut seed));
            let v = SMatrix::<f64, 8, 1>::from_fn(|_, _| uniform(&mut seed));
            assert_eq!(transpose(&a), a.transpose());
            let bound = a.abs().transpose() * b.abs();
            close_to_product(&tr_mul(&a, &b), &(a.transpose() * b), &bound);
            let bound = a.abs().transpose() * v.abs();
            close_to_product(&tr_mul(&a, &v), &(a.transpose() * v), &bound);
        }
    }

    #[test]
    fn norm_and_largest_entry_match_nalgebras() {
        let mut seed = 31u64;
        for _ in 0..50 {
            let m = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed) * 1e3);
            assert!((norm(&m) - m.norm()).abs() <= 4.0 * f64::EPSILON * m.norm());
            assert_eq!(abs_max(&m), m.amax());
            let v = SMatrix::<f64, 7, 3>::from_fn(|_, _| uniform(&mut seed));
            assert!((norm(&v) - v.norm()).abs() <= 4.0 * f64::EPSILON * v.norm());
        }
        let mut m = SMatrix::<f64, 3, 3>::identity();
        m[(1, 2)] = f64::NAN;
        assert!(norm(&m).is_nan());
        // NaN entries are skipped by both, as the pivots' thresholds expect.
        assert_eq!(abs_max(&m), m.amax());
        m[(1, 2)] = f64::INFINITY;
        assert_eq!(norm(&m), f64::INFINITY);
        assert_eq!(abs_max(&m), f64::INFINITY);
    }

    #[test]
    fn sums_give_nalgebras_bits() {
        let mut seed = 13u64;
        for _ in 0..20 {
            let a = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed));
            let b = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed));
            assert_eq!(add(&a, &b), a + b);
            let mut s = a;
            symmetrize(&mut s);
            assert_eq!(s, (a + a.transpose()) * 0.5);
            crate::linalg::assert_same_bits(symmetrized(&a).as_slice(), s.as_slice());
            let odd = SMatrix::<f64, 3, 3>::from_fn(|_, _| uniform(&mut seed));
            assert_eq!(symmetrized(&odd), (odd + odd.transpose()) * 0.5);
            let c = uniform(&mut seed);
            crate::linalg::assert_same_bits(
                sub_scaled(&a, &b, c).as_slice(),
                (a - b * c).as_slice(),
            );
            crate::linalg::assert_same_bits(sub_scaled(&a, &b, 1.0).as_slice(), (a - b).as_slice());
        }
    }

    #[test]
    fn dispatched_products_are_within_rounding_of_nalgebras() {
        // Odd sizes too: the 8-, 4- and 1-row paths of the fused kernel.
        let mut seed = 9u64;
        for _ in 0..20 {
            let a = SMatrix::<f64, 11, 7>::from_fn(|_, _| uniform(&mut seed));
            let b = SMatrix::<f64, 7, 5>::from_fn(|_, _| uniform(&mut seed));
            let bt = SMatrix::<f64, 5, 7>::from_fn(|_, _| uniform(&mut seed));
            let bound = a.abs() * b.abs();
            close_to_product(&mul(&a, &b), &(a * b), &bound);
            let bound = a.abs() * bt.abs().transpose();
            close_to_product(&mul_tr(&a, &bt), &(a * bt.transpose()), &bound);
            let s = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed));
            let t = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed));
            close_to_product(&mul(&s, &t), &(s * t), &(s.abs() * t.abs()));
        }
    }
}
