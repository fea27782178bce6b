//! [`OcpQp`] through the `clarabel` crate's conic interior-point method: the QP written out
//! as one sparse problem `min 1/2 z'Pz + q'z  s.t.  Az + s = b,  s in {0}^me x R+^mi`.
//!
//! The variables are `z = [u_0, x_1, u_1, x_2, ..., u_{N-1}, x_N, slacks]`; the dynamics are
//! the zero-cone rows `x_{k+1} - A_k x_k - B_k u_k = c_k` (with `A_0 x_0` on the right), the
//! finite bounds and `s >= 0` the non-negative rows. Clarabel's duals `y` map to this
//! module's multipliers as `pi_k = -y_k` (dynamics) and `lam = y` (bounds). It allocates
//! per solve: a reference for tests and tools, not the control step.

use super::{OcpQp, QpError, QpInfo, QpParams, QpSolution, QpSolver};
use ::clarabel::algebra::CscMatrix;
use ::clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use alloc::vec::Vec;

/// The `clarabel` backend (stateless: each solve builds its own problem).
#[derive(Clone, Copy, Debug, Default)]
pub struct ClarabelQp;

/// Where a bound row's slack and multiplier go.
#[derive(Clone, Copy)]
enum Slot {
    ULo(usize, usize),
    UHi(usize, usize),
    XLo(usize, usize, usize),
    XHi(usize, usize, usize),
    SLo(usize, usize),
    SHi(usize, usize),
}

