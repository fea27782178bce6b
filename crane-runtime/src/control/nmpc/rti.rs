//! The real-time iteration (Diehl, Bock and Schloeder 2005): per sampling period one
//! Gauss-Newton QP, from the previous solution shifted by one period and the new estimate as
//! `x_0` (initial-value embedding), so the iterate tracks the moving optimum instead of
//! converging at every instant.

use super::qp::QpInfo;
use super::sqp::{OcpError, OcpInfo, OcpProblem, OcpSolver};
use crate::model::CraneModel;

/// One real-time iteration on `solver` for `prob`, a period `ts` after the previous one:
/// shift, embed `prob.x0`, one QP, full step. The KKT residual reported is the one at the
/// linearization (before the step).
pub fn rti_step<M, const NQ: usize, const NX: usize, const NU: usize>(
    solver: &mut OcpSolver<M, NQ, NX, NU>,
    model: &M::Params,
    prob: &OcpProblem<NX, NU>,
    ts: f64,
) -> Result<OcpInfo, OcpError>
where
    M: CraneModel<NQ, NX, NU>,
{
    solver.shift(ts);
    let terminal = solver.update_terminal(model, prob)?;
    solver.set_initial_state(&prob.x0);
    let kkt = solver.kkt_residual(model, prob)?;
    let QpInfo { iterations, .. } = solver.iterate(model, prob)?;
    Ok(OcpInfo {
        iterations: 1,
        qp_iterations: iterations,
        kkt,
        converged: kkt.max() <= solver.params().tolerance,
        cost: solver.cost(prob),
        terminal,
    })
}
