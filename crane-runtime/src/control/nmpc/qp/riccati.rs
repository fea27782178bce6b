//! A primal-dual interior-point method for [`OcpQp`] whose Newton steps are Riccati
//! recursions (the structure HPIPM exploits), allocation-free after construction.
//!
//! Every finite bound is a one-sided constraint `c = sigma (v - b) + s >= 0` on one variable
//! `v` (`sigma = +1` for a lower bound, `-1` for an upper one; `s = 0` for the hard input
//! bounds, the slack `s >= 0` of a soft state bound otherwise) with a slack `t` (`c - t = 0`,
//! `t >= 0`) and a multiplier `lam >= 0`; `s >= 0` has its own multiplier `lam_s`. Per
//! Newton step the bound rows are eliminated (scalar by scalar: with `w = lam / t`, a hard
//! bound adds `w` to the diagonal of the Hessian of its variable; a soft one, after
//! eliminating its slack, `w - w^2 / (l2 + w + lam_s / s)`), which leaves an equality-
//! constrained LQ problem with the same dynamics, solved by the backward Riccati recursion
//!
//! ```text
//! P_N = Qt_N,  R_e = Rt_k + B' P_{k+1} B,  K_k = -R_e^-1 B' P_{k+1} A,
//! P_k = Qt_k + A' P_{k+1} A + (B' P_{k+1} A)' K_k
//! ```
//!
//! and a forward sweep. Mehrotra's predictor-corrector: the predictor aims at `mu = 0`, the
//! centering `sigma = (mu_aff / mu)^3`, and the corrector reuses the factorization (one
//! backward vector pass more). Steps stop 0.995 of the way to the boundary.

use super::{OcpQp, QpError, QpInfo, QpParams, QpSolution, QpSolver};
use crate::linalg::Cholesky;
use alloc::vec;
use alloc::vec::Vec;
use nalgebra::{SMatrix, SVector};

/// The solver's workspace for QPs of `n` intervals.
#[derive(Clone, Debug)]
pub struct RiccatiIpm<const NX: usize, const NU: usize> {
    n: usize,
    // Slacks t of the bound rows.
    t_u_lo: Vec<SVector<f64, NU>>,
    t_u_hi: Vec<SVector<f64, NU>>,
    t_x_lo: Vec<SVector<f64, NX>>,
    t_x_hi: Vec<SVector<f64, NX>>,
    // Residuals.
    r_u: Vec<SVector<f64, NU>>,
    r_x: Vec<SVector<f64, NX>>,
    r_dyn: Vec<SVector<f64, NX>>,
    // Condensed Hessian diagonals and gradients.
    h_u: Vec<SVector<f64, NU>>,
    h_x: Vec<SVector<f64, NX>>,
    g_u: Vec<SVector<f64, NU>>,
    g_x: Vec<SVector<f64, NX>>,
    // Riccati factorization.
    p: Vec<SMatrix<f64, NX, NX>>,
    pv: Vec<SVector<f64, NX>>,
    k: Vec<SMatrix<f64, NU, NX>>,
    /// `B' P_{k+1} A` per stage.
    se: Vec<SMatrix<f64, NU, NX>>,
    kff: Vec<SVector<f64, NU>>,
    chol: Vec<Cholesky<NU>>,
    // Directions.
    d: QpSolution<NX, NU>,
    dt_u_lo: Vec<SVector<f64, NU>>,
    dt_u_hi: Vec<SVector<f64, NU>>,
    dt_x_lo: Vec<SVector<f64, NX>>,
    dt_x_hi: Vec<SVector<f64, NX>>,
    // Mehrotra's second-order terms dlam_aff * dt_aff (and dlam_s_aff * ds_aff).
    c_u_lo: Vec<SVector<f64, NU>>,
    c_u_hi: Vec<SVector<f64, NU>>,
    c_x_lo: Vec<SVector<f64, NX>>,
    c_x_hi: Vec<SVector<f64, NX>>,
    c_s_lo: Vec<SVector<f64, NX>>,
    c_s_hi: Vec<SVector<f64, NX>>,
}

/// One one-sided bound row: its data for the condensation and the recovery.
#[derive(Clone, Copy)]
struct Row {
    sigma: f64,
    /// `c - t`.
    r_ineq: f64,
    t: f64,
    lam: f64,
    /// `lam t - target + corr`.
    r_comp: f64,
    /// Soft rows: `(s, lam_s, r_s, lam_s s - target + corr_s, l2)`.
    soft: Option<(f64, f64, f64, f64, f64)>,
}

