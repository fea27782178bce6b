//! The cold path: SDA doubling ([`sda`]) from scratch with an automatic Cayley shift, then,
//! if the residual is not yet below the tolerance, Newton (Kleinman) steps: Bartels-Stewart on
//! the real Schur form of `A - SP`, recomputed only when a step contracts by less than 1e-2
//! (otherwise the previous form serves as a chord).

use super::accept::{diagnose, finalize, Candidate};
use super::error::{NoSolutionReason, RiccatiError};
use super::info::RiccatiInfo;
use super::params::RiccatiParams;
use super::shift::{shift_from_determinant, shift_from_eigenvalues};
use super::workspace::RiccatiWorkspace;
use crate::linalg::cholesky::is_positive_definite;
use crate::linalg::newton::{care_residual, correction_step};
use crate::linalg::schur::real_schur;
use crate::linalg::sda::{sda, SdaFailure};
use crate::linalg::symmetric::symmetric_eigenvalues;
use nalgebra::SMatrix;

/// Cold solve (`params` validated by the caller).
pub(super) fn solve_cold<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    params: &RiccatiParams,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> Result<RiccatiInfo, RiccatiError> {
    let mut gamma = match (params.shift, &ws.solution, &ws.basis) {
        (Some(g), _, _) => g,
        (None, Some(_), Some(basis)) => shift_from_eigenvalues(&basis.eig),
        (None, _, _) => shift_from_determinant(a, s, q),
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
    let candidate = Candidate {
        residual: rel,
        iterations: sda_steps + steps,
        warm_started: false,
        certify: false,
    };
    finalize(a, s, q, &x, candidate, params, ws, p)
}

/// Newton (Kleinman) steps from `x`: the Schur form of `A - SX` is recomputed only when the
/// residual contracts by less than `refresh` per step (otherwise the previous one serves as a
/// chord), until the relative residual is below a tenth of the tolerance or stagnates below
/// the tolerance. Returns the final relative residual and the number of steps.
pub(super) fn newton_refine<const N: usize>(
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
