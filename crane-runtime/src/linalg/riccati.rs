//! The stabilizing solution of the algebraic Riccati equation of the H-infinity controller,
//! `A'P + PA + Q - PSP = 0` with `S = (2/r) B B' - (1/rho^2) L L'` (paper eqs. 99, 107).
//!
//! Method (see the [module docs](super) for why):
//! - cold: SDA doubling ([`sda`](super::sda)) with an automatic shift, then, if the residual
//!   is not yet below the tolerance, Newton steps (Bartels-Stewart on the real Schur form of
//!   `A - SP`, recomputed only when a step contracts by less than 1e-2);
//! - warm: chord steps `P += L^-1(-F(P))` from the workspace's previous `P`, with the explicit
//!   inverse Lyapunov operator `L^-1` ([`LyapunovInverse`]) of an earlier closed loop, kept
//!   across solves (built at the first warm solve from the predicted closed loop
//!   `A - S P_prev`; rebuilt when the contraction per step grows past 5e-3 and 3x the rate
//!   seen when it was built). If a step contracts by less than 0.25 (a jump the operator cannot
//!   follow, typical close to `rho_min`), chord steps in a fresh real Schur basis, then Newton
//!   steps; after such a miss, warm solves first try chord steps in the Schur basis of the last
//!   exact acceptance (the previous algorithm), until the problem contracts fast again; if all
//!   fails, cold;
//! - acceptance: `P > 0` by Cholesky and `A - SP` stable (which also certifies that the
//!   Hamiltonian has no imaginary-axis eigenvalue, its eigenvalues being `+-eig(A - SP)`).
//!   Cold solves, warm solves that built the operator, and Newton-refined ones take the
//!   spectral abscissa from the real Schur form. Other warm solves first try a Lyapunov
//!   certificate, `X > 0` and `-(Ac'X + X Ac) > cX` with `X = P` or `X = X0`
//!   (`Ac0'X0 + X0 Ac0 = -I` for the operator's `Ac0`), which proves `Re eig(Ac) < -c/2`;
//!   they then report that bound, flagged [`RiccatiInfo::abscissa_is_bound`] (conservative:
//!   `-c/2` can be 4x to 50x closer to 0 than the true abscissa). The reported
//!   residual is always the one of the returned `P`.
//!
//! Cost budget at `N = 8` (this 2-core machine): real Schur ~2.8 us, SDA step ~1.7 us,
//! quasi-triangular Lyapunov solve ~0.7 us, residual ~0.35 us, building `L^-1` (36 x 36
//! Gauss-Jordan) ~15 us, applying it ~0.15 us, a certificate ~0.3 us.

use super::hamiltonian::closest_to_imaginary_axis;
use super::lyapunov::solve_quasi_triangular_lyapunov;
use super::lyapunov_operator::LyapunovInverse;
use super::newton::{care_residual, correction_step};
use super::schur::{real_schur, schur_eigenvalues};
use super::sda::{sda, SdaFailure};
use super::symmetric::{is_positive_definite, symmetric_eigenvalues};
use nalgebra::SMatrix;
use std::fmt;

/// Solver settings.
#[derive(Clone, Copy, Debug)]
pub struct RiccatiParams {
    /// Budget of SDA doubling steps for a cold solve (each squares the contraction).
    pub max_iterations: usize,
    /// Largest accepted relative residual. The iterations aim at a tenth of it and stop
    /// early when they stagnate at the rounding floor (~1e-16 times the conditioning, which
    /// grows like `1 / (rho - rho_min)` near `rho_min`).
    pub tolerance: f64,
    /// Start from the workspace's previous solution (chord steps) before solving cold.
    pub warm_start: bool,
    /// Budget of Newton / chord correction steps (warm path and cold refinement each).
    pub max_refinements: usize,
    /// SDA Cayley shift `g > 0`; `None` picks it from the previous closed loop's eigenvalues
    /// or, cold, from `|det Ham|^(1/2N)` (the geometric mean of the eigenvalue moduli).
    pub shift: Option<f64>,
    /// A solution is rejected unless `spectral_abscissa < -axis_tolerance * max(1, ||A - SP||)`;
    /// the same relative margin flags Hamiltonian eigenvalues as "on the imaginary axis".
    pub axis_tolerance: f64,
    /// Relative Cholesky pivot below which `P` counts as not positive definite.
    pub definiteness_tolerance: f64,
}

