//! Running a resolved study: one test, or the robustness sweep, with a named controller and
//! the H-infinity Kalman filter on the nonlinear plant.

use super::disturbances::{build_disturbances, ExtraDisturbances};
use super::error::StudyError;
use super::laws::LawSettings;
use super::resolve::Study;
use super::typed::RunSetup;
use crane_runtime::estimate::{HinfFilterParams, InputDisturbanceModel};
use crane_runtime::model::{CraneModel, Parameters};
use crane_runtime::simulate::{ClosedLoopSetup, Trajectory};

/// Everything a run takes besides the study's scenario.
#[derive(Clone, Debug)]
pub struct RunSettings<P, const NX: usize, const NU: usize, const NY: usize> {
    /// Parameters of the model the controller and the filter use.
    pub model: P,
    /// Parameters of the simulated plant (differ from `model` for a mismatch).
    pub plant: P,
    /// The control law.
    pub controller: LawSettings<NX, NU>,
    /// The filter.
    pub filter: HinfFilterParams<NX, NY>,
    /// The filter's input-disturbance estimate, if any.
    pub disturbance_model: Option<InputDisturbanceModel<NU>>,
    /// Seed of the measurement noise.
    pub seed: u64,
    /// Measurement noise on (`false`: exact measurements).
    pub noise: bool,
    /// Disturbances added to the test's own.
    pub extra: ExtraDisturbances<NU>,
}

/// The bounds past which a run counts as diverged: each coordinate may leave its declared
/// range by one range width on either side, and a position error may not exceed twice the
/// range width. A working loop never comes near either (the declared ranges cover the
/// crane's workspace); a diverging one passes them long before it overflows.
pub fn divergence_bounds<M, const NQ: usize, const NX: usize, const NU: usize>(
) -> ([(f64, f64); NQ], [f64; NX])
where
    M: CraneModel<NQ, NX, NU>,
{
    let coords = M::info().coordinates;
    let width = |i: usize| {
        coords
            .get(i)
            .map_or(f64::INFINITY, |c| c.range.1 - c.range.0)
    };
    let bounds = core::array::from_fn(|i| {
        coords
            .get(i)
            .map_or((f64::NEG_INFINITY, f64::INFINITY), |c| {
                (c.range.0 - width(i), c.range.1 + width(i))
            })
    });
    let error = core::array::from_fn(|k| {
        if k % 2 == 0 {
            2.0 * width(k / 2)
        } else {
            f64::INFINITY
        }
    });
    (bounds, error)
}

/// Changes of a test's loop for programs that drive a study directly (benches, tests).
#[derive(Clone, Copy, Debug, Default)]
pub struct LoopOverrides {
    /// Duration replacing the scenario's, seconds.
    pub duration: Option<f64>,
    /// Plant RK4 sub-steps per period replacing the study's.
    pub plant_substeps: Option<usize>,
}

/// The full setup of test `n` (1-based) of `study` on model `M` under `run`: the one place
/// where a [`ClosedLoopSetup`] is filled. The plant is `run.plant` with the test's own plant
/// parameters over it; the sampling period is the law's; the disturbances are the test's own
/// and `run.extra`.
pub fn run_setup<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    study: &Study<NQ, NX, NU, NY>,
    n: usize,
    run: &RunSettings<M::Params, NX, NU, NY>,
    overrides: LoopOverrides,
) -> Result<RunSetup<M, NQ, NX, NU, NY>, StudyError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let scenario = study.scenario(n)?;
    let (bounds, error_bound) = divergence_bounds::<M, NQ, NX, NU>();
    let mut plant = run.plant.clone();
    for (i, v) in &scenario.plant {
        if let Some(p) = plant.value_mut(*i) {
            *p = *v;
        }
    }
    let setup = ClosedLoopSetup::<M, NQ, NX, NU, NY> {
        model: run.model.clone(),
        plant,
        ts: run.controller.ts(),
        plant_substeps: overrides
            .plant_substeps
            .unwrap_or(study.file.plant_substeps),
        noise_sigma: if run.noise { study.noise } else { [0.0; NY] },
        seed: run.seed,
        duration: overrides.duration.unwrap_or(scenario.duration),
        x0: scenario.x0,
        initial_estimate: study.initial_estimate,
        reference: scenario.reference.clone(),
        disturbances: build_disturbances::<M, NQ, NX, NU, NY>(scenario, &run.extra)?,
        coordinate_bounds: Some(bounds),
        error_bound: Some(error_bound),
    };
    Ok(RunSetup {
        scenario: scenario.clone(),
        setup,
        controller: run.controller.clone(),
        filter: run.filter,
        disturbance_model: run.disturbance_model,
    })
}

/// Runs test `n` (1-based) of `study` on model `M`.
pub fn run_test<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    study: &Study<NQ, NX, NU, NY>,
    n: usize,
    run: &RunSettings<M::Params, NX, NU, NY>,
) -> Result<Trajectory<NX, NU>, StudyError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let run_setup = run_setup::<M, NQ, NX, NU, NY>(study, n, run, LoopOverrides::default())?;
    run_setup.check_feasible()?;
    run_setup.run().map_err(|error| StudyError::Simulation {
        test: run_setup.scenario.name.clone(),
        error,
    })
}
