//! A faulty sensor.

use super::{boxed_clone, Disturbance};
use crate::model::CraneModel;
use nalgebra::SVector;

/// What a faulty sensor does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SensorFaultKind {
    /// Keeps reporting the value it had at the start of the fault.
    Stuck,
    /// Reports zero.
    Dead,
    /// Adds `size` to the one sample at the start of the fault.
    Spike { size: f64 },
}

/// A sensor fault injected into measured output `output` from `start` on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorFault {
    /// Index of the measured output.
    pub output: usize,
    /// When the fault begins, seconds.
    pub start: f64,
    /// What the sensor does.
    pub kind: SensorFaultKind,
    /// The value a stuck sensor holds (set at the first faulty sample).
    held: Option<f64>,
}

impl SensorFault {
    /// Output `output` fails as `kind` from `start` on.
    pub fn new(output: usize, start: f64, kind: SensorFaultKind) -> Self {
        SensorFault {
            output,
            start,
            kind,
            held: None,
        }
    }
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    Disturbance<M, NQ, NX, NU, NY> for SensorFault
where
    M: CraneModel<NQ, NX, NU>,
{
    fn reset(&mut self, _ts: f64) {
        self.held = None;
    }

    fn measure(&mut self, t: f64, ts: f64, y: &mut SVector<f64, NY>) {
        if self.output >= NY || t < self.start {
            return;
        }
        let first = t - self.start < 0.5 * ts;
        let v = &mut y[self.output];
        match self.kind {
            SensorFaultKind::Stuck => *v = *self.held.get_or_insert(*v),
            SensorFaultKind::Dead => *v = 0.0,
            SensorFaultKind::Spike { size } if first => *v += size,
            SensorFaultKind::Spike { .. } => {}
        }
    }

    boxed_clone!();
}