impl<const NX: usize, const NU: usize> QpSolver<NX, NU> for ClarabelQp {
    fn solve(
        &mut self,
        qp: &OcpQp<NX, NU>,
        params: &QpParams,
        sol: &mut QpSolution<NX, NU>,
    ) -> Result<QpInfo, QpError> {
        let n = qp.intervals();
        if sol.u.len() != n {
            return Err(QpError::Size);
        }
        let stride = NU + NX;
        let iu = |k: usize, i: usize| k * stride + i;
        let ix = |k: usize, i: usize| (k - 1) * stride + NU + i;
        // Slack variables: one per finite soft bound.
        let mut slacks: Vec<(usize, usize, bool)> = Vec::new();
        for k in 1..=n {
            for i in 0..NX {
                if qp.x_lo[k][i].is_finite() {
                    slacks.push((k, i, false));
                }
                if qp.x_hi[k][i].is_finite() {
                    slacks.push((k, i, true));
                }
            }
        }
        let nz = n * stride + slacks.len();
        let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
        let mut q = alloc::vec![0.0; nz];
        for k in 0..n {
            for i in 0..NU {
                for j in i..NU {
                    pi.push(iu(k, i));
                    pj.push(iu(k, j));
                    pv.push(0.5 * (qp.r[k][(i, j)] + qp.r[k][(j, i)]));
                }
                q[iu(k, i)] = qp.rv[k][i];
            }
        }
        for k in 1..=n {
            for i in 0..NX {
                for j in i..NX {
                    pi.push(ix(k, i));
                    pj.push(ix(k, j));
                    pv.push(0.5 * (qp.q[k][(i, j)] + qp.q[k][(j, i)]));
                }
                q[ix(k, i)] = qp.qv[k][i];
            }
        }
        for s in 0..slacks.len() {
            let z = n * stride + s;
            pi.push(z);
            pj.push(z);
            pv.push(qp.soft_l2);
            q[z] = qp.soft_l1;
        }
        let (mut ai, mut aj, mut av, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut row = 0;
        for k in 0..n {
            let rhs = if k == 0 {
                qp.c[0] + qp.a[0] * qp.x0
            } else {
                qp.c[k]
            };
            for r in 0..NX {
                ai.push(row);
                aj.push(ix(k + 1, r));
                av.push(1.0);
                for j in 0..NU {
                    ai.push(row);
                    aj.push(iu(k, j));
                    av.push(-qp.b[k][(r, j)]);
                }
                if k >= 1 {
                    for j in 0..NX {
                        ai.push(row);
                        aj.push(ix(k, j));
                        av.push(-qp.a[k][(r, j)]);
                    }
                }
                b.push(rhs[r]);
                row += 1;
            }
        }
        let me = row;
        let mut slots = Vec::new();
        for k in 0..n {
            for i in 0..NU {
                if qp.u_lo[k][i].is_finite() {
                    ai.push(row);
                    aj.push(iu(k, i));
                    av.push(-1.0);
                    b.push(-qp.u_lo[k][i]);
                    slots.push(Slot::ULo(k, i));
                    row += 1;
                }
                if qp.u_hi[k][i].is_finite() {
                    ai.push(row);
                    aj.push(iu(k, i));
                    av.push(1.0);
                    b.push(qp.u_hi[k][i]);
                    slots.push(Slot::UHi(k, i));
                    row += 1;
                }
            }
        }
        for (s, &(k, i, hi)) in slacks.iter().enumerate() {
            let z = n * stride + s;
            let sign = if hi { 1.0 } else { -1.0 };
            ai.extend([row, row]);
            aj.extend([ix(k, i), z]);
            av.extend([sign, -1.0]);
            b.push(if hi { qp.x_hi[k][i] } else { -qp.x_lo[k][i] });
            slots.push(if hi {
                Slot::XHi(k, i, z)
            } else {
                Slot::XLo(k, i, z)
            });
            row += 1;
            ai.push(row);
            aj.push(z);
            av.push(-1.0);
            b.push(0.0);
            slots.push(if hi { Slot::SHi(k, i) } else { Slot::SLo(k, i) });
            row += 1;
        }
        let m = row;
        let p_mat = CscMatrix::new_from_triplets(nz, nz, pi, pj, pv);
        let a_mat = CscMatrix::new_from_triplets(m, nz, ai, aj, av);
        let mut cones = Vec::new();
        if me > 0 {
            cones.push(SupportedConeT::ZeroConeT(me));
        }
        if m > me {
            cones.push(SupportedConeT::NonnegativeConeT(m - me));
        }
        let tol = params.tolerance.max(1e-14);
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(params.max_iterations.max(200) as u32)
            .tol_gap_abs(tol)
            .tol_gap_rel(tol)
            .tol_feas(tol)
            .tol_ktratio(1e-8)
            .build()
            .map_err(|_| QpError::Backend {
                status: "invalid settings",
            })?;
        let mut solver =
            DefaultSolver::new(&p_mat, &q, &a_mat, &b, &cones, settings).map_err(|_| {
                QpError::Backend {
                    status: "invalid problem data",
                }
            })?;
        solver.solve();
        let s = &solver.solution;
        match s.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::MaxIterations => {
                return Err(QpError::MaxIterations {
                    residual: s.r_prim.max(s.r_dual),
                })
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return Err(QpError::Backend {
                    status: "primal infeasible",
                })
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                return Err(QpError::Backend {
                    status: "dual infeasible (unbounded)",
                })
            }
            _ => {
                return Err(QpError::Backend {
                    status: "numerical error",
                })
            }
        }
        *sol = QpSolution::new(n);
        sol.x[0] = qp.x0;
        for k in 0..n {
            for i in 0..NU {
                sol.u[k][i] = s.x[iu(k, i)];
            }
            for i in 0..NX {
                sol.x[k + 1][i] = s.x[ix(k + 1, i)];
                sol.pi[k][i] = -s.z[k * NX + i];
            }
        }
        for (r, slot) in slots.iter().enumerate() {
            let y = s.z[me + r];
            match *slot {
                Slot::ULo(k, i) => sol.lam_u_lo[k][i] = y,
                Slot::UHi(k, i) => sol.lam_u_hi[k][i] = y,
                Slot::XLo(k, i, z) => {
                    sol.lam_x_lo[k][i] = y;
                    sol.s_lo[k][i] = s.x[z];
                }
                Slot::XHi(k, i, z) => {
                    sol.lam_x_hi[k][i] = y;
                    sol.s_hi[k][i] = s.x[z];
                }
                Slot::SLo(k, i) => sol.lam_s_lo[k][i] = y,
                Slot::SHi(k, i) => sol.lam_s_hi[k][i] = y,
            }
        }
        Ok(QpInfo {
            iterations: s.iterations as usize,
            residual: qp.kkt_residual(sol).max(),
        })
    }
}
