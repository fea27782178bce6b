//! Real Schur decomposition `M = Z T Z'` of a small dense matrix (Householder Hessenberg
//! reduction, then Francis double-shift QR; Golub & Van Loan, Matrix Computations, Alg. 7.4.2
//! and 7.5.2), with 2x2 blocks standardized as LAPACK's `dlanv2` does.
//!
//! The routines work on flat column-major slices so that the same code serves the `N x N`
//! closed-loop matrix (hot path) and the `2N x 2N` Hamiltonian (diagnostics only) without
//! `2 * N` const expressions. No allocation.

use super::hypot;

/// Returned when the QR iteration does not deflate within `30 n` sweeps or meets a non-finite
/// entry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SchurFailed;

#[inline(always)]
fn at(n: usize, i: usize, j: usize) -> usize {
    i + j * n
}

/// Householder vector for `x` (length 2 or 3): returns `(v, beta)` with `(I - beta v v') x = alpha e1`.
#[inline(always)]
fn house3(x: [f64; 3], len: usize) -> ([f64; 3], f64) {
    let tail = if len == 3 {
        x[1] * x[1] + x[2] * x[2]
    } else {
        x[1] * x[1]
    };
    if tail == 0.0 {
        return ([1.0, 0.0, 0.0], 0.0);
    }
    let norm = crane_math::sqrt(x[0] * x[0] + tail);
    let alpha = if x[0] >= 0.0 { -norm } else { norm };
    let v0 = x[0] - alpha;
    let v = [v0, x[1], if len == 3 { x[2] } else { 0.0 }];
    let vtv = v0 * v0 + tail;
    (v, 2.0 / vtv)
}

/// Applies `I - beta v v'` from the left to rows `r0..r0+len`, columns `c0..c1` of `h`
/// (`len` is 2 or 3).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn reflect_rows(
    h: &mut [f64],
    n: usize,
    r0: usize,
    len: usize,
    v: &[f64; 3],
    beta: f64,
    c0: usize,
    c1: usize,
) {
    // One bounds check per column: the len entries are contiguous in column-major storage.
    for j in c0..c1 {
        let col = &mut h[j * n + r0..j * n + r0 + len];
        if len == 3 {
            let s = beta * (v[0] * col[0] + v[1] * col[1] + v[2] * col[2]);
            col[0] -= s * v[0];
            col[1] -= s * v[1];
            col[2] -= s * v[2];
        } else {
            let s = beta * (v[0] * col[0] + v[1] * col[1]);
            col[0] -= s * v[0];
            col[1] -= s * v[1];
        }
    }
}

/// Applies `I - beta v v'` from the right to columns `c0..c0+len`, rows `r0..r1` of `h`
/// (`len` is 2 or 3).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn reflect_cols(
    h: &mut [f64],
    n: usize,
    c0: usize,
    len: usize,
    v: &[f64; 3],
    beta: f64,
    r0: usize,
    r1: usize,
) {
    // Split into disjoint column slices so the row loop is bounds-check free (vectorizes).
    let block = &mut h[c0 * n..(c0 + len) * n];
    let (x, rest) = block.split_at_mut(n);
    if len == 3 {
        let (y, w) = rest.split_at_mut(n);
        for ((xi, yi), wi) in x[r0..r1].iter_mut().zip(&mut y[r0..r1]).zip(&mut w[r0..r1]) {
            let s = beta * (*xi * v[0] + *yi * v[1] + *wi * v[2]);
            *xi -= s * v[0];
            *yi -= s * v[1];
            *wi -= s * v[2];
        }
    } else {
        for (xi, yi) in x[r0..r1].iter_mut().zip(&mut rest[r0..r1]) {
            let s = beta * (*xi * v[0] + *yi * v[1]);
            *xi -= s * v[0];
            *yi -= s * v[1];
        }
    }
}

