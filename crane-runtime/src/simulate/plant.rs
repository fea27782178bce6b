//! The simulated crane: the full nonlinear model under a zero-order hold.
//!
//! The plant owns its own parameters, which may differ from the controller's model (the
//! robustness runs of paper Table 2 change the trolley mass in the plant only).

use crate::integrate::rk4_period;
use crate::linalg::kernels::all_finite;
use crate::model::{CraneModel, DynamicsError};
use core::fmt;
use core::marker::PhantomData;
use nalgebra::SVector;

/// Why a plant step failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlantError {
    /// The input or disturbance handed to the plant is NaN or infinite.
    NonFiniteInput,
    /// The model could not be evaluated (singular inertia, or the state blew up).
    Dynamics(DynamicsError),
    /// The period or the number of sub-steps is not usable.
    InvalidStep { ts: f64, substeps: usize },
}

impl fmt::Display for PlantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlantError::NonFiniteInput => write!(f, "plant input or disturbance is not finite"),
            PlantError::Dynamics(e) => write!(f, "plant dynamics failed: {e}"),
            PlantError::InvalidStep { ts, substeps } => {
                write!(f, "invalid plant step: ts = {ts}, substeps = {substeps}")
            }
        }
    }
}

impl core::error::Error for PlantError {}

impl From<DynamicsError> for PlantError {
    fn from(e: DynamicsError) -> Self {
        PlantError::Dynamics(e)
    }
}

/// A crane integrated by RK4 with `substeps` sub-steps per sampling period.
#[derive(Clone, Debug)]
pub struct Plant<M, const NQ: usize, const NX: usize, const NU: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    params: M::Params,
    x: SVector<f64, NX>,
    t: f64,
    substeps: usize,
    _model: PhantomData<fn() -> M>,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> Plant<M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// A plant at state `x0` and time 0.
    pub fn new(params: M::Params, x0: SVector<f64, NX>, substeps: usize) -> Self {
        Plant {
            params,
            x: x0,
            t: 0.0,
            substeps: substeps.max(1),
            _model: PhantomData,
        }
    }

    /// The true state.
    pub fn state(&self) -> &SVector<f64, NX> {
        &self.x
    }

    /// The simulated time, seconds.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The plant's own parameters.
    pub fn params(&self) -> &M::Params {
        &self.params
    }

    /// Advances one period `ts` holding `u` and the external generalized force `tau_d`.
    ///
    /// On error the state is left unchanged.
    pub fn step(
        &mut self,
        u: &SVector<f64, NU>,
        tau_d: &SVector<f64, NQ>,
        ts: f64,
    ) -> Result<(), PlantError> {
        if !(ts.is_finite() && ts > 0.0) {
            return Err(PlantError::InvalidStep {
                ts,
                substeps: self.substeps,
            });
        }
        if !(all_finite(u.as_slice()) && all_finite(tau_d.as_slice())) {
            return Err(PlantError::NonFiniteInput);
        }
        self.x = rk4_period::<M, NQ, NX, NU>(&self.params, &self.x, u, tau_d, ts, self.substeps)?;
        self.t += ts;
        Ok(())
    }
}
