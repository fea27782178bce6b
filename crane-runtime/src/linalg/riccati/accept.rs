//! Acceptance of a candidate solution `X`: `P > 0` (Cholesky) and `Ac = A - SX` stable, which
//! also certifies that the Hamiltonian has no imaginary-axis eigenvalue (its eigenvalues are
//! `+-eig(Ac)`), then the commit to the caller's `p` and the workspace.
//!
//! Stability is shown either exactly, by the spectral abscissa of the real Schur form of `Ac`
//! (cold solves, warm solves in a Schur basis, Newton-refined ones), or by a
//! Lyapunov certificate: `X > 0` and `W = -(Ac'X + X Ac) - cX > 0` give, for every
//! eigenvector `v` of `Ac`, `2 Re(l) v*Xv = -v*(W + cX)v < -c v*Xv`, so `Re eig(Ac) < -c/2`.
//! Failures are diagnosed into the most specific [`RiccatiError`].

use super::error::{NoSolutionReason, RiccatiError};
use super::info::RiccatiInfo;
use super::params::RiccatiParams;
use super::workspace::{RiccatiWorkspace, SchurBasis};
use crate::linalg::cholesky::is_positive_definite;
use crate::linalg::hamiltonian::closest_to_imaginary_axis;
use crate::linalg::kernels::{mul, norm, sub_scaled};
use crate::linalg::schur::{real_schur, schur_eigenvalues};
use crate::linalg::sda::SdaFailure;
use crate::linalg::symmetric::symmetric_eigenvalues;
use nalgebra::SMatrix;

/// How a candidate was reached, for the acceptance test.
#[derive(Clone, Copy, Debug)]
pub(super) struct Candidate {
    /// Its relative residual.
    pub(super) residual: f64,
    /// Steps of the path that produced it.
    pub(super) iterations: usize,
    /// Produced by the warm path.
    pub(super) warm_started: bool,
    /// Try a Lyapunov certificate before the Schur form (warm chord steps with an operator
    /// already in service).
    pub(super) certify: bool,
}

