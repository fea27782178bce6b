//! The QP of one Gauss-Newton step: an optimal-control QP with box bounds on the inputs and
//! softened box bounds on the states, the interface its solvers implement, and the solvers
//! (one file each).
//!
//! ```text
//! minimize   sum_{k<N} [ 1/2 x_k' Q_k x_k + q_k' x_k + 1/2 u_k' R_k u_k + r_k' u_k ]
//!            + 1/2 x_N' Q_N x_N + q_N' x_N + sum_{k=1..N} sum_i (l1 (sl_ki + sh_ki) + l2/2 (sl_ki^2 + sh_ki^2))
//! subject to x_0 = x0 (given),   x_{k+1} = A_k x_k + B_k u_k + c_k,
//!            ulo_k <= u_k <= uhi_k,
//!            xlo_k - sl_k <= x_k <= xhi_k + sh_k,  sl_k, sh_k >= 0       (k = 1..N)
//! ```
//!
//! An infinite bound is absent. The multipliers follow the Lagrangian
//! `cost + sum pi_k' (A_k x_k + B_k u_k + c_k - x_{k+1}) - sum lam' (bound constraints >= 0)`.

pub mod riccati;

#[cfg(feature = "clarabel")]
pub mod clarabel;

use crate::control::interface::ControlError;
use crate::linalg::kernels::{mul, tr_mul};
use alloc::vec;
use alloc::vec::Vec;
use core::fmt;
use nalgebra::{SMatrix, SVector};

/// Which QP solver the NMPC uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum QpSolverKind {
    /// The structure-exploiting primal-dual interior-point method with a Riccati recursion
    /// per Newton step ([`riccati::RiccatiIpm`]); allocation-free after construction.
    #[default]
    Riccati,
    /// The `clarabel` crate's interior-point solver on the sparse QP (feature `clarabel`;
    /// allocates per solve).
    Clarabel,
}

impl QpSolverKind {
    /// The name used in settings: `riccati` or `clarabel`.
    pub fn name(self) -> &'static str {
        match self {
            QpSolverKind::Riccati => "riccati",
            QpSolverKind::Clarabel => "clarabel",
        }
    }

    /// Looks a solver up by name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "riccati" => Some(QpSolverKind::Riccati),
            "clarabel" => Some(QpSolverKind::Clarabel),
            _ => None,
        }
    }

    /// True if this build has the solver (`clarabel` needs the crate feature).
    pub fn available(self) -> bool {
        match self {
            QpSolverKind::Riccati => true,
            QpSolverKind::Clarabel => cfg!(feature = "clarabel"),
        }
    }
}

/// Settings of a QP solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpParams {
    /// Interior-point iterations at most.
    pub max_iterations: usize,
    /// Tolerance on the stationarity, equality and bound residuals (infinity norms); where
    /// round-off keeps the residual above it, the Riccati solver accepts it relative to
    /// `1 +` the size of the QP's linear terms ([`riccati`]).
    pub tolerance: f64,
    /// Tolerance on the mean complementarity `mu`.
    pub complementarity_tolerance: f64,
}

impl Default for QpParams {
    /// 100 iterations, residuals to `1e-10`, `mu` to `1e-11`.
    fn default() -> Self {
        QpParams {
            max_iterations: 100,
            tolerance: 1e-10,
            complementarity_tolerance: 1e-11,
        }
    }
}

impl QpParams {
    /// Checks the settings: at least one iteration, tolerances finite and positive.
    pub fn validate(&self) -> Result<(), ControlError> {
        if self.max_iterations == 0 {
            return Err(ControlError::InvalidParams {
                what: "the QP solver needs at least 1 iteration",
            });
        }
        let fine = |t: f64| t > 0.0 && t.is_finite();
        if !(fine(self.tolerance) && fine(self.complementarity_tolerance)) {
            return Err(ControlError::InvalidParams {
                what: "the QP tolerances must be finite and > 0",
            });
        }
        Ok(())
    }
}

