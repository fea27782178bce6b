//! A constant load on the inputs.

use super::{boxed_clone, Disturbance, PlantLoad};
use crate::model::{CraneModel, DynamicsError};
use nalgebra::SVector;

/// A constant offset added to every input at the plant, `u + du` (an unmodelled load or an
/// actuator bias the controller does not know about).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputLoad<const NU: usize> {
    /// The offset per input, in the input's unit.
    pub du: [f64; NU],
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    Disturbance<M, NQ, NX, NU, NY> for InputLoad<NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn reset(&mut self, _ts: f64) {}

    fn plant(
        &mut self,
        _t: f64,
        _ts: f64,
        _x: &SVector<f64, NX>,
        _plant: &M::Params,
        load: &mut PlantLoad<NQ, NU>,
    ) -> Result<(), DynamicsError> {
        load.du += SVector::from(self.du);
        Ok(())
    }

    boxed_clone!();
}
