//! The disturbances of a run, built from the test's own (study file) and those the command
//! line adds to every test, as parts behind [`Disturbance`] in the order their hooks run:
//! force pulses, input loads, wind, sensor faults, then the measurement delay (a fault is at
//! the sensor, the delay in the transmission after it).

use super::error::StudyError;
use super::scenario::{Scenario, WindSettings};
use crane_runtime::model::CraneModel;
use crane_runtime::simulate::{Disturbance, InputLoad, MeasurementDelay, SensorFault, Wind};

/// Disturbances laid over every test of a run (`--disturbance`, `--sensor-fault`, `--wind`,
/// `--delay`), on top of the test's own.
#[derive(Clone, Debug, PartialEq)]
pub struct ExtraDisturbances<const NU: usize> {
    /// A constant load on the inputs at the plant.
    pub load: [f64; NU],
    /// A faulty sensor.
    pub sensor_fault: Option<SensorFault>,
    /// Wind on a named point.
    pub wind: Option<WindSettings>,
    /// Measurement delay, whole periods (added to the test's).
    pub delay: usize,
}

impl<const NU: usize> Default for ExtraDisturbances<NU> {
    fn default() -> Self {
        ExtraDisturbances {
            load: [0.0; NU],
            sensor_fault: None,
            wind: None,
            delay: 0,
        }
    }
}

/// A disturbance of model `M`, boxed.
pub type BoxedDisturbance<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize> =
    Box<dyn Disturbance<M, NQ, NX, NU, NY>>;

fn wind<M, const NQ: usize, const NX: usize, const NU: usize>(
    w: &WindSettings,
) -> Result<Wind<NQ>, StudyError>
where
    M: CraneModel<NQ, NX, NU>,
{
    Wind::new::<M, NX, NU>(&w.point, w.steady, w.gusts.clone(), w.turbulence).map_err(|e| {
        StudyError::Invalid {
            at: "wind".into(),
            message: format!("{e}."),
        }
    })
}

/// The disturbances of `scenario` plus `extra`, in hook order (see the module docs).
pub fn build_disturbances<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    scenario: &Scenario<NQ, NX>,
    extra: &ExtraDisturbances<NU>,
) -> Result<Vec<BoxedDisturbance<M, NQ, NX, NU, NY>>, StudyError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut out: Vec<BoxedDisturbance<M, NQ, NX, NU, NY>> = Vec::new();
    for p in &scenario.disturbances {
        out.push(Box::new(*p));
    }
    if !scenario.load.is_empty() {
        let mut du = [0.0; NU];
        for &(i, v) in &scenario.load {
            if let Some(d) = du.get_mut(i) {
                *d = v;
            }
        }
        out.push(Box::new(InputLoad { du }));
    }
    if extra.load.iter().any(|v| *v != 0.0) {
        out.push(Box::new(InputLoad { du: extra.load }));
    }
    for w in scenario.wind.iter().chain(&extra.wind) {
        out.push(Box::new(wind::<M, NQ, NX, NU>(w)?));
    }
    for f in scenario.sensor_fault.iter().chain(&extra.sensor_fault) {
        out.push(Box::new(*f));
    }
    let delay = scenario.delay + extra.delay;
    if delay > 0 {
        out.push(Box::new(MeasurementDelay::<NY>::new(delay).map_err(
            |e| StudyError::Invalid {
                at: "delay".into(),
                message: format!("{e}."),
            },
        )?));
    }
    Ok(out)
}
