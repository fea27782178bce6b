//! Continuous Lyapunov equation `A' X + X A = C` (C symmetric) by Bartels-Stewart on a given
//! real Schur form `A = Z T Z'`: solve `T' Y + Y T = Z' C Z` block by block, `X = Z Y Z'`.
//!
//! The Schur form is an input so the Newton / chord iterations of the Riccati solver can reuse
//! one factorization for several right-hand sides.

use nalgebra::SMatrix;

/// Returned when `T' Y + Y T` is (numerically) singular: `A` has eigenvalues `l1 + l2 = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingularLyapunov;

/// Gaussian elimination with partial pivoting on a 4 x 4 system (fully unrolled).
// A deliberate hot-path specialization next to the shared LU (`super::lu`): it runs once per
// pair of 2x2 Schur blocks in every Bartels-Stewart sweep, and on arrays in registers it
// beats the general kernel (measured: the shared LU in its place costs several percent more
// instructions per warm solve close to rho_min, where the chord steps in a Schur basis run).
#[inline(always)]
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4], tiny: f64) -> Result<[f64; 4], SingularLyapunov> {
    const M: usize = 4;
    // Reciprocal pivots: one division per column instead of one per row.
    let mut inv = [0.0; M];
    for k in 0..M {
        let mut p = k;
        for i in k + 1..M {
            if a[i][k].abs() > a[p][k].abs() {
                p = i;
            }
        }
        if !(a[p][k].abs() > tiny) {
            return Err(SingularLyapunov);
        }
        a.swap(k, p);
        b.swap(k, p);
        inv[k] = 1.0 / a[k][k];
        for i in k + 1..M {
            let f = a[i][k] * inv[k];
            for j in k + 1..M {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    for k in (0..M).rev() {
        let mut s = b[k];
        for j in k + 1..M {
            s -= a[k][j] * b[j];
        }
        b[k] = s * inv[k];
    }
    Ok(b)
}

/// Solves `T_kk' X + X T_ll = R` for one block pair (sizes 1 or 2); `X` column-major.
#[inline(always)]
fn solve_block<const N: usize>(
    t: &SMatrix<f64, N, N>,
    rk: usize,
    sk: usize,
    cl: usize,
    sl: usize,
    rhs: [f64; 4],
    tiny: f64,
) -> Result<[f64; 4], SingularLyapunov> {
    match (sk, sl) {
        (1, 1) => {
            let d = t[(rk, rk)] + t[(cl, cl)];
            if !(d.abs() > tiny) {
                return Err(SingularLyapunov);
            }
            // Multiply by the reciprocal: it does not depend on rhs, so the division stays
            // off the (serial) substitution chain.
            let inv = 1.0 / d;
            Ok([rhs[0] * inv, 0.0, 0.0, 0.0])
        }
        // X is 2x1: (T_kk' + t_ll I) X = R.
        (2, 1) => {
            let tl = t[(cl, cl)];
            let m = [
                [t[(rk, rk)] + tl, t[(rk + 1, rk)]],
                [t[(rk, rk + 1)], t[(rk + 1, rk + 1)] + tl],
            ];
            solve2(m, [rhs[0], rhs[1]], tiny)
        }
        // X is 1x2: (T_ll' + t_kk I) X' = R'.
        (1, 2) => {
            let tk = t[(rk, rk)];
            let m = [
                [t[(cl, cl)] + tk, t[(cl + 1, cl)]],
                [t[(cl, cl + 1)], t[(cl + 1, cl + 1)] + tk],
            ];
            solve2(m, [rhs[0], rhs[1]], tiny)
        }
        // Kronecker form (I kron T_kk' + T_ll' kron I) vec(X) = vec(R).
        _ => {
            let mut a = [[0.0; 4]; 4];
            for cc in 0..2 {
                for rr in 0..2 {
                    for c2 in 0..2 {
                        for r2 in 0..2 {
                            let mut v = 0.0;
                            if cc == c2 {
                                v += t[(rk + r2, rk + rr)];
                            }
                            if rr == r2 {
                                v += t[(cl + c2, cl + cc)];
                            }
                            a[rr + cc * 2][r2 + c2 * 2] = v;
                        }
                    }
                }
            }
            solve4(a, rhs, tiny)
        }
    }
}

/// A 2 x 2 system by Cramer's rule (a shifted 2 x 2 Schur block, well scaled).
#[inline(always)]
fn solve2(m: [[f64; 2]; 2], b: [f64; 2], tiny: f64) -> Result<[f64; 4], SingularLyapunov> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let scale = m[0][0]
        .abs()
        .max(m[1][1].abs())
        .max(m[0][1].abs())
        .max(m[1][0].abs());
    if !(det.abs() > tiny * scale) {
        return Err(SingularLyapunov);
    }
    let inv = 1.0 / det;
    Ok([
        (b[0] * m[1][1] - m[0][1] * b[1]) * inv,
        (m[0][0] * b[1] - m[1][0] * b[0]) * inv,
        0.0,
        0.0,
    ])
}

/// Diagonal blocks of a quasi-triangular `t`: `(start, size)` pairs, `count` of them.
fn blocks<const N: usize>(t: &SMatrix<f64, N, N>) -> ([(usize, usize); N], usize) {
    let mut out = [(0, 0); N];
    let mut count = 0;
    let mut i = 0;
    while i < N {
        let size = if i + 1 < N && t[(i + 1, i)] != 0.0 {
            2
        } else {
            1
        };
        out[count] = (i, size);
        count += 1;
        i += size;
    }
    (out, count)
}

/// Solves `T' Y + Y T = C` for symmetric `Y`, `T` upper quasi-triangular, `C` symmetric
/// (only its lower triangle is read). Overwrites `c` with `Y`.
///
/// Blocks are solved column by column, lower triangle only, each mirrored at once.
#[inline(always)]
pub fn solve_quasi_triangular_lyapunov<const N: usize>(
    t: &SMatrix<f64, N, N>,
    c: &mut SMatrix<f64, N, N>,
) -> Result<(), SingularLyapunov> {
    let (blk, count) = blocks(t);
    let tiny = f64::EPSILON * super::kernels::abs_max(t).max(f64::MIN_POSITIVE) * 1e-2;
    // Rows of T as contiguous columns of T', so every update below is a contiguous axpy.
    let tt = t.transpose();
    let (ts, tts) = (t.as_slice(), tt.as_slice());
    for lb in 0..count {
        let (cl, sl) = blk[lb];
        // Right-hand sides of the rows cl..N of this block column, with the contributions of
        // the already solved block columns (j < cl, and by symmetry i < cl) moved over.
        let mut rhs = [[0.0f64; N]; 2];
        for (cc, rcol) in rhs.iter_mut().enumerate().take(sl) {
            let col = cl + cc;
            let ys = c.as_slice();
            rcol[cl..].copy_from_slice(&ys[col * N + cl..(col + 1) * N]);
            for j in 0..cl {
                // - Y[r, j] T[j, col]
                axpy(
                    -ts[col * N + j],
                    &ys[j * N + cl..(j + 1) * N],
                    &mut rcol[cl..],
                );
                // - T[j, r] Y[j, col]
                axpy(
                    -ys[j + col * N],
                    &tts[j * N + cl..(j + 1) * N],
                    &mut rcol[cl..],
                );
            }
        }
        for kb in lb..count {
            let (rk, sk) = blk[kb];
            let mut r4 = [0.0; 4];
            for cc in 0..sl {
                for rr in 0..sk {
                    r4[rr + cc * sk] = rhs[cc][rk + rr];
                }
            }
            let x = solve_block(t, rk, sk, cl, sl, r4, tiny)?;
            for (cc, rcol) in rhs.iter_mut().enumerate().take(sl) {
                for rr in 0..sk {
                    let v = x[rr + cc * sk];
                    c[(rk + rr, cl + cc)] = v;
                    c[(cl + cc, rk + rr)] = v;
                    // The rows below block k see this block through T[i, r] Y[i, col].
                    let i = rk + rr;
                    axpy(-v, &tts[i * N + rk + sk..(i + 1) * N], &mut rcol[rk + sk..]);
                }
            }
            if kb == lb && sk == 2 {
                // A symmetric diagonal block: remove the rounding asymmetry.
                let v = 0.5 * (c[(rk + 1, rk)] + c[(rk, rk + 1)]);
                c[(rk + 1, rk)] = v;
                c[(rk, rk + 1)] = v;
            }
        }
    }
    Ok(())
}

#[inline(always)]
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Solves `A' X + X A = C` given the real Schur form `A = Z T Z'`; overwrites `c` with `X`
/// (symmetric).
pub fn solve_lyapunov_schur<const N: usize>(
    z: &SMatrix<f64, N, N>,
    t: &SMatrix<f64, N, N>,
    c: &mut SMatrix<f64, N, N>,
) -> Result<(), SingularLyapunov> {
    let mut tmp = SMatrix::<f64, N, N>::zeros();
    z.tr_mul_to(c, &mut tmp);
    tmp.mul_to(z, c);
    solve_quasi_triangular_lyapunov(t, c)?;
    z.mul_to(c, &mut tmp);
    tmp.mul_to(&z.transpose(), c);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::real_schur;

    use crate::linalg::test_uniform as uniform;

    #[test]
    fn bartels_stewart_satisfies_the_equation() {
        let mut seed = 3u64;
        for _ in 0..200 {
            let a = SMatrix::<f64, 6, 6>::from_fn(|_, _| uniform(&mut seed) * 3.0)
                - SMatrix::<f64, 6, 6>::identity() * 2.0;
            let g = SMatrix::<f64, 6, 6>::from_fn(|_, _| uniform(&mut seed));
            let c = g + g.transpose();
            let mut t = a;
            let mut z = SMatrix::<f64, 6, 6>::identity();
            real_schur(t.as_mut_slice(), Some(z.as_mut_slice()), 6).unwrap();
            let mut x = c;
            solve_lyapunov_schur(&z, &t, &mut x).unwrap();
            let res = a.transpose() * x + x * a - c;
            assert!(
                res.norm() <= 1e-12 * (c.norm() + a.norm() * x.norm()),
                "{}",
                res.norm()
            );
            assert!((x - x.transpose()).norm() <= 1e-13 * x.norm());
        }
    }

    #[test]
    fn reports_singular_operator() {
        // Eigenvalues 1 and -1 sum to zero.
        let t = SMatrix::<f64, 2, 2>::new(1.0, 0.5, 0.0, -1.0);
        let mut c = SMatrix::<f64, 2, 2>::identity();
        assert_eq!(
            solve_quasi_triangular_lyapunov(&t, &mut c),
            Err(SingularLyapunov)
        );
    }
}
