//! Jacobians of generic functions by seeding [`Dual`] numbers.

use super::Dual;
use nalgebra::{SMatrix, SVector};

/// Seeds `x` as `N` dual variables: `x[k]` carries the unit tangent `e_k`.
pub fn seed<const N: usize>(x: &SVector<f64, N>) -> [Dual<N>; N] {
    core::array::from_fn(|k| Dual::variable(x[k], k))
}

/// Splits dual outputs into values and the Jacobian `d out / d seed` (row `i` = output `i`).
pub fn unseed<const M: usize, const N: usize>(
    out: &[Dual<N>; M],
) -> (SVector<f64, M>, SMatrix<f64, M, N>) {
    let value = SVector::<f64, M>::from_fn(|i, _| out[i].re);
    let jac = SMatrix::<f64, M, N>::from_fn(|i, j| out[i].eps[j]);
    (value, jac)
}
