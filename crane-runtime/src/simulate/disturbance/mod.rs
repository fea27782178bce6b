//! Disturbances of the closed loop, as one mechanism: a [`Disturbance`] sees time, the true
//! plant state and the plant's parameters, and may add generalized forces and input offsets
//! to the plant over a sampling period (its plant hook) and corrupt or delay the measurement
//! (its measurement hook). The closed loop knows only the trait; one file per kind:
//!
//! - [`DisturbancePulse`] (`pulse.rs`): a generalized force on `[start, start + duration)`;
//! - [`InputLoad`] (`input_load.rs`): a constant offset on the inputs at the plant (an
//!   unmodelled load, an actuator bias);
//! - [`SensorFault`] (`sensor_fault.rs`): a stuck, dead or spiking sensor;
//! - [`Wind`] (`wind.rs`): a world-frame force on a named point (steady, 1-cosine gusts,
//!   Gauss-Markov turbulence), entering as `tau = J_p(q)' F`;
//! - [`MeasurementDelay`] (`delay.rs`): the measurement delivered a whole number of periods
//!   late.
//!
//! Order: at each sampling instant `t_k` the measurement hooks run in list order on
//! `y_k = C x(t_k) + v_k`; after the control step the plant hooks run in list order, each
//! adding to one [`PlantLoad`] that starts at zero and is held over `[t_k, t_k+1)`.

mod delay;
mod input_load;
mod pulse;
mod sensor_fault;
mod wind;

pub use delay::MeasurementDelay;
pub use input_load::InputLoad;
pub use pulse::DisturbancePulse;
pub use sensor_fault::{SensorFault, SensorFaultKind};
pub use wind::{gust_mean, point_generalized_force, Gust, Turbulence, Wind};

use crate::model::{CraneModel, DynamicsError};
use alloc::boxed::Box;
use core::fmt;
use nalgebra::SVector;

/// What the plant hooks add over one period `[t_k, t_k+1)`: external generalized forces
/// (on the right-hand side of `M q'' + C q' + G + d = S u + tau`) and offsets on the inputs
/// (the plant sees `u + du`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantLoad<const NQ: usize, const NU: usize> {
    /// Generalized force per coordinate (N m for angles, N for lengths).
    pub tau: SVector<f64, NQ>,
    /// Offset on each input, in the input's unit.
    pub du: SVector<f64, NU>,
}

impl<const NQ: usize, const NU: usize> PlantLoad<NQ, NU> {
    /// Nothing added.
    pub fn zero() -> Self {
        PlantLoad {
            tau: SVector::zeros(),
            du: SVector::zeros(),
        }
    }
}

/// Why a disturbance cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum DisturbanceError {
    /// A setting is unusable (`what` says which and why).
    Invalid { what: &'static str },
    /// The named point is not one of the model's (`known` lists them).
    UnknownPoint {
        name: alloc::string::String,
        known: &'static [&'static str],
    },
}

impl fmt::Display for DisturbanceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DisturbanceError::Invalid { what } => write!(f, "invalid disturbance: {what}"),
            DisturbanceError::UnknownPoint { name, known } => write!(
                f,
                "unknown point `{name}` (the model's named points: {})",
                if known.is_empty() {
                    alloc::string::String::from("none")
                } else {
                    known.join(", ")
                }
            ),
        }
    }
}

impl core::error::Error for DisturbanceError {}

/// A disturbance of the closed loop of model `M` with `NY` measured outputs.
///
/// Both hooks are called once per sampling period and must not allocate (buffers are made
/// at construction); a disturbance keeps its state between calls and [`Self::reset`] returns
/// it to the start of a run.
pub trait Disturbance<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>:
    fmt::Debug + Send + Sync
where
    M: CraneModel<NQ, NX, NU>,
{
    /// Back to the start of a run sampled every `ts` seconds (held values cleared, random
    /// sequences restarted from their seeds).
    fn reset(&mut self, ts: f64);

    /// Adds to `load` what acts on the plant over `[t, t + ts)`, given the true state `x`
    /// at `t` and the plant's parameters. The default adds nothing.
    fn plant(
        &mut self,
        t: f64,
        ts: f64,
        x: &SVector<f64, NX>,
        plant: &M::Params,
        load: &mut PlantLoad<NQ, NU>,
    ) -> Result<(), DynamicsError> {
        let _ = (t, ts, x, plant, load);
        Ok(())
    }

    /// Corrupts or delays the measurement `y` taken at `t`. The default leaves it.
    fn measure(&mut self, t: f64, ts: f64, y: &mut SVector<f64, NY>) {
        let _ = (t, ts, y);
    }

    /// A boxed copy (for [`Clone`] of a list of disturbances).
    fn boxed(&self) -> Box<dyn Disturbance<M, NQ, NX, NU, NY>>;
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize> Clone
    for Box<dyn Disturbance<M, NQ, NX, NU, NY>>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn clone(&self) -> Self {
        self.boxed()
    }
}

/// Implements [`Disturbance::boxed`] for a `Clone` kind.
macro_rules! boxed_clone {
    () => {
        fn boxed(&self) -> alloc::boxed::Box<dyn super::Disturbance<M, NQ, NX, NU, NY>> {
            alloc::boxed::Box::new(self.clone())
        }
    };
}
pub(crate) use boxed_clone;
