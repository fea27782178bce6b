//! Settings of the NMPC ([`NmpcParams`]) with their defaults, and their validation.

use super::qp::{QpParams, QpSolverKind};
use crate::control::interface::ControlError;
use crate::linalg::RiccatiParams;
use crate::model::CraneModel;
use nalgebra::SMatrix;

/// How each sampling instant solves the optimal control problem.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NmpcMode {
    /// Real-time iteration: one Gauss-Newton QP per sampling period, from the previous
    /// solution shifted by one period (the first step after a reset iterates to convergence).
    #[default]
    Rti,
    /// Full SQP: Gauss-Newton iterations until the KKT residual is below the tolerance (or
    /// `max_iterations`).
    Sqp,
}

impl NmpcMode {
    /// The name used in settings: `rti` or `sqp`.
    pub fn name(self) -> &'static str {
        match self {
            NmpcMode::Rti => "rti",
            NmpcMode::Sqp => "sqp",
        }
    }

    /// Looks a mode up by name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "rti" => Some(NmpcMode::Rti),
            "sqp" => Some(NmpcMode::Sqp),
            _ => None,
        }
    }
}

/// Soft constraints on the generalized coordinates: `lo_i - s <= q_i <= hi_i + s`, `s >= 0`,
/// with the penalty `l1 s + l2 s^2` per bound and shooting node `k = 1..N`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SoftRanges<const NX: usize> {
    /// Bounds `(lo, hi)` per state (infinite: none); the velocities are normally unbounded.
    pub bounds: [(f64, f64); NX],
    /// Weight of the L1 part (exact penalty: above the largest multiplier it keeps the
    /// bound wherever the bound can be kept).
    pub l1: f64,
    /// Weight of the L2 part (`> 0` makes the slack unique).
    pub l2: f64,
}

/// Parameters of [`super::NmpcController`] and [`super::OcpSolver`].
///
/// The problem (multiple shooting, `h = horizon / intervals`, `u_k` held over each interval):
///
/// ```text
/// minimize  sum_{k<N} h [ (x_k - x_d,k)' Q (x_k - x_d,k) + r |u_k - u_d,k|^2 ]
///           + (x_N - x_d,N)' P_f (x_N - x_d,N)
///           + sum_{k=1..N} sum_i (l1 s_ki + l2 s_ki^2)                   (with soft ranges only)
/// subject to x_0 = x_hat,  x_{k+1} = RK4_h(x_k, u_k),  lo <= u_k <= hi,
///            lo_i - s_ki <= x_k,i <= hi_i + s_ki,  s_ki >= 0            (with soft ranges only)
/// ```
///
/// `x_d,k` is the setpoint previewed at `t + k h` and `u_d,k` its reference input (in the
/// closed loop, see [`super::NmpcController`]; without a preview, and in a single solve, every
/// stage holds one setpoint `x_d` and its `u_d`). `P_f` is the stabilizing solution of
/// `A'P + PA + Q - P B (1/r) B' P = 0` at the last stage's reference (`A`, `B` of the
/// linearization at `(x_d,N, u_d,N)`), the value function of the continuous-time LQR with the
/// same weights.
#[derive(Clone, Debug)]
pub struct NmpcParams<const NX: usize, const NU: usize> {
    /// Prediction horizon, seconds.
    pub horizon: f64,
    /// Number of shooting intervals `N`.
    pub intervals: usize,
    /// Real-time iteration or full SQP.
    pub mode: NmpcMode,
    /// SQP iterations at most (per step in `sqp` mode, and for the first `rti` step).
    pub max_iterations: usize,
    /// KKT residual (stationarity, primal feasibility, complementarity; infinity norms) at
    /// which SQP stops.
    pub tolerance: f64,
    /// State weight `Q` (symmetric positive semidefinite).
    pub q: SMatrix<f64, NX, NX>,
    /// Input weight `r > 0`.
    pub r: f64,
    /// Input limits `(lo, hi)` per input, hard bounds; `None` uses the model's declared
    /// limits, if any.
    pub limits: Option<[(f64, f64); NU]>,
    /// Soft bounds on the states; `None`: none.
    pub soft: Option<SoftRanges<NX>>,
    /// Sampling period `Ts` of the controller, seconds (the RTI shift).
    pub ts: f64,
    /// Predict with `u + d`, `d` the estimator's input-disturbance estimate, and take
    /// `u_d - d` as the reference input.
    pub disturbance_feedforward: bool,
    /// The QP solver.
    pub qp_solver: QpSolverKind,
    /// Settings of the QP solver.
    pub qp: QpParams,
    /// Settings of the Riccati solver of the terminal weight.
    pub riccati: RiccatiParams,
    /// Consecutive failed steps after which the law gives up with an error (the shifted plan
    /// and the terminal LQR carry the steps before).
    pub max_consecutive_failures: usize,
}

impl<const NX: usize, const NU: usize> Default for NmpcParams<NX, NU> {
    /// A 2.5 s horizon in 25 intervals (0.1 s each), RTI, 20 SQP iterations to `1e-8`,
    /// `Q = I`, `r = 0.01`, the model's limits, no soft bounds, `Ts = 0.01 s`, the
    /// disturbance estimate cancelled, the Riccati QP solver, 200 consecutive failures (2 s
    /// at that `Ts`) at most.
    fn default() -> Self {
        NmpcParams {
            horizon: 2.5,
            intervals: 25,
            mode: NmpcMode::Rti,
            max_iterations: 20,
            tolerance: 1e-8,
            q: SMatrix::identity(),
            r: 0.01,
            limits: None,
            soft: None,
            ts: 0.01,
            disturbance_feedforward: true,
            qp_solver: QpSolverKind::Riccati,
            qp: QpParams::default(),
            riccati: RiccatiParams::default(),
            max_consecutive_failures: 200,
        }
    }
}