impl Default for RiccatiParams {
    fn default() -> Self {
        Self {
            max_iterations: 60,
            tolerance: 1e-12,
            warm_start: true,
            max_refinements: 8,
            shift: None,
            axis_tolerance: 1e-10,
            definiteness_tolerance: 1e-15,
        }
    }
}

/// What the solver did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RiccatiInfo {
    /// SDA doubling steps plus Newton / chord correction steps of the accepted path.
    pub iterations: usize,
    /// Relative residual `||A'P + PA + Q - PSP|| / (||A'P|| + ||PA|| + ||Q|| + ||PSP||)`.
    pub residual: f64,
    /// Largest real part of the eigenvalues of `A - SP` (negative for an accepted solution);
    /// a certified upper bound on it when `abscissa_is_bound`.
    pub spectral_abscissa: f64,
    /// True if `spectral_abscissa` is the Lyapunov bound `-c/2` of a warm solve (certificate
    /// `P > 0`, `-(Ac'P + P Ac) > cP`, see [`solve_care`]) instead of the Schur-form value.
    /// The bound is conservative: about -0.24 against a true -1.09 along tower test 1 (with
    /// `X = P`), and as weak as -0.02 against -0.98 on the reference H-infinity case (with `X0`).
    /// It is never used to decide anything but acceptance, which it proves.
    pub abscissa_is_bound: bool,
    /// True if the warm path (from the workspace's previous solution) produced the result.
    pub warm_started: bool,
}

/// Why no stabilizing positive definite solution was returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoSolutionReason {
    /// The Hamiltonian has an eigenvalue on (or within the tolerance of) the imaginary axis.
    ImaginaryAxisEigenvalue {
        /// Its real part.
        re: f64,
        /// Its imaginary part.
        im: f64,
    },
    /// The stabilizing solution exists but is not positive definite (H-infinity needs `P > 0`;
    /// this is what happens just below `rho_min`).
    NotPositiveDefinite {
        /// Smallest eigenvalue of that solution.
        min_eigenvalue: f64,
    },
    /// The computed solution does not make `A - SP` stable.
    NotStabilizing {
        /// Largest real part of the eigenvalues of `A - SP`.
        spectral_abscissa: f64,
    },
    /// The stable invariant subspace is not a graph `[I; P]` (the solution is infinite).
    Unbounded,
}

/// Typed failure of [`solve_care`] and [`rho_min`](super::rho_min).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RiccatiError {
    /// No stabilizing positive definite solution exists (or it is numerically out of reach).
    NoStabilizingSolution {
        /// What was found instead.
        reason: NoSolutionReason,
    },
    /// The iterations did not reach the tolerance.
    NotConverged {
        /// Steps taken.
        iterations: usize,
        /// Best relative residual reached (infinite if none was computed).
        residual: f64,
    },
    /// An input contains NaN or infinity.
    NonFinite,
    /// An argument is out of range (for example `r <= 0`, `rho <= 0`, an empty bracket).
    InvalidArgument(&'static str),
}

impl fmt::Display for RiccatiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoStabilizingSolution { reason } => match reason {
                NoSolutionReason::ImaginaryAxisEigenvalue { re, im } => write!(
                    f,
                    "no stabilizing Riccati solution: Hamiltonian eigenvalue {re:e}{im:+e}i on the imaginary axis"
                ),
                NoSolutionReason::NotPositiveDefinite { min_eigenvalue } => write!(
                    f,
                    "no positive definite stabilizing Riccati solution (min eigenvalue {min_eigenvalue:e}); rho is below rho_min"
                ),
                NoSolutionReason::NotStabilizing { spectral_abscissa } => write!(
                    f,
                    "Riccati solution does not stabilize A - SP (spectral abscissa {spectral_abscissa:e})"
                ),
                NoSolutionReason::Unbounded => {
                    write!(f, "no stabilizing Riccati solution: it is unbounded (stable subspace not a graph)")
                }
            },
            Self::NotConverged { iterations, residual } => write!(
                f,
                "Riccati solver did not converge in {iterations} iterations (relative residual {residual:e})"
            ),
            Self::NonFinite => write!(f, "Riccati input contains NaN or infinity"),
            Self::InvalidArgument(what) => write!(f, "invalid Riccati argument: {what}"),
        }
    }
}

impl std::error::Error for RiccatiError {}

