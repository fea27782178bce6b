//! A Cholesky solve generic over the scalar, so dual numbers flow through it.

use crane_runtime::dual::Real;
use crane_runtime::model::DynamicsError;
use nalgebra::{SMatrix, SVector};

/// Solves `M x = b` for symmetric positive definite `M` by `M = L L'`.
///
/// Errors with [`DynamicsError::SingularInertia`] when a pivot is not positive and finite.
pub fn cholesky_solve<T: Real + nalgebra::Scalar, const N: usize>(
    m: &SMatrix<T, N, N>,
    b: &SVector<T, N>,
) -> Result<SVector<T, N>, DynamicsError> {
    let mut l = *m;
    for j in 0..N {
        let mut d = l[(j, j)];
        for k in 0..j {
            d = d - l[(j, k)] * l[(j, k)];
        }
        let pivot = d.re();
        if !(pivot > 0.0 && pivot.is_finite()) {
            return Err(DynamicsError::SingularInertia { index: j, pivot });
        }
        let djj = d.sqrt();
        l[(j, j)] = djj;
        for i in j + 1..N {
            let mut s = l[(i, j)];
            for k in 0..j {
                s = s - l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s / djj;
        }
    }
    // L y = b, then L' x = y.
    let mut x = *b;
    for i in 0..N {
        let mut s = x[i];
        for k in 0..i {
            s = s - l[(i, k)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    for i in (0..N).rev() {
        let mut s = x[i];
        for k in i + 1..N {
            s = s - l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    Ok(x)
}