impl Row {
    /// `(diagonal, gradient)` additions for the variable of the row.
    fn condense(&self) -> (f64, f64) {
        let w = self.lam / self.t;
        let rho1 = w * self.r_ineq + self.r_comp / self.t;
        match self.soft {
            None => (w, self.sigma * rho1),
            Some((s, ls, r_s, rc_s, l2)) => {
                let rho2 = rc_s / s;
                let dd = l2 + w + ls / s;
                (
                    w - w * w / dd,
                    self.sigma * rho1 - self.sigma * w * (r_s + rho1 + rho2) / dd,
                )
            }
        }
    }

    /// `(dlam, dt, ds, dlam_s)` given the variable's step `dv`.
    fn recover(&self, dv: f64) -> (f64, f64, f64, f64) {
        let w = self.lam / self.t;
        let rho1 = w * self.r_ineq + self.r_comp / self.t;
        let (ds, dls) = match self.soft {
            None => (0.0, 0.0),
            Some((s, ls, r_s, rc_s, l2)) => {
                let rho2 = rc_s / s;
                let dd = l2 + w + ls / s;
                let ds = (-r_s - rho1 - rho2 - self.sigma * w * dv) / dd;
                (ds, -(ls / s) * ds - rho2)
            }
        };
        let dl = -w * (self.sigma * dv + ds) - rho1;
        let dt = self.sigma * dv + ds + self.r_ineq;
        (dl, dt, ds, dls)
    }
}

/// Largest `a <= 1` with `v + a dv >= 0` (1 if `dv >= 0`).
fn max_step(v: f64, dv: f64, a: f64) -> f64 {
    if dv < 0.0 {
        a.min(-v / dv)
    } else {
        a
    }
}

impl<const NX: usize, const NU: usize> RiccatiIpm<NX, NU> {
    /// A workspace for `n` intervals.
    pub fn new(n: usize) -> Self {
        let zu = || vec![SVector::<f64, NU>::zeros(); n];
        let zx = || vec![SVector::<f64, NX>::zeros(); n + 1];
        let eye = Cholesky::new(&SMatrix::<f64, NU, NU>::identity(), 0.5)
            .unwrap_or_else(|_| unreachable!("the identity is positive definite"));
        RiccatiIpm {
            n,
            t_u_lo: zu(),
            t_u_hi: zu(),
            t_x_lo: zx(),
            t_x_hi: zx(),
            r_u: zu(),
            r_x: zx(),
            r_dyn: vec![SVector::zeros(); n],
            h_u: zu(),
            h_x: zx(),
            g_u: zu(),
            g_x: zx(),
            p: vec![SMatrix::zeros(); n + 1],
            pv: zx(),
            k: vec![SMatrix::zeros(); n],
            se: vec![SMatrix::zeros(); n],
            kff: zu(),
            chol: vec![eye; n],
            d: QpSolution::new(n),
            dt_u_lo: zu(),
            dt_u_hi: zu(),
            dt_x_lo: zx(),
            dt_x_hi: zx(),
            c_u_lo: zu(),
            c_u_hi: zu(),
            c_x_lo: zx(),
            c_x_hi: zx(),
            c_s_lo: zx(),
            c_s_hi: zx(),
        }
    }

    /// Number of intervals of the workspace.
    pub fn intervals(&self) -> usize {
        self.n
    }

