//! A measurement delivered whole periods late.

use super::{boxed_clone, Disturbance, DisturbanceError};
use crate::model::CraneModel;
use alloc::vec::Vec;
use nalgebra::SVector;

/// The measurement delivered `periods` sampling periods late: at `t_k` the estimator gets
/// `y_(k - periods)`, and the first measurement `y_0` until `periods` periods have passed.
/// The ring buffer of `periods + 1` measurements is allocated at construction.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasurementDelay<const NY: usize> {
    periods: usize,
    ring: Vec<SVector<f64, NY>>,
    /// Measurements taken since the reset.
    taken: usize,
}

impl<const NY: usize> MeasurementDelay<NY> {
    /// A delay of `periods` whole periods (0: none). Refuses more than a million periods.
    pub fn new(periods: usize) -> Result<Self, DisturbanceError> {
        if periods > 1_000_000 {
            return Err(DisturbanceError::Invalid {
                what: "a measurement delay must be at most 1000000 periods",
            });
        }
        Ok(MeasurementDelay {
            periods,
            ring: alloc::vec![SVector::zeros(); periods + 1],
            taken: 0,
        })
    }

    /// The delay, in periods.
    pub fn periods(&self) -> usize {
        self.periods
    }
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    Disturbance<M, NQ, NX, NU, NY> for MeasurementDelay<NY>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn reset(&mut self, _ts: f64) {
        self.taken = 0;
    }

    fn measure(&mut self, _t: f64, _ts: f64, y: &mut SVector<f64, NY>) {
        let n = self.ring.len();
        self.ring[self.taken % n] = *y;
        let delivered = self.taken.saturating_sub(self.periods);
        *y = self.ring[delivered % n];
        self.taken += 1;
    }

    boxed_clone!();
}
