//! The solver's state between calls: the last accepted solution and what the warm path
//! ([`warm`](super::warm)) keeps to start from it.
//!
//! Everything is inline fixed-size data except the explicit Lyapunov operator
//! ([`LyapunovInverse`], `m^2` entries, `m = N(N+1)/2`), which lives on the heap with the
//! `alloc` feature, allocated once in [`RiccatiWorkspace::new`] and never per solve. Without
//! `alloc` (or with [`RiccatiWorkspace::without_operator`]) the warm path uses chord steps in
//! the stored Schur basis and Newton steps instead.

#[cfg(feature = "alloc")]
use crate::linalg::lyapunov_operator::LyapunovInverse;
use nalgebra::SMatrix;

/// Warm solves an operator serves before a failed chord iteration may discard it (doubled,
/// up to [`OP_MAX_PATIENCE`], each time a fresh operator contracts poorly).
#[cfg(feature = "alloc")]
pub(super) const OP_MIN_AGE: usize = 8;
#[cfg(feature = "alloc")]
pub(super) const OP_MAX_PATIENCE: usize = 512;

/// The real Schur form `Ac = Z T Z'` of the closed loop of the last exact acceptance (one
/// whose stability came from the Schur form, not from a certificate), and its eigenvalues.
#[derive(Clone, Debug)]
pub(super) struct SchurBasis<const N: usize> {
    pub(super) z: SMatrix<f64, N, N>,
    pub(super) t: SMatrix<f64, N, N>,
    /// Eigenvalues `(re, im)` of `t` (for the SDA shift of a later cold solve).
    pub(super) eig: [(f64, f64); N],
}

/// How the next warm solve starts.
#[cfg(feature = "alloc")]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum WarmStart {
    /// Chord steps with the explicit operator (built first if there is none).
    Operator,
    /// The operator missed last time (a jump it could not follow, typical close to
    /// `rho_min`): chord steps in the stored [`SchurBasis`] first, until a solve contracts
    /// fast again.
    SchurBasis,
}

/// `X0 > 0` with `Ac0'X0 + X0 Ac0 = -I` for the operator's `Ac0`: a Lyapunov matrix that
/// certifies the stability of nearby closed loops, and its last certified decay rate.
#[cfg(feature = "alloc")]
#[derive(Clone, Debug)]
pub(super) struct OperatorCertificate<const N: usize> {
    pub(super) x0: SMatrix<f64, N, N>,
    pub(super) decay: f64,
}

/// Whether the explicit operator is in service.
#[cfg(feature = "alloc")]
#[derive(Clone, Debug)]
pub(super) enum OperatorState<const N: usize> {
    /// None built yet, or discarded: the next warm solve in [`WarmStart::Operator`] builds one
    /// from its predicted closed loop.
    Stale,
    /// Built and serving.
    Serving {
        /// Warm solves since it was built (including the building one).
        age: usize,
        /// Its Lyapunov certificate, if `X0 > 0`.
        certificate: Option<OperatorCertificate<N>>,
    },
}

/// The explicit inverse Lyapunov operator of a recent closed loop (the chord steps'
/// "Jacobian") and the policy state that decides when to rebuild it.
#[cfg(feature = "alloc")]
#[derive(Clone, Debug)]
pub(super) struct ChordOperator<const N: usize> {
    pub(super) inverse: LyapunovInverse<N>,
    pub(super) state: OperatorState<N>,
    /// How the next warm solve starts.
    pub(super) start: WarmStart,
    /// Worst chord contraction seen in the solve that built the serving operator.
    pub(super) build_rate: f64,
    /// How many warm solves an operator must serve before a miss discards it.
    pub(super) patience: usize,
}

#[cfg(feature = "alloc")]
impl<const N: usize> ChordOperator<N> {
    fn new() -> Self {
        Self {
            inverse: LyapunovInverse::new(),
            state: OperatorState::Stale,
            start: WarmStart::Operator,
            build_rate: 0.0,
            patience: OP_MIN_AGE,
        }
    }

    /// Takes the operator out of service (the next warm solve rebuilds it).
    pub(super) fn discard(&mut self) {
        self.inverse.invalidate();
        self.state = OperatorState::Stale;
    }
}

/// Mutable state of the solver: the last accepted solution and what warm starts from it need
/// (the Schur basis of the last exact acceptance, the explicit chord operator and when to
/// rebuild it). Fixed-size inline data except the operator's `m^2` entries, `m = N(N+1)/2`,
/// which are on the heap (`alloc` feature), allocated once by [`new`](Self::new); `Clone`
/// copies everything.
#[derive(Clone, Debug)]
pub struct RiccatiWorkspace<const N: usize> {
    /// The last accepted solution.
    pub(super) solution: Option<SMatrix<f64, N, N>>,
    /// Present whenever `solution` is (the first acceptance is always exact).
    pub(super) basis: Option<SchurBasis<N>>,
    /// Last certified Lyapunov decay rate `c` of the certificate with `X = P`.
    pub(super) decay: f64,
    /// `None`: warm solves never build the explicit operator.
    #[cfg(feature = "alloc")]
    pub(super) chord: Option<ChordOperator<N>>,
}

impl<const N: usize> RiccatiWorkspace<N> {
    /// An empty workspace (the first solve is cold). With the `alloc` feature this allocates
    /// the explicit Lyapunov operator's `m^2` entries, once.
    pub fn new() -> Self {
        Self {
            #[cfg(feature = "alloc")]
            chord: Some(ChordOperator::new()),
            ..Self::without_operator()
        }
    }

    /// An empty workspace whose warm solves use chord steps in the stored Schur basis and
    /// Newton steps, never the explicit operator; it does not allocate. What
    /// [`rho_min`](crate::linalg::rho_min)'s cold feasibility tests use, and what
    /// [`new`](Self::new) is without the `alloc` feature.
    pub fn without_operator() -> Self {
        Self {
            solution: None,
            basis: None,
            decay: 0.0,
            #[cfg(feature = "alloc")]
            chord: None,
        }
    }

    /// Forgets the stored solution, so the next solve is cold.
    pub fn reset(&mut self) {
        self.solution = None;
        self.basis = None;
        #[cfg(feature = "alloc")]
        if let Some(op) = &mut self.chord {
            op.start = WarmStart::Operator;
        }
        self.discard_operator();
    }

    /// The last accepted solution, if any.
    pub fn last_solution(&self) -> Option<&SMatrix<f64, N, N>> {
        self.solution.as_ref()
    }

    /// Takes the chord operator (if any) out of service.
    pub(super) fn discard_operator(&mut self) {
        #[cfg(feature = "alloc")]
        if let Some(op) = &mut self.chord {
            op.discard();
        }
    }

    /// The serving operator's Lyapunov certificate, if any.
    #[cfg(feature = "alloc")]
    pub(super) fn operator_certificate(&mut self) -> Option<&mut OperatorCertificate<N>> {
        if let Some(ChordOperator {
            state:
                OperatorState::Serving {
                    certificate: Some(c),
                    ..
                },
            ..
        }) = &mut self.chord
        {
            return Some(c);
        }
        None
    }
}

impl<const N: usize> Default for RiccatiWorkspace<N> {
    fn default() -> Self {
        Self::new()
    }
}
