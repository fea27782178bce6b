//! Estimation of a constant disturbance on the inputs, jointly with the state.
//!
//! The filter's model becomes `x' = f(x) + g(x) (u + d)`, `d' = w_d`: `d` is a random walk
//! (variance `q_d` added per period) that absorbs whatever acts like a slowly varying input
//! the model does not know: a load torque, friction, a payload heavier than modelled (its
//! gravity torque at rest). The controller subtracts the estimate from its input, so a constant
//! disturbance leaves no offset and the innovations stay zero-mean (the sensor-fault gate
//! does not mistake a load for a fault).
//!
//! The augmented covariance is kept in blocks, `P = [Pxx Pxd; Pdx Pdd]`. With the zero-order
//! hold of the linearization over one period, `Phi = exp(A Ts)` and `Gamma = int_0^Ts exp(A s)
//! ds B` ([`crate::linalg::expm_integral`]):
//!
//! ```text
//! time update:   Pxx <- Phi Pxx Phi' + Phi Pxd Gamma' + Gamma Pdx Phi' + Gamma Pdd Gamma' + Q_f
//!                Pxd <- Phi Pxd + Gamma Pdd,        Pdd <- Pdd + Q_d,      d <- d
//! measurement:   the H-infinity update of the augmented state with C_a = [C 0], W_a = diag(W, 0)
//! ```
//!
//! The measurement update of the augmented filter, `P_a+ = (P_a^-1 + E Lam E')^-1` with
//! `Lam = C'R^-1 C - theta W` and `E = [I; 0]`, splits by the push-through identity into the
//! state filter's own update `Pxx+ = (Pxx^-1 + Lam)^-1` (unchanged, with the same existence
//! condition: the Schur complement of the augmented information matrix is `Pxx^-1 + Lam`) and,
//! with `H = Pdx Pxx^-1`,
//!
//! ```text
//! d   <- d + H (x+ - x-),     Pdx <- H Pxx+,     Pdd <- Pdd - H Pxx+ Lam Pxd
//! ```

use nalgebra::{SMatrix, SVector};

/// Settings of the input-disturbance estimate (diagonal, per input).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputDisturbanceModel<const NU: usize> {
    /// Variance added to each `d_j` per period (the random walk's `Q_d`), `>= 0`.
    pub q_d: [f64; NU],
    /// Initial variance of each `d_j` (`> 0`); the estimate starts at zero.
    pub p0_d: [f64; NU],
}

impl<const NU: usize> InputDisturbanceModel<NU> {
    /// A random walk whose standard deviation grows by `rate_j` per square root of a second
    /// (`q_d = rate^2 Ts`), starting with standard deviation `initial_j`.
    pub fn from_rates(rate: [f64; NU], initial: [f64; NU], ts: f64) -> Self {
        InputDisturbanceModel {
            q_d: rate.map(|r| r * r * ts),
            p0_d: initial.map(|s| s * s),
        }
    }

    /// Whether every variance is finite, `q_d >= 0` and `p0_d > 0`.
    pub fn is_valid(&self) -> bool {
        self.q_d.iter().all(|q| q.is_finite() && *q >= 0.0)
            && self.p0_d.iter().all(|p| p.is_finite() && *p > 0.0)
    }
}

/// The disturbance estimate and its covariance blocks, kept by the filter between calls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisturbanceState<const NX: usize, const NU: usize> {
    /// The settings.
    pub model: InputDisturbanceModel<NU>,
    /// The estimate `d`.
    pub d: SVector<f64, NU>,
    /// Cross covariance `Pxd`.
    pub pxd: SMatrix<f64, NX, NU>,
    /// Covariance `Pdd`.
    pub pdd: SMatrix<f64, NU, NU>,
}

impl<const NX: usize, const NU: usize> DisturbanceState<NX, NU> {
    /// Zero estimate, uncorrelated with the state, `Pdd = diag(p0_d)`.
    pub fn new(model: InputDisturbanceModel<NU>) -> Self {
        DisturbanceState {
            model,
            d: SVector::zeros(),
            pxd: SMatrix::zeros(),
            pdd: SMatrix::from_diagonal(&SVector::from(model.p0_d)),
        }
    }
}