/// The data of one QP (module docs), sized once for `n` intervals.
#[derive(Clone, Debug, PartialEq)]
pub struct OcpQp<const NX: usize, const NU: usize> {
    /// The given initial state.
    pub x0: SVector<f64, NX>,
    /// `A_k`, `k < N`.
    pub a: Vec<SMatrix<f64, NX, NX>>,
    /// `B_k`, `k < N`.
    pub b: Vec<SMatrix<f64, NX, NU>>,
    /// `c_k`, `k < N`.
    pub c: Vec<SVector<f64, NX>>,
    /// `Q_k`, `k <= N` (`Q_0` does not matter: `x_0` is given).
    pub q: Vec<SMatrix<f64, NX, NX>>,
    /// `q_k`, `k <= N`.
    pub qv: Vec<SVector<f64, NX>>,
    /// `R_k`, `k < N`.
    pub r: Vec<SMatrix<f64, NU, NU>>,
    /// `r_k`, `k < N`.
    pub rv: Vec<SVector<f64, NU>>,
    /// Lower input bounds, `k < N` (`-inf`: none).
    pub u_lo: Vec<SVector<f64, NU>>,
    /// Upper input bounds, `k < N` (`inf`: none).
    pub u_hi: Vec<SVector<f64, NU>>,
    /// Lower soft state bounds, `k <= N` (entry 0 unused; `-inf`: none).
    pub x_lo: Vec<SVector<f64, NX>>,
    /// Upper soft state bounds, `k <= N` (entry 0 unused; `inf`: none).
    pub x_hi: Vec<SVector<f64, NX>>,
    /// L1 weight of a slack.
    pub soft_l1: f64,
    /// L2 weight of a slack (the cost has `l2/2 s^2`).
    pub soft_l2: f64,
}

impl<const NX: usize, const NU: usize> OcpQp<NX, NU> {
    /// A QP of `n` intervals with zero data and no bounds.
    pub fn new(n: usize) -> Self {
        OcpQp {
            x0: SVector::zeros(),
            a: vec![SMatrix::zeros(); n],
            b: vec![SMatrix::zeros(); n],
            c: vec![SVector::zeros(); n],
            q: vec![SMatrix::zeros(); n + 1],
            qv: vec![SVector::zeros(); n + 1],
            r: vec![SMatrix::zeros(); n],
            rv: vec![SVector::zeros(); n],
            u_lo: vec![SVector::repeat(f64::NEG_INFINITY); n],
            u_hi: vec![SVector::repeat(f64::INFINITY); n],
            x_lo: vec![SVector::repeat(f64::NEG_INFINITY); n + 1],
            x_hi: vec![SVector::repeat(f64::INFINITY); n + 1],
            soft_l1: 0.0,
            soft_l2: 0.0,
        }
    }

    /// Number of intervals `N`.
    pub fn intervals(&self) -> usize {
        self.a.len()
    }

    /// The objective at `sol` (including the slack penalty).
    pub fn objective(&self, sol: &QpSolution<NX, NU>) -> f64 {
        let n = self.intervals();
        let mut j = 0.0;
        for k in 0..=n {
            let x = &sol.x[k];
            j += 0.5 * (x.transpose() * self.q[k] * x)[0] + self.qv[k].dot(x);
            if k < n {
                let u = &sol.u[k];
                j += 0.5 * (u.transpose() * self.r[k] * u)[0] + self.rv[k].dot(u);
            }
            if k >= 1 {
                for s in sol.s_lo[k].iter().chain(sol.s_hi[k].iter()) {
                    j += self.soft_l1 * s + 0.5 * self.soft_l2 * s * s;
                }
            }
        }
        j
    }

