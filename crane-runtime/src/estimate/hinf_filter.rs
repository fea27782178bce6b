//! The H-infinity Kalman filter of paper Section 5.2 (Simon, Optimal State Estimation, ch. 11),
//! as a measurement update and a time update on the nonlinear model.
//!
//! ```text
//! measurement update (eq. 120):
//!   D     = [I - theta W P^- + C' R^-1 C P^-]^-1
//!   K     = P^- D C' R^-1
//!   x_hat = x_hat^- + K (y - C x_hat^-)
//! time update (eq. 121, corrected):
//!   x_hat^-(k+1) = x_hat(k) propagated through x' = f(x) + g(x) u(k) over Ts (RK4)
//!   P^-(k+1)     = Phi P^- D Phi' + Q_f,   Phi = exp(A Ts),  A = d(f + g u)/dx at (x_hat(k), u(k))
//! ```
//!
//! The printed time update `A(k) x(k) + B(k) u(k)` is a slip: the filter propagates its
//! estimate, not the (unknown) true state, and dropping the affine part `f(x*) - A x*` of the
//! linearization would bias it; propagating through the nonlinear model avoids both.
//!
//! Phi is the exact zero-order-hold transition of the linearization, computed by
//! [`super::expm()`] (scaling and squaring, Pade).
//!
//! Existence: the filter is defined only while `M = P^-^-1 - theta W + C' R^-1 C` is positive
//! definite. Every update checks it with a Cholesky factorization, with a safety margin
//! (`M - mu (P^-^-1 + C' R^-1 C) > 0`, see [`HinfFilterParams::existence_margin`]), and halves
//! `theta` (by `theta_backoff`) until it holds, falling back to `theta = 0` (the ordinary Kalman filter,
//! for which `M` is always positive definite). Since `D = (M P^-)^-1`, the posterior
//! covariance is `P^- D = M^-1`, which this code forms from the same Cholesky factor: this
//! keeps P symmetric positive definite by construction.
//!
//! Optionally ([`HinfKalmanFilter::with_input_disturbance`]) the filter also estimates a
//! constant disturbance on the inputs; the blocks of the augmented covariance are updated as
//! derived in [`super::disturbance`].

use super::disturbance::{DisturbanceState, InputDisturbanceModel};
use super::interface::EstimateError;
use super::params::HinfFilterParams;
use crate::integrate::rk4_period_from_slope;
use crate::linalg::kernels::{all_finite, mul, mul_tr, symmetrize};
use crate::linalg::{expm, expm_integral_times, is_positive_definite, spd_inverse, ExpmError};
use crate::linalg::{expm_and_phi1_times, ExpAndPhi1};
use crate::model::{CraneModel, DynamicsError};
use crate::stats::{LawStats, Stat, StatValue};
use core::any::Any;
use core::fmt;
use core::marker::PhantomData;
use nalgebra::{SMatrix, SVector};

/// Why a filter operation failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilterError {
    /// Measurement `index` is NaN or infinite.
    NonFiniteMeasurement { index: usize },
    /// The input, period or initial state given to the filter is not finite.
    NonFiniteInput,
    /// The model declares `declared` outputs but the filter was built for `expected`.
    OutputCount { expected: usize, declared: usize },
    /// The model's output list names state `index`, which does not exist.
    OutputIndex { index: usize },
    /// A parameter is unusable (`what` says which).
    InvalidParams { what: &'static str },
    /// The covariance lost positive definiteness (numerical breakdown).
    CovarianceNotPositive,
    /// The estimate or its covariance left every sensible range (a `theta` too large for the
    /// problem makes the covariance grow at every step even though the filter exists).
    Diverged,
    /// Measured output `index` failed its innovation check `periods` updates in a row (last
    /// normalized innovation `nis`): a stuck, dead or disconnected sensor.
    SensorFault {
        index: usize,
        periods: usize,
        nis: f64,
    },
    /// The model could not be evaluated at the estimate.
    Dynamics(DynamicsError),
    /// The transition matrix could not be computed.
    Discretization(ExpmError),
}

