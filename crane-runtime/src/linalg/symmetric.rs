//! Eigenvalues of small symmetric matrices by cyclic Jacobi rotations (Golub & Van Loan
//! Alg. 8.5.3), fixed-size and allocation-free. Positive definiteness is decided by the
//! Cholesky factorization instead ([`is_positive_definite`](super::is_positive_definite)),
//! which is much cheaper than the spectrum.

use nalgebra::SMatrix;

/// Eigenvalues of the symmetric `m` (ascending), by cyclic Jacobi rotations.
pub fn symmetric_eigenvalues<const N: usize>(m: &SMatrix<f64, N, N>) -> [f64; N] {
    let mut a = *m;
    for _sweep in 0..50 {
        let mut off = 0.0;
        for j in 0..N {
            for i in 0..N {
                if i != j {
                    off += a[(i, j)] * a[(i, j)];
                }
            }
        }
        if !(off > 1e-30 * a.norm_squared()) {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + crane_math::sqrt(theta * theta + 1.0));
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / crane_math::sqrt(t * t + 1.0);
                let s = t * c;
                for k in 0..N {
                    let akp = a[(k, p)];
                    let akq = a[(k, q)];
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..N {
                    let apk = a[(p, k)];
                    let aqk = a[(q, k)];
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
            }
        }
    }
    let mut ev = [0.0; N];
    for (i, e) in ev.iter_mut().enumerate() {
        *e = a[(i, i)];
    }
    ev.sort_unstable_by(|x, y| x.total_cmp(y));
    ev
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::is_positive_definite;
    use nalgebra::Matrix4;

    #[test]
    fn jacobi_matches_nalgebra_and_cholesky_agrees_with_sign() {
        let g = Matrix4::new(
            1.0, 2.0, -0.5, 0.3, 0.0, 1.5, 0.2, -1.0, 0.7, 0.1, -2.0, 0.4, 0.0, 0.3, 0.9, 1.1,
        );
        let m = g + g.transpose();
        let ours = symmetric_eigenvalues(&m);
        let mut theirs: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
        theirs.sort_by(|x, y| x.total_cmp(y));
        for (a, b) in ours.iter().zip(&theirs) {
            assert!((a - b).abs() < 1e-13);
        }
        assert!(ours[0] < 0.0);
        assert!(!is_positive_definite(&m, 1e-14));
        let shifted = m + Matrix4::identity() * (1.0 - ours[0]);
        assert!(is_positive_definite(&shifted, 1e-14));
    }
}