/// Turns an SDA failure into the most specific error.
pub(super) fn diagnose<const N: usize>(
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
pub(super) fn finalize<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    x: &SMatrix<f64, N, N>,
    candidate: Candidate,
    params: &RiccatiParams,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> Result<RiccatiInfo, RiccatiError> {
    finalize_with_sx(a, s, q, x, &mul(s, x), candidate, params, ws, p)
}

/// [`finalize`] given `sx = S X` (as the residual of `x` computed it).
#[allow(clippy::too_many_arguments)]
pub(super) fn finalize_with_sx<const N: usize>(
    a: &SMatrix<f64, N, N>,
    s: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    x: &SMatrix<f64, N, N>,
    sx: &SMatrix<f64, N, N>,
    candidate: Candidate,
    params: &RiccatiParams,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> Result<RiccatiInfo, RiccatiError> {
    let Candidate {
        residual,
        iterations,
        warm_started,
        certify,
    } = candidate;
    let ac = sub_scaled(a, sx, 1.0);
    let ac_norm = norm(&ac);
    let margin = params.axis_tolerance * ac_norm.max(1.0);
    if certify && is_positive_definite(x, params.definiteness_tolerance) {
        // Lyapunov certificates, cheapest first: with P itself (works when Q + PSP > 0, e.g.
        // LQR-like S), else with the operator's X0 (`Ac0'X0 + X0 Ac0 = -I`, Ac0 ~ Ac).
        #[allow(unused_mut)]
        let mut c = lyapunov_decay(&ac, x, &mut ws.decay, margin);
        #[cfg(feature = "alloc")]
        if c.is_none() {
            if let Some(cert) = ws.operator_certificate() {
                c = lyapunov_decay(&ac, &cert.x0, &mut cert.decay, margin);
            }
        }
        if let Some(c) = c {
            return Ok(commit(x, candidate, -0.5 * c, true, ws, p));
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
    ws.basis = Some(SchurBasis { z, t, eig });
    // The certificate's best decay rate is <= -2 abscissa; start well inside it.
    if !warm_started || !(ws.decay > 0.0) {
        ws.decay = -0.5 * abscissa;
    }
    if !warm_started {
        // The closed loop may have moved far from the operator's: rebuild on the next warm.
        ws.discard_operator();
    }
    Ok(commit(x, candidate, abscissa, false, ws, p))
}

/// A certified decay rate `c > 2 margin` with `Re eig(ac) < -c/2`, from the Lyapunov matrix
/// `x > 0` (positive definiteness of `x` is the caller's to check; see the
/// [module docs](self)). `decay` is the previous solve's `c`; it adapts (grow 20%, else
/// shrink) and is updated on success.
fn lyapunov_decay<const N: usize>(
    ac: &SMatrix<f64, N, N>,
    x: &SMatrix<f64, N, N>,
    decay: &mut f64,
    margin: f64,
) -> Option<f64> {
    if !(*decay > 0.0) {
        return None;
    }
    // W = -(Ac'X + X Ac) from X Ac alone (X is symmetric, so Ac'X = (X Ac)').
    let xa = mul(x, ac);
    let w = negated_symmetric_sum(&xa);
    for c in [1.2, 0.9, 0.5, 0.1].map(|f| f * *decay) {
        // The relative pivot margin 1e-10 dwarfs the rounding of W (~1e-15 relative).
        if 0.5 * c > margin && is_positive_definite(&sub_scaled(&w, x, c), 1e-10) {
            *decay = c;
            return Some(c);
        }
    }
    None
}

/// `-(M + M')`, exactly symmetric (`-(m_ji + m_ij)` in both places).
fn negated_symmetric_sum<const N: usize>(m: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    let mut w = SMatrix::<f64, N, N>::zeros();
    #[cfg(target_arch = "x86_64")]
    if N.is_multiple_of(4) && crate::linalg::kernels::simd_in_use() {
        // SAFETY: AVX2 and FMA are present; both matrices are `N x N`.
        unsafe {
            crate::linalg::kernels::x86::negated_symmetric_sum::<N>(m.as_slice(), w.as_mut_slice())
        };
        return w;
    }
    let (ms, ws) = (m.as_slice(), w.as_mut_slice());
    for j in 0..N {
        for i in 0..N {
            ws[i + j * N] = -(ms[j + i * N] + ms[i + j * N]);
        }
    }
    w
}

/// Stores an accepted solution in `p` and the workspace.
fn commit<const N: usize>(
    x: &SMatrix<f64, N, N>,
    candidate: Candidate,
    spectral_abscissa: f64,
    abscissa_is_bound: bool,
    ws: &mut RiccatiWorkspace<N>,
    p: &mut SMatrix<f64, N, N>,
) -> RiccatiInfo {
    *p = *x;
    ws.solution = Some(*x);
    RiccatiInfo {
        iterations: candidate.iterations,
        residual: candidate.residual,
        spectral_abscissa,
        abscissa_is_bound,
        warm_started: candidate.warm_started,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::test_uniform as uniform;

    fn both_ways<const N: usize>(seed: &mut u64) {
        let m = SMatrix::<f64, N, N>::from_fn(|_, _| uniform(seed));
        let w = negated_symmetric_sum(&m);
        // The definition, entry by entry.
        let expected = SMatrix::<f64, N, N>::from_fn(|i, j| -(m[(j, i)] + m[(i, j)]));
        crate::linalg::assert_same_bits(w.as_slice(), expected.as_slice());
    }

    #[test]
    fn the_negated_symmetric_sum_is_the_definition_bit_for_bit() {
        let mut seed = 29u64;
        for _ in 0..10 {
            both_ways::<3>(&mut seed);
            both_ways::<4>(&mut seed);
            both_ways::<8>(&mut seed);
            both_ways::<12>(&mut seed);
        }
    }
}