    /// The KKT residual of `sol` (infinity norms): stationarity, dynamics, bound violation,
    /// and complementarity `|lam * c|` with the sign conditions `lam, s >= 0` (their
    /// violations included).
    pub fn kkt_residual(&self, sol: &QpSolution<NX, NU>) -> KktResidual {
        let n = self.intervals();
        let mut res = KktResidual::default();
        let up = |v: &mut f64, x: f64| *v = v.max(x.abs());
        for k in 0..n {
            let g = mul(&self.r[k], &sol.u[k]) + self.rv[k] + tr_mul(&self.b[k], &sol.pi[k])
                - sol.lam_u_lo[k]
                + sol.lam_u_hi[k];
            g.iter().for_each(|v| up(&mut res.stationarity, *v));
            let d =
                mul(&self.a[k], &sol.x[k]) + mul(&self.b[k], &sol.u[k]) + self.c[k] - sol.x[k + 1];
            d.iter().for_each(|v| up(&mut res.equality, *v));
            for i in 0..NU {
                bound_terms(&mut res, sol.u[k][i] - self.u_lo[k][i], sol.lam_u_lo[k][i]);
                bound_terms(&mut res, self.u_hi[k][i] - sol.u[k][i], sol.lam_u_hi[k][i]);
            }
        }
        for k in 1..=n {
            let mut g = mul(&self.q[k], &sol.x[k]) + self.qv[k] - sol.pi[k - 1] - sol.lam_x_lo[k]
                + sol.lam_x_hi[k];
            if k < n {
                g += tr_mul(&self.a[k], &sol.pi[k]);
            }
            g.iter().for_each(|v| up(&mut res.stationarity, *v));
            for i in 0..NX {
                for (c, lam, s, ls) in [
                    (
                        sol.x[k][i] - self.x_lo[k][i] + sol.s_lo[k][i],
                        sol.lam_x_lo[k][i],
                        sol.s_lo[k][i],
                        sol.lam_s_lo[k][i],
                    ),
                    (
                        self.x_hi[k][i] - sol.x[k][i] + sol.s_hi[k][i],
                        sol.lam_x_hi[k][i],
                        sol.s_hi[k][i],
                        sol.lam_s_hi[k][i],
                    ),
                ] {
                    bound_terms(&mut res, c, lam);
                    if c.is_finite() {
                        // The slack's stationarity and its own bound s >= 0.
                        up(
                            &mut res.stationarity,
                            self.soft_l1 + self.soft_l2 * s - lam - ls,
                        );
                        bound_terms(&mut res, s, ls);
                    }
                }
            }
        }
        res
    }
}

/// Adds a one-sided bound `c >= 0` with multiplier `lam` to the residual (`c` infinite: no
/// bound).
fn bound_terms(res: &mut KktResidual, c: f64, lam: f64) {
    if !c.is_finite() {
        return;
    }
    res.inequality = res.inequality.max((-c).max(0.0));
    res.complementarity = res
        .complementarity
        .max((lam * c).abs())
        .max((-lam).max(0.0));
}

/// The parts of a KKT residual (infinity norms).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KktResidual {
    /// Gradient of the Lagrangian.
    pub stationarity: f64,
    /// Equality constraints (dynamics).
    pub equality: f64,
    /// Violation of the inequality constraints.
    pub inequality: f64,
    /// `|lam * c|` over the inequalities, and the violation of `lam >= 0`.
    pub complementarity: f64,
}

impl KktResidual {
    /// The largest part.
    pub fn max(&self) -> f64 {
        self.stationarity
            .max(self.equality)
            .max(self.inequality)
            .max(self.complementarity)
    }
}

