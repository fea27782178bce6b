//! The smallest attenuation level `rho` for which the H-infinity Riccati equation
//! `A'P + PA + Q - P S(rho) P = 0`, `S(rho) = (2/r) B B' - (1/rho^2) L L'`, has a stabilizing
//! positive definite solution, by bisection on `log rho`.
//!
//! Feasibility is monotone in `rho` (a larger `rho` only adds `B B'`-like definiteness), so
//! bisection between an infeasible lower and a feasible upper end converges to `rho_min`. At
//! `rho_min` the solution typically passes through infinity (then turns indefinite) before the
//! Hamiltonian reaches the imaginary axis; both count as infeasible, as in the reference data.

use super::riccati::{
    hinf_quadratic_term, solve_care, RiccatiError, RiccatiParams, RiccatiWorkspace,
};
use nalgebra::SMatrix;

/// Settings of [`rho_min`]; [`validate`](Self::validate) says whether they make sense.
#[derive(Clone, Copy, Debug)]
pub struct RhoMinParams {
    /// Lower end of the search bracket (must be infeasible, else it is returned as is).
    pub lower: f64,
    /// Upper end of the search bracket (must be feasible).
    pub upper: f64,
    /// Stop when `hi / lo - 1` is below this.
    pub rel_tolerance: f64,
    /// Solver settings for each feasibility test (always solved cold). The default accepts
    /// a relative residual of 1e-4: near `rho_min` the equation is ill-conditioned
    /// (`||P|| ~ 1 / (rho - rho_min)`) and this is an existence test, not a design solve; the
    /// sign of the huge eigenvalue of `P` that decides it is robust to that inaccuracy.
    pub riccati: RiccatiParams,
}

impl RhoMinParams {
    /// Checks the settings: `0 < lower < upper < inf` ([`RiccatiError::InvalidArgument`], the
    /// bracket being the search's argument), `rel_tolerance` positive and finite and the
    /// solver settings ([`RiccatiParams::validate`]) ([`RiccatiError::InvalidParams`]).
    pub fn validate(&self) -> Result<(), RiccatiError> {
        if !(self.lower > 0.0 && self.upper > self.lower && self.upper.is_finite()) {
            return Err(RiccatiError::InvalidArgument(
                "the rho bracket needs 0 < lower < upper < infinity",
            ));
        }
        if !(self.rel_tolerance > 0.0 && self.rel_tolerance.is_finite()) {
            return Err(RiccatiError::InvalidParams {
                what: "rel_tolerance must be positive and finite",
            });
        }
        self.riccati.validate()
    }
}

impl Default for RhoMinParams {
    fn default() -> Self {
        Self {
            lower: 1e-3,
            upper: 1e3,
            rel_tolerance: 1e-10,
            riccati: RiccatiParams {
                tolerance: 1e-4,
                ..RiccatiParams::default()
            },
        }
    }
}

/// True if a stabilizing positive definite solution exists at this `rho` (any solver failure
/// counts as "no").
pub fn hinf_feasible<const N: usize, const NU: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, NU>,
    q: &SMatrix<f64, N, N>,
    r: f64,
    l: &SMatrix<f64, N, N>,
    rho: f64,
    params: &RiccatiParams,
) -> Result<bool, RiccatiError> {
    let s = hinf_quadratic_term(b, r, l, rho);
    // Cold solves only: no chord operator (and no allocation) needed.
    let mut ws = RiccatiWorkspace::<N>::without_operator();
    let mut p = SMatrix::<f64, N, N>::zeros();
    let cold = RiccatiParams {
        warm_start: false,
        ..*params
    };
    match solve_care(a, &s, q, &cold, &mut ws, &mut p) {
        Ok(_) => Ok(true),
        Err(RiccatiError::NonFinite) => Err(RiccatiError::NonFinite),
        Err(_) => Ok(false),
    }
}

/// Smallest `rho` in `[params.lower, params.upper]` with a stabilizing positive definite
/// solution, to `params.rel_tolerance` (the feasible end of the final bracket is returned).
///
/// Errors: `InvalidParams` for invalid settings ([`RhoMinParams::validate`], checked first),
/// `NonFinite` for NaN/inf input, `InvalidArgument` for `r <= 0` or a bad bracket,
/// `NoStabilizingSolution` if even `params.upper` is infeasible. If `params.lower` is already
/// feasible it is returned (the true `rho_min` is then below the bracket).
/// About `log2(ln(upper / lower) / rel_tolerance)` cold solves (~40 by default).
pub fn rho_min<const N: usize, const NU: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, NU>,
    q: &SMatrix<f64, N, N>,
    r: f64,
    l: &SMatrix<f64, N, N>,
    params: &RhoMinParams,
) -> Result<f64, RiccatiError> {
    params.validate()?;
    if !(r > 0.0 && r.is_finite()) {
        return Err(RiccatiError::InvalidArgument(
            "r must be positive and finite",
        ));
    }
    let (mut lo, mut hi) = (params.lower, params.upper);
    if !hinf_feasible(a, b, q, r, l, hi, &params.riccati)? {
        // Report why the upper end fails (typed), so the caller can widen the bracket.
        let s = hinf_quadratic_term(b, r, l, hi);
        let mut ws = RiccatiWorkspace::<N>::without_operator();
        let mut p = SMatrix::<f64, N, N>::zeros();
        let cold = RiccatiParams {
            warm_start: false,
            ..params.riccati
        };
        return Err(solve_care(a, &s, q, &cold, &mut ws, &mut p)
            .err()
            .unwrap_or(RiccatiError::InvalidArgument(
                "upper end of the rho bracket is infeasible",
            )));
    }
    if hinf_feasible(a, b, q, r, l, lo, &params.riccati)? {
        return Ok(lo);
    }
    while hi / lo - 1.0 > params.rel_tolerance {
        let mid = crane_math::sqrt(lo * hi);
        if hinf_feasible(a, b, q, r, l, mid, &params.riccati)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(hi)
}