/// Mutable state of the solver: the last accepted solution and the Schur form of its closed
/// loop (for warm starts). Plain fixed-size data, `Clone` copies it.
#[derive(Clone, Debug)]
pub struct RiccatiWorkspace<const N: usize> {
    p: SMatrix<f64, N, N>,
    /// Closed-loop eigenvalues of `p` (for the SDA shift of a later cold solve).
    eig: [(f64, f64); N],
    /// Inverse Lyapunov operator of a recent closed loop (the chord steps' "Jacobian").
    op: LyapunovInverse<N>,
    /// Last certified Lyapunov decay rate `c` of the stability certificate.
    decay: f64,
    /// Worst chord contraction seen in the solve that built `op`.
    build_rate: f64,
    /// Real Schur basis `Z T Z'` of the closed loop of the last exact acceptance, and whether
    /// warm solves start with chord steps in it (after an operator miss).
    z: SMatrix<f64, N, N>,
    t: SMatrix<f64, N, N>,
    basis_valid: bool,
    basis_mode: bool,
    /// Warm solves since `op` was built, and how many it must serve before a miss discards it.
    op_age: usize,
    op_patience: usize,
    /// `X0` with `Ac0'X0 + X0 Ac0 = -I` for the operator's `Ac0`, if `X0 > 0`.
    lyap: SMatrix<f64, N, N>,
    lyap_ok: bool,
    /// Last certified decay rate with `X0`.
    lyap_decay: f64,
    valid: bool,
}

impl<const N: usize> RiccatiWorkspace<N> {
    /// An empty workspace (the first solve is cold).
    pub fn new() -> Self {
        Self {
            p: SMatrix::zeros(),
            eig: [(0.0, 0.0); N],
            op: LyapunovInverse::new(),
            decay: 0.0,
            build_rate: 0.0,
            z: SMatrix::identity(),
            t: SMatrix::zeros(),
            basis_valid: false,
            basis_mode: false,
            op_age: 0,
            op_patience: OP_MIN_AGE,
            lyap: SMatrix::zeros(),
            lyap_ok: false,
            lyap_decay: 0.0,
            valid: false,
        }
    }

    /// Forgets the stored solution, so the next solve is cold.
    pub fn reset(&mut self) {
        self.valid = false;
        self.basis_valid = false;
        self.basis_mode = false;
        self.op.invalidate();
    }

    /// The last accepted solution, if any.
    pub fn last_solution(&self) -> Option<&SMatrix<f64, N, N>> {
        self.valid.then_some(&self.p)
    }
}

impl<const N: usize> Default for RiccatiWorkspace<N> {
    fn default() -> Self {
        Self::new()
    }
}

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