    /// The starting point: inputs at zero (projected on their bounds), states by forward
    /// simulation, `t = max(c, 1)`, `lam = 1`, slacks and their multipliers 1.
    fn initialize(&mut self, qp: &OcpQp<NX, NU>, sol: &mut QpSolution<NX, NU>) {
        let n = self.n;
        sol.x[0] = qp.x0;
        for k in 0..n {
            for i in 0..NU {
                sol.u[k][i] = 0.0f64.clamp(
                    qp.u_lo[k][i].min(qp.u_hi[k][i]),
                    qp.u_hi[k][i].max(qp.u_lo[k][i]),
                );
            }
            sol.x[k + 1] = qp.a[k] * sol.x[k] + qp.b[k] * sol.u[k] + qp.c[k];
            sol.pi[k] = SVector::zeros();
        }
        for k in 0..n {
            for i in 0..NU {
                let u = sol.u[k][i];
                init_row(
                    qp.u_lo[k][i],
                    u - qp.u_lo[k][i],
                    &mut self.t_u_lo[k][i],
                    &mut sol.lam_u_lo[k][i],
                );
                init_row(
                    qp.u_hi[k][i],
                    qp.u_hi[k][i] - u,
                    &mut self.t_u_hi[k][i],
                    &mut sol.lam_u_hi[k][i],
                );
            }
        }
        for k in 0..=n {
            for i in 0..NX {
                let x = sol.x[k][i];
                for (b, c, t, lam, s, ls) in [
                    (
                        qp.x_lo[k][i],
                        x - qp.x_lo[k][i] + 1.0,
                        &mut self.t_x_lo[k][i],
                        &mut sol.lam_x_lo[k][i],
                        &mut sol.s_lo[k][i],
                        &mut sol.lam_s_lo[k][i],
                    ),
                    (
                        qp.x_hi[k][i],
                        qp.x_hi[k][i] - x + 1.0,
                        &mut self.t_x_hi[k][i],
                        &mut sol.lam_x_hi[k][i],
                        &mut sol.s_hi[k][i],
                        &mut sol.lam_s_hi[k][i],
                    ),
                ] {
                    if k >= 1 && b.is_finite() {
                        *t = c.max(1.0);
                        *lam = 1.0;
                        *s = 1.0;
                        *ls = 1.0;
                    } else {
                        *t = 1.0;
                        *lam = 0.0;
                        *s = 0.0;
                        *ls = 0.0;
                    }
                }
            }
        }
    }

    /// The residuals at `sol`; returns `(max residual, mu, number of complementarity pairs)`.
    fn residuals(&mut self, qp: &OcpQp<NX, NU>, sol: &QpSolution<NX, NU>) -> (f64, f64, usize) {
        let n = self.n;
        let mut worst = 0.0f64;
        let mut comp = 0.0;
        let mut m = 0usize;
        for k in 0..n {
            self.r_u[k] = qp.r[k] * sol.u[k] + qp.rv[k] + qp.b[k].transpose() * sol.pi[k]
                - sol.lam_u_lo[k]
                + sol.lam_u_hi[k];
            self.r_dyn[k] = qp.a[k] * sol.x[k] + qp.b[k] * sol.u[k] + qp.c[k] - sol.x[k + 1];
            worst = worst.max(self.r_u[k].amax()).max(self.r_dyn[k].amax());
            for i in 0..NU {
                if qp.u_lo[k][i].is_finite() {
                    let r = sol.u[k][i] - qp.u_lo[k][i] - self.t_u_lo[k][i];
                    worst = worst.max(r.abs());
                    comp += sol.lam_u_lo[k][i] * self.t_u_lo[k][i];
                    m += 1;
                }
                if qp.u_hi[k][i].is_finite() {
                    let r = qp.u_hi[k][i] - sol.u[k][i] - self.t_u_hi[k][i];
                    worst = worst.max(r.abs());
                    comp += sol.lam_u_hi[k][i] * self.t_u_hi[k][i];
                    m += 1;
                }
            }
        }
        self.r_x[0] = SVector::zeros();
        for k in 1..=n {
            let mut g =
                qp.q[k] * sol.x[k] + qp.qv[k] - sol.pi[k - 1] - sol.lam_x_lo[k] + sol.lam_x_hi[k];
            if k < n {
                g += qp.a[k].transpose() * sol.pi[k];
            }
            self.r_x[k] = g;
            worst = worst.max(g.amax());
            for i in 0..NX {
                if qp.x_lo[k][i].is_finite() {
                    let s = sol.s_lo[k][i];
                    let r = sol.x[k][i] - qp.x_lo[k][i] + s - self.t_x_lo[k][i];
                    let rs = qp.soft_l1 + qp.soft_l2 * s - sol.lam_x_lo[k][i] - sol.lam_s_lo[k][i];
                    worst = worst.max(r.abs()).max(rs.abs());
                    comp += sol.lam_x_lo[k][i] * self.t_x_lo[k][i] + sol.lam_s_lo[k][i] * s;
                    m += 2;
                }
                if qp.x_hi[k][i].is_finite() {
                    let s = sol.s_hi[k][i];
                    let r = qp.x_hi[k][i] - sol.x[k][i] + s - self.t_x_hi[k][i];
                    let rs = qp.soft_l1 + qp.soft_l2 * s - sol.lam_x_hi[k][i] - sol.lam_s_hi[k][i];
                    worst = worst.max(r.abs()).max(rs.abs());
                    comp += sol.lam_x_hi[k][i] * self.t_x_hi[k][i] + sol.lam_s_hi[k][i] * s;
                    m += 2;
                }
            }
        }
        let mu = if m > 0 { comp / m as f64 } else { 0.0 };
        (worst, mu, m)
    }