/// Reduces `h` (n x n, column-major) to upper Hessenberg form, accumulating into `z` if given.
#[inline(always)]
fn hessenberg(h: &mut [f64], mut z: Option<&mut [f64]>, n: usize) {
    // Householder vectors longer than 3 are needed here, so handle them with a strided loop.
    for k in 0..n.saturating_sub(2) {
        let mut tail = 0.0;
        for i in k + 2..n {
            tail += h[at(n, i, k)] * h[at(n, i, k)];
        }
        if tail == 0.0 {
            continue;
        }
        let x0 = h[at(n, k + 1, k)];
        let norm = crane_math::sqrt(x0 * x0 + tail);
        let alpha = if x0 >= 0.0 { -norm } else { norm };
        let v0 = x0 - alpha;
        let beta = 2.0 / (v0 * v0 + tail);
        // v = [v0, h[k+2..n, k]]; store v0 temporarily, the rest lives in column k.
        // Left: rows k+1..n, columns k+1..n (column k becomes alpha e1).
        for j in k + 1..n {
            let mut s = v0 * h[at(n, k + 1, j)];
            for i in k + 2..n {
                s += h[at(n, i, k)] * h[at(n, i, j)];
            }
            s *= beta;
            h[at(n, k + 1, j)] -= s * v0;
            for i in k + 2..n {
                let vi = h[at(n, i, k)];
                h[at(n, i, j)] -= s * vi;
            }
        }
        // Right: columns k+1..n, all rows.
        for i in 0..n {
            let mut s = h[at(n, i, k + 1)] * v0;
            for j in k + 2..n {
                s += h[at(n, i, j)] * h[at(n, j, k)];
            }
            s *= beta;
            h[at(n, i, k + 1)] -= s * v0;
            for j in k + 2..n {
                let vj = h[at(n, j, k)];
                h[at(n, i, j)] -= s * vj;
            }
        }
        if let Some(z) = z.as_deref_mut() {
            for i in 0..n {
                let mut s = z[at(n, i, k + 1)] * v0;
                for j in k + 2..n {
                    s += z[at(n, i, j)] * h[at(n, j, k)];
                }
                s *= beta;
                z[at(n, i, k + 1)] -= s * v0;
                for j in k + 2..n {
                    let vj = h[at(n, j, k)];
                    z[at(n, i, j)] -= s * vj;
                }
            }
        }
        h[at(n, k + 1, k)] = alpha;
        for i in k + 2..n {
            h[at(n, i, k)] = 0.0;
        }
    }
}

