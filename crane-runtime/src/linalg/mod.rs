//! Fixed-size dense linear algebra for the controller: the H-infinity Riccati solver
//! ([`solve_care`], paper eqs. 99/107), the `rho_min` search ([`rho_min`]), the matrix
//! exponential of the filter ([`expm`]) and the kernels behind them. Everything works on
//! `SMatrix<f64, N, N>` (or on stack arrays); `N` is a const generic with no extra bounds
//! (nalgebra's own LU/Schur on a generic `Const<N>` would need `ToTypenum` bounds in every
//! caller, so the kernels are written here, once each: one LU ([`Lu`]), one Cholesky
//! ([`Cholesky`]), one real Schur form ([`real_schur`])).
//!
//! Ready for `no_std`: only `core` is used, and the float functions that `core` lacks come
//! from `crane_math`. The one heap object is the explicit Lyapunov operator of the warm
//! Riccati path ([`LyapunovInverse`], `alloc` feature), allocated once per workspace; solves
//! never allocate.
//!
//! # Method, and why
//!
//! `A'P + PA + Q - PSP = 0` with `S = (2/r) BB' - rho^-2 LL'` indefinite.
//!
//! - **Cold: SDA** ([`sda`]), the structure-preserving doubling algorithm of Chu, Fan & Lin
//!   (2005). It converges quadratically like the Hamiltonian sign function but every step is a
//!   handful of `N x N` products and one `N x N` LU (the sign function needs a `2N x 2N`
//!   inverse per step, ~8x the flops, and `2N` sizes that stable Rust cannot name); unlike
//!   Newton-Kleinman it needs no stabilizing initial guess, which an indefinite `S` makes hard
//!   to find. The Cayley shift is chosen as `|det Ham|^(1/2N)` (geometric mean of the
//!   Hamiltonian eigenvalue moduli) or, after a first solve, by minimizing the contraction
//!   `max |(l + g)/(l - g)|` over the previous closed-loop eigenvalues. 6-8 steps on the crane.
//! - **Refinement: Newton** ([`correction_step`]): Kleinman's Newton step is a Lyapunov
//!   solve by Bartels-Stewart ([`solve_lyapunov_schur`]) on the real Schur form
//!   ([`real_schur`]) of `A - SP`, reused as a chord while the residual contracts fast.
//! - **Warm start: chord steps with an explicit Lyapunov operator** ([`LyapunovInverse`]):
//!   between consecutive linearizations the closed loop barely moves, so the LU factors of
//!   `X -> Ac0'X + X Ac0` for an earlier `Ac0` (a 36 x 36 matrix on packed symmetric matrices
//!   at `N = 8`) serve many solves; each chord step is then a residual and two triangular
//!   sweeps, linear convergence at a rate ~ `||Ac - Ac0|| / sep` (1e-4..1e-2 on the crane:
//!   3-6 steps). Chosen over chord steps in a stored Schur basis (Bartels-Stewart's serial
//!   substitution plus four basis changes per solve cost about twice as much), which remain
//!   the fallback and the method without `alloc`, and over a Schur form per solve.
//! - **Acceptance**: `P > 0` (Cholesky) and `A - SP` stable, which certifies that the
//!   Hamiltonian, with eigenvalues `+-eig(A - SP)`, is off the imaginary axis. Stability comes
//!   from the real Schur form (exact spectral abscissa) on cold solves and those of the
//!   Schur-basis fallback, and on warm solves with the explicit operator (freshly built or
//!   not) from a cheap Lyapunov certificate that proves an upper bound on the
//!   abscissa, reported as such ([`RiccatiInfo::abscissa_is_bound`]); the Schur form is the
//!   fallback when no certificate is found. Failures are diagnosed into
//!   [`NoSolutionReason`] (imaginary-axis Hamiltonian eigenvalue via
//!   [`closest_to_imaginary_axis`], indefinite `P` below `rho_min`, unbounded `P`).

// `!(x > tol)` is deliberate throughout: it also rejects NaN. Index loops are the clearest way
// to write these small dense kernels.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

mod cholesky;
mod expm;
mod expm_integral;
mod gauss_jordan;
mod hamiltonian;
pub(crate) mod kernels;
pub use kernels::{set_simd, simd_in_use};
mod lu;
mod lyapunov;
#[cfg(feature = "alloc")]
mod lyapunov_operator;
mod newton;
mod rho_min;
mod riccati;
mod schur;
mod sda;
mod symmetric;

pub use cholesky::{is_positive_definite, spd_inverse, Cholesky, NotPositiveDefinite};
pub use expm::{expm, ExpmError};
pub(crate) use expm::{expm_and_phi1_times, ExpAndPhi1};
pub use expm_integral::{expm_integral, expm_integral_times};
pub use hamiltonian::closest_to_imaginary_axis;
pub(crate) use lu::solve_partial_pivoting;
pub use lu::{Lu, SingularMatrix};
pub use lyapunov::{solve_lyapunov_schur, solve_quasi_triangular_lyapunov, SingularLyapunov};
#[cfg(feature = "alloc")]
pub use lyapunov_operator::LyapunovInverse;
pub use newton::{care_residual, correction_step};
pub use rho_min::{hinf_feasible, rho_min, RhoMinParams};
pub use riccati::{
    hinf_quadratic_term, solve_care, NoSolutionReason, RiccatiError, RiccatiInfo, RiccatiParams,
    RiccatiWorkspace,
};
pub use schur::{real_schur, schur_eigenvalues, standardize_2x2, SchurFailed};
pub use sda::{sda, SdaFailure, SdaOutcome};
pub use symmetric::symmetric_eigenvalues;

/// `sqrt(x^2 + y^2)` without undue overflow or underflow (`f64::hypot` is not in `core`):
/// the larger modulus times `sqrt(1 + r^2)`, `r <= 1` the ratio of the two.
#[inline]
pub(crate) fn hypot(x: f64, y: f64) -> f64 {
    let (x, y) = (x.abs(), y.abs());
    let (big, small) = if x >= y { (x, y) } else { (y, x) };
    if big == 0.0 || big == f64::INFINITY {
        return big + small;
    }
    let r = small / big;
    big * crane_math::sqrt(1.0 + r * r)
}

/// Uniform in [-0.5, 0.5) from the crate's one generator, for the kernels' randomized tests.
#[cfg(test)]
pub(crate) fn test_uniform(state: &mut u64) -> f64 {
    (crate::random::splitmix64(state) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// Asserts that `a` and `b` hold the same numbers to the bit, entry by entry (the kernels'
/// tests that a faster path computes the same operations).
#[cfg(test)]
pub(crate) fn assert_same_bits(a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len());
    for (u, v) in a.iter().zip(b) {
        assert_eq!(u.to_bits(), v.to_bits(), "{u} {v}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hypot_matches_std_without_overflow() {
        for (x, y) in [
            (3.0, 4.0),
            (-5.0, 12.0),
            (1e-200, 1e-200),
            (1e300, 1e300),
            (0.0, -2.0),
        ] {
            let h = hypot(x, y);
            let reference = f64::hypot(x, y);
            assert!(
                (h - reference).abs() <= 2.0 * f64::EPSILON * reference,
                "{x} {y}: {h}"
            );
        }
        assert_eq!(hypot(0.0, 0.0), 0.0);
        assert_eq!(hypot(f64::INFINITY, 1.0), f64::INFINITY);
        assert!(hypot(f64::NAN, 1.0).is_nan());
    }
}
