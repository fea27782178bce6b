//! A primal-dual interior-point method for [`OcpQp`] whose Newton steps are Riccati
//! recursions (the structure HPIPM exploits), allocation-free after construction.
//!
//! Every finite bound is a *row*: a one-sided constraint `c = sigma (v - b) + s >= 0` on one
//! variable `v` (`sigma = +1` for a lower bound, `-1` for an upper one; `s = 0` for the hard
//! input bounds, the slack `s >= 0` of a soft state bound otherwise) with a slack `t`
//! (`c - t = 0`, `t >= 0`) and a multiplier `lam >= 0`; `s >= 0` has its own multiplier
//! `lam_s`. The rows are kept in one flat list (the variable, the side and the bound of each),
//! so every operation on them is one loop. Per Newton step the rows are eliminated scalar by
//! scalar: with `w = lam / t`, a hard row adds `w` to the diagonal of the Hessian of its
//! variable; a soft one, after eliminating its slack, `w (l2 + lam_s / s) / (l2 + w + lam_s / s)`.
//! What is left is an equality-constrained LQ problem with the same dynamics, solved by the
//! backward Riccati recursion
//!
//! ```text
//! P_N = Qt_N,  R_e = Rt_k + B' P_{k+1} B,  K_k = -R_e^-1 B' P_{k+1} A,
//! P_k = Qt_k + K_k' Rt_k K_k + (A + B K_k)' P_{k+1} (A + B K_k)
//! ```
//!
//! and a forward sweep. `P_k` is written as a sum of positive semidefinite terms (equal to
//! `Qt_k + A' P_{k+1} A + (B' P_{k+1} A)' K_k` at this `K_k`): at an active bound `w` grows
//! like `1 / t`, and in the difference form the cancellation of such large terms can leave
//! `P_k` indefinite. For the same reason `R_e` is factored after scaling it to a unit
//! diagonal: next to a `w` of `1e12` the other diagonal entries stay at the size of `R`, and
//! a pivot test relative to the largest entry would call the matrix singular.
//!
//! Mehrotra's predictor-corrector: the predictor aims at `mu = 0`, the centering
//! `sigma = (mu_aff / mu)^3`, and the corrector reuses the factorization (one backward vector
//! pass more). Steps stop 0.995 of the way to the boundary. A step must decrease the mean
//! complementarity, `mu(alpha) <= (1 - alpha / 100) mu`, and keep every product `lam t`,
//! `lam_s s` above `1e-3` times the new mean (the sufficient decrease and the neighbourhood
//! of the long-step path-following method, Wright 1997, ch. 5-6). Mehrotra's second-order
//! term can violate them: when the affine step is short (a variable whose optimal value lies
//! between its bounds, such as the stage at which a bang-bang input switches, in a QP whose
//! input weight is small next to the state weights), the term predicted from it is large and
//! wrong, and the corrected step swings that variable from one bound to the other, iteration
//! after iteration, with `mu` never falling. Such a step is replaced by the plain centering
//! step (target `max(sigma, 0.1) mu`, no second-order term), halved until both conditions
//! hold; its derivative `d mu / d alpha = (sigma - 1) mu < 0` guarantees a step.
//!
//! Once `mu` is below its tolerance the target stays at a tenth of it (only the residuals
//! must still fall; a smaller `mu` would only make the Newton systems worse conditioned). The
//! solve stops when `mu` and the residuals are below their tolerances, or, once the residual
//! has stopped falling (round-off), when it is below the tolerance times `1 +` the size of the
//! QP's linear terms (`q_k`, `r_k`, `c_k`, `x_0`, `l1`).

use super::{OcpQp, QpError, QpInfo, QpParams, QpSolution, QpSolver};
use crate::linalg::kernels::{add, mul, symmetrize, tr_mul};
use crate::linalg::Cholesky;
use alloc::vec;
use alloc::vec::Vec;
use nalgebra::{SMatrix, SVector};

/// Which side of its box a row bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    Lo,
    Hi,
}

impl Side {
    const BOTH: [Side; 2] = [Side::Lo, Side::Hi];

    /// `sigma`: `+1` for a lower bound, `-1` for an upper one.
    fn sign(self) -> f64 {
        match self {
            Side::Lo => 1.0,
            Side::Hi => -1.0,
        }
    }
}