/// Standardizes the 2x2 block `[a b; c d]` (LAPACK `dlanv2`): returns the new block and the
/// rotation `(cs, sn)` with `[a b; c d]_old = [cs -sn; sn cs] [a b; c d]_new [cs sn; -sn cs]`.
/// Afterwards either `c = 0` (two real eigenvalues) or `a = d` and `b c < 0` (a complex pair).
pub fn standardize_2x2(a: f64, b: f64, c: f64, d: f64) -> ([f64; 4], f64, f64) {
    let eps = f64::EPSILON;
    let (mut a, mut b, mut c, mut d) = (a, b, c, d);
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        cs = 0.0;
        sn = 1.0;
        core::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && b.signum() != c.signum() {
        cs = 1.0;
        sn = 0.0;
    } else {
        let temp = a - d;
        let p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
        let scale = p.abs().max(bcmax);
        let z = p / scale * p + bcmax / scale * bcmis;
        if z >= 4.0 * eps {
            // Real eigenvalues.
            let z = p + (crane_math::sqrt(scale) * crane_math::sqrt(z)).copysign(p);
            a = d + z;
            d -= bcmax / z * bcmis;
            let tau = hypot(c, z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // Complex or nearly equal real eigenvalues: make the diagonal equal.
            let sigma = b + c;
            let tau = hypot(sigma, temp);
            cs = crane_math::sqrt(0.5 * (1.0 + sigma.abs() / tau));
            sn = -(p / (tau * cs)) * if sigma >= 0.0 { 1.0 } else { -1.0 };
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc = c * cs + d * sn;
            let dd = -c * sn + d * cs;
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            let temp = 0.5 * (a + d);
            a = temp;
            d = temp;
            if c != 0.0 {
                if b != 0.0 {
                    if b.signum() == c.signum() {
                        // Real eigenvalues after all: reduce to upper triangular.
                        let sab = crane_math::sqrt(b.abs());
                        let sac = crane_math::sqrt(c.abs());
                        let p = (sab * sac).copysign(c);
                        let tau = 1.0 / crane_math::sqrt((b + c).abs());
                        a = temp + p;
                        d = temp - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let t = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = t;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t = cs;
                    cs = -sn;
                    sn = t;
                }
            }
        }
    }
    ([a, b, c, d], cs, sn)
}

/// Applies the plane rotation `x' = cs x + sn y, y' = cs y - sn x` to rows `i, i+1`,
/// columns `c0..c1`.
#[inline(always)]
fn rot_rows(h: &mut [f64], n: usize, i: usize, cs: f64, sn: f64, c0: usize, c1: usize) {
    for j in c0..c1 {
        let x = h[at(n, i, j)];
        let y = h[at(n, i + 1, j)];
        h[at(n, i, j)] = cs * x + sn * y;
        h[at(n, i + 1, j)] = cs * y - sn * x;
    }
}

/// Same rotation on columns `j, j+1`, rows `r0..r1`.
#[inline(always)]
fn rot_cols(h: &mut [f64], n: usize, j: usize, cs: f64, sn: f64, r0: usize, r1: usize) {
    for i in r0..r1 {
        let x = h[at(n, i, j)];
        let y = h[at(n, i, j + 1)];
        h[at(n, i, j)] = cs * x + sn * y;
        h[at(n, i, j + 1)] = cs * y - sn * x;
    }
}

/// Overwrites `h` (n x n, column-major) with its real Schur form `T` and, if `z` is given,
/// multiplies `z` from the right by the orthogonal transformation (start with `z = I` to get
/// `M = Z T Z'`). Without `z` only the eigenvalues are meaningful: the part of `T` outside the
/// active window is then not updated (cheaper, as in LAPACK's eigenvalues-only mode).
#[inline(always)]
pub fn real_schur(h: &mut [f64], mut z: Option<&mut [f64]>, n: usize) -> Result<(), SchurFailed> {
    debug_assert!(h.len() >= n * n);
    if h[..n * n].iter().any(|v| !v.is_finite()) {
        return Err(SchurFailed);
    }
    hessenberg(h, z.as_deref_mut(), n);
    let full = z.is_some();
    let norm: f64 = h[..n * n].iter().map(|v| v.abs()).fold(0.0, f64::max);
    if n < 2 || norm == 0.0 {
        return Ok(());
    }
    let eps = f64::EPSILON;
    let mut p = n - 1;
    let mut iter = 0usize;
    let mut total = 0usize;
    let max_total = 30 * n.max(10);
    loop {
        // Find the start l of the unreduced block ending at p.
        let mut l = p;
        while l > 0 {
            let s = h[at(n, l - 1, l - 1)].abs() + h[at(n, l, l)].abs();
            let s = if s == 0.0 { norm } else { s };
            if h[at(n, l, l - 1)].abs() <= eps * s {
                h[at(n, l, l - 1)] = 0.0;
                break;
            }
            l -= 1;
        }
        if l == p {
            // 1x1 block converged.
            if p == 0 {
                break;
            }
            p -= 1;
            iter = 0;
            continue;
        }
        if l + 1 == p {
            // 2x2 block converged: standardize it.
            let (blk, cs, sn) = standardize_2x2(
                h[at(n, p - 1, p - 1)],
                h[at(n, p - 1, p)],
                h[at(n, p, p - 1)],
                h[at(n, p, p)],
            );
            h[at(n, p - 1, p - 1)] = blk[0];
            h[at(n, p - 1, p)] = blk[1];
            h[at(n, p, p - 1)] = blk[2];
            h[at(n, p, p)] = blk[3];
            if full {
                rot_rows(h, n, p - 1, cs, sn, p + 1, n);
                rot_cols(h, n, p - 1, cs, sn, 0, p - 1);
            }
            if let Some(z) = z.as_deref_mut() {
                rot_cols(z, n, p - 1, cs, sn, 0, n);
            }
            if p < 2 {
                break;
            }
            p -= 2;
            iter = 0;
            continue;
        }
        iter += 1;
        total += 1;
        if total > max_total {
            return Err(SchurFailed);
        }
        // Shifts: eigenvalues of the trailing 2x2 block, or exceptional ones.
        let (s, t) = if iter == 10 || iter == 20 {
            let e = h[at(n, p, p - 1)].abs() + h[at(n, p - 1, p - 2)].abs();
            let h11 = 0.75 * e + h[at(n, p, p)];
            (2.0 * h11, h11 * h11 + 0.4375 * e * e)
        } else {
            let a = h[at(n, p - 1, p - 1)];
            let b = h[at(n, p - 1, p)];
            let c = h[at(n, p, p - 1)];
            let d = h[at(n, p, p)];
            (a + d, a * d - b * c)
        };
        let (c_lo, c_hi) = if full { (0, n) } else { (l, p + 1) };
        let hll = h[at(n, l, l)];
        let h21 = h[at(n, l + 1, l)];
        let mut x = hll * hll + h[at(n, l, l + 1)] * h21 - s * hll + t;
        let mut y = h21 * (hll + h[at(n, l + 1, l + 1)] - s);
        let mut zz = h21 * h[at(n, l + 2, l + 1)];
        for k in l..p - 1 {
            let (v, beta) = house3([x, y, zz], 3);
            if beta != 0.0 {
                let col0 = if k > l { k - 1 } else { l };
                reflect_rows(h, n, k, 3, &v, beta, col0, c_hi);
                let row1 = (k + 4).min(p + 1);
                reflect_cols(h, n, k, 3, &v, beta, c_lo, row1);
                if let Some(z) = z.as_deref_mut() {
                    reflect_cols(z, n, k, 3, &v, beta, 0, n);
                }
            }
            if k > l {
                h[at(n, k + 1, k - 1)] = 0.0;
                h[at(n, k + 2, k - 1)] = 0.0;
            }
            x = h[at(n, k + 1, k)];
            y = h[at(n, k + 2, k)];
            if k + 3 <= p {
                zz = h[at(n, k + 3, k)];
            }
        }
        let (v, beta) = house3([x, y, 0.0], 2);
        if beta != 0.0 {
            reflect_rows(h, n, p - 1, 2, &v, beta, p - 2, c_hi);
            reflect_cols(h, n, p - 1, 2, &v, beta, c_lo, p + 1);
            if let Some(z) = z.as_deref_mut() {
                reflect_cols(z, n, p - 1, 2, &v, beta, 0, n);
            }
        }
        h[at(n, p, p - 2)] = 0.0;
        if !h[at(n, p, p)].is_finite() {
            return Err(SchurFailed);
        }
    }
    Ok(())
}

/// Eigenvalue `(re, im)` pairs of a real Schur form `t` (n x n, standardized 2x2 blocks), in
/// diagonal order, passed to `f`.
pub fn schur_eigenvalues(t: &[f64], n: usize, mut f: impl FnMut(f64, f64)) {
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[at(n, i + 1, i)] != 0.0 {
            let a = t[at(n, i, i)];
            let d = t[at(n, i + 1, i + 1)];
            let b = t[at(n, i, i + 1)];
            let c = t[at(n, i + 1, i)];
            // Standardized block: a = d (up to rounding), b c < 0.
            let re = 0.5 * (a + d);
            let disc = 0.25 * (a - d) * (a - d) + b * c;
            let im = crane_math::sqrt((-disc).max(0.0));
            f(re, im);
            f(re, -im);
            i += 2;
        } else {
            f(t[at(n, i, i)], 0.0);
            i += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SMatrix;

    use crate::linalg::test_uniform as uniform;

    #[test]
    fn schur_form_reconstructs_the_matrix_and_matches_nalgebra_eigenvalues() {
        let mut seed = 7u64;
        for trial in 0..200 {
            let m = SMatrix::<f64, 7, 7>::from_fn(|_, _| uniform(&mut seed) * 4.0);
            let mut t = m;
            let mut z = SMatrix::<f64, 7, 7>::identity();
            real_schur(t.as_mut_slice(), Some(z.as_mut_slice()), 7).unwrap();
            assert!((z.transpose() * z - SMatrix::<f64, 7, 7>::identity()).norm() < 1e-13);
            assert!(
                (z * t * z.transpose() - m).norm() < 1e-13 * m.norm(),
                "trial {trial}"
            );
            for j in 0..7 {
                for i in j + 2..7 {
                    assert_eq!(t[(i, j)], 0.0);
                }
            }
            for j in 0..6 {
                if t[(j + 1, j)] != 0.0 {
                    // Standardized complex block, not followed by another subdiagonal entry.
                    assert!((t[(j, j)] - t[(j + 1, j + 1)]).abs() < 1e-12 * m.norm());
                    assert!(t[(j, j + 1)] * t[(j + 1, j)] < 0.0);
                    assert!(j + 2 >= 7 || t[(j + 2, j + 1)] == 0.0);
                }
            }
            let mut ours = Vec::new();
            schur_eigenvalues(t.as_slice(), 7, |re, im| ours.push((re, im)));
            // Eigenvalues-only mode gives the same spectrum.
            let mut t2 = m;
            real_schur(t2.as_mut_slice(), None, 7).unwrap();
            let mut only = Vec::new();
            schur_eigenvalues(t2.as_slice(), 7, |re, im| only.push((re, im)));
            let reference = m.complex_eigenvalues();
            for lam in reference.iter() {
                let d1 = ours
                    .iter()
                    .map(|&(r, i)| (r - lam.re).hypot(i - lam.im))
                    .fold(f64::MAX, f64::min);
                let d2 = only
                    .iter()
                    .map(|&(r, i)| (r - lam.re).hypot(i - lam.im))
                    .fold(f64::MAX, f64::min);
                assert!(d1 < 1e-9 && d2 < 1e-9, "trial {trial}: {lam} not found");
            }
        }
    }

    #[test]
    fn handles_trivial_and_nonfinite_input() {
        let mut z = SMatrix::<f64, 3, 3>::zeros();
        assert!(real_schur(z.as_mut_slice(), None, 3).is_ok());
        z[(1, 2)] = f64::NAN;
        assert_eq!(real_schur(z.as_mut_slice(), None, 3), Err(SchurFailed));
    }
}
