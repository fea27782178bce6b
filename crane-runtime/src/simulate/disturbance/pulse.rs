//! A generalized force pulse.

use super::{boxed_clone, Disturbance, PlantLoad};
use crate::model::{CraneModel, DynamicsError};
use nalgebra::SVector;

/// An external generalized force `force` acting on `[start, start + duration)`: it is added
/// over every period whose start `t_k` lies in that interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisturbancePulse<const NQ: usize> {
    /// Start time, seconds.
    pub start: f64,
    /// Duration, seconds.
    pub duration: f64,
    /// Generalized force per coordinate (N m for angles, N for lengths).
    pub force: [f64; NQ],
}

impl<const NQ: usize> DisturbancePulse<NQ> {
    /// Whether the pulse acts over the period starting at `t`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.start + self.duration
    }
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    Disturbance<M, NQ, NX, NU, NY> for DisturbancePulse<NQ>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn reset(&mut self, _ts: f64) {}

    fn plant(
        &mut self,
        t: f64,
        _ts: f64,
        _x: &SVector<f64, NX>,
        _plant: &M::Params,
        load: &mut PlantLoad<NQ, NU>,
    ) -> Result<(), DynamicsError> {
        if self.active(t) {
            load.tau += SVector::from(self.force);
        }
        Ok(())
    }

    boxed_clone!();
}
