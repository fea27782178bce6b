//! Imaginary-axis check of the Hamiltonian `Ham = [A  -S; -Q  -A']` of
//! `A'P + PA + Q - PSP = 0`: a stabilizing solution needs `Ham` free of eigenvalues with zero
//! real part (its eigenvalues are `eig(A - SP)` and their negatives).
//!
//! Used only to diagnose a failed solve; an accepted solution certifies the axis margin
//! through the spectral abscissa of `A - SP` directly. The `2N x 2N` matrix lives on the
//! stack as nested `[[f64; N]; ..]` arrays (no `2 * N` const expression needed).

use super::schur::{real_schur, schur_eigenvalues};
use nalgebra::SMatrix;

/// The Hamiltonian eigenvalue closest to the imaginary axis, `(re, im)`, or `None` if the
/// QR iteration failed (non-finite data).
pub fn closest_to_imaginary_axis<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
) -> Option<(f64, f64)> {
    // 2N columns of 2N entries, column-major.
    let mut buf = [[[[0.0f64; N]; 2]; N]; 2];
    let h = buf.as_flattened_mut().as_flattened_mut().as_flattened_mut();
    assemble_hamiltonian(a, s, q, h);
    let n = 2 * N;
    real_schur(h, None, n).ok()?;
    let mut best: Option<(f64, f64)> = None;
    schur_eigenvalues(h, n, |re, im| {
        if !matches!(best, Some((r, _)) if r.abs() <= re.abs()) {
            best = Some((re, im));
        }
    });
    best
}

/// Writes the Hamiltonian `[A, -S; -Q, -A']` column-major into `h` (`2N x 2N` entries).
pub(crate) fn assemble_hamiltonian<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    h: &mut [f64],
) {
    let n = 2 * N;
    for j in 0..N {
        for i in 0..N {
            h[i + j * n] = a[(i, j)];
            h[i + (j + N) * n] = -s[(i, j)];
            h[(i + N) + j * n] = -q[(i, j)];
            h[(i + N) + (j + N) * n] = -a[(j, i)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2;

    #[test]
    fn finds_the_oscillatory_pair() {
        // Undamped oscillator, no control, no cost: Ham has eigenvalues +-i (twice).
        let a = Matrix2::new(0.0, 1.0, -1.0, 0.0);
        let (re, im) = closest_to_imaginary_axis(&a, &Matrix2::zeros(), &Matrix2::zeros()).unwrap();
        assert!(re.abs() < 1e-12 && (im.abs() - 1.0).abs() < 1e-12);
        // With damping the eigenvalues are -0.1 +- i and their mirror images.
        let ad = Matrix2::new(-0.1, 1.0, -1.0, -0.1);
        let (re, _) = closest_to_imaginary_axis(&ad, &Matrix2::zeros(), &Matrix2::zeros()).unwrap();
        assert!((re.abs() - 0.1).abs() < 1e-12);
    }
}
