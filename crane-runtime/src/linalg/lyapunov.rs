//! Continuous Lyapunov equation `A' X + X A = C` (C symmetric) by Bartels-Stewart on a given
//! real Schur form `A = Z T Z'`: solve `T' Y + Y T = Z' C Z` block by block, `X = Z Y Z'`.
//!
//! The Schur form is an input so the Newton / chord iterations of the Riccati solver can reuse
//! one factorization for several right-hand sides.

use nalgebra::SMatrix;

/// Returned when `T' Y + Y T` is (numerically) singular: `A` has eigenvalues `l1 + l2 = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingularLyapunov;

/// Gaussian elimination with partial pivoting on an `m x m` system, `m <= 4`.
fn solve_small(
    mut a: [[f64; 4]; 4],
    mut b: [f64; 4],
    m: usize,
    tiny: f64,
) -> Result<[f64; 4], SingularLyapunov> {
    for k in 0..m {
        let mut p = k;
        for i in k + 1..m {
            if a[i][k].abs() > a[p][k].abs() {
                p = i;
            }
        }
        if !(a[p][k].abs() > tiny) {
            return Err(SingularLyapunov);
        }
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..m {
            let f = a[i][k] / a[k][k];
            for j in k + 1..m {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    for k in (0..m).rev() {
        let mut s = b[k];
        for j in k + 1..m {
            s -= a[k][j] * b[j];
        }
        b[k] = s / a[k][k];
    }
    Ok(b)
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
#[inline(always)]
pub fn solve_quasi_triangular_lyapunov<const N: usize>(
    t: &SMatrix<f64, N, N>,
    c: &mut SMatrix<f64, N, N>,
) -> Result<(), SingularLyapunov> {
    let (blk, count) = blocks(t);
    let tiny = f64::EPSILON * t.amax().max(f64::MIN_POSITIVE) * 1e-2;
    for lb in 0..count {
        let (cl, sl) = blk[lb];
        for kb in lb..count {
            let (rk, sk) = blk[kb];
            // Right-hand side with the already known blocks moved over.
            let mut rhs = [0.0; 4];
            for cc in 0..sl {
                for rr in 0..sk {
                    let (r, col) = (rk + rr, cl + cc);
                    let mut s = c[(r, col)];
                    for i in 0..rk {
                        s -= t[(i, r)] * c[(i, col)];
                    }
                    for j in 0..cl {
                        s -= c[(r, j)] * t[(j, col)];
                    }
                    rhs[rr + cc * sk] = s;
                }
            }
            // Kronecker form (I kron T_kk' + T_ll' kron I) vec(X) = vec(R).
            let m = sk * sl;
            let mut a = [[0.0; 4]; 4];
            for cc in 0..sl {
                for rr in 0..sk {
                    let e = rr + cc * sk;
                    for c2 in 0..sl {
                        for r2 in 0..sk {
                            let u = r2 + c2 * sk;
                            let mut v = 0.0;
                            if cc == c2 {
                                v += t[(rk + r2, rk + rr)];
                            }
                            if rr == r2 {
                                v += t[(cl + c2, cl + cc)];
                            }
                            a[e][u] = v;
                        }
                    }
                }
            }
            let x = solve_small(a, rhs, m, tiny)?;
            for cc in 0..sl {
                for rr in 0..sk {
                    let v = x[rr + cc * sk];
                    c[(rk + rr, cl + cc)] = v;
                    c[(cl + cc, rk + rr)] = v;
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

    fn lcg(s: &mut u64) -> f64 {
        *s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    #[test]
    fn bartels_stewart_satisfies_the_equation() {
        let mut seed = 3u64;
        for _ in 0..200 {
            let a = SMatrix::<f64, 6, 6>::from_fn(|_, _| lcg(&mut seed) * 3.0)
                - SMatrix::<f64, 6, 6>::identity() * 2.0;
            let g = SMatrix::<f64, 6, 6>::from_fn(|_, _| lcg(&mut seed));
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