fn symmetrize<const N: usize>(m: &mut SMatrix<f64, N, N>) {
    for j in 0..N {
        for i in j + 1..N {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

fn all_finite<const N: usize>(m: &SMatrix<f64, N, N>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// Solves `A'P + PA + Q - PSP = 0` for the stabilizing symmetric `P` (`S` symmetric, possibly
/// indefinite), and requires `P > 0`.
///
/// `S` and `Q` are symmetrized first. On success `p` holds the solution and `ws` remembers it
/// for the next warm start; on failure `p` and the stored solution are left untouched (never
/// a wrong `P` or a NaN; only the chord operator may have been rebuilt). Cost at `N = 8` on
/// the 2-core reference machine: ~15 us cold, ~4-5 us warm along a trajectory (see
/// `benches/riccati.rs` and the `control/riccati/*` benches).
pub fn solve_care<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    params: &RiccatiParams,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> Result<RiccatiInfo, RiccatiError> {
    if N == 0 {
        return Err(RiccatiError::InvalidArgument("empty system (N = 0)"));
    }
    if !(all_finite(a) && all_finite(s) && all_finite(q)) {
        return Err(RiccatiError::NonFinite);
    }
    let mut s = *s;
    symmetrize(&mut s);
    let mut q = *q;
    symmetrize(&mut q);
    if params.warm_start && ws.valid {
        if let Ok(info) = solve_warm(a, &s, &q, params, ws, p) {
            return Ok(info);
        }
    }
    solve_cold(a, &s, &q, params, ws, p)
}

fn solve_warm<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    params: &RiccatiParams,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> Result<RiccatiInfo, RiccatiError> {
    // Chord steps `X += L^-1(-F(X))` with the stored inverse Lyapunov operator of an earlier
    // closed loop `Ac0`: linear convergence at a rate ~ ||Ac - Ac0|| / sep(Ac0', -Ac0).
    let mut x = ws.p;
    if ws.basis_mode && ws.basis_valid {
        // The operator missed last time (close to rho_min): chord steps in the Schur basis of
        // the previous closed loop, which the last exact acceptance computed anyway.
        let (z, t) = (ws.z, ws.t);
        if let Some((rel, steps, rate)) = chord_in_basis(a, s, q, &z, &t, &mut x, params) {
            // An easy problem again: back to the operator next time.
            ws.basis_mode = rate > STALE_RATE;
            return finalize(a, s, q, &x, rel, steps, true, false, params, ws, p);
        }
        x = ws.p;
    }
    // A freshly built operator means the closed loop moved: report the exact abscissa then.
    let built_here = !ws.op.is_valid();
    let singular = |steps, residual| RiccatiError::NotConverged {
        iterations: steps,
        residual,
    };
    if built_here {
        // First-order prediction of the new closed loop: new data, previous P.
        ws.op
            .build(&(a - s * x))
            .map_err(|_| singular(0, f64::INFINITY))?;
        ws.op_age = 0;
        ws.op
            .apply(&-SMatrix::<f64, N, N>::identity(), &mut ws.lyap);
        ws.lyap_ok = is_positive_definite(&ws.lyap, 1e-12);
        // The best decay rate of X0 is about 1 / lambda_max(X0) >= 1 / trace(X0).
        ws.lyap_decay = 1.0 / ws.lyap.trace();
    }
    ws.op_age += 1;
    let mut r = SMatrix::<f64, N, N>::zeros();
    let mut y = SMatrix::<f64, N, N>::zeros();
    let mut prev = f64::INFINITY;
    let mut steps = 0;
    let mut worst_rate = 0.0f64;
    let (converged, rel) = loop {
        let rel = care_residual(a, s, q, &x, &mut r);
        if !rel.is_finite() {
            return Err(RiccatiError::NonFinite);
        }
        if rel <= 0.1 * params.tolerance {
            break (true, rel);
        }
        let rate = rel / prev;
        if rate > 0.25 {
            // Slow contraction: fine near the rounding floor, within the tolerance; otherwise
            // the operator is too far from this closed loop.
            break (rel <= params.tolerance, rel);
        }
        if steps >= params.max_refinements {
            break (false, rel);
        }
        if steps > 0 && rel > params.tolerance {
            // (Rates below the tolerance reflect the rounding floor, not the operator.)
            worst_rate = worst_rate.max(rate);
        }
        prev = rel;
        r.neg_mut();
        ws.op.apply(&r, &mut y);
        x += y;
        steps += 1;
    };
    let info = if converged {
        finalize(a, s, q, &x, rel, steps, true, !built_here, params, ws, p)?
    } else {
        // A jump the operator cannot follow: exact Newton steps (fresh Schur forms) from this
        // guess. The operator is rebuilt only once it has served a while: if the data keep
        // jumping (alternating operating points), a new one would not do better.
        ws.basis_mode = true;
        if built_here {
            ws.build_rate = 1.0;
            ws.op_patience = (2 * ws.op_patience).min(OP_MAX_PATIENCE);
        } else if ws.op_age >= ws.op_patience {
            ws.op.invalidate();
        }
        if let Some((rel, more)) = schur_chord(a, s, q, &mut x, params) {
            return finalize(a, s, q, &x, rel, steps + more, true, false, params, ws, p);
        }
        let (rel, more) = newton_refine(a, s, q, &mut x, params, steps, 1e-2)?;
        return finalize(a, s, q, &x, rel, steps + more, true, false, params, ws, p);
    };
    // A slowly contracting operator costs more chord steps than a rebuild at the next solve,
    // unless a fresh one contracted no better (the data jump, not the drift, sets the rate).
    if built_here {
        ws.build_rate = worst_rate;
        // A fresh operator that contracts poorly (close to rho_min, where P reacts strongly to
        // the data) is not worth rebuilding often: back off.
        ws.op_patience = if worst_rate > 0.05 {
            (2 * ws.op_patience).min(OP_MAX_PATIENCE)
        } else {
            OP_MIN_AGE
        };
    } else if worst_rate > STALE_RATE.max(3.0 * ws.build_rate) {
        ws.op.invalidate();
    }
    Ok(info)
}

/// Warm solves an operator serves before a failed chord iteration may discard it (doubled,
/// up to `OP_MAX_PATIENCE`, each time a fresh operator contracts poorly).
const OP_MIN_AGE: usize = 8;
const OP_MAX_PATIENCE: usize = 512;

/// Chord contraction per step above which the next warm solve may rebuild the operator.
const STALE_RATE: f64 = 5e-3;

/// One Newton step and then chord steps, all in the real Schur basis `A - SX = Z T Z'` of the
/// starting closed loop: with `M~ = Z' M Z` the correction equation is `T'Y + YT = -F~(X~)`
/// directly (Frobenius norms, hence relative residuals, are invariant), so the data are
/// transformed once instead of twice per step. For jumps the operator cannot follow (close to
/// `rho_min`, where `P` reacts strongly to the data). Returns the relative residual of the
/// updated `x` and the steps, or `None` (and `x` untouched) if the chord contracts by less
/// than 0.25 per step or the result is not within the tolerance.
fn schur_chord<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    x: &mut SMatrix<f64, N, N>,
    params: &RiccatiParams,
) -> Option<(f64, usize)> {
    let mut t = a - s * *x;
    let mut z = SMatrix::<f64, N, N>::identity();
    real_schur(t.as_mut_slice(), Some(z.as_mut_slice()), N).ok()?;
    chord_in_basis(a, s, q, &z, &t, x, params).map(|(rel, steps, _)| (rel, steps))
}

/// Chord steps in a given real Schur basis `Ac0 = Z T Z'` (see [`schur_chord`]); also returns
/// the worst contraction per step seen above the tolerance.
fn chord_in_basis<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    z: &SMatrix<f64, N, N>,
    t: &SMatrix<f64, N, N>,
    x: &mut SMatrix<f64, N, N>,
    params: &RiccatiParams,
) -> Option<(f64, usize, f64)> {
    let (at, st, qt) = (congruence(z, a), congruence(z, s), congruence(z, q));
    let mut xt = congruence(z, x);
    let mut r = SMatrix::<f64, N, N>::zeros();
    let mut prev = f64::INFINITY;
    let mut steps = 0;
    let mut worst_rate = 0.0f64;
    loop {
        let rel = care_residual(&at, &st, &qt, &xt, &mut r);
        if steps > 0 && rel > params.tolerance {
            worst_rate = worst_rate.max(rel / prev);
        }
        if !rel.is_finite() || rel > 0.25 * prev {
            if rel <= params.tolerance {
                break;
            }
            return None;
        }
        if rel <= 0.1 * params.tolerance {
            break;
        }
        if steps >= params.max_refinements {
            return None;
        }
        prev = rel;
        let mut y = -r;
        solve_quasi_triangular_lyapunov(t, &mut y).ok()?;
        xt += y;
        steps += 1;
    }
    let mut out = z * xt * z.transpose();
    symmetrize(&mut out);
    // The accepted residual is the one of the returned X, in the original coordinates.
    let rel = care_residual(a, s, q, &out, &mut r);
    if !(rel <= params.tolerance) {
        return None;
    }
    *x = out;
    Some((rel, steps, worst_rate))
}

/// `Z' M Z`.
fn congruence<const N: usize>(
    z: &SMatrix<f64, N, N>,
    m: &SMatrix<f64, N, N>,
) -> SMatrix<f64, N, N> {
    let mut tmp = SMatrix::<f64, N, N>::zeros();
    z.tr_mul_to(m, &mut tmp);
    let mut out = SMatrix::<f64, N, N>::zeros();
    tmp.mul_to(z, &mut out);
    out
}

/// Newton (Kleinman) steps from `x`: the Schur form of `A - SX` is recomputed only when the
/// residual contracts by less than `refresh` per step (otherwise the previous one serves as a
/// chord), until the relative residual is below a tenth of the tolerance or stagnates below
/// the tolerance. Returns the final relative residual and the number of steps.
fn newton_refine<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    x: &mut SMatrix<f64, N, N>,
    params: &RiccatiParams,
    steps_before: usize,
    refresh: f64,
) -> Result<(f64, usize), RiccatiError> {
    let mut r = SMatrix::<f64, N, N>::zeros();
    let mut z = SMatrix::<f64, N, N>::identity();
    let mut t = SMatrix::<f64, N, N>::zeros();
    let mut have_basis = false;
    let mut fresh = false;
    let mut steps = 0;
    let mut prev = f64::INFINITY;
    loop {
        let rel = care_residual(a, s, q, x, &mut r);
        if !rel.is_finite() {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: NoSolutionReason::Unbounded,
            });
        }
        // Stuck: no progress even with a fresh basis (an exact Newton step), or out of budget.
        let stuck = (fresh && rel > 0.5 * prev) || steps >= params.max_refinements;
        if rel <= 0.1 * params.tolerance || (stuck && rel <= params.tolerance) {
            return Ok((rel, steps));
        }
        let not_converged = RiccatiError::NotConverged {
            iterations: steps_before + steps,
            residual: rel,
        };
        if stuck {
            // Not accurate enough, but close to a solution: if that one is not positive
            // definite (just below rho_min) say so, since no accuracy would make it acceptable.
            if rel <= 1e-6 && !is_positive_definite(x, params.definiteness_tolerance) {
                return Err(RiccatiError::NoStabilizingSolution {
                    reason: NoSolutionReason::NotPositiveDefinite {
                        min_eigenvalue: symmetric_eigenvalues(x)[0],
                    },
                });
            }
            return Err(not_converged);
        }
        fresh = !have_basis || rel > refresh * prev;
        if fresh {
            t = a - s * *x;
            z = SMatrix::identity();
            real_schur(t.as_mut_slice(), Some(z.as_mut_slice()), N).map_err(|_| not_converged)?;
            have_basis = true;
        }
        prev = rel;
        correction_step(&z, &t, &r, x).map_err(|_| not_converged)?;
        steps += 1;
    }
}

