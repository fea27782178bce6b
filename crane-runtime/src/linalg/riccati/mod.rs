//! The stabilizing solution of the algebraic Riccati equation of the H-infinity controller
//! (paper eqs. 99, 107):
//!
//! ```text
//! F(P) = A'P + PA + Q - PSP = 0,   S = (2/r) B B' - (1/rho^2) L L'   (eq. 99)
//! ```
//!
//! with `S` symmetric and indefinite, for the `P` that makes `A - SP` stable and is positive
//! definite (eq. 107: the feedback `u = -(1/r) B'P x` then meets the attenuation level `rho`).
//! Equivalently, `P` spans the stable invariant subspace `[I; P]` of the Hamiltonian
//! `Ham = [A -S; -Q -A']`, whose eigenvalues are `+-eig(A - SP)`.
//!
//! Method (see the [`linalg` docs](crate::linalg) for why):
//! - [`cold`]: SDA doubling with an automatic Cayley shift ([`shift`]), then Newton steps if
//!   the residual is not yet below the tolerance;
//! - [`warm`]: from the workspace's previous `P`, chord steps with the Lyapunov operator of an
//!   earlier closed loop (explicit, or in a stored Schur basis), Newton if they stall, cold if
//!   all fails;
//! - [`accept`]: `P > 0` by Cholesky and `A - SP` stable, from the real Schur form or from a
//!   Lyapunov certificate (reported as a bound, [`RiccatiInfo::abscissa_is_bound`]). The
//!   reported residual is always the one of the returned `P`.
//!
//! Settings are [`RiccatiParams`] (checked by [`RiccatiParams::validate`]), the state between
//! calls is [`RiccatiWorkspace`], failures are [`RiccatiError`].

mod accept;
mod cold;
mod error;
mod info;
mod params;
mod shift;
mod warm;
mod workspace;

pub use error::{NoSolutionReason, RiccatiError};
pub use info::RiccatiInfo;
pub use params::RiccatiParams;
pub use workspace::RiccatiWorkspace;

use crate::linalg::kernels::{all_finite, symmetrize, symmetrized};
use nalgebra::SMatrix;

/// `S = (2/r) B B' - (1/rho^2) L L'` (paper eq. 99), symmetrized.
///
/// Caveat: `r` and `rho` are not checked here ([`solve_care`] rejects the non-finite `S`
/// that `r = 0` or `rho = 0` produce).
pub fn hinf_quadratic_term<const N: usize, const NU: usize>(
    b: &SMatrix<f64, N, NU>,
    r: f64,
    l: &SMatrix<f64, N, N>,
    rho: f64,
) -> SMatrix<f64, N, N> {
    let mut s = b * b.transpose() * (2.0 / r) - l * l.transpose() * (1.0 / (rho * rho));
    symmetrize(&mut s);
    s
}

