//! The warm path: from the workspace's previous solution, chord steps `P += L0^-1(-F(P))`
//! with the Lyapunov operator `L0(Y) = Ac0'Y + Y Ac0` of an earlier closed loop `Ac0`, linear
//! convergence at a rate ~ `||Ac - Ac0|| / sep(Ac0', -Ac0)`.
//!
//! With the explicit operator ([`LyapunovInverse`](crate::linalg::LyapunovInverse), `alloc`
//! feature) the state machine of [`RiccatiWorkspace`] is:
//! - [`OperatorState::Stale`]: the next warm solve builds the operator from the predicted
//!   closed loop `A - S P_prev` (and its certificate `X0`, `Ac0'X0 + X0 Ac0 = -I`), then
//!   serves;
//! - [`OperatorState::Serving`]: chord steps with it; it is discarded (back to stale) when the
//!   contraction per step grows past [`STALE_RATE`] and 3x the rate seen when it was built, or
//!   when a step contracts by less than 0.25 after it has served its `patience` (doubled, up
//!   to [`OP_MAX_PATIENCE`], each time a fresh operator contracts poorly);
//! - a step that contracts by less than 0.25 (a jump the operator cannot follow, typical close
//!   to `rho_min`) continues with chord steps in a fresh real Schur basis, then Newton steps,
//!   and switches to [`WarmStart::SchurBasis`]: later warm solves first try chord steps in the
//!   Schur basis of the last exact acceptance, until one contracts fast again (by at most
//!   [`STALE_RATE`] per step: back to the operator as it is; by at most [`RETURN_RATE`]: back to
//!   a rebuilt one, since the data have moved on from where it was built). While that basis
//!   contracts by at most [`BASIS_REFRESH_RATE`] per step such a solve is certified by a
//!   Lyapunov matrix and the basis is kept; beyond, the exact acceptance's Schur form
//!   refreshes it.
//!
//! Without the operator (no `alloc`, or [`RiccatiWorkspace::without_operator`]) every warm
//! solve takes that Schur-basis path. If all fails, [`solve_care`](super::solve_care) solves
//! cold.

#[cfg(feature = "alloc")]
use super::accept::finalize_with_sx;
use super::accept::{finalize, Candidate};
use super::cold::newton_refine;
use super::error::RiccatiError;
use super::info::RiccatiInfo;
use super::params::RiccatiParams;
use super::workspace::RiccatiWorkspace;
#[cfg(feature = "alloc")]
use super::workspace::{
    OperatorCertificate, OperatorState, WarmStart, OP_MAX_PATIENCE, OP_MIN_AGE,
};
#[cfg(feature = "alloc")]
use crate::linalg::cholesky::is_positive_definite;
use crate::linalg::kernels::symmetrize;
#[cfg(feature = "alloc")]
use crate::linalg::kernels::{mul, mul_to};
use crate::linalg::lyapunov::solve_quasi_triangular_lyapunov;
use crate::linalg::newton::care_residual;
#[cfg(feature = "alloc")]
use crate::linalg::newton::care_residual_with_sp;
use crate::linalg::schur::real_schur;
use nalgebra::SMatrix;

/// Chord contraction per step above which the next warm solve may rebuild the operator.
#[cfg(feature = "alloc")]
pub(super) const STALE_RATE: f64 = 5e-3;

/// Chord contraction per step in the stored Schur basis up to which the next warm solve
/// returns to the operator, rebuilt (below [`STALE_RATE`], the one it has).
#[cfg(feature = "alloc")]
const RETURN_RATE: f64 = 5e-2;

/// Chord contraction per step in the stored Schur basis up to which a warm solve keeps that
/// basis (certified by a Lyapunov matrix) rather than refreshing it by an exact acceptance.
#[cfg(feature = "alloc")]
const BASIS_REFRESH_RATE: f64 = 2e-2;

/// Without a stored solution there is nothing to warm-start from: "solve cold".
fn no_previous_solution() -> RiccatiError {
    RiccatiError::NotConverged {
        iterations: 0,
        residual: f64::INFINITY,
    }
}