impl fmt::Display for FilterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FilterError::NonFiniteMeasurement { index } => {
                write!(f, "measurement {index} is not finite")
            }
            FilterError::NonFiniteInput => write!(f, "filter input is not finite"),
            FilterError::SensorFault {
                index,
                periods,
                nis,
            } => write!(
                f,
                "measured output {index} failed its innovation check {periods} times in a row \
                 (normalized innovation {nis:.3e}): the sensor is stuck, dead or disconnected"
            ),
            FilterError::OutputCount { expected, declared } => write!(
                f,
                "filter built for {expected} outputs but the model declares {declared}"
            ),
            FilterError::OutputIndex { index } => {
                write!(f, "model output names state {index}, which does not exist")
            }
            FilterError::InvalidParams { what } => write!(f, "invalid filter parameter: {what}"),
            FilterError::CovarianceNotPositive => {
                write!(f, "filter covariance is not positive definite")
            }
            FilterError::Diverged => write!(f, "filter diverged (try a smaller theta)"),
            FilterError::Dynamics(e) => write!(f, "filter model evaluation failed: {e}"),
            FilterError::Discretization(e) => write!(f, "filter discretization failed: {e}"),
        }
    }
}

impl core::error::Error for FilterError {}

impl From<DynamicsError> for FilterError {
    fn from(e: DynamicsError) -> Self {
        FilterError::Dynamics(e)
    }
}

impl From<FilterError> for EstimateError {
    /// The law-neutral form; the messages are the filter's own.
    fn from(e: FilterError) -> Self {
        match e {
            FilterError::NonFiniteMeasurement { index } => {
                EstimateError::NonFiniteMeasurement { index }
            }
            FilterError::NonFiniteInput => EstimateError::NonFiniteInput,
            FilterError::SensorFault {
                index,
                periods,
                nis,
            } => EstimateError::SensorFault {
                output: index,
                periods,
                nis,
            },
            FilterError::Dynamics(e) => EstimateError::Dynamics(e),
            FilterError::Diverged => EstimateError::NonFiniteEstimate {
                what: "filter diverged (try a smaller theta)",
            },
            FilterError::CovarianceNotPositive => EstimateError::Numerical {
                what: "filter covariance is not positive definite",
            },
            FilterError::Discretization(_) => EstimateError::Numerical {
                what: "filter discretization failed: the transition matrix exp(A Ts) could not be computed",
            },
            FilterError::OutputCount { .. } => EstimateError::Numerical {
                what: "the filter's output count differs from the model's",
            },
            FilterError::OutputIndex { .. } => EstimateError::Numerical {
                what: "the model's output list names a state that does not exist",
            },
            FilterError::InvalidParams { what } => EstimateError::Numerical { what },
        }
    }
}

impl From<ExpmError> for FilterError {
    fn from(e: ExpmError) -> Self {
        FilterError::Discretization(e)
    }
}

/// What one measurement update did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateInfo<const NY: usize> {
    /// The `theta` actually used (after any back-off).
    pub theta: f64,
    /// How many times `theta` was reduced in this update.
    pub backoffs: usize,
    /// The innovation `y - C x_hat^-`.
    pub innovation: SVector<f64, NY>,
}

/// Counters over the life of a filter.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FilterStats {
    /// Measurement updates performed.
    pub updates: usize,
    /// Time updates performed.
    pub predictions: usize,
    /// Updates in which `theta` had to be reduced.
    pub backed_off_updates: usize,
    /// The smallest `theta` used.
    pub min_theta: f64,
    /// Updates skipped because a measurement failed its innovation check.
    pub rejected_updates: usize,
}

