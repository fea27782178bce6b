//! Choice of the SDA Cayley shift `g > 0` (see [`sda`](crate::linalg::sda)): the doubling
//! contracts like `max |mu|^(2^k)`, `mu(l) = (l + g)/(l - g)` over the stable Hamiltonian
//! eigenvalues `l`, so `g` should sit among their moduli.

use crate::linalg::hamiltonian::assemble_hamiltonian;
use crate::linalg::hypot;
use crate::linalg::lu::{factor_in_place, log_abs_det_factored};
use nalgebra::SMatrix;

/// `|mu(l, g)| = |(l + g) / (l - g)|` for `l = re + i im`.
fn cayley_modulus(re: f64, im: f64, g: f64) -> f64 {
    (hypot(re + g, im) / hypot(re - g, im)).abs()
}

/// Shift minimizing `max |mu|` over the closed-loop eigenvalues of a previous solution
/// (golden-section search on `log g`; the eigenvalues of nearby problems are close).
pub(super) fn shift_from_eigenvalues<const N: usize>(eig: &[(f64, f64); N]) -> f64 {
    let worst = |g: f64| {
        eig.iter()
            .map(|&(re, im)| cayley_modulus(-re.abs(), im, g))
            .fold(0.0, f64::max)
    };
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for &(re, im) in eig {
        let m = hypot(re, im);
        lo = lo.min(m);
        hi = hi.max(m);
    }
    if !(lo > 0.0 && hi.is_finite()) {
        return 1.0;
    }
    let (mut x0, mut x1) = (crane_math::ln(lo), crane_math::ln(hi));
    let phi = 0.618_033_988_749_895;
    for _ in 0..30 {
        let m0 = x1 - phi * (x1 - x0);
        let m1 = x0 + phi * (x1 - x0);
        if worst(crane_math::exp(m0)) <= worst(crane_math::exp(m1)) {
            x1 = m1;
        } else {
            x0 = m0;
        }
    }
    crane_math::exp(0.5 * (x0 + x1))
}

/// `|det Ham|^(1/2N)`: the geometric mean of the Hamiltonian eigenvalue moduli, by the shared
/// LU of the `2N x 2N` Hamiltonian on the stack. Falls back to a norm-based guess if singular.
pub(super) fn shift_from_determinant<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
) -> f64 {
    let mut buf = [[[[0.0f64; N]; 2]; N]; 2];
    let h = buf.as_flattened_mut().as_flattened_mut().as_flattened_mut();
    assemble_hamiltonian(a, s, q, h);
    let n = 2 * N;
    let fallback = 1.0f64
        .max(crane_math::sqrt(a.norm_squared() + s.norm() * q.norm()) / crane_math::sqrt(N as f64));
    let mut perm = [[0usize; N]; 2];
    if factor_in_place(h, n, perm.as_flattened_mut(), 0.0).is_err() {
        return fallback;
    }
    let g = crane_math::exp(log_abs_det_factored(h, n) / n as f64);
    if g.is_finite() && g > 0.0 {
        g
    } else {
        fallback
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shift_heuristics_are_sensible() {
        // Diagonal closed loop with eigenvalues -1 and -4: the minimax shift lies between.
        let g = shift_from_eigenvalues(&[(-1.0, 0.0), (-4.0, 0.0)]);
        assert!((1.0..=4.0).contains(&g) && (g - 2.0).abs() < 0.05, "{g}");
        // Hamiltonian of a = -2, s = 0, q = 0 has eigenvalues +-2.
        let g = shift_from_determinant(
            &nalgebra::Matrix1::new(-2.0),
            &nalgebra::Matrix1::new(0.0),
            &nalgebra::Matrix1::new(0.0),
        );
        assert!((g - 2.0).abs() < 1e-14);
        // A singular Hamiltonian (a = 0, s = 0): the norm-based fallback, at least 1.
        let z = nalgebra::Matrix2::<f64>::zeros();
        assert_eq!(shift_from_determinant(&z, &z, &z), 1.0);
    }

    #[test]
    fn determinant_shift_is_the_geometric_mean_of_the_moduli() {
        // Ham = diag(A, -A') for s = q = 0: moduli 1, 1, 9, 9, geometric mean 3.
        let a = nalgebra::Matrix2::new(-1.0, 5.0, 0.0, -9.0);
        let z = nalgebra::Matrix2::<f64>::zeros();
        assert!((shift_from_determinant(&a, &z, &z) - 3.0).abs() < 1e-13);
    }
}
