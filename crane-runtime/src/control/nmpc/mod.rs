//! Nonlinear model predictive control: multiple shooting on the generated model, a
//! Gauss-Newton SQP, real-time iteration by default, and a structure-exploiting QP solver.
//!
//! The problem ([`NmpcParams`] states it in full): minimize
//! `sum_{k<N} h [ (x_k - x_d,k)' Q (x_k - x_d,k) + r |u_k - u_d,k|^2 ] + (x_N - x_d,N)' P_f (x_N - x_d,N)`
//! over `x_{k+1} = RK4_h(x_k, u_k)` from `x_0 = x_hat`, with the input limits as hard bounds
//! and, optionally, the coordinate ranges as soft bounds; `x_d,k`, `u_d,k` are the reference
//! previewed at `t + k h` and its reference input (one setpoint held over the horizon when
//! there is no preview).
//!
//! One file per concern, in the manner of acados' `ocp_nlp`: [`options`] (settings),
//! [`cost`] (objective and terminal weight), [`shooting`] (RK4 and its sensitivities),
//! [`constraints`] (bounds and penalties), [`qp`] (the QP, its interface and solvers),
//! [`sqp`] (the NLP solver, [`OcpSolver`]), [`rti`] (the real-time iteration) and
//! [`controller`] (the law, [`NmpcController`]). Needs `alloc` (workspaces sized by the
//! number of intervals, allocated once).

pub mod constraints;
pub mod controller;
pub mod cost;
pub mod options;
pub mod qp;
pub mod rti;
pub mod shooting;
pub mod sqp;

pub use controller::{NmpcController, NmpcStats};
pub use options::{coordinate_ranges, NmpcMode, NmpcParams, SoftRanges, MAX_INTERVALS};
pub use qp::{KktResidual, OcpQp, QpError, QpInfo, QpParams, QpSolution, QpSolver, QpSolverKind};
pub use sqp::{OcpError, OcpInfo, OcpProblem, OcpSolver};