/// Solves `A'P + PA + Q - PSP = 0` for the stabilizing symmetric `P` (`S` symmetric, possibly
/// indefinite), and requires `P > 0`.
///
/// Invalid `params` are refused first ([`RiccatiError::InvalidParams`]), then non-finite
/// data. `S` and `Q` are symmetrized. With `params.warm_start` and a stored solution the warm
/// path (chord steps from it) runs first; if it fails, the cold one (SDA, then Newton). See
/// the [`linalg` docs](crate::linalg) for both. On success `p` holds the
/// solution and `ws` remembers it for the next warm start; on failure `p` and the stored
/// solution are left untouched (never a wrong `P` or a NaN; only the chord operator may have
/// been rebuilt). Never allocates.
pub fn solve_care<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    params: &RiccatiParams,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> Result<RiccatiInfo, RiccatiError> {
    params.validate()?;
    if N == 0 {
        return Err(RiccatiError::InvalidArgument("empty system (N = 0)"));
    }
    if !(all_finite(a.as_slice()) && all_finite(s.as_slice()) && all_finite(q.as_slice())) {
        return Err(RiccatiError::NonFinite);
    }
    let s = symmetrized(s);
    let q = symmetrized(q);
    if params.warm_start && ws.solution.is_some() {
        if let Ok(info) = warm::solve_warm(a, &s, &q, params, ws, p) {
            return Ok(info);
        }
    }
    cold::solve_cold(a, &s, &q, params, ws, p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix1, Matrix2, Matrix2x1};

    #[test]
    fn quadratic_term_follows_eq_99() {
        let b = Matrix2x1::new(1.0, 2.0);
        let l = Matrix2::new(1.0, 0.0, 0.5, 1.0);
        let s = hinf_quadratic_term(&b, 0.5, &l, 2.0);
        // (2/r) B B' = 4 [1 2; 2 4];  L L' / rho^2 = [1 0.5; 0.5 1.25] / 4.
        let expected = Matrix2::new(4.0 - 0.25, 8.0 - 0.125, 8.0 - 0.125, 16.0 - 0.3125);
        assert!((s - expected).norm() < 1e-14);
        assert_eq!(s, s.transpose());
    }

    #[test]
    fn scalar_hinf_equation_matches_closed_form() {
        // 2 a p + q - s p^2 = 0 with s > 0: p = (a + sqrt(a^2 + s q)) / s.
        let (a, s, q) = (0.3, 0.8, 2.0);
        let mut p = Matrix1::zeros();
        let info = solve_care(
            &Matrix1::new(a),
            &Matrix1::new(s),
            &Matrix1::new(q),
            &RiccatiParams::default(),
            &mut RiccatiWorkspace::new(),
            &mut p,
        )
        .unwrap();
        let exact = (a + (a * a + s * q).sqrt()) / s;
        assert!((p[0] - exact).abs() < 1e-14 * exact);
        assert!((info.spectral_abscissa - (a - s * exact)).abs() < 1e-14);
        // s < 0 (disturbance dominates): the stabilizing root makes a - s p < 0 impossible
        // with p > 0 when a > 0, so this must be a typed error.
        let r = solve_care(
            &Matrix1::new(a),
            &Matrix1::new(-s),
            &Matrix1::new(q),
            &RiccatiParams::default(),
            &mut RiccatiWorkspace::new(),
            &mut p,
        );
        assert!(
            matches!(r, Err(RiccatiError::NoStabilizingSolution { .. })),
            "{r:?}"
        );
    }

    #[test]
    fn invalid_settings_are_refused_before_any_work() {
        let (a, s, q) = (Matrix1::new(0.3), Matrix1::new(0.8), Matrix1::new(2.0));
        let mut ws = RiccatiWorkspace::new();
        let mut p = Matrix1::new(7.0);
        let bad = RiccatiParams {
            tolerance: f64::NAN,
            ..RiccatiParams::default()
        };
        // Even with NaN data the settings are reported first.
        let nan = Matrix1::new(f64::NAN);
        for a in [a, nan] {
            let r = solve_care(&a, &s, &q, &bad, &mut ws, &mut p);
            assert!(
                matches!(r, Err(RiccatiError::InvalidParams { .. })),
                "{r:?}"
            );
        }
        assert_eq!(p[0], 7.0);
        assert!(ws.last_solution().is_none());
    }

    #[test]
    fn workspace_without_operator_solves_warm_through_the_schur_basis() {
        let a = Matrix2::new(0.0, 1.0, -2.0, -0.3);
        let s = Matrix2::new(0.5, 0.1, 0.1, 1.0);
        let q = Matrix2::identity();
        let params = RiccatiParams::default();
        let mut ws = RiccatiWorkspace::without_operator();
        let mut p = Matrix2::zeros();
        let cold = solve_care(&a, &s, &q, &params, &mut ws, &mut p).unwrap();
        assert!(!cold.warm_started);
        let a2 = a * (1.0 + 1e-3);
        let warm = solve_care(&a2, &s, &q, &params, &mut ws, &mut p).unwrap();
        assert!(warm.warm_started && !warm.abscissa_is_bound, "{warm:?}");
        let r = a2.transpose() * p + p * a2 + q - p * s * p;
        assert!(r.norm() <= 1e-11 * p.norm(), "{}", r.norm());
        let mut p_cold = Matrix2::zeros();
        solve_care(
            &a2,
            &s,
            &q,
            &params,
            &mut RiccatiWorkspace::new(),
            &mut p_cold,
        )
        .unwrap();
        assert!((p - p_cold).norm() <= 1e-10 * p_cold.norm());
        ws.reset();
        assert!(ws.last_solution().is_none());
    }
}