/// A primal-dual solution of an [`OcpQp`].
#[derive(Clone, Debug, PartialEq)]
pub struct QpSolution<const NX: usize, const NU: usize> {
    /// `x_k`, `k <= N` (`x_0` the given initial state).
    pub x: Vec<SVector<f64, NX>>,
    /// `u_k`, `k < N`.
    pub u: Vec<SVector<f64, NU>>,
    /// Multipliers of the dynamics, `k < N`.
    pub pi: Vec<SVector<f64, NX>>,
    /// Multipliers of the lower input bounds.
    pub lam_u_lo: Vec<SVector<f64, NU>>,
    /// Multipliers of the upper input bounds.
    pub lam_u_hi: Vec<SVector<f64, NU>>,
    /// Multipliers of the lower soft state bounds, `k <= N`.
    pub lam_x_lo: Vec<SVector<f64, NX>>,
    /// Multipliers of the upper soft state bounds.
    pub lam_x_hi: Vec<SVector<f64, NX>>,
    /// Slacks of the lower soft state bounds.
    pub s_lo: Vec<SVector<f64, NX>>,
    /// Slacks of the upper soft state bounds.
    pub s_hi: Vec<SVector<f64, NX>>,
    /// Multipliers of `s_lo >= 0`.
    pub lam_s_lo: Vec<SVector<f64, NX>>,
    /// Multipliers of `s_hi >= 0`.
    pub lam_s_hi: Vec<SVector<f64, NX>>,
}

impl<const NX: usize, const NU: usize> QpSolution<NX, NU> {
    /// Zeros, sized for `n` intervals.
    pub fn new(n: usize) -> Self {
        QpSolution {
            x: vec![SVector::zeros(); n + 1],
            u: vec![SVector::zeros(); n],
            pi: vec![SVector::zeros(); n],
            lam_u_lo: vec![SVector::zeros(); n],
            lam_u_hi: vec![SVector::zeros(); n],
            lam_x_lo: vec![SVector::zeros(); n + 1],
            lam_x_hi: vec![SVector::zeros(); n + 1],
            s_lo: vec![SVector::zeros(); n + 1],
            s_hi: vec![SVector::zeros(); n + 1],
            lam_s_lo: vec![SVector::zeros(); n + 1],
            lam_s_hi: vec![SVector::zeros(); n + 1],
        }
    }
}

/// What a QP solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct QpInfo {
    /// Interior-point iterations.
    pub iterations: usize,
    /// The KKT residual of the returned solution.
    pub residual: f64,
}

/// Why a QP solve failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum QpError {
    /// The data are not finite.
    NonFinite,
    /// A Newton system was singular: `R_k + B_k' P_{k+1} B_k` not positive definite (a
    /// non-convex QP, or breakdown).
    NotConvex {
        /// The stage.
        stage: usize,
    },
    /// The iteration budget ran out.
    MaxIterations {
        /// The residual reached.
        residual: f64,
    },
    /// The requested solver is not in this build.
    Unavailable,
    /// The external solver reported a failure.
    Backend {
        /// Its status.
        status: &'static str,
    },
    /// The QP's size differs from the solver's workspace.
    Size,
}

impl fmt::Display for QpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            QpError::NonFinite => f.write_str("the QP data are not finite"),
            QpError::NotConvex { stage } => write!(
                f,
                "the Newton system of the QP is not positive definite at stage {stage}"
            ),
            QpError::MaxIterations { residual } => write!(
                f,
                "the QP solver reached its iteration limit at a KKT residual of {residual:e}"
            ),
            QpError::Unavailable => {
                f.write_str("the QP solver `clarabel` is not in this build (feature `clarabel`)")
            }
            QpError::Backend { status } => write!(f, "the QP solver failed: {status}"),
            QpError::Size => f.write_str("the QP has another number of intervals than the solver"),
        }
    }
}

impl core::error::Error for QpError {}

/// A solver of [`OcpQp`]s of one size.
pub trait QpSolver<const NX: usize, const NU: usize> {
    /// Solves `qp` into `sol` (on failure `sol` holds the last iterate).
    fn solve(
        &mut self,
        qp: &OcpQp<NX, NU>,
        params: &QpParams,
        sol: &mut QpSolution<NX, NU>,
    ) -> Result<QpInfo, QpError>;
}