fn solve_cold<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    params: &RiccatiParams,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> Result<RiccatiInfo, RiccatiError> {
    let mut gamma = match params.shift {
        Some(g) if g > 0.0 && g.is_finite() => g,
        Some(_) => {
            return Err(RiccatiError::InvalidArgument(
                "SDA shift must be positive and finite",
            ))
        }
        None if ws.valid => shift_from_eigenvalues(&ws.eig),
        None => shift_from_determinant(a, s, q),
    };
    let mut x = SMatrix::<f64, N, N>::zeros();
    let mut sda_steps = 0;
    let mut outcome = Err(SdaFailure::Breakdown);
    // A breakdown (singular A - gI, W or I + GH) depends on the shift: try a few others.
    for attempt in 0..4 {
        outcome = sda(a, s, q, gamma, 1e-8, params.max_iterations, &mut x);
        match outcome {
            Ok(o) => {
                sda_steps += o.iterations;
                break;
            }
            Err(SdaFailure::Breakdown) => {
                gamma *= if attempt % 2 == 0 { 1.75 } else { 0.3 };
            }
            Err(_) => break,
        }
    }
    if let Err(failure) = outcome {
        return Err(diagnose(a, s, q, params, failure, params.max_iterations));
    }
    let (rel, steps) = match newton_refine(a, s, q, &mut x, params, sda_steps, 1e-2) {
        Err(RiccatiError::NoStabilizingSolution {
            reason: NoSolutionReason::Unbounded,
        }) => return Err(diagnose(a, s, q, params, SdaFailure::Diverged, sda_steps)),
        // SDA "converged" to something Newton cannot fix: name the cause if it is the axis.
        Err(e @ RiccatiError::NotConverged { .. }) => {
            return Err(
                match diagnose(a, s, q, params, SdaFailure::NotConverged, sda_steps) {
                    d @ RiccatiError::NoStabilizingSolution { .. } => d,
                    _ => e,
                },
            )
        }
        other => other?,
    };
    finalize(
        a,
        s,
        q,
        &x,
        rel,
        sda_steps + steps,
        false,
        false,
        params,
        ws,
        p,
    )
}

