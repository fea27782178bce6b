//! Structure-preserving doubling algorithm (SDA) for the continuous-time algebraic Riccati
//! equation `A' X + X A + H - X G X = 0` (Chu, Fan & Lin, Linear Algebra Appl. 396 (2005) 55-80).
//!
//! The Cayley transform `(Ham + g I)(Ham - g I)^-1` of the Hamiltonian
//! `Ham = [A  -G; -H  -A']` maps its stable eigenvalues `l` into the unit disc
//! (`mu = (l + g)/(l - g)`); in standard symplectic form `M = [E 0; -Hk I]`,
//! `L = [I Gk; 0 E']` the doubling step squares the pencil:
//!
//! ```text
//! A_g = A - g I,  W = A_g' + H A_g^-1 G
//! E0 = I + 2g W^-T,  G0 = 2g A_g^-1 G W^-1,  H0 = 2g W^-1 H A_g^-1
//! E+ = E (I + Gk Hk)^-1 E,  G+ = Gk + E (I + Gk Hk)^-1 Gk E',  H+ = Hk + E' Hk (I + Gk Hk)^-1 E
//! ```
//!
//! `Hk -> X` quadratically, with error `~ max|mu|^(2^k)`. Only `N x N` operations: one
//! elimination per step (Gauss-Jordan on both right-hand sides, [`super::gauss_jordan`]; two
//! more for the start, of `A_g` and `W'` with the identity beside), no `2N` matrices. `G` may
//! be indefinite (H-infinity); the step then needs `I + Gk Hk` invertible, which is checked.

use super::gauss_jordan::solve_pair_in_place;
use super::kernels::{mul, mul_to, mul_tr, norm, symmetrize, tr_mul, transpose};
use nalgebra::SMatrix;

/// Why a doubling run stopped without a solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SdaFailure {
    /// `A - g I`, `W` or `I + Gk Hk` was singular for this shift.
    Breakdown,
    /// The iterates grew without bound (the stable subspace is not a graph: `X` infinite).
    Diverged,
    /// Not converged within the iteration budget (unit-modulus `mu`, i.e. imaginary-axis
    /// Hamiltonian eigenvalues, or a too slow contraction).
    NotConverged,
}

/// Result of a successful doubling run.
#[derive(Clone, Copy, Debug)]
pub struct SdaOutcome {
    /// Doubling steps taken.
    pub iterations: usize,
}

/// Runs SDA with shift `gamma > 0`; writes the approximate stabilizing solution into `x`.
/// Stops when the relative change of `Hk` is below `step_tol` (the next iterate is then
/// accurate to about `step_tol^2`, which is the one returned).
pub fn sda<const N: usize>(
    a: &SMatrix<f64, N, N>,
    g: &SMatrix<f64, N, N>,
    h: &SMatrix<f64, N, N>,
    gamma: f64,
    step_tol: f64,
    max_iterations: usize,
    x: &mut SMatrix<f64, N, N>,
) -> Result<SdaOutcome, SdaFailure> {
    const PIVOT: f64 = 1e-14;
    let id = SMatrix::<f64, N, N>::identity();
    let two_g = 2.0 * gamma;
    let ag = a - id * gamma;
    // A_g^-1 G and A_g^-1 by one elimination; H A_g^-1 as a product.
    let mut ainv_g = *g;
    let mut ainv = id;
    solve_pair_in_place(&ag, PIVOT, &mut ainv_g, &mut ainv).map_err(|_| SdaFailure::Breakdown)?;
    let h_ainv = mul(h, &ainv);
    let w = ag.transpose() + mul(h, &ainv_g);
    // W^-T (A_g^-1 G)' and W^-T by one elimination of W'.
    let mut gk = transpose(&ainv_g);
    let mut ek = id;
    solve_pair_in_place(&transpose(&w), PIVOT, &mut gk, &mut ek)
        .map_err(|_| SdaFailure::Breakdown)?;
    // H0 = 2g W^-1 H A_g^-1 = 2g (W^-T)' (H A_g^-1).
    let mut hk = tr_mul(&ek, &h_ainv);
    hk *= two_g;
    // G0 = 2g (W^-T (A_g^-1 G)')'.
    gk.transpose_mut();
    gk *= two_g;
    ek *= two_g;
    ek += id;
    symmetrize(&mut gk);
    symmetrize(&mut hk);

    let mut m = id;
    let mut tmp = id;
    let mut tmp2 = id;
    for it in 1..=max_iterations {
        // M = I + Gk Hk.
        mul_to(&gk, &hk, &mut m);
        for i in 0..N {
            m[(i, i)] += 1.0;
        }
        // E1 = M^-1 E, G1 = M^-1 Gk.
        let mut e1 = ek;
        let mut g1 = gk;
        solve_pair_in_place(&m, PIVOT, &mut e1, &mut g1).map_err(|_| SdaFailure::Breakdown)?;
        // H+ = Hk + E' (Hk E1).
        mul_to(&hk, &e1, &mut tmp);
        mul_to(&ek.transpose(), &tmp, &mut tmp2);
        let h_norm = norm(&hk);
        let dh = norm(&tmp2);
        hk += tmp2;
        symmetrize(&mut hk);
        // G+ = Gk + (E G1) E'.
        mul_to(&ek, &g1, &mut tmp);
        tmp2 = mul_tr(&tmp, &ek);
        gk += tmp2;
        symmetrize(&mut gk);
        // E+ = E E1.
        mul_to(&ek, &e1, &mut tmp);
        ek = tmp;
        let hn = norm(&hk);
        if !hn.is_finite() || !norm(&gk).is_finite() {
            return Err(SdaFailure::Diverged);
        }
        if hn > 1e15 * (1.0 + h_norm.min(hn)) && it > 2 {
            return Err(SdaFailure::Diverged);
        }
        if dh <= step_tol * hn {
            *x = hk;
            return Ok(SdaOutcome { iterations: it });
        }
    }
    Err(SdaFailure::NotConverged)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix1;

    #[test]
    fn scalar_lqr_matches_closed_form() {
        // -2x - x^2 + 1 = 0  ->  x = sqrt(2) - 1.
        let mut x = Matrix1::zeros();
        let out = sda(
            &Matrix1::new(-1.0),
            &Matrix1::new(1.0),
            &Matrix1::new(1.0),
            1.0,
            1e-8,
            30,
            &mut x,
        )
        .unwrap();
        assert!((x[0] - (2f64.sqrt() - 1.0)).abs() < 1e-15);
        assert!(out.iterations < 8);
    }

    #[test]
    fn scalar_with_imaginary_axis_eigenvalues_does_not_converge() {
        // a = 0, g = -1, h = 1: Ham = [0 1; -1 0] has eigenvalues +-i.
        let mut x = Matrix1::zeros();
        let r = sda(
            &Matrix1::new(0.0),
            &Matrix1::new(-1.0),
            &Matrix1::new(1.0),
            1.0,
            1e-8,
            60,
            &mut x,
        );
        assert!(r.is_err());
    }
}
