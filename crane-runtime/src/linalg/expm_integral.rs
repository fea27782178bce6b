//! The zero-order-hold input integral `Psi(A, T) = int_0^T exp(A s) ds = T phi_1(A T)`, which
//! maps a constant input held over a period to its effect on the state (`Gamma = Psi B`).
//!
//! `phi_1(X) = sum_k X^k / (k+1)!` needs no inverse of `A` (crane linearizations are
//! singular: positions integrate rates). Scaling and squaring: `X` is halved `s` times until
//! `||X||_1 <= 1/2`, the series is summed to 14 terms (truncation below `1e-16` there), and
//! the halvings are undone with `phi_1(2X) = phi_1(X) (exp(X) + I) / 2`, `exp(2X) = exp(X)^2`.

use super::expm::ExpmError;
use super::kernels::{all_finite, mul_to};
use nalgebra::SMatrix;

/// `int_0^t exp(A s) ds` for finite `a` and `t >= 0`.
pub fn expm_integral<const N: usize>(
    a: &SMatrix<f64, N, N>,
    t: f64,
) -> Result<SMatrix<f64, N, N>, ExpmError> {
    if !(t.is_finite() && t >= 0.0 && all_finite(a.as_slice())) {
        return Err(ExpmError::NonFinite);
    }
    let x = a * t;
    let norm = (0..N)
        .map(|j| x.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut s = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 && s < 64 {
        scale *= 0.5;
        s += 1;
    }
    let xs = x * scale;
    // exp(xs) = I + xs * phi_1(xs); phi_1 by Horner: I + X/2 (I + X/3 (I + ...)).
    let id = SMatrix::<f64, N, N>::identity();
    let mut phi = id;
    for k in (2..=15).rev() {
        phi = id + xs * phi * (1.0 / k as f64);
    }
    let mut e = id + xs * phi;
    for _ in 0..s {
        phi = phi * (e + id) * 0.5;
        e = e * e;
    }
    let psi = phi * t;
    if all_finite(psi.as_slice()) {
        Ok(psi)
    } else {
        Err(ExpmError::NonFinite)
    }
}

/// `int_0^t exp(A s) ds B` for finite `a`, `b` and `t >= 0`: the zero-order-hold input
/// matrix `Gamma` of a period.
///
/// When `||A t||_1 <= 1` the series is applied to `B` directly (Horner on the `N x M` block,
/// 18 terms: truncation below `1/19! < 1e-16`), which costs `N^2 M` per term instead of the
/// `N^3` of [`expm_integral`]; otherwise it is [`expm_integral`] times `B`.
pub fn expm_integral_times<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    t: f64,
) -> Result<SMatrix<f64, N, M>, ExpmError> {
    if !(t.is_finite() && t >= 0.0 && all_finite(b.as_slice())) {
        return Err(ExpmError::NonFinite);
    }
    let x = a * t;
    let norm = (0..N)
        .map(|j| x.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    if !norm.is_finite() {
        return Err(ExpmError::NonFinite);
    }
    if norm > 1.0 {
        return Ok(expm_integral(a, t)? * b);
    }
    // phi_1(X) B = B + X/2 (B + X/3 (B + ...)).
    let mut acc = *b;
    let mut xacc = SMatrix::<f64, N, M>::zeros();
    for k in (2..=19).rev() {
        mul_to(&x, &acc, &mut xacc);
        let inv = 1.0 / k as f64;
        for ((o, bv), t) in acc
            .as_mut_slice()
            .iter_mut()
            .zip(b.as_slice())
            .zip(xacc.as_slice())
        {
            *o = bv + t * inv;
        }
    }
    let gamma = acc * t;
    if all_finite(gamma.as_slice()) {
        Ok(gamma)
    } else {
        Err(ExpmError::NonFinite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::expm;
    use nalgebra::{Matrix2, Matrix3};

    #[test]
    fn double_integrator_is_exact() {
        // A = [0 1; 0 0]: exp(As) = [1 s; 0 1], integral [T T^2/2; 0 T].
        let a = Matrix2::new(0.0, 1.0, 0.0, 0.0);
        let t = 0.37;
        let psi = expm_integral(&a, t).unwrap();
        let exact = Matrix2::new(t, t * t / 2.0, 0.0, t);
        assert!((psi - exact).amax() < 1e-15, "{psi}");
    }

    #[test]
    fn invertible_case_matches_a_inverse_times_exp_minus_identity() {
        // Large norm (many squarings), an oscillatory and a stable mode.
        let a = Matrix3::new(-3.0, 40.0, 0.0, -40.0, -3.0, 1.0, 0.0, 0.0, -0.5);
        let t = 0.3;
        let psi = expm_integral(&a, t).unwrap();
        let reference = a.try_inverse().unwrap() * (expm(&(a * t)).unwrap() - Matrix3::identity());
        assert!(
            (psi - reference).amax() < 1e-12 * reference.amax(),
            "{}",
            (psi - reference).amax()
        );
    }

    #[test]
    fn applied_to_b_it_matches_the_full_integral() {
        // A small norm (the series on B) and a large one (the scaled full integral).
        let b = nalgebra::Matrix3x2::new(0.0, 1.0, 2.0, -1.0, 0.5, 0.3);
        for scale in [0.01, 0.5, 3.0] {
            let a = Matrix3::new(-3.0, 40.0, 0.0, -40.0, -3.0, 1.0, 0.0, 0.0, -0.5) * scale;
            let t = 0.02;
            let full = expm_integral(&a, t).unwrap() * b;
            let direct = expm_integral_times(&a, &b, t).unwrap();
            assert!(
                (direct - full).amax() <= 1e-14 * full.amax(),
                "scale {scale}: {}",
                (direct - full).amax()
            );
        }
    }

    #[test]
    fn non_finite_input_is_refused() {
        let a = Matrix2::new(0.0, f64::NAN, 0.0, 0.0);
        assert_eq!(expm_integral(&a, 0.1), Err(ExpmError::NonFinite));
        assert_eq!(
            expm_integral(&Matrix2::identity(), -1.0),
            Err(ExpmError::NonFinite)
        );
    }
}