    /// The rows of input `i` at stage `k`: `(lower, upper)`, `None` where the bound is absent.
    fn u_rows(
        &self,
        qp: &OcpQp<NX, NU>,
        sol: &QpSolution<NX, NU>,
        k: usize,
        i: usize,
        target: f64,
        corr: bool,
    ) -> [Option<Row>; 2] {
        let u = sol.u[k][i];
        let row = |b: f64, sigma: f64, t: f64, lam: f64, cc: f64| {
            b.is_finite().then_some(Row {
                sigma,
                r_ineq: sigma * (u - b) - t,
                t,
                lam,
                r_comp: lam * t - target + if corr { cc } else { 0.0 },
                soft: None,
            })
        };
        [
            row(
                qp.u_lo[k][i],
                1.0,
                self.t_u_lo[k][i],
                sol.lam_u_lo[k][i],
                self.c_u_lo[k][i],
            ),
            row(
                qp.u_hi[k][i],
                -1.0,
                self.t_u_hi[k][i],
                sol.lam_u_hi[k][i],
                self.c_u_hi[k][i],
            ),
        ]
    }

    /// The rows of state `i` at stage `k >= 1`: `(lower, upper)`.
    fn x_rows(
        &self,
        qp: &OcpQp<NX, NU>,
        sol: &QpSolution<NX, NU>,
        k: usize,
        i: usize,
        target: f64,
        corr: bool,
    ) -> [Option<Row>; 2] {
        let x = sol.x[k][i];
        let row = |b: f64, sigma: f64, t: f64, lam: f64, s: f64, ls: f64, cc: f64, cs: f64| {
            b.is_finite().then_some(Row {
                sigma,
                r_ineq: sigma * (x - b) + s - t,
                t,
                lam,
                r_comp: lam * t - target + if corr { cc } else { 0.0 },
                soft: Some((
                    s,
                    ls,
                    qp.soft_l1 + qp.soft_l2 * s - lam - ls,
                    ls * s - target + if corr { cs } else { 0.0 },
                    qp.soft_l2,
                )),
            })
        };
        [
            row(
                qp.x_lo[k][i],
                1.0,
                self.t_x_lo[k][i],
                sol.lam_x_lo[k][i],
                sol.s_lo[k][i],
                sol.lam_s_lo[k][i],
                self.c_x_lo[k][i],
                self.c_s_lo[k][i],
            ),
            row(
                qp.x_hi[k][i],
                -1.0,
                self.t_x_hi[k][i],
                sol.lam_x_hi[k][i],
                sol.s_hi[k][i],
                sol.lam_s_hi[k][i],
                self.c_x_hi[k][i],
                self.c_s_hi[k][i],
            ),
        ]
    }

    /// Eliminates the bound rows: Hessian diagonals `h_*` and gradients `g_*`.
    fn condense(&mut self, qp: &OcpQp<NX, NU>, sol: &QpSolution<NX, NU>, target: f64, corr: bool) {
        let n = self.n;
        for k in 0..n {
            let mut h = SVector::<f64, NU>::zeros();
            let mut g = self.r_u[k];
            for i in 0..NU {
                for row in self
                    .u_rows(qp, sol, k, i, target, corr)
                    .into_iter()
                    .flatten()
                {
                    let (dh, dg) = row.condense();
                    h[i] += dh;
                    g[i] += dg;
                }
            }
            self.h_u[k] = h;
            self.g_u[k] = g;
        }
        for k in 1..=n {
            let mut h = SVector::<f64, NX>::zeros();
            let mut g = self.r_x[k];
            for i in 0..NX {
                for row in self
                    .x_rows(qp, sol, k, i, target, corr)
                    .into_iter()
                    .flatten()
                {
                    let (dh, dg) = row.condense();
                    h[i] += dh;
                    g[i] += dg;
                }
            }
            self.h_x[k] = h;
            self.g_x[k] = g;
        }
    }