/// Warm solve from `ws.solution` (`params` validated by the caller). An error means "solve
/// cold"; `p` and the stored solution are then untouched.
pub(super) fn solve_warm<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    params: &RiccatiParams,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> Result<RiccatiInfo, RiccatiError> {
    #[cfg(feature = "alloc")]
    if ws.chord.is_some() {
        return solve_with_operator(a, s, q, params, ws, p);
    }
    let Some(previous) = ws.solution else {
        return Err(no_previous_solution());
    };
    let mut x = previous;
    if let Some(basis) = &ws.basis {
        let (z, t) = (basis.z, basis.t);
        if let Some((rel, steps, _)) = chord_in_basis(a, s, q, &z, &t, &mut x, params) {
            let candidate = exact(rel, steps);
            return finalize(a, s, q, &x, candidate, params, ws, p);
        }
        x = previous;
    }
    fresh_basis(a, s, q, &mut x, 0, params, ws, p)
}

/// A warm candidate accepted through the Schur form.
fn exact(residual: f64, iterations: usize) -> Candidate {
    Candidate {
        residual,
        iterations,
        warm_started: true,
        certify: false,
    }
}

/// Chord steps with the explicit operator, see the [module docs](self).
#[cfg(feature = "alloc")]
#[allow(clippy::too_many_arguments)]
fn solve_with_operator<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    params: &RiccatiParams,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> Result<RiccatiInfo, RiccatiError> {
    // The previous solution, read from the workspace (where it stays until a new one is
    // committed) rather than passed by value.
    let mut x = match &ws.solution {
        Some(previous) => *previous,
        None => return Err(no_previous_solution()),
    };
    if let (Some(op), Some(basis)) = (&mut ws.chord, &ws.basis) {
        if op.start == WarmStart::SchurBasis {
            // The operator missed last time (close to rho_min): chord steps in the Schur basis
            // of the previous closed loop, which the last exact acceptance computed anyway.
            let (z, t) = (basis.z, basis.t);
            if let Some((rel, steps, rate)) = chord_in_basis(a, s, q, &z, &t, &mut x, params) {
                // An easy problem again: back to the operator next time; to a fresh one if the
                // old basis contracted only moderately (the data have moved on from where the
                // operator was built, and a rebuild costs less than the Schur-basis steps).
                if !(rate > STALE_RATE) {
                    op.start = WarmStart::Operator;
                } else if !(rate > RETURN_RATE) {
                    op.start = WarmStart::Operator;
                    op.discard();
                }
                // While the stored basis still contracts fast it is kept, and a Lyapunov
                // certificate shows stability without the Schur form (which would refresh it).
                let candidate = Candidate {
                    certify: rate <= BASIS_REFRESH_RATE,
                    ..exact(rel, steps)
                };
                return finalize(a, s, q, &x, candidate, params, ws, p);
            }
            if let Some(previous) = &ws.solution {
                x = *previous;
            }
        }
    }
    let Some(op) = ws.chord.as_mut() else {
        return fresh_basis(a, s, q, &mut x, 0, params, ws, p);
    };
    // A freshly built operator comes with a fresh certificate `X0` for this very closed loop
    // (up to the prediction), so its solve is certified like the others.
    let built_here = matches!(op.state, OperatorState::Stale);
    if built_here {
        // First-order prediction of the new closed loop: new data, previous P.
        op.inverse
            .build(&(a - mul(s, &x)))
            .map_err(|_| RiccatiError::NotConverged {
                iterations: 0,
                residual: f64::INFINITY,
            })?;
        let mut x0 = SMatrix::<f64, N, N>::zeros();
        op.inverse
            .apply(&-SMatrix::<f64, N, N>::identity(), &mut x0);
        // The best decay rate of X0 is about 1 / lambda_max(X0) >= 1 / trace(X0).
        let certificate = is_positive_definite(&x0, 1e-12).then(|| OperatorCertificate {
            decay: 1.0 / x0.trace(),
            x0,
        });
        op.state = OperatorState::Serving {
            age: 0,
            certificate,
        };
    }
    let age = match &mut op.state {
        OperatorState::Serving { age, .. } => {
            *age += 1;
            *age
        }
        OperatorState::Stale => 0,
    };
    let mut sx = SMatrix::<f64, N, N>::zeros();
    let ChordRun {
        converged,
        residual: rel,
        steps,
        worst_rate,
    } = operator_chord(a, s, q, params, &op.inverse, &mut x, &mut sx)?;
    if !converged {
        // A jump the operator cannot follow: exact Newton steps (fresh Schur forms) from this
        // guess. The operator is rebuilt only once it has served a while: if the data keep
        // jumping (alternating operating points), a new one would not do better.
        op.start = WarmStart::SchurBasis;
        if built_here {
            op.build_rate = 1.0;
            op.patience = (2 * op.patience).min(OP_MAX_PATIENCE);
        } else if age >= op.patience {
            op.discard();
        }
        return fresh_basis(a, s, q, &mut x, steps, params, ws, p);
    }
    let candidate = Candidate {
        residual: rel,
        iterations: steps,
        warm_started: true,
        certify: true,
    };
    let info = finalize_with_sx(a, s, q, &x, &sx, candidate, params, ws, p)?;
    // A slowly contracting operator costs more chord steps than a rebuild at the next solve,
    // unless a fresh one contracted no better (the data jump, not the drift, sets the rate).
    if let Some(op) = ws.chord.as_mut() {
        if built_here {
            op.build_rate = worst_rate;
            // A fresh operator that contracts poorly (close to rho_min, where P reacts
            // strongly to the data) is not worth rebuilding often: back off.
            op.patience = if worst_rate > 0.05 {
                (2 * op.patience).min(OP_MAX_PATIENCE)
            } else {
                OP_MIN_AGE
            };
        } else if worst_rate > STALE_RATE.max(3.0 * op.build_rate) {
            op.discard();
        }
    }
    Ok(info)
}