/// Turns an SDA failure into the most specific error.
fn diagnose<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    params: &RiccatiParams,
    failure: SdaFailure,
    iterations: usize,
) -> RiccatiError {
    let scale = 1.0f64.max(a.norm() + s.norm().max(q.norm()));
    match closest_to_imaginary_axis(a, s, q) {
        Some((re, im)) if re.abs() <= params.axis_tolerance.max(1e-12) * scale * 1e2 => {
            RiccatiError::NoStabilizingSolution {
                reason: NoSolutionReason::ImaginaryAxisEigenvalue { re, im },
            }
        }
        None => RiccatiError::NonFinite,
        Some(_) => match failure {
            SdaFailure::Diverged => RiccatiError::NoStabilizingSolution {
                reason: NoSolutionReason::Unbounded,
            },
            _ => RiccatiError::NotConverged {
                iterations,
                residual: f64::INFINITY,
            },
        },
    }
}

/// Checks stability and definiteness of `x` and commits it to `p` and the workspace.
#[allow(clippy::too_many_arguments)]
fn finalize<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    x: &SMatrix<f64, N, N>,
    residual: f64,
    iterations: usize,
    warm_started: bool,
    certify: bool,
    params: &RiccatiParams,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> Result<RiccatiInfo, RiccatiError> {
    let ac = a - s * x;
    let ac_norm = ac.norm();
    let margin = params.axis_tolerance * ac_norm.max(1.0);
    if certify && is_positive_definite(x, params.definiteness_tolerance) {
        // Lyapunov certificates, cheapest first: with P itself (works when Q + PSP > 0, e.g.
        // LQR-like S), else with the operator's X0 (`Ac0'X0 + X0 Ac0 = -I`, Ac0 ~ Ac).
        let mut c = lyapunov_decay(&ac, x, &mut ws.decay, margin);
        if c.is_none() && ws.lyap_ok {
            let x0 = ws.lyap;
            c = lyapunov_decay(&ac, &x0, &mut ws.lyap_decay, margin);
        }
        if let Some(c) = c {
            return Ok(commit(
                x,
                residual,
                iterations,
                warm_started,
                -0.5 * c,
                true,
                ws,
                p,
            ));
        }
    }
    let mut t = ac;
    let mut z = SMatrix::<f64, N, N>::identity();
    real_schur(t.as_mut_slice(), Some(z.as_mut_slice()), N).map_err(|_| {
        RiccatiError::NotConverged {
            iterations,
            residual,
        }
    })?;
    let mut abscissa = f64::NEG_INFINITY;
    let mut eig = [(0.0, 0.0); N];
    let mut k = 0;
    schur_eigenvalues(t.as_slice(), N, |re, im| {
        abscissa = abscissa.max(re);
        eig[k] = (re, im);
        k += 1;
    });
    if !(abscissa < -margin) {
        // Say "imaginary axis" when that is the cause (e.g. an undamped mode nobody controls).
        return Err(
            match diagnose(a, s, q, params, SdaFailure::NotConverged, iterations) {
                e @ RiccatiError::NoStabilizingSolution { .. } => e,
                _ => RiccatiError::NoStabilizingSolution {
                    reason: NoSolutionReason::NotStabilizing {
                        spectral_abscissa: abscissa,
                    },
                },
            },
        );
    }
    if !is_positive_definite(x, params.definiteness_tolerance) {
        return Err(RiccatiError::NoStabilizingSolution {
            reason: NoSolutionReason::NotPositiveDefinite {
                min_eigenvalue: symmetric_eigenvalues(x)[0],
            },
        });
    }
    ws.eig = eig;
    ws.z = z;
    ws.t = t;
    ws.basis_valid = true;
    // The certificate's best decay rate is <= -2 abscissa; start well inside it.
    if !warm_started || !(ws.decay > 0.0) {
        ws.decay = -0.5 * abscissa;
    }
    if !warm_started {
        // The closed loop may have moved far from the operator's: rebuild on the next warm.
        ws.op.invalidate();
    }
    Ok(commit(
        x,
        residual,
        iterations,
        warm_started,
        abscissa,
        false,
        ws,
        p,
    ))
}

