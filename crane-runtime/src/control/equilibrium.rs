//! The reference input `u_ref`: the input that makes the model follow `x_d` where it can.
//!
//! Solves the rows of `f(x_d) + g(x_d) u = x_d'` that belong to the accelerations of the
//! actuated coordinates (`InputInfo::drives`) in the least-squares sense. For a constant
//! setpoint (`x_d' = 0`) this is the equilibrium input `u_eq(x_d)`: zero for the
//! tower crane at rest, the gravity-holding torque for cranes whose actuated joints carry
//! weight. For a moving reference it adds the friction, Coriolis and inertia feedforward of the
//! actuated joints, so tracking does not need a steady error to push the motors.

use crate::linalg::solve_partial_pivoting;
use crate::model::{CraneModel, DynamicsError};
use nalgebra::{SMatrix, SVector};

/// `u` minimizing `sum over actuated acceleration rows of (f + g u - x_d')^2`.
///
/// Rows are those of `2 drives + 1` for each input. The normal equations
/// `(G'G + eps I) u = G' r` are solved by Cholesky with `eps = 1e-13 trace(G'G)`: negligible
/// for a well-posed actuated block, and it picks the small-norm solution (instead of a
/// blow-up) when an input does not reach its row.
pub fn reference_input<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x_d: &SVector<f64, NX>,
    xdot_d: &SVector<f64, NX>,
) -> Result<SVector<f64, NU>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let f = M::f(p, x_d)?;
    let g = M::g(p, x_d)?;
    let inputs = M::info().inputs;
    let mut ga = SMatrix::<f64, NU, NU>::zeros();
    let mut rhs = SVector::<f64, NU>::zeros();
    for (row, info) in inputs.iter().take(NU).enumerate() {
        let i = 2 * info.drives + 1;
        if i >= NX {
            continue;
        }
        for j in 0..NU {
            ga[(row, j)] = g[(i, j)];
        }
        rhs[row] = xdot_d[i] - f[i];
    }
    let normal = ga.transpose() * ga;
    let trace = normal.trace();
    if !trace.is_finite() {
        return Err(DynamicsError::NonFiniteOutput { what: "u" });
    }
    if trace == 0.0 {
        return Ok(SVector::zeros());
    }
    let regularized = normal + SMatrix::<f64, NU, NU>::identity() * (1e-13 * trace);
    let u = match regularized.cholesky() {
        Some(ch) => ch.solve(&(ga.transpose() * rhs)),
        None => return Err(DynamicsError::NonFiniteOutput { what: "u" }),
    };
    if u.iter().all(|v| v.is_finite()) {
        Ok(u)
    } else {
        Err(DynamicsError::NonFiniteOutput { what: "u" })
    }
}

/// The equilibrium input `u_eq(x_d)`: [`reference_input`] with `x_d' = 0`.
pub fn equilibrium_input<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x_d: &SVector<f64, NX>,
) -> Result<SVector<f64, NU>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    reference_input::<M, NQ, NX, NU>(p, x_d, &SVector::zeros())
}

/// A setpoint the crane can actually follow: `x_d` with its unactuated coordinates replaced by
/// the quasi-static values the commanded motion requires, and the input that holds it.
///
/// Solves all `NQ` acceleration rows of `f(x) + g(x) u = x_d'` for the `NU` inputs and the
/// `NQ - NU` unactuated coordinates (Newton, Jacobian from [`CraneModel::linearize`], at most
/// 8 steps), keeping the actuated coordinates and all velocities of `x_d`. For a setpoint at
/// rest this is the equilibrium (for the tower crane: zero swing, `x_d` unchanged); for a
/// moving reference it is the swing that accelerates the payload with the trolley (about
/// `-a/g`), which a reference with zero swing would ask the controller to fight.
/// Falls back to `(x_d, reference_input)` when the model has no unactuated coordinate, or
/// when Newton does not converge.
pub fn consistent_setpoint<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x_d: &SVector<f64, NX>,
    xdot_d: &SVector<f64, NX>,
) -> Result<(SVector<f64, NX>, SVector<f64, NU>), DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    match solve_consistent_setpoint::<M, NQ, NX, NU>(p, x_d, xdot_d)? {
        Some(solved) => Ok(solved),
        None => Ok((*x_d, reference_input::<M, NQ, NX, NU>(p, x_d, xdot_d)?)),
    }
}

/// A setpoint and the input that holds it.
pub(crate) type SetpointAndInput<const NX: usize, const NU: usize> =
    (SVector<f64, NX>, SVector<f64, NU>);

/// [`consistent_setpoint`], `None` where it falls back because Newton failed (a singular
/// Jacobian, a non-finite step, no convergence in 8 steps); a model without unactuated
/// coordinates gets `x_d` and its reference input, as a solution.
pub(crate) fn solve_consistent_setpoint<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x_d: &SVector<f64, NX>,
    xdot_d: &SVector<f64, NX>,
) -> Result<Option<SetpointAndInput<NX, NU>>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let u0 = reference_input::<M, NQ, NX, NU>(p, x_d, xdot_d)?;
    let inputs = M::info().inputs;
    // Unknown j: input j for j < NU, then the unactuated coordinates in order.
    let mut unknown_coord = [usize::MAX; NQ];
    let mut n_unact = 0;
    for c in 0..NQ {
        if !inputs.iter().any(|i| i.drives == c) {
            if NU + n_unact >= NQ {
                return Ok(Some((*x_d, u0)));
            }
            unknown_coord[NU + n_unact] = c;
            n_unact += 1;
        }
    }
    if n_unact == 0 || NU + n_unact != NQ {
        return Ok(Some((*x_d, u0)));
    }
    let mut x = *x_d;
    let mut u = u0;
    for _ in 0..8 {
        let lin = M::linearize(p, &x, &u)?;
        let mut jac = SMatrix::<f64, NQ, NQ>::zeros();
        let mut res = SMatrix::<f64, NQ, 1>::zeros();
        for row in 0..NQ {
            let i = 2 * row + 1;
            res[row] = lin.xdot[i] - xdot_d[i];
            for j in 0..NQ {
                jac[(row, j)] = if j < NU {
                    lin.b[(i, j)]
                } else {
                    lin.a[(i, 2 * unknown_coord[j])]
                };
            }
        }
        let step = match solve_partial_pivoting(jac, res) {
            Some(s) => s,
            None => return Ok(None),
        };
        for j in 0..NQ {
            if j < NU {
                u[j] -= step[j];
            } else {
                x[2 * unknown_coord[j]] -= step[j];
            }
        }
        if !(x.iter().all(|v| v.is_finite()) && u.iter().all(|v| v.is_finite())) {
            return Ok(None);
        }
        if step.amax() < 1e-12 {
            return Ok(Some((x, u)));
        }
    }
    let r = M::xdot(p, &x, &u)?;
    let worst = (0..NQ)
        .map(|c| (r[2 * c + 1] - xdot_d[2 * c + 1]).abs())
        .fold(0.0, f64::max);
    Ok((worst < 1e-8).then_some((x, u)))
}
