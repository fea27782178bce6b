//! The matrix exponential by scaling and squaring with a diagonal Pade approximant.
//!
//! Higham, "The scaling and squaring method for the matrix exponential revisited", SIAM J.
//! Matrix Anal. Appl. 26 (2005): pick the smallest degree m in {3, 5, 7, 9, 13} whose
//! bound theta_m covers ||A||_1, else scale A by 2^-s so that ||A 2^-s||_1 <= theta_13, form
//! r_m = (V - U)^-1 (V + U) (U odd, V even part of the numerator) and square s times. The
//! backward error is below the unit roundoff. Used for the filter's transition matrix
//! Phi = exp(A Ts), where ||A Ts|| is usually well below 1, so a degree 5-9 approximant with
//! no squaring is the common case. The Pade denominator is solved with the shared LU
//! ([`Lu`]).

use super::lu::Lu;
use core::fmt;
use nalgebra::SMatrix;

/// Why `expm` failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExpmError {
    /// An entry of the argument is NaN or infinite.
    NonFinite,
    /// The Pade denominator was singular (cannot happen for finite input within theta_m).
    SingularDenominator,
}

impl fmt::Display for ExpmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExpmError::NonFinite => f.write_str(
                "the matrix exponential is not defined here: the matrix or the result contains NaN or infinity",
            ),
            ExpmError::SingularDenominator => f.write_str(
                "the matrix exponential failed: the Pade denominator is singular",
            ),
        }
    }
}

impl core::error::Error for ExpmError {}

/// Higham's theta_m for m = 3, 5, 7, 9, 13 (double precision).
const THETA: [(usize, f64); 5] = [
    (3, 1.495_585_217_958_292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504_178_996_162_932e-1),
    (9, 2.097_847_961_257_068e0),
    (13, 5.371_920_351_148_152e0),
];

/// Coefficients c_j of the [m/m] Pade numerator of exp, c_0 = 1 (denominator: (-1)^j c_j).
fn pade_coefficients(m: usize, c: &mut [f64; 14]) {
    c[0] = 1.0;
    for j in 0..m {
        c[j + 1] = c[j] * (m - j) as f64 / (((2 * m - j) * (j + 1)) as f64);
    }
}

