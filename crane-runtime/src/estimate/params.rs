//! Settings of the H-infinity Kalman filter (its own, separate from the controller's Q, r).

use nalgebra::{SMatrix, SVector};

/// Parameters of [`super::HinfKalmanFilter`] (paper Section 5.2, Simon ch. 11).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HinfFilterParams<const NX: usize, const NY: usize> {
    /// Process noise covariance `Q_f` added in the time update.
    pub q_f: SMatrix<f64, NX, NX>,
    /// Measurement noise covariance `R` (positive definite).
    pub r: SMatrix<f64, NY, NY>,
    /// Weight `W` of the estimation error in the H-infinity cost (symmetric, usually `I`).
    pub w: SMatrix<f64, NX, NX>,
    /// Performance bound `theta >= 0`; `0` gives the ordinary Kalman filter.
    pub theta: f64,
    /// Initial covariance `P^-(0)` (positive definite).
    pub p0: SMatrix<f64, NX, NX>,
    /// Required margin `mu` in [0, 1) of the existence condition: `theta` is backed off until
    /// `P^-^-1 - theta W + C'R^-1 C >= mu (P^-^-1 + C'R^-1 C)` (positive definite difference),
    /// which bounds the posterior covariance by `1/mu` times the Kalman one. `mu = 0` is the
    /// bare condition of the paper, under which a `theta` just inside the bound gives a nearly
    /// singular matrix, a huge covariance and a diverging estimate.
    pub existence_margin: f64,
    /// Factor in (0, 1) by which `theta` is reduced when the existence condition fails.
    pub theta_backoff: f64,
    /// Reductions tried before falling back to `theta = 0` for the step.
    pub max_backoffs: usize,
    /// RK4 sub-steps used to propagate the estimate over one period.
    pub substeps: usize,
    /// Innovation monitoring: `None` off; see [`InnovationGate`].
    pub innovation_gate: Option<InnovationGate>,
}

/// Sensor-fault detection by the normalized innovation of each measured output,
/// `nu_i^2 / S_ii` with `S = C P^- C' + R`: about 1 for a healthy sensor (chi-square with one
/// degree of freedom). A measurement whose normalized innovation exceeds `threshold` is not
/// used for that update (a spike is rejected); the same output exceeding it for `periods`
/// consecutive updates is a sensor fault, reported as [`super::FilterError::SensorFault`]
/// (a stuck or dead sensor while the crane moves, a disconnected sensor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InnovationGate {
    /// Threshold on `nu_i^2 / S_ii` (25 is a 5-sigma innovation).
    pub threshold: f64,
    /// Consecutive rejected updates of one output that make a fault.
    pub periods: usize,
}

impl Default for InnovationGate {
    /// A 6-sigma gate (`threshold = 36`), a fault after 25 consecutive rejections (0.25 s at
    /// `Ts = 0.01 s`).
    fn default() -> Self {
        InnovationGate {
            threshold: 36.0,
            periods: 25,
        }
    }
}

impl<const NX: usize, const NY: usize> Default for HinfFilterParams<NX, NY> {
    /// Unit-scale defaults: `Q_f = 1e-6 I`, `R = 1e-6 I` (1 mrad / 1 mm sensors), `W = I`,
    /// `theta = 1e-2`, `P0 = 1e-2 I`, existence margin 0.1, back-off by halves up to 30 times,
    /// 4 RK4 sub-steps.
    fn default() -> Self {
        HinfFilterParams {
            q_f: SMatrix::identity() * 1e-6,
            r: SMatrix::identity() * 1e-6,
            w: SMatrix::identity(),
            theta: 1e-2,
            p0: SMatrix::identity() * 1e-2,
            existence_margin: 0.1,
            theta_backoff: 0.5,
            max_backoffs: 30,
            substeps: 4,
            innovation_gate: None,
        }
    }
}

impl<const NX: usize, const NY: usize> HinfFilterParams<NX, NY> {
    /// Diagonal `Q_f` and `P0`, `R = diag(sigma^2)` from the sensors' noise, and the settings
    /// every tuned study uses: `theta = 10`, `W = I`, existence margin 0.1, `theta` halved up to
    /// 30 times when the existence condition fails, one RK4 step per period.
    pub fn diagonal(q_f: [f64; NX], sigma: [f64; NY], p0: [f64; NX]) -> Self {
        HinfFilterParams {
            q_f: SMatrix::from_diagonal(&SVector::from(q_f)),
            r: SMatrix::from_diagonal(&SVector::from(sigma.map(|s| s * s))),
            w: SMatrix::identity(),
            theta: 10.0,
            p0: SMatrix::from_diagonal(&SVector::from(p0)),
            existence_margin: 0.1,
            theta_backoff: 0.5,
            max_backoffs: 30,
            substeps: 1,
            innovation_gate: None,
        }
    }
}