/// The outcome of [`operator_chord`].
#[cfg(feature = "alloc")]
struct ChordRun {
    /// Below a tenth of the tolerance, or stagnating below the tolerance.
    converged: bool,
    /// The relative residual of the last iterate.
    residual: f64,
    /// Chord steps taken.
    steps: usize,
    /// The worst contraction per step seen above the tolerance.
    worst_rate: f64,
}

/// Chord steps `x += L0^-1(-F(x))` with the explicit operator until the residual is below a
/// tenth of the tolerance, contracts by less than 0.25 per step, or the budget is spent;
/// `sx` is left holding `S X` of the last iterate (its residual's, and once accepted its
/// closed loop's).
#[cfg(feature = "alloc")]
fn operator_chord<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    params: &RiccatiParams,
    inverse: &crate::linalg::LyapunovInverse<N>,
    x: &mut SMatrix<f64, N, N>,
    sx: &mut SMatrix<f64, N, N>,
) -> Result<ChordRun, RiccatiError> {
    let mut r = SMatrix::<f64, N, N>::zeros();
    let mut y = SMatrix::<f64, N, N>::zeros();
    let mut prev = f64::INFINITY;
    let mut steps = 0;
    let mut worst_rate = 0.0f64;
    let q_norm = crate::linalg::kernels::norm(q);
    // `x` stays exactly symmetric (the stored solution is, and every correction is), as the
    // residual of the chord steps requires.
    let (converged, residual) = loop {
        mul_to(s, x, sx);
        let rel = care_residual_with_sp(a, q, x, sx, q_norm, &mut r);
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
        // x += L0^-1(-F) as x -= L0^-1(F): the operator is linear and negation exact, so the
        // same bits without negating F.
        inverse.apply_overwriting(&mut r, &mut y);
        for (v, d) in x.as_mut_slice().iter_mut().zip(y.as_slice()) {
            *v -= d;
        }
        steps += 1;
    };
    Ok(ChordRun {
        converged,
        residual,
        steps,
        worst_rate,
    })
}

/// From `x`: chord steps in a fresh Schur basis of `A - SX`, else Newton steps; `steps`
/// already taken are counted in the result.
#[allow(clippy::too_many_arguments)]
fn fresh_basis<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    x: &mut SMatrix<f64, N, N>,
    steps: usize,
    params: &RiccatiParams,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> Result<RiccatiInfo, RiccatiError> {
    if let Some((rel, more)) = schur_chord(a, s, q, x, params) {
        return finalize(a, s, q, x, exact(rel, steps + more), params, ws, p);
    }
    let (rel, more) = newton_refine(a, s, q, x, params, steps, 1e-2)?;
    finalize(a, s, q, x, exact(rel, steps + more), params, ws, p)
}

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
