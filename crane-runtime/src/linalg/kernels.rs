//! Small dense kernels on fixed-size matrices for the per-period hot paths (the warm Riccati
//! residual, the matrix exponential, the filter's covariance propagation).
//!
//! Written as flat loops over the column-major storage with constant trip counts, which the
//! compiler unrolls and vectorizes (SSE2 on the baseline x86-64 target, wider where the
//! target allows), instead of nalgebra's generic `gemm`, whose column-by-column `gemv`
//! calls leave most of the time in loads, stores and loop control at these sizes.
//!
//! [`mul_to`] adds the terms of every entry in the same order as nalgebra's product
//! (`c_ij = ((a_i0 b_0j + a_i1 b_1j) + a_i2 b_2j) + ...`), so it gives the same bits.
use nalgebra::SMatrix;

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
    let mut c = SMatrix::<f64, N, M>::zeros();
    mul_to(a, b, &mut c);
    c
}

/// `a b'` (`c_ij = sum_k a_ik b_jk`, terms in the order of `k`).
#[inline(always)]
pub(crate) fn mul_tr<const N: usize, const K: usize, const M: usize>(
    a: &SMatrix<f64, N, K>,
    b: &SMatrix<f64, M, K>,
) -> SMatrix<f64, N, M> {
    let mut c = SMatrix::<f64, N, M>::zeros();
    if K == 0 {
        return c;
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
    c
}

/// The squared Frobenius norms of three matrices in one pass, each summed in storage order
/// (three independent chains; nalgebra's `norm_squared` groups the terms by columns, so the
/// two differ in rounding).
#[cfg(any(feature = "alloc", test))]
#[inline(always)]
pub(crate) fn norms_squared3<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, M>,
    b: &SMatrix<f64, N, M>,
    c: &SMatrix<f64, N, M>,
) -> (f64, f64, f64) {
    let (mut x, mut y, mut z) = (0.0, 0.0, 0.0);
    for ((u, v), w) in a.as_slice().iter().zip(b.as_slice()).zip(c.as_slice()) {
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

    #[test]
    fn products_give_nalgebras_bits() {
        let mut seed = 5u64;
        for _ in 0..20 {
            let a = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed));
            let b = SMatrix::<f64, 8, 8>::from_fn(|_, _| uniform(&mut seed));
            let g = SMatrix::<f64, 8, 2>::from_fn(|_, _| uniform(&mut seed));
            assert_eq!(mul(&a, &b), a * b);
            assert_eq!(mul(&a, &g), a * g);
            assert_eq!(mul_tr(&a, &b), a * b.transpose());
            assert_eq!(mul_tr(&g, &g), g * g.transpose());
            let (x, y, z) = norms_squared3(&a, &b, &(a + b));
            for (v, m) in [(x, a), (y, b), (z, a + b)] {
                assert!((v - m.norm_squared()).abs() <= 1e-14 * v);
            }
        }
    }
}