/// `Ok` if `c` holds, else the invalid-setting error `what`.
fn ok(c: bool, what: &'static str) -> Result<(), ControlError> {
    if c {
        Ok(())
    } else {
        Err(ControlError::InvalidParams { what })
    }
}

/// Intervals at most (the workspace grows linearly with them).
pub const MAX_INTERVALS: usize = 10_000;

impl<const NX: usize, const NU: usize> NmpcParams<NX, NU> {
    /// The interval length `h = horizon / intervals`.
    pub fn interval(&self) -> f64 {
        self.horizon / self.intervals as f64
    }

    /// The sampling periods a plan covers, `ceil(horizon / Ts)`: the failed steps in a row
    /// that may apply the shifted plan.
    pub fn plan_periods(&self) -> usize {
        let p = self.horizon / self.ts;
        if p.is_finite() && p >= 1.0 {
            // `ceil` without the float library (core has none): the truncation, plus one if
            // it fell short.
            let t = p as usize;
            if (t as f64) < p {
                t + 1
            } else {
                t
            }
        } else {
            1
        }
    }

    /// Checks every setting and returns the input limits in force for model `M` (these
    /// settings' own, else the model's; `(-inf, inf)` for an unlimited input).
    pub fn validate<M, const NQ: usize>(&self) -> Result<[(f64, f64); NU], ControlError>
    where
        M: CraneModel<NQ, NX, NU>,
    {
        ok(
            self.horizon.is_finite() && self.horizon > 0.0,
            "the horizon must be finite and > 0",
        )?;
        ok(
            self.intervals >= 1 && self.intervals <= MAX_INTERVALS,
            "intervals must be in 1..=10000",
        )?;
        ok(
            self.max_iterations >= 1,
            "max_iterations must be at least 1",
        )?;
        ok(
            self.max_consecutive_failures >= 1,
            "max_consecutive_failures must be at least 1",
        )?;
        ok(
            self.tolerance.is_finite() && self.tolerance > 0.0,
            "the tolerance must be finite and > 0",
        )?;
        ok(
            self.r.is_finite() && self.r > 0.0,
            "r must be finite and > 0",
        )?;
        ok(
            self.ts.is_finite() && self.ts > 0.0,
            "Ts must be finite and > 0",
        )?;
        ok(self.q.iter().all(|v| v.is_finite()), "Q must be finite")?;
        ok(
            (self.q - self.q.transpose()).amax() <= 1e-12 * self.q.amax().max(1.0),
            "Q must be symmetric",
        )?;
        ok(
            crate::linalg::symmetric_eigenvalues(&self.q)
                .iter()
                .all(|e| *e >= -1e-12 * self.q.amax().max(1.0)),
            "Q must be positive semidefinite",
        )?;
        if let Some(soft) = &self.soft {
            ok(
                soft.l1.is_finite() && soft.l1 >= 0.0,
                "the soft-constraint L1 weight must be finite and >= 0",
            )?;
            ok(
                soft.l2.is_finite() && soft.l2 >= 0.0 && soft.l1 + soft.l2 > 0.0,
                "the soft-constraint L2 weight must be finite and >= 0, and not both weights 0",
            )?;
            ok(
                soft.bounds
                    .iter()
                    .all(|(lo, hi)| !lo.is_nan() && !hi.is_nan() && lo <= hi),
                "soft bounds must satisfy lo <= hi",
            )?;
        }
        self.qp.validate()?;
        ok(
            self.riccati.validate().is_ok(),
            "the Riccati solver settings are invalid",
        )?;
        let mut limits = [(f64::NEG_INFINITY, f64::INFINITY); NU];
        match self.limits {
            Some(l) => {
                for (i, (lo, hi)) in l.iter().enumerate() {
                    ok(
                        !lo.is_nan() && !hi.is_nan() && lo < hi,
                        "limits must satisfy lo < hi",
                    )?;
                    limits[i] = (*lo, *hi);
                }
            }
            None => {
                for (i, info) in M::info().inputs.iter().take(NU).enumerate() {
                    if let Some((lo, hi)) = info.limits {
                        ok(lo < hi, "the model's limits must satisfy lo < hi")?;
                        limits[i] = (lo, hi);
                    }
                }
            }
        }
        Ok(limits)
    }
}

/// The declared ranges of the generalized coordinates of `M` as soft bounds on the states
/// (velocities unbounded), with weights `l1`, `l2`.
pub fn coordinate_ranges<M, const NQ: usize, const NX: usize, const NU: usize>(
    l1: f64,
    l2: f64,
) -> SoftRanges<NX>
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut bounds = [(f64::NEG_INFINITY, f64::INFINITY); NX];
    for (i, c) in M::info().coordinates.iter().take(NQ).enumerate() {
        if 2 * i < NX {
            bounds[2 * i] = c.range;
        }
    }
    SoftRanges { bounds, l1, l2 }
}