/// The variable of a row: input `u_k[i]` or state `x_k[i]` (`k >= 1`, soft).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Var {
    U(usize, usize),
    X(usize, usize),
}

/// The constant data of a row.
#[derive(Clone, Copy, Debug)]
struct Bound {
    var: Var,
    side: Side,
    /// The bound `b`.
    b: f64,
}

impl Bound {
    fn sign(&self) -> f64 {
        self.side.sign()
    }

    fn soft(&self) -> bool {
        matches!(self.var, Var::X(..))
    }
}

/// The iterate of a row, or its direction: `(lam, t)`, and `(s, lam_s)` of a soft row (zero
/// for a hard one).
#[derive(Clone, Copy, Debug, Default)]
struct RowVars {
    lam: f64,
    t: f64,
    s: f64,
    lam_s: f64,
}

impl RowVars {
    /// `self + a d`.
    fn step(&self, d: &RowVars, a: f64) -> RowVars {
        RowVars {
            lam: self.lam + a * d.lam,
            t: self.t + a * d.t,
            s: self.s + a * d.s,
            lam_s: self.lam_s + a * d.lam_s,
        }
    }

    /// The sum of its complementarity products (`lam t`, and `lam_s s` if `soft`).
    fn complementarity(&self, soft: bool) -> f64 {
        self.lam * self.t + if soft { self.lam_s * self.s } else { 0.0 }
    }

    /// Largest `a <= amax` keeping the iterate `self + a d` non-negative.
    fn max_step(&self, d: &RowVars, soft: bool, amax: f64) -> f64 {
        let a = max_step(self.lam, d.lam, max_step(self.t, d.t, amax));
        if soft {
            max_step(self.s, d.s, max_step(self.lam_s, d.lam_s, a))
        } else {
            a
        }
    }
}

/// A row linearized at the iterate, for the condensation and the recovery.
#[derive(Clone, Copy)]
struct Linearized {
    sigma: f64,
    /// `w = lam / t`.
    w: f64,
    /// `w r_ineq + r_comp / t`, with `r_ineq = c - t` and `r_comp = lam t - target + corr`.
    rho1: f64,
    /// Soft rows: `(l2 + w + lam_s / s, lam_s / s, r_s + rho1 + rho2, rho2)` with the slack's
    /// stationarity `r_s = l1 + l2 s - lam - lam_s` and `rho2 = (lam_s s - target + corr_s) / s`.
    soft: Option<(f64, f64, f64, f64)>,
}

impl Linearized {
    /// `(diagonal, gradient)` additions for the variable of the row.
    fn condense(&self) -> (f64, f64) {
        match self.soft {
            None => (self.w, self.sigma * self.rho1),
            Some((dd, ws, rr, _)) => {
                // w - w^2 / dd, written without the cancellation.
                let l2 = dd - self.w - ws;
                (
                    self.w * (l2 + ws) / dd,
                    self.sigma * self.rho1 - self.sigma * self.w * rr / dd,
                )
            }
        }
    }

    /// The row's direction given the variable's step `dv` (`r_ineq` its current residual).
    fn recover(&self, dv: f64, r_ineq: f64) -> RowVars {
        let (ds, dls) = match self.soft {
            None => (0.0, 0.0),
            Some((dd, ws, rr, rho2)) => {
                let ds = (-rr - self.sigma * self.w * dv) / dd;
                (ds, -ws * ds - rho2)
            }
        };
        RowVars {
            lam: -self.w * (self.sigma * dv + ds) - self.rho1,
            t: self.sigma * dv + ds + r_ineq,
            s: ds,
            lam_s: dls,
        }
    }
}

/// Appends a row for every finite bound of `bounds[first..]` (stage `k`, entry `i`: the
/// variable `var(k, i)`).
fn push_finite<const N: usize>(
    rows: &mut Vec<Bound>,
    side: Side,
    bounds: &[SVector<f64, N>],
    first: usize,
    var: fn(usize, usize) -> Var,
) {
    for (k, b) in bounds.iter().enumerate().skip(first) {
        for (i, b) in b.iter().enumerate() {
            if b.is_finite() {
                rows.push(Bound {
                    var: var(k, i),
                    side,
                    b: *b,
                });
            }
        }
    }
}

/// Largest `a' <= a` with `v + a' dv >= 0` (`a` if `dv >= 0`).
fn max_step(v: f64, dv: f64, a: f64) -> f64 {
    if dv < 0.0 {
        a.min(-v / dv)
    } else {
        a
    }
}