/// A certified decay rate `c > 2 margin` with `Re eig(ac) < -c/2`, from the Lyapunov matrix
/// `x > 0` (positive definiteness of `x` is the caller's to check): if
/// `W = -(Ac'X + X Ac) - cX > 0`, every eigenvector `v` of `Ac` gives
/// `2 Re(l) v*Xv = -v*(W + cX)v < -c v*Xv`. `decay` is the previous solve's `c`; it adapts
/// (grow 20%, else shrink) and is updated on success.
fn lyapunov_decay<const N: usize>(
    ac: &SMatrix<f64, N, N>,
    x: &SMatrix<f64, N, N>,
    decay: &mut f64,
    margin: f64,
) -> Option<f64> {
    if !(*decay > 0.0) {
        return None;
    }
    let mut w = SMatrix::<f64, N, N>::zeros();
    ac.tr_mul_to(x, &mut w);
    let w = -(w + w.transpose());
    for c in [1.2, 0.9, 0.5, 0.1].map(|f| f * *decay) {
        // The relative pivot margin 1e-10 dwarfs the rounding of W (~1e-15 relative).
        if 0.5 * c > margin && is_positive_definite(&(w - x * c), 1e-10) {
            *decay = c;
            return Some(c);
        }
    }
    None
}

/// Stores an accepted solution in `p` and the workspace.
#[allow(clippy::too_many_arguments)]
fn commit<const N: usize>(
    x: &SMatrix<f64, N, N>,
    residual: f64,
    iterations: usize,
    warm_started: bool,
    spectral_abscissa: f64,
    abscissa_is_bound: bool,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> RiccatiInfo {
    *p = *x;
    ws.p = *x;
    ws.valid = true;
    RiccatiInfo {
        iterations,
        residual,
        spectral_abscissa,
        abscissa_is_bound,
        warm_started,
    }
}

/// `|mu(l, g)| = |(l + g) / (l - g)|` for `l = re + i im`.
fn cayley_modulus(re: f64, im: f64, g: f64) -> f64 {
    ((re + g).hypot(im) / (re - g).hypot(im)).abs()
}

/// Shift minimizing `max |mu|` over the closed-loop eigenvalues of a previous solution
/// (golden-section search on `log g`; the eigenvalues of nearby problems are close).
fn shift_from_eigenvalues<const N: usize>(eig: &[(f64, f64); N]) -> f64 {
    let worst = |g: f64| {
        eig.iter()
            .map(|&(re, im)| cayley_modulus(-re.abs(), im, g))
            .fold(0.0, f64::max)
    };
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for &(re, im) in eig {
        let m = re.hypot(im);
        lo = lo.min(m);
        hi = hi.max(m);
    }
    if !(lo > 0.0 && hi.is_finite()) {
        return 1.0;
    }
    let (mut x0, mut x1) = (lo.ln(), hi.ln());
    let phi = 0.618_033_988_749_895;
    for _ in 0..30 {
        let m0 = x1 - phi * (x1 - x0);
        let m1 = x0 + phi * (x1 - x0);
        if worst(m0.exp()) <= worst(m1.exp()) {
            x1 = m1;
        } else {
            x0 = m0;
        }
    }
    (0.5 * (x0 + x1)).exp()
}

/// `|det Ham|^(1/2N)`: the geometric mean of the Hamiltonian eigenvalue moduli, by an LU of
/// the `2N x 2N` Hamiltonian on the stack. Falls back to a norm-based guess if singular.
fn shift_from_determinant<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
) -> f64 {
    let mut buf = [[[[0.0f64; N]; 2]; N]; 2];
    let h = buf.as_flattened_mut().as_flattened_mut().as_flattened_mut();
    super::hamiltonian::assemble_hamiltonian(a, s, q, h);
    let n = 2 * N;
    let fallback = 1.0f64.max((a.norm_squared() + s.norm() * q.norm()).sqrt() / (N as f64).sqrt());
    let mut log_det = 0.0;
    for k in 0..n {
        let mut piv = k;
        for i in k + 1..n {
            if h[i + k * n].abs() > h[piv + k * n].abs() {
                piv = i;
            }
        }
        let d = h[piv + k * n];
        if !(d.abs() > 0.0) || !d.is_finite() {
            return fallback;
        }
        if piv != k {
            for j in k..n {
                h.swap(k + j * n, piv + j * n);
            }
        }
        log_det += d.abs().ln();
        for i in k + 1..n {
            let f = h[i + k * n] / d;
            if f != 0.0 {
                for j in k + 1..n {
                    h[i + j * n] -= f * h[k + j * n];
                }
            }
        }
    }
    let g = (log_det / n as f64).exp();
    if g.is_finite() && g > 0.0 {
        g
    } else {
        fallback
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix2x1};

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
        let mut p = nalgebra::Matrix1::zeros();
        let info = solve_care(
            &nalgebra::Matrix1::new(a),
            &nalgebra::Matrix1::new(s),
            &nalgebra::Matrix1::new(q),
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
            &nalgebra::Matrix1::new(a),
            &nalgebra::Matrix1::new(-s),
            &nalgebra::Matrix1::new(q),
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
    }

    #[test]
    fn errors_display_their_cause() {
        let e = RiccatiError::NoStabilizingSolution {
            reason: NoSolutionReason::NotPositiveDefinite {
                min_eigenvalue: -3.0,
            },
        };
        assert!(e.to_string().contains("rho_min"));
        assert!(RiccatiError::NonFinite.to_string().contains("NaN"));
        let d = RiccatiParams::default();
        assert!(d.warm_start && d.tolerance <= 1e-12 && d.max_iterations > 10);
    }
}