fn norm1<const N: usize>(a: &SMatrix<f64, N, N>) -> f64 {
    (0..N)
        .map(|j| a.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// `exp(a)`, allocation-free.
pub fn expm<const N: usize>(a: &SMatrix<f64, N, N>) -> Result<SMatrix<f64, N, N>, ExpmError> {
    if !a.iter().all(|v| v.is_finite()) {
        return Err(ExpmError::NonFinite);
    }
    let norm = norm1(a);
    let (m, s) = match THETA.iter().find(|(_, th)| norm <= *th) {
        Some((m, _)) => (*m, 0i32),
        None => (13, ceil_log2(norm / THETA[4].1)),
    };
    let scaled = a * crane_math::powi(2.0, -s);
    let mut c = [0.0; 14];
    pade_coefficients(m, &mut c);

    // Even powers A^0, A^2, ..., A^(m-1) (m odd); U = A * sum c_{2k+1} A^{2k}, V = sum c_{2k} A^{2k}.
    let id = SMatrix::<f64, N, N>::identity();
    let a2 = scaled * scaled;
    let mut power = id;
    let mut u_inner = SMatrix::<f64, N, N>::zeros();
    let mut v = SMatrix::<f64, N, N>::zeros();
    let mut k = 0;
    while 2 * k < m {
        v += power * c[2 * k];
        u_inner += power * c[2 * k + 1];
        k += 1;
        if 2 * k < m {
            power *= a2;
        }
    }
    let u = scaled * u_inner;
    let den = v - u;
    let num = v + u;
    let mut r = num;
    Lu::new(&den, 0.0)
        .map_err(|_| ExpmError::SingularDenominator)?
        .solve_in_place(&mut r);
    for _ in 0..s {
        r = r * r;
    }
    if r.iter().all(|x| x.is_finite()) {
        Ok(r)
    } else {
        Err(ExpmError::NonFinite)
    }
}

/// `max(0, ceil(log2 r))` without `f64::ceil` (not in `core`).
fn ceil_log2(r: f64) -> i32 {
    let l = crane_math::log2(r);
    if !(l > 0.0) {
        return 0;
    }
    // `as` truncates (towards zero, saturating), which is the floor for l > 0.
    let s = l as i32;
    if (s as f64) < l {
        s.saturating_add(1)
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2;

    fn taylor<const N: usize>(a: &SMatrix<f64, N, N>, terms: usize) -> SMatrix<f64, N, N> {
        let mut sum = SMatrix::<f64, N, N>::identity();
        let mut term = SMatrix::<f64, N, N>::identity();
        for k in 1..terms {
            term = term * a / k as f64;
            sum += term;
        }
        sum
    }

    #[test]
    fn pade_coefficients_match_higham_table() {
        let mut c = [0.0; 14];
        pade_coefficients(13, &mut c);
        let b13 = 64764752532480000.0;
        assert!((c[1] * b13 - 32382376266240000.0).abs() < 1.0);
        assert!((c[12] * b13 - 182.0).abs() < 1e-9);
        assert!((c[13] * b13 - 1.0).abs() < 1e-12);
        pade_coefficients(5, &mut c);
        assert!((c[2] * 30240.0 - 3360.0).abs() < 1e-9);
    }

    #[test]
    fn rotation_generator_gives_rotation() {
        for &w in &[0.01, 0.3, 2.0, 7.0, 40.0] {
            let a = Matrix2::new(0.0, w, -w, 0.0);
            let e = expm(&a).unwrap();
            let r = Matrix2::new(w.cos(), w.sin(), -w.sin(), w.cos());
            assert!(
                (e - r).norm() < 1e-13 * (1.0 + w),
                "w={w}: {}",
                (e - r).norm()
            );
        }
    }

    #[test]
    fn matches_long_taylor_series_for_every_degree() {
        // Norms spanning every Pade degree and the squaring branch.
        let base = SMatrix::<f64, 4, 4>::from_fn(|i, j| {
            ((i * 7 + j * 3) % 5) as f64 - 2.0 + 0.1 * i as f64
        });
        let bn = norm1(&base);
        for &target in &[0.01, 0.2, 0.9, 2.0, 5.0, 12.0] {
            let a = base * (target / bn);
            let e = expm(&a).unwrap();
            // Taylor on a/2^4 then squaring is accurate for these norms.
            let mut t = taylor(&(a / 16.0), 40);
            for _ in 0..4 {
                t = t * t;
            }
            let rel = (e - t).norm() / t.norm();
            assert!(rel < 1e-13, "norm {target}: rel {rel}");
        }
    }

    #[test]
    fn exp_of_a_times_exp_of_minus_a_is_identity() {
        let a = SMatrix::<f64, 8, 8>::from_fn(|i, j| ((i + 2 * j) as f64 * 0.37).sin());
        let e = expm(&a).unwrap();
        let f = expm(&(-a)).unwrap();
        let id = SMatrix::<f64, 8, 8>::identity();
        assert!((e * f - id).norm() < 1e-11);
    }

    #[test]
    fn ceil_log2_matches_the_float_ceiling() {
        for r in [0.3, 1.0, 1.5, 2.0, 2.000001, 7.9, 8.0, 1e6, 3.3e12] {
            assert_eq!(ceil_log2(r), r.log2().ceil().max(0.0) as i32, "{r}");
        }
    }

    #[test]
    fn nan_is_a_typed_error() {
        let mut a = Matrix2::<f64>::zeros();
        a[(0, 1)] = f64::NAN;
        assert_eq!(expm(&a), Err(ExpmError::NonFinite));
    }
}
