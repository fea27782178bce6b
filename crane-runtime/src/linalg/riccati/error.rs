//! Typed failures of [`solve_care`](super::solve_care) and [`rho_min`](crate::linalg::rho_min).

use core::fmt;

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

/// Typed failure of [`solve_care`](super::solve_care) and
/// [`rho_min`](crate::linalg::rho_min).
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
    /// A solver setting is out of range ([`RiccatiParams::validate`](super::RiccatiParams::validate),
    /// [`RhoMinParams::validate`](crate::linalg::RhoMinParams::validate)); nothing was solved.
    InvalidParams {
        /// Which setting, and what it must be.
        what: &'static str,
    },
}

impl fmt::Display for NoSolutionReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ImaginaryAxisEigenvalue { re, im } => write!(
                f,
                "the Hamiltonian has the eigenvalue {re:e} {sign} {abs:e}i on the imaginary axis",
                sign = if *im < 0.0 { '-' } else { '+' },
                abs = im.abs(),
            ),
            Self::NotPositiveDefinite { min_eigenvalue } => write!(
                f,
                "the stabilizing solution is not positive definite (its smallest eigenvalue is {min_eigenvalue:e}), so rho is below rho_min"
            ),
            Self::NotStabilizing { spectral_abscissa } => write!(
                f,
                "the computed solution does not stabilize A - SP (its spectral abscissa is {spectral_abscissa:e})"
            ),
            Self::Unbounded => f.write_str(
                "the solution is unbounded (the stable invariant subspace is not a graph)",
            ),
        }
    }
}

impl fmt::Display for RiccatiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoStabilizingSolution { reason } => {
                write!(f, "The Riccati equation has no stabilizing positive definite solution: {reason}.")
            }
            Self::NotConverged { iterations, residual } => write!(
                f,
                "The Riccati solver did not converge in {iterations} iterations (relative residual {residual:e})."
            ),
            Self::NonFinite => f.write_str("The Riccati input contains NaN or infinity."),
            Self::InvalidArgument(what) => write!(f, "Invalid Riccati argument: {what}."),
            Self::InvalidParams { what } => write!(f, "Invalid Riccati solver settings: {what}."),
        }
    }
}

impl core::error::Error for RiccatiError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_display_their_cause_as_sentences() {
        let cases = [
            RiccatiError::NoStabilizingSolution {
                reason: NoSolutionReason::NotPositiveDefinite {
                    min_eigenvalue: -3.0,
                },
            },
            RiccatiError::NoStabilizingSolution {
                reason: NoSolutionReason::ImaginaryAxisEigenvalue { re: 0.0, im: -1.0 },
            },
            RiccatiError::NoStabilizingSolution {
                reason: NoSolutionReason::NotStabilizing {
                    spectral_abscissa: 0.5,
                },
            },
            RiccatiError::NoStabilizingSolution {
                reason: NoSolutionReason::Unbounded,
            },
            RiccatiError::NotConverged {
                iterations: 7,
                residual: 1e-3,
            },
            RiccatiError::NonFinite,
            RiccatiError::InvalidArgument("r must be positive and finite"),
            RiccatiError::InvalidParams {
                what: "tolerance must be a number in (0, 1)",
            },
        ];
        for e in cases {
            let m = e.to_string();
            assert!(
                m.starts_with(|c: char| c.is_ascii_uppercase()) && m.ends_with('.'),
                "{m}"
            );
            // Never a Debug dump of the value.
            assert!(!m.contains('{') && !m.contains("InvalidParams"), "{m}");
        }
        assert!(cases[0].to_string().contains("rho_min"));
        assert!(cases[1].to_string().contains("0e0 - 1e0i"));
        assert!(RiccatiError::NonFinite.to_string().contains("NaN"));
        assert!(cases[7].to_string().contains("tolerance"));
    }
}