impl LawStats for FilterStats {
    fn title(&self) -> &'static str {
        "Filter statistics"
    }

    /// `rejected_measurements` (the headline count: refused by the sensor-fault gate) and
    /// `theta_backoff_updates` (updates in which `theta` had to be reduced).
    fn visit(&self, f: &mut dyn FnMut(Stat)) {
        f(Stat {
            key: "rejected_measurements",
            label: "rejected measurements",
            value: StatValue::Count(self.rejected_updates),
            headline: true,
        });
        f(Stat {
            key: "theta_backoff_updates",
            label: "theta back-offs",
            value: StatValue::Count(self.backed_off_updates),
            headline: false,
        });
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// H-infinity Kalman filter on model `M` measuring the states `M::info().outputs`.
#[derive(Clone, Debug)]
pub struct HinfKalmanFilter<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    params: HinfFilterParams<NX, NY>,
    c: SMatrix<f64, NY, NX>,
    ct_rinv: SMatrix<f64, NX, NY>,
    ct_rinv_c: SMatrix<f64, NX, NX>,
    x: SVector<f64, NX>,
    p: SMatrix<f64, NX, NX>,
    stats: FilterStats,
    /// Consecutive rejected updates per measured output.
    rejected: [usize; NY],
    /// The input-disturbance estimate, if enabled ([`Self::with_input_disturbance`]).
    disturbance: Option<DisturbanceState<NX, NU>>,
    /// The time update's `exp(A Ts)` and `Ts phi_1(A Ts) B` with the powers they share,
    /// written in place each period (no state: every entry is overwritten before it is read).
    propagation: ExpAndPhi1<NX, NU>,
    _model: PhantomData<fn() -> M>,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    HinfKalmanFilter<M, NQ, NX, NU, NY>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// A filter with prior `x0`, `P^-(0) = params.p0`; checks the parameters and the model's
    /// output list.
    pub fn new(
        params: HinfFilterParams<NX, NY>,
        x0: SVector<f64, NX>,
    ) -> Result<Self, FilterError> {
        let outputs = M::info().outputs;
        if outputs.len() != NY {
            return Err(FilterError::OutputCount {
                expected: NY,
                declared: outputs.len(),
            });
        }
        let mut c = SMatrix::<f64, NY, NX>::zeros();
        for (row, &state) in outputs.iter().enumerate() {
            if state >= NX {
                return Err(FilterError::OutputIndex { index: state });
            }
            c[(row, state)] = 1.0;
        }
        Self::with_output_matrix(params, c, x0)
    }

    /// A filter with an explicit output matrix `C` (for models whose outputs are not a plain
    /// selection of states).
    pub fn with_output_matrix(
        params: HinfFilterParams<NX, NY>,
        c: SMatrix<f64, NY, NX>,
        x0: SVector<f64, NX>,
    ) -> Result<Self, FilterError> {
        let finite = |m: &[f64]| m.iter().all(|v| v.is_finite());
        if !finite(params.q_f.as_slice()) || !finite(params.w.as_slice()) || !finite(c.as_slice()) {
            return Err(FilterError::InvalidParams {
                what: "Q_f, W and C must be finite",
            });
        }
        if !(params.theta.is_finite() && params.theta >= 0.0) {
            return Err(FilterError::InvalidParams {
                what: "theta must be finite and >= 0",
            });
        }
        if !(params.existence_margin >= 0.0 && params.existence_margin < 1.0) {
            return Err(FilterError::InvalidParams {
                what: "existence_margin must lie in [0, 1)",
            });
        }
        if !(params.theta_backoff > 0.0 && params.theta_backoff < 1.0) {
            return Err(FilterError::InvalidParams {
                what: "theta_backoff must lie in (0, 1)",
            });
        }
        let r_chol = params.r.cholesky().ok_or(FilterError::InvalidParams {
            what: "R must be symmetric positive definite",
        })?;
        if params.p0.cholesky().is_none() {
            return Err(FilterError::InvalidParams {
                what: "P0 must be symmetric positive definite",
            });
        }
        if !finite(x0.as_slice()) {
            return Err(FilterError::NonFiniteInput);
        }
        let r_inv = r_chol.inverse();
        let ct_rinv = c.transpose() * r_inv;
        let ct_rinv_c = ct_rinv * c;
        Ok(HinfKalmanFilter {
            params,
            c,
            ct_rinv,
            ct_rinv_c,
            x: x0,
            p: params.p0,
            stats: FilterStats {
                min_theta: params.theta,
                ..FilterStats::default()
            },
            rejected: [0; NY],
            disturbance: None,
            propagation: ExpAndPhi1::zeros(),
            _model: PhantomData,
        })
    }

    /// The same filter, also estimating a constant disturbance on the inputs (see
    /// [`super::disturbance`]).
    pub fn with_input_disturbance(
        mut self,
        model: InputDisturbanceModel<NU>,
    ) -> Result<Self, FilterError> {
        if !model.is_valid() {
            return Err(FilterError::InvalidParams {
                what: "the disturbance variances must be finite, q_d >= 0 and p0_d > 0",
            });
        }
        self.disturbance = Some(DisturbanceState::new(model));
        Ok(self)
    }

    /// The input-disturbance estimate and its covariance blocks, if enabled.
    pub fn disturbance_state(&self) -> Option<&DisturbanceState<NX, NU>> {
        self.disturbance.as_ref()
    }

    /// The current estimate (posterior after [`Self::update`], prior after [`Self::predict`]).
    pub fn estimate(&self) -> &SVector<f64, NX> {
        &self.x
    }

    /// The current covariance (posterior `P^- D` after an update, `P^-` after a prediction).
    pub fn covariance(&self) -> &SMatrix<f64, NX, NX> {
        &self.p
    }

    /// The output matrix `C`.
    pub fn output_matrix(&self) -> &SMatrix<f64, NY, NX> {
        &self.c
    }

    /// The parameters.
    pub fn params(&self) -> &HinfFilterParams<NX, NY> {
        &self.params
    }

    /// Counters.
    pub fn stats(&self) -> FilterStats {
        self.stats
    }

    /// Restarts from prior `x0` with `P^- = P0`; keeps the parameters, clears the counters.
    pub fn reset(&mut self, x0: SVector<f64, NX>) {
        self.x = x0;
        self.p = self.params.p0;
        self.stats = FilterStats {
            min_theta: self.params.theta,
            ..FilterStats::default()
        };
        self.rejected = [0; NY];
        if let Some(dist) = &mut self.disturbance {
            *dist = DisturbanceState::new(dist.model);
        }
    }

    /// Measurement update with `y` (eq. 120), backing `theta` off until the filter exists.
    pub fn update(&mut self, y: &SVector<f64, NY>) -> Result<UpdateInfo<NY>, FilterError> {
        #[cfg(target_arch = "x86_64")]
        if crate::linalg::simd_in_use() {
            // SAFETY: AVX2 and FMA are present.
            return unsafe { self.update_avx2(y) };
        }
        self.update_steps(y)
    }

    /// [`Self::update_steps`] compiled for AVX2: the entrywise loops inlined into it run 4
    /// wide. Rust never fuses a multiplication and an addition, so the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn update_avx2(&mut self, y: &SVector<f64, NY>) -> Result<UpdateInfo<NY>, FilterError> {
        self.update_steps(y)
    }

    /// The body of [`Self::update`].
    #[inline(always)]
    fn update_steps(&mut self, y: &SVector<f64, NY>) -> Result<UpdateInfo<NY>, FilterError> {
        if let Some(index) = y.iter().position(|v| !v.is_finite()) {
            return Err(FilterError::NonFiniteMeasurement { index });
        }
        if let Some(gate) = self.params.innovation_gate {
            let innovation = y - mul(&self.c, &self.x);
            let s = mul_tr(&mul(&self.c, &self.p), &self.c) + self.params.r;
            let mut reject = false;
            for i in 0..NY {
                let nis = innovation[i] * innovation[i] / s[(i, i)];
                if nis > gate.threshold {
                    reject = true;
                    self.rejected[i] += 1;
                    if self.rejected[i] >= gate.periods {
                        return Err(FilterError::SensorFault {
                            index: i,
                            periods: self.rejected[i],
                            nis,
                        });
                    }
                } else {
                    self.rejected[i] = 0;
                }
            }
            if reject {
                // A measurement that fails the gate is not used: the estimate stays the
                // prediction for this period.
                self.stats.rejected_updates += 1;
                return Ok(UpdateInfo {
                    theta: self.params.theta,
                    backoffs: 0,
                    innovation,
                });
            }
        }
        let inverted = spd_inverse(&self.p, 0.0);
        let Ok(p_inv) = &inverted else {
            return Err(FilterError::CovarianceNotPositive);
        };
        let base = p_inv + self.ct_rinv_c;
        let mut theta = self.params.theta;
        let mut backoffs = 0;
        let margin = self.params.existence_margin;
        // The inverse is read where `spd_inverse` wrote it: moving it out of the `Result`
        // copies it.
        let mut inverted_m;
        let m_inv = loop {
            // A diagonal entry that is not positive (or NaN) makes the Cholesky factorization
            // of the existence test fail: its pivot only decreases. Checking the diagonal
            // first (the same values the factorization would read) gives the same decision
            // without forming the matrix, which matters while `theta` backs off.
            let diagonal_positive = theta == 0.0
                || (0..NX).all(|i| {
                    let b = base[(i, i)];
                    (b - self.params.w[(i, i)] * theta) - b * margin > 0.0
                });
            if diagonal_positive {
                let m = if theta > 0.0 {
                    base - self.params.w * theta
                } else {
                    base
                };
                let exists = theta == 0.0 || is_positive_definite(&(m - base * margin), 0.0);
                if exists {
                    inverted_m = spd_inverse(&m, 0.0);
                    if let Ok(inverse) = &inverted_m {
                        break inverse;
                    }
                }
            }
            if theta == 0.0 {
                return Err(FilterError::CovarianceNotPositive);
            }
            backoffs += 1;
            theta = if backoffs > self.params.max_backoffs {
                0.0
            } else {
                theta * self.params.theta_backoff
            };
        };
        // P^- D = M^-1 (see the module docs), exactly symmetric.
        let p_post = m_inv;
        let gain = mul(p_post, &self.ct_rinv);
        let innovation = y - mul(&self.c, &self.x);
        let x_new = self.x + mul(&gain, &innovation);
        if !all_finite(x_new.as_slice()) || !all_finite(p_post.as_slice()) {
            return Err(FilterError::CovarianceNotPositive);
        }
        if let Some(dist) = &mut self.disturbance {
            // H = Pdx Pxx^-1; see the `disturbance` module for the update.
            let h = mul(&dist.pxd.transpose(), p_inv);
            let lambda = if theta > 0.0 {
                self.ct_rinv_c - self.params.w * theta
            } else {
                self.ct_rinv_c
            };
            let h_post = mul(&h, p_post);
            let d = dist.d + mul(&h, &(x_new - self.x));
            let mut pdd = dist.pdd - mul(&mul(&h_post, &lambda), &dist.pxd);
            symmetrize(&mut pdd);
            if !(all_finite(d.as_slice())
                && all_finite(pdd.as_slice())
                && pdd.diagonal().iter().all(|v| *v > 0.0))
            {
                return Err(FilterError::CovarianceNotPositive);
            }
            dist.d = d;
            dist.pxd = h_post.transpose();
            dist.pdd = pdd;
        }
        self.x = x_new;
        self.p = *p_post;
        self.stats.updates += 1;
        if backoffs > 0 {
            self.stats.backed_off_updates += 1;
        }
        self.stats.min_theta = self.stats.min_theta.min(theta);
        Ok(UpdateInfo {
            theta,
            backoffs,
            innovation,
        })
    }

    /// Time update over one period `ts` with the input `u` held (eq. 121, corrected).
    pub fn predict(
        &mut self,
        model: &M::Params,
        u: &SVector<f64, NU>,
        ts: f64,
    ) -> Result<(), FilterError> {
        #[cfg(target_arch = "x86_64")]
        if crate::linalg::simd_in_use() {
            // SAFETY: AVX2 and FMA are present.
            return unsafe { self.predict_avx2(model, u, ts) };
        }
        self.predict_steps(model, u, ts)
    }

    /// [`Self::predict_steps`] compiled for AVX2 (as [`Self::update_avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn predict_avx2(
        &mut self,
        model: &M::Params,
        u: &SVector<f64, NU>,
        ts: f64,
    ) -> Result<(), FilterError> {
        self.predict_steps(model, u, ts)
    }

    /// The body of [`Self::predict`].
    #[inline(always)]
    fn predict_steps(
        &mut self,
        model: &M::Params,
        u: &SVector<f64, NU>,
        ts: f64,
    ) -> Result<(), FilterError> {
        if !(ts.is_finite() && ts > 0.0 && all_finite(u.as_slice())) {
            return Err(FilterError::NonFiniteInput);
        }
        // The input the plant sees: the one applied plus the disturbance estimate.
        let u_eff = match &self.disturbance {
            Some(dist) => u + dist.d,
            None => *u,
        };
        // Borrowed where the model wrote it: moving it out of the `Result` copies it.
        let linearized = M::linearize(model, &self.x, &u_eff);
        let lin = match &linearized {
            Ok(lin) => lin,
            Err(e) => return Err((*e).into()),
        };
        if !all_finite(lin.a.as_slice()) {
            return Err(FilterError::Diverged);
        }
        let a_ts = lin.a * ts;
        // With the disturbance model, `exp(A Ts)` and `Gamma = Ts phi_1(A Ts) B` share their
        // powers of `A Ts` (at the filter's small norms).
        let shared = &mut self.propagation;
        let is_shared = match &self.disturbance {
            Some(_) => expm_and_phi1_times(&a_ts, &lin.b, shared)?,
            None => false,
        };
        let own_phi;
        let phi = if is_shared {
            shared.exp()
        } else {
            own_phi = expm(&a_ts)?;
            &own_phi
        };
        // The linearization's `x'` is the first stage of the first RK4 step.
        let x_next = rk4_period_from_slope::<M, NQ, NX, NU>(
            model,
            &self.x,
            &lin.xdot,
            &u_eff,
            &SVector::zeros(),
            ts,
            self.params.substeps,
        )?;
        // `+=`: nalgebra's `+` on an owned matrix moves it first (a copy); the same sums.
        let mut p_next = mul_tr(&mul(phi, &self.p), phi);
        p_next += self.params.q_f;
        let mut dist_next = None;
        if let Some(dist) = &self.disturbance {
            let gamma = if is_shared {
                shared.phi1_b * ts
            } else {
                expm_integral_times(&lin.a, &lin.b, ts)?
            };
            let phi_pxd = mul(phi, &dist.pxd);
            let gamma_pdd = mul(&gamma, &dist.pdd);
            let cross = mul_tr(&phi_pxd, &gamma);
            p_next += cross + cross.transpose() + mul_tr(&gamma_pdd, &gamma);
            let mut pdd = dist.pdd;
            for j in 0..NU {
                pdd[(j, j)] += dist.model.q_d[j];
            }
            dist_next = Some((phi_pxd + gamma_pdd, pdd));
        }
        symmetrize(&mut p_next);
        // 1e12 is far beyond any physical variance, and still far from overflow.
        if !all_finite(p_next.as_slice()) || p_next.trace() > 1e12 {
            return Err(FilterError::Diverged);
        }
        if let (Some(dist), Some((pxd, pdd))) = (&mut self.disturbance, dist_next) {
            if !(all_finite(pxd.as_slice()) && all_finite(pdd.as_slice())) {
                return Err(FilterError::Diverged);
            }
            dist.pxd = pxd;
            dist.pdd = pdd;
        }
        self.x = x_next;
        self.p = p_next;
        self.stats.predictions += 1;
        Ok(())
    }
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    super::Estimator<M, NQ, NX, NU, NY> for HinfKalmanFilter<M, NQ, NX, NU, NY>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn output_matrix(&self) -> &SMatrix<f64, NY, NX> {
        &self.c
    }

    fn reset(&mut self, x0: &SVector<f64, NX>) {
        HinfKalmanFilter::reset(self, *x0);
    }

    fn update(&mut self, y: &SVector<f64, NY>) -> Result<(), EstimateError> {
        HinfKalmanFilter::update(self, y)
            .map(drop)
            .map_err(EstimateError::from)
    }

    fn predict(
        &mut self,
        model: &M::Params,
        u: &SVector<f64, NU>,
        ts: f64,
    ) -> Result<(), EstimateError> {
        HinfKalmanFilter::predict(self, model, u, ts).map_err(EstimateError::from)
    }

    fn estimate(&self) -> &SVector<f64, NX> {
        &self.x
    }

    fn input_disturbance(&self) -> Option<&SVector<f64, NU>> {
        self.disturbance.as_ref().map(|d| &d.d)
    }

    fn stats(&self) -> &dyn LawStats {
        &self.stats
    }
}