    /// The backward Riccati factorization with the condensed Hessians.
    fn factor(&mut self, qp: &OcpQp<NX, NU>) -> Result<(), QpError> {
        let n = self.n;
        let mut p = qp.q[n];
        for i in 0..NX {
            p[(i, i)] += self.h_x[n][i];
        }
        self.p[n] = p;
        for k in (0..n).rev() {
            let pn = self.p[k + 1];
            let bp = qp.b[k].transpose() * pn;
            let mut re = qp.r[k] + bp * qp.b[k];
            for i in 0..NU {
                re[(i, i)] += self.h_u[k][i];
            }
            let se = bp * qp.a[k];
            let ch = Cholesky::new(&re, 1e-14).map_err(|_| QpError::NotConvex { stage: k })?;
            let mut kk = -se;
            ch.solve_in_place(&mut kk);
            self.k[k] = kk;
            self.se[k] = se;
            self.chol[k] = ch;
            if k >= 1 {
                let mut pk = qp.q[k] + qp.a[k].transpose() * pn * qp.a[k] + se.transpose() * kk;
                for i in 0..NX {
                    pk[(i, i)] += self.h_x[k][i];
                }
                self.p[k] = (pk + pk.transpose()) * 0.5;
            }
        }
        Ok(())
    }

    /// The backward vector pass and forward sweep: `d.x`, `d.u`, `d.pi`.
    fn backsolve(&mut self, qp: &OcpQp<NX, NU>) {
        let n = self.n;
        self.pv[n] = self.g_x[n];
        for k in (0..n).rev() {
            let w = self.p[k + 1] * self.r_dyn[k] + self.pv[k + 1];
            let mut kf = -(self.g_u[k] + qp.b[k].transpose() * w);
            self.chol[k].solve_in_place(&mut kf);
            self.kff[k] = kf;
            if k >= 1 {
                self.pv[k] = self.g_x[k] + qp.a[k].transpose() * w + self.se[k].transpose() * kf;
            }
        }
        self.d.x[0] = SVector::zeros();
        for k in 0..n {
            let du = self.k[k] * self.d.x[k] + self.kff[k];
            self.d.u[k] = du;
            let dx = qp.a[k] * self.d.x[k] + qp.b[k] * du + self.r_dyn[k];
            self.d.x[k + 1] = dx;
            self.d.pi[k] = self.p[k + 1] * dx + self.pv[k + 1];
        }
    }

    /// The bound rows' directions from `d.x`, `d.u`, and the largest step to the boundary
    /// (times `tau`, at most 1).
    fn recover(
        &mut self,
        qp: &OcpQp<NX, NU>,
        sol: &QpSolution<NX, NU>,
        target: f64,
        corr: bool,
        tau: f64,
    ) -> f64 {
        let n = self.n;
        let mut alpha = 1.0f64;
        for k in 0..n {
            for i in 0..NU {
                let rows = self.u_rows(qp, sol, k, i, target, corr);
                let dv = self.d.u[k][i];
                if let Some(row) = rows[0] {
                    let (dl, dt, _, _) = row.recover(dv);
                    self.d.lam_u_lo[k][i] = dl;
                    self.dt_u_lo[k][i] = dt;
                    alpha = max_step(row.t, dt, max_step(row.lam, dl, alpha));
                }
                if let Some(row) = rows[1] {
                    let (dl, dt, _, _) = row.recover(dv);
                    self.d.lam_u_hi[k][i] = dl;
                    self.dt_u_hi[k][i] = dt;
                    alpha = max_step(row.t, dt, max_step(row.lam, dl, alpha));
                }
            }
        }
        for k in 1..=n {
            for i in 0..NX {
                let rows = self.x_rows(qp, sol, k, i, target, corr);
                let dv = self.d.x[k][i];
                if let Some(row) = rows[0] {
                    let (dl, dt, ds, dls) = row.recover(dv);
                    self.d.lam_x_lo[k][i] = dl;
                    self.dt_x_lo[k][i] = dt;
                    self.d.s_lo[k][i] = ds;
                    self.d.lam_s_lo[k][i] = dls;
                    let (s, ls) = (sol.s_lo[k][i], sol.lam_s_lo[k][i]);
                    alpha = max_step(row.t, dt, max_step(row.lam, dl, alpha));
                    alpha = max_step(s, ds, max_step(ls, dls, alpha));
                }
                if let Some(row) = rows[1] {
                    let (dl, dt, ds, dls) = row.recover(dv);
                    self.d.lam_x_hi[k][i] = dl;
                    self.dt_x_hi[k][i] = dt;
                    self.d.s_hi[k][i] = ds;
                    self.d.lam_s_hi[k][i] = dls;
                    let (s, ls) = (sol.s_hi[k][i], sol.lam_s_hi[k][i]);
                    alpha = max_step(row.t, dt, max_step(row.lam, dl, alpha));
                    alpha = max_step(s, ds, max_step(ls, dls, alpha));
                }
            }
        }
        if alpha < 1.0 {
            (tau * alpha).min(1.0)
        } else {
            1.0
        }
    }