/// Sufficient decrease of `mu` a step must give: `mu(alpha) <= (1 - DECREASE alpha) mu`.
const DECREASE: f64 = 0.01;
/// The neighbourhood of the central path the iterates stay in: every complementarity product
/// at least this fraction of their mean.
const NEIGHBOURHOOD: f64 = 1e-3;
/// The least centering target, as a fraction of the complementarity tolerance.
const MU_FLOOR: f64 = 0.1;
/// The least centering `sigma` of a safeguard step.
const MIN_CENTERING: f64 = 0.1;
/// Halvings of a centering step at most.
const MAX_HALVINGS: usize = 40;
/// Fraction of the way to the boundary a step goes.
const TO_BOUNDARY: f64 = 0.995;

/// The solver's workspace for QPs of `n` intervals.
#[derive(Clone, Debug)]
pub struct RiccatiIpm<const NX: usize, const NU: usize> {
    n: usize,
    /// The finite bounds of the current QP (capacity: every bound of every stage).
    rows: Vec<Bound>,
    /// The number of complementarity pairs among them (two per soft row).
    pairs: usize,
    /// Their iterate, direction, and Mehrotra's second-order terms
    /// `(dlam_aff dt_aff, dlam_s_aff ds_aff)`.
    z: Vec<RowVars>,
    dz: Vec<RowVars>,
    corr: Vec<(f64, f64)>,
    // Residuals of stationarity (u, x) and of the dynamics.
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
    /// The Cholesky factor of `D R_e D` and the scaling `D = diag(R_e)^-1/2` per stage.
    chol: Vec<Cholesky<NU>>,
    scale: Vec<SVector<f64, NU>>,
    // Directions of the inputs, states and dynamics multipliers.
    du: Vec<SVector<f64, NU>>,
    dx: Vec<SVector<f64, NX>>,
    dpi: Vec<SVector<f64, NX>>,
}

/// A Newton direction's target: the complementarity `target` and whether Mehrotra's
/// second-order terms enter.
#[derive(Clone, Copy)]
struct Target {
    mu: f64,
    corrected: bool,
}

impl<const NX: usize, const NU: usize> RiccatiIpm<NX, NU> {
    /// A workspace for `n` intervals.
    pub fn new(n: usize) -> Self {
        let zu = || vec![SVector::<f64, NU>::zeros(); n];
        let zx = || vec![SVector::<f64, NX>::zeros(); n + 1];
        let eye = Cholesky::new(&SMatrix::<f64, NU, NU>::identity(), 0.5)
            .unwrap_or_else(|_| unreachable!("the identity is positive definite"));
        let rows = 2 * n * (NU + NX);
        RiccatiIpm {
            n,
            rows: Vec::with_capacity(rows),
            pairs: 0,
            z: vec![RowVars::default(); rows],
            dz: vec![RowVars::default(); rows],
            corr: vec![(0.0, 0.0); rows],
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
            scale: zu(),
            du: zu(),
            dx: zx(),
            dpi: vec![SVector::zeros(); n],
        }
    }

    /// Number of intervals of the workspace.
    pub fn intervals(&self) -> usize {
        self.n
    }

    /// The value of a row's variable in `sol`.
    fn value(sol: &QpSolution<NX, NU>, var: Var) -> f64 {
        match var {
            Var::U(k, i) => sol.u[k][i],
            Var::X(k, i) => sol.x[k][i],
        }
    }

    /// The step of a row's variable in the current direction.
    fn step_of(&self, var: Var) -> f64 {
        match var {
            Var::U(k, i) => self.du[k][i],
            Var::X(k, i) => self.dx[k][i],
        }
    }

    /// `r_ineq = sigma (v - b) + s - t` of row `j`.
    fn r_ineq(&self, sol: &QpSolution<NX, NU>, j: usize) -> f64 {
        let (row, z) = (&self.rows[j], &self.z[j]);
        row.sign() * (Self::value(sol, row.var) - row.b) + z.s - z.t
    }