    /// Mean complementarity after a step `alpha` along the current directions, and the
    /// second-order terms for the corrector.
    fn affine_mu(
        &mut self,
        qp: &OcpQp<NX, NU>,
        sol: &QpSolution<NX, NU>,
        alpha: f64,
        m: usize,
    ) -> f64 {
        let n = self.n;
        let mut comp = 0.0;
        for k in 0..n {
            for i in 0..NU {
                if qp.u_lo[k][i].is_finite() {
                    let (l, dl, t, dt) = (
                        sol.lam_u_lo[k][i],
                        self.d.lam_u_lo[k][i],
                        self.t_u_lo[k][i],
                        self.dt_u_lo[k][i],
                    );
                    comp += (l + alpha * dl) * (t + alpha * dt);
                    self.c_u_lo[k][i] = dl * dt;
                }
                if qp.u_hi[k][i].is_finite() {
                    let (l, dl, t, dt) = (
                        sol.lam_u_hi[k][i],
                        self.d.lam_u_hi[k][i],
                        self.t_u_hi[k][i],
                        self.dt_u_hi[k][i],
                    );
                    comp += (l + alpha * dl) * (t + alpha * dt);
                    self.c_u_hi[k][i] = dl * dt;
                }
            }
        }
        for k in 1..=n {
            for i in 0..NX {
                if qp.x_lo[k][i].is_finite() {
                    let (l, dl, t, dt) = (
                        sol.lam_x_lo[k][i],
                        self.d.lam_x_lo[k][i],
                        self.t_x_lo[k][i],
                        self.dt_x_lo[k][i],
                    );
                    let (s, ds, ls, dls) = (
                        sol.s_lo[k][i],
                        self.d.s_lo[k][i],
                        sol.lam_s_lo[k][i],
                        self.d.lam_s_lo[k][i],
                    );
                    comp +=
                        (l + alpha * dl) * (t + alpha * dt) + (ls + alpha * dls) * (s + alpha * ds);
                    self.c_x_lo[k][i] = dl * dt;
                    self.c_s_lo[k][i] = dls * ds;
                }
                if qp.x_hi[k][i].is_finite() {
                    let (l, dl, t, dt) = (
                        sol.lam_x_hi[k][i],
                        self.d.lam_x_hi[k][i],
                        self.t_x_hi[k][i],
                        self.dt_x_hi[k][i],
                    );
                    let (s, ds, ls, dls) = (
                        sol.s_hi[k][i],
                        self.d.s_hi[k][i],
                        sol.lam_s_hi[k][i],
                        self.d.lam_s_hi[k][i],
                    );
                    comp +=
                        (l + alpha * dl) * (t + alpha * dt) + (ls + alpha * dls) * (s + alpha * ds);
                    self.c_x_hi[k][i] = dl * dt;
                    self.c_s_hi[k][i] = dls * ds;
                }
            }
        }
        if m > 0 {
            comp / m as f64
        } else {
            0.0
        }
    }