    /// Collects the finite bounds of `qp` as rows.
    fn collect_rows(&mut self, qp: &OcpQp<NX, NU>) {
        self.rows.clear();
        for side in Side::BOTH {
            let (u, x) = match side {
                Side::Lo => (&qp.u_lo, &qp.x_lo),
                Side::Hi => (&qp.u_hi, &qp.x_hi),
            };
            push_finite(&mut self.rows, side, u, 0, Var::U);
            // `x_0` is given: its bounds do not count.
            push_finite(&mut self.rows, side, x, 1, Var::X);
        }
        self.pairs = self.rows.iter().map(|r| if r.soft() { 2 } else { 1 }).sum();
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
            sol.x[k + 1] = mul(&qp.a[k], &sol.x[k]) + mul(&qp.b[k], &sol.u[k]) + qp.c[k];
            sol.pi[k] = SVector::zeros();
        }
        for j in 0..self.rows.len() {
            let row = self.rows[j];
            let soft = row.soft();
            let s = if soft { 1.0 } else { 0.0 };
            let c = row.sign() * (Self::value(sol, row.var) - row.b) + s;
            self.z[j] = RowVars {
                lam: 1.0,
                t: c.max(1.0),
                s,
                lam_s: s,
            };
        }
    }

    /// Writes the rows' multipliers and slacks into `sol` (zero where a bound is absent).
    fn store(&self, sol: &mut QpSolution<NX, NU>) {
        for v in sol.lam_u_lo.iter_mut().chain(sol.lam_u_hi.iter_mut()) {
            *v = SVector::zeros();
        }
        for v in sol
            .lam_x_lo
            .iter_mut()
            .chain(sol.lam_x_hi.iter_mut())
            .chain(sol.s_lo.iter_mut())
            .chain(sol.s_hi.iter_mut())
            .chain(sol.lam_s_lo.iter_mut())
            .chain(sol.lam_s_hi.iter_mut())
        {
            *v = SVector::zeros();
        }
        for (row, z) in self.rows.iter().zip(&self.z) {
            match (row.var, row.side) {
                (Var::U(k, i), Side::Lo) => sol.lam_u_lo[k][i] = z.lam,
                (Var::U(k, i), Side::Hi) => sol.lam_u_hi[k][i] = z.lam,
                (Var::X(k, i), Side::Lo) => {
                    sol.lam_x_lo[k][i] = z.lam;
                    sol.s_lo[k][i] = z.s;
                    sol.lam_s_lo[k][i] = z.lam_s;
                }
                (Var::X(k, i), Side::Hi) => {
                    sol.lam_x_hi[k][i] = z.lam;
                    sol.s_hi[k][i] = z.s;
                    sol.lam_s_hi[k][i] = z.lam_s;
                }
            }
        }
    }

    /// The residuals at the iterate; returns `(max residual, mu)`.
    fn residuals(&mut self, qp: &OcpQp<NX, NU>, sol: &QpSolution<NX, NU>) -> (f64, f64) {
        let n = self.n;
        for k in 0..n {
            self.r_u[k] = mul(&qp.r[k], &sol.u[k]) + qp.rv[k] + tr_mul(&qp.b[k], &sol.pi[k]);
            self.r_dyn[k] =
                mul(&qp.a[k], &sol.x[k]) + mul(&qp.b[k], &sol.u[k]) + qp.c[k] - sol.x[k + 1];
        }
        self.r_x[0] = SVector::zeros();
        for k in 1..=n {
            let mut g = mul(&qp.q[k], &sol.x[k]) + qp.qv[k] - sol.pi[k - 1];
            if k < n {
                g += tr_mul(&qp.a[k], &sol.pi[k]);
            }
            self.r_x[k] = g;
        }
        let mut worst = 0.0f64;
        let mut comp = 0.0;
        for j in 0..self.rows.len() {
            let (row, z) = (self.rows[j], self.z[j]);
            // The row's term `-sigma lam` in its variable's stationarity.
            match row.var {
                Var::U(k, i) => self.r_u[k][i] -= row.sign() * z.lam,
                Var::X(k, i) => self.r_x[k][i] -= row.sign() * z.lam,
            }
            worst = worst.max(self.r_ineq(sol, j).abs());
            if row.soft() {
                let r_s = qp.soft_l1 + qp.soft_l2 * z.s - z.lam - z.lam_s;
                worst = worst.max(r_s.abs());
            }
            comp += z.complementarity(row.soft());
        }
        for k in 0..n {
            worst = worst
                .max(self.r_u[k].amax())
                .max(self.r_dyn[k].amax())
                .max(self.r_x[k + 1].amax());
        }
        let m = self.pairs;
        let mu = if m > 0 { comp / m as f64 } else { 0.0 };
        (worst, mu)
    }

    /// Row `j` linearized at the iterate for the direction's target.
    fn linearize(
        &self,
        qp: &OcpQp<NX, NU>,
        sol: &QpSolution<NX, NU>,
        j: usize,
        target: Target,
    ) -> Linearized {
        let (row, z) = (&self.rows[j], &self.z[j]);
        let (cc, cs) = if target.corrected {
            self.corr[j]
        } else {
            (0.0, 0.0)
        };
        let w = z.lam / z.t;
        let r_comp = z.lam * z.t - target.mu + cc;
        let rho1 = w * self.r_ineq(sol, j) + r_comp / z.t;
        let soft = row.soft().then(|| {
            let ws = z.lam_s / z.s;
            let rho2 = (z.lam_s * z.s - target.mu + cs) / z.s;
            let r_s = qp.soft_l1 + qp.soft_l2 * z.s - z.lam - z.lam_s;
            (qp.soft_l2 + w + ws, ws, r_s + rho1 + rho2, rho2)
        });
        Linearized {
            sigma: row.sign(),
            w,
            rho1,
            soft,
        }
    }

    /// Eliminates the rows: Hessian diagonals `h_*` and gradients `g_*`.
    fn condense(&mut self, qp: &OcpQp<NX, NU>, sol: &QpSolution<NX, NU>, target: Target) {
        for k in 0..self.n {
            self.h_u[k] = SVector::zeros();
            self.g_u[k] = self.r_u[k];
            self.h_x[k + 1] = SVector::zeros();
            self.g_x[k + 1] = self.r_x[k + 1];
        }
        for j in 0..self.rows.len() {
            let (dh, dg) = self.linearize(qp, sol, j, target).condense();
            match self.rows[j].var {
                Var::U(k, i) => {
                    self.h_u[k][i] += dh;
                    self.g_u[k][i] += dg;
                }
                Var::X(k, i) => {
                    self.h_x[k][i] += dh;
                    self.g_x[k][i] += dg;
                }
            }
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
            let bp = tr_mul(&qp.b[k], &pn);
            let mut re = qp.r[k] + mul(&bp, &qp.b[k]);
            for i in 0..NU {
                re[(i, i)] += self.h_u[k][i];
            }
            // Scale to a unit diagonal before the factorization (module docs).
            let mut d = SVector::<f64, NU>::zeros();
            for i in 0..NU {
                let rii = re[(i, i)];
                if !(rii > 0.0 && rii.is_finite()) {
                    return Err(QpError::NotConvex { stage: k });
                }
                d[i] = 1.0 / crane_math::sqrt(rii);
            }
            let scaled = SMatrix::<f64, NU, NU>::from_fn(|i, j| d[i] * re[(i, j)] * d[j]);
            let ch = Cholesky::new(&scaled, 1e-14).map_err(|_| QpError::NotConvex { stage: k })?;
            self.chol[k] = ch;
            self.scale[k] = d;
            let se = mul(&bp, &qp.a[k]);
            let mut kk = -se;
            self.solve_re(k, &mut kk);
            self.k[k] = kk;
            self.se[k] = se;
            if k >= 1 {
                // P_k = Qt + K' Rt K + (A + B K)' P (A + B K): the same as
                // Qt + A'PA + (B'PA)' K at the optimal K, but a sum of positive semidefinite
                // terms, so the cancellation of large terms cannot make it indefinite.
                let mut rt = qp.r[k];
                for i in 0..NU {
                    rt[(i, i)] += self.h_u[k][i];
                }
                let acl = add(&qp.a[k], &mul(&qp.b[k], &kk));
                let mut pk = add(
                    &add(&qp.q[k], &tr_mul(&kk, &mul(&rt, &kk))),
                    &tr_mul(&acl, &mul(&pn, &acl)),
                );
                for i in 0..NX {
                    pk[(i, i)] += self.h_x[k][i];
                }
                symmetrize(&mut pk);
                self.p[k] = pk;
            }
        }
        Ok(())
    }

    /// Overwrites `b` with `R_e^-1 b` at stage `k` (`R_e^-1 = D (D R_e D)^-1 D`).
    fn solve_re<const C: usize>(&self, k: usize, b: &mut SMatrix<f64, NU, C>) {
        let d = &self.scale[k];
        for c in 0..C {
            for i in 0..NU {
                b[(i, c)] *= d[i];
            }
        }
        self.chol[k].solve_in_place(b);
        for c in 0..C {
            for i in 0..NU {
                b[(i, c)] *= d[i];
            }
        }
    }

    /// The backward vector pass and forward sweep: `du`, `dx`, `dpi`.
    fn backsolve(&mut self, qp: &OcpQp<NX, NU>) {
        let n = self.n;
        self.pv[n] = self.g_x[n];
        for k in (0..n).rev() {
            let w = mul(&self.p[k + 1], &self.r_dyn[k]) + self.pv[k + 1];
            let mut kf = -(self.g_u[k] + tr_mul(&qp.b[k], &w));
            self.solve_re(k, &mut kf);
            self.kff[k] = kf;
            if k >= 1 {
                self.pv[k] = self.g_x[k] + tr_mul(&qp.a[k], &w) + tr_mul(&self.se[k], &kf);
            }
        }
        self.dx[0] = SVector::zeros();
        for k in 0..n {
            let du = mul(&self.k[k], &self.dx[k]) + self.kff[k];
            self.du[k] = du;
            let dx = mul(&qp.a[k], &self.dx[k]) + mul(&qp.b[k], &du) + self.r_dyn[k];
            self.dx[k + 1] = dx;
            self.dpi[k] = mul(&self.p[k + 1], &dx) + self.pv[k + 1];
        }
    }

    /// One Newton direction for `target` (the factorization in place): condensation, then
    /// [`Self::solve_condensed`].
    fn direction(&mut self, qp: &OcpQp<NX, NU>, sol: &QpSolution<NX, NU>, target: Target) -> f64 {
        self.condense(qp, sol, target);
        self.solve_condensed(qp, sol, target)
    }

    /// The direction of the condensed system: backward pass and forward sweep, the rows'
    /// directions; returns the step `TO_BOUNDARY` of the way to the boundary (at most 1).
    fn solve_condensed(
        &mut self,
        qp: &OcpQp<NX, NU>,
        sol: &QpSolution<NX, NU>,
        target: Target,
    ) -> f64 {
        self.backsolve(qp);
        let mut alpha = 1.0f64;
        for j in 0..self.rows.len() {
            let lin = self.linearize(qp, sol, j, target);
            let dv = self.step_of(self.rows[j].var);
            let d = lin.recover(dv, self.r_ineq(sol, j));
            self.dz[j] = d;
            alpha = self.z[j].max_step(&d, self.rows[j].soft(), alpha);
        }
        if alpha < 1.0 {
            TO_BOUNDARY * alpha
        } else {
            1.0
        }
    }

    /// `(mean, smallest)` complementarity product after a step `alpha` along the current
    /// direction.
    fn products_at(&self, alpha: f64) -> (f64, f64) {
        let m = self.pairs;
        if m == 0 {
            return (0.0, 0.0);
        }
        let mut comp = 0.0;
        let mut least = f64::INFINITY;
        for (row, (z, d)) in self.rows.iter().zip(self.z.iter().zip(&self.dz)) {
            let v = z.step(d, alpha);
            comp += v.complementarity(row.soft());
            least = least.min(v.lam * v.t);
            if row.soft() {
                least = least.min(v.lam_s * v.s);
            }
        }
        (comp / m as f64, least)
    }

    /// Mean complementarity after a step `alpha` along the current direction.
    fn mu_at(&self, alpha: f64) -> f64 {
        self.products_at(alpha).0
    }

    /// True if a step `alpha` along the current direction decreases `mu` enough and keeps
    /// every product above `gamma` times the new mean.
    fn acceptable(&self, alpha: f64, mu: f64, gamma: f64, mu_tolerance: f64) -> bool {
        let (mean, least) = self.products_at(alpha);
        (mean <= (1.0 - DECREASE * alpha) * mu || mean <= mu_tolerance) && least >= gamma * mean
    }

    /// Keeps the current direction's second-order terms for the corrector.
    fn keep_second_order(&mut self) {
        for (c, d) in self.corr.iter_mut().zip(&self.dz) {
            *c = (d.lam * d.t, d.lam_s * d.s);
        }
    }

    /// `iterate += alpha direction`.
    fn take_step(&mut self, sol: &mut QpSolution<NX, NU>, alpha: f64) {
        for k in 0..self.n {
            sol.u[k] += self.du[k] * alpha;
            sol.x[k + 1] += self.dx[k + 1] * alpha;
            sol.pi[k] += self.dpi[k] * alpha;
        }
        for (z, d) in self.z.iter_mut().zip(&self.dz) {
            *z = z.step(d, alpha);
        }
    }
}