    /// `sol += alpha d` (and the row slacks).
    fn take_step(&mut self, qp: &OcpQp<NX, NU>, sol: &mut QpSolution<NX, NU>, alpha: f64) {
        let n = self.n;
        for k in 0..n {
            sol.u[k] += self.d.u[k] * alpha;
            sol.x[k + 1] += self.d.x[k + 1] * alpha;
            sol.pi[k] += self.d.pi[k] * alpha;
            for i in 0..NU {
                if qp.u_lo[k][i].is_finite() {
                    sol.lam_u_lo[k][i] += alpha * self.d.lam_u_lo[k][i];
                    self.t_u_lo[k][i] += alpha * self.dt_u_lo[k][i];
                }
                if qp.u_hi[k][i].is_finite() {
                    sol.lam_u_hi[k][i] += alpha * self.d.lam_u_hi[k][i];
                    self.t_u_hi[k][i] += alpha * self.dt_u_hi[k][i];
                }
            }
        }
        for k in 1..=n {
            for i in 0..NX {
                if qp.x_lo[k][i].is_finite() {
                    sol.lam_x_lo[k][i] += alpha * self.d.lam_x_lo[k][i];
                    self.t_x_lo[k][i] += alpha * self.dt_x_lo[k][i];
                    sol.s_lo[k][i] += alpha * self.d.s_lo[k][i];
                    sol.lam_s_lo[k][i] += alpha * self.d.lam_s_lo[k][i];
                }
                if qp.x_hi[k][i].is_finite() {
                    sol.lam_x_hi[k][i] += alpha * self.d.lam_x_hi[k][i];
                    self.t_x_hi[k][i] += alpha * self.dt_x_hi[k][i];
                    sol.s_hi[k][i] += alpha * self.d.s_hi[k][i];
                    sol.lam_s_hi[k][i] += alpha * self.d.lam_s_hi[k][i];
                }
            }
        }
    }
}

fn init_row(b: f64, c: f64, t: &mut f64, lam: &mut f64) {
    if b.is_finite() {
        *t = c.max(1.0);
        *lam = 1.0;
    } else {
        *t = 1.0;
        *lam = 0.0;
    }
}

fn qp_is_finite<const NX: usize, const NU: usize>(qp: &OcpQp<NX, NU>) -> bool {
    let fin = |v: &f64| v.is_finite();
    let no_nan = |v: &f64| !v.is_nan();
    qp.x0.iter().all(fin)
        && qp.a.iter().all(|m| m.iter().all(fin))
        && qp.b.iter().all(|m| m.iter().all(fin))
        && qp.c.iter().all(|m| m.iter().all(fin))
        && qp.q.iter().all(|m| m.iter().all(fin))
        && qp.qv.iter().all(|m| m.iter().all(fin))
        && qp.r.iter().all(|m| m.iter().all(fin))
        && qp.rv.iter().all(|m| m.iter().all(fin))
        && qp.u_lo.iter().chain(&qp.u_hi).all(|m| m.iter().all(no_nan))
        && qp.x_lo.iter().chain(&qp.x_hi).all(|m| m.iter().all(no_nan))
        && qp.soft_l1.is_finite()
        && qp.soft_l2.is_finite()
        && qp.soft_l1 >= 0.0
        && qp.soft_l2 >= 0.0
}

impl<const NX: usize, const NU: usize> QpSolver<NX, NU> for RiccatiIpm<NX, NU> {
    fn solve(
        &mut self,
        qp: &OcpQp<NX, NU>,
        params: &QpParams,
        sol: &mut QpSolution<NX, NU>,
    ) -> Result<QpInfo, QpError> {
        if qp.intervals() != self.n || sol.u.len() != self.n {
            return Err(QpError::Size);
        }
        if !qp_is_finite(qp) {
            return Err(QpError::NonFinite);
        }
        self.initialize(qp, sol);
        let mut last = f64::INFINITY;
        for it in 0..=params.max_iterations {
            let (worst, mu, m) = self.residuals(qp, sol);
            last = worst.max(mu);
            if !last.is_finite() {
                return Err(QpError::NonFinite);
            }
            if worst <= params.tolerance && mu <= params.complementarity_tolerance {
                return Ok(QpInfo {
                    iterations: it,
                    residual: qp.kkt_residual(sol).max(),
                });
            }
            if it == params.max_iterations {
                break;
            }
            // Predictor (affine scaling).
            self.condense(qp, sol, 0.0, false);
            self.factor(qp)?;
            self.backsolve(qp);
            if m == 0 {
                self.take_step(qp, sol, 1.0);
                continue;
            }
            let alpha_aff = self.recover(qp, sol, 0.0, false, 1.0);
            let mu_aff = self.affine_mu(qp, sol, alpha_aff, m);
            let ratio = if mu > 0.0 {
                (mu_aff / mu).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let sigma = ratio * ratio * ratio;
            // Corrector, on the same factorization.
            self.condense(qp, sol, sigma * mu, true);
            self.backsolve(qp);
            let alpha = self.recover(qp, sol, sigma * mu, true, 0.995);
            self.take_step(qp, sol, alpha);
        }
        Err(QpError::MaxIterations { residual: last })
    }
}