/// The size of the QP's linear terms, `max(|q_k|, |r_k|, |c_k|, |x_0|, l1)`: the residual
/// tolerance is relative to `1 +` it (round-off in the residuals grows with it).
fn data_scale<const NX: usize, const NU: usize>(qp: &OcpQp<NX, NU>) -> f64 {
    let amax = |v: f64, m: f64| v.max(m);
    let mut s = qp.x0.amax().max(qp.soft_l1);
    s = qp.qv.iter().map(|v| v.amax()).fold(s, amax);
    s = qp.rv.iter().map(|v| v.amax()).fold(s, amax);
    qp.c.iter().map(|v| v.amax()).fold(s, amax)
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
        self.collect_rows(qp);
        self.initialize(qp, sol);
        let relative_tolerance = params.tolerance * (1.0 + data_scale(qp));
        let mu_tolerance = params.complementarity_tolerance;
        let mut last = f64::INFINITY;
        let mut previous = f64::INFINITY;
        let mut result = Err(QpError::MaxIterations { residual: last });
        for it in 0..=params.max_iterations {
            let (worst, mu) = self.residuals(qp, sol);
            last = worst.max(mu);
            if !last.is_finite() {
                result = Err(QpError::NonFinite);
                break;
            }
            // Converged at the tolerance, or, once the residual has stopped falling (at the
            // round-off of large data), at the tolerance relative to the data's size.
            let stalled = worst > 0.5 * previous;
            if mu <= mu_tolerance
                && (worst <= params.tolerance || (stalled && worst <= relative_tolerance))
            {
                result = Ok(it);
                break;
            }
            previous = worst;
            if it == params.max_iterations {
                result = Err(QpError::MaxIterations { residual: last });
                break;
            }
            // Predictor (affine scaling).
            let affine = Target {
                mu: 0.0,
                corrected: false,
            };
            self.condense(qp, sol, affine);
            if let Err(e) = self.factor(qp) {
                result = Err(e);
                break;
            }
            let alpha_aff = self.solve_condensed(qp, sol, affine);
            if self.rows.is_empty() {
                self.take_step(sol, 1.0);
                continue;
            }
            let mu_aff = self.mu_at(alpha_aff);
            let ratio = if mu > 0.0 {
                (mu_aff / mu).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let sigma = ratio * ratio * ratio;
            self.keep_second_order();
            // The neighbourhood: no product below `gamma` times the mean (or, if one is
            // already, below half its current share).
            let gamma = NEIGHBOURHOOD.min(0.5 * self.products_at(0.0).1 / mu);
            // Below the tolerance `mu` need not fall further (only the residuals must):
            // driving it to zero would only make `w = lam / t` and the Newton systems
            // needlessly ill-conditioned.
            let floor = MU_FLOOR * mu_tolerance;
            let sigma = sigma.max(floor / mu).min(1.0);
            // Corrector, on the same factorization.
            let mut alpha = self.direction(
                qp,
                sol,
                Target {
                    mu: sigma * mu,
                    corrected: true,
                },
            );
            if !self.acceptable(alpha, mu, gamma, mu_tolerance) {
                // The safeguard (module docs): the centering step, shortened until `mu`
                // decreases enough and the products stay in the neighbourhood.
                alpha = self.direction(
                    qp,
                    sol,
                    Target {
                        mu: sigma.max(MIN_CENTERING) * mu,
                        corrected: false,
                    },
                );
                for _ in 0..MAX_HALVINGS {
                    if self.acceptable(alpha, mu, gamma, mu_tolerance) {
                        break;
                    }
                    alpha *= 0.5;
                }
            }
            self.take_step(sol, alpha);
        }
        self.store(sol);
        match result {
            Ok(iterations) => Ok(QpInfo {
                iterations,
                residual: qp.kkt_residual(sol).max(),
            }),
            Err(e) => Err(e),
        }
    }
}
