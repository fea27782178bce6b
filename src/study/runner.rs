//! Running a study: its scenarios one by one, all of them, and the robustness sweep.
//!
//! A study is a model plus its scenario list and tuned settings ([`Study`]); the tower crane of
//! the paper is [`super::TowerStudy`], and other models register theirs by implementing the
//! trait (issue 4).

use super::scenario::Scenario;
use crane_runtime::control::ControllerParams;
use crane_runtime::estimate::HinfFilterParams;
use crane_runtime::model::{CraneModel, ParamError, ParamName, Parameters};
use crane_runtime::simulate::{
    simulate_closed_loop, ClosedLoopSetup, InitialEstimate, SimulationError, Trajectory,
};
use std::fmt;

/// A model's simulation study: scenarios and tuned settings.
pub trait Study<const NQ: usize, const NX: usize, const NU: usize, const NY: usize> {
    /// The model under study.
    type Model: CraneModel<NQ, NX, NU>;
    /// Short name used for output folders, e.g. `tower`.
    fn name() -> &'static str;
    /// The scenarios, test `n` being element `n - 1`.
    fn scenarios() -> Vec<Scenario<NQ, NX>>;
    /// Tuned controller settings.
    fn controller_params() -> ControllerParams<NX, NU>;
    /// Tuned filter settings.
    fn filter_params() -> HinfFilterParams<NX, NY>;
    /// Standard deviation of each measured output's noise.
    fn noise_sigma() -> [f64; NY];
    /// RK4 sub-steps of the plant per sampling period (default 2: on the tower tests the
    /// closed-loop states differ from a 20-sub-step run by < 1e-9).
    fn plant_substeps() -> usize {
        2
    }
    /// How the filter starts.
    fn initial_estimate() -> InitialEstimate<NX> {
        InitialEstimate::FirstMeasurement
    }
    /// The plant parameter the robustness sweep changes (paper Table 2: trolley mass `M`).
    fn robustness_parameter() -> &'static str;
    /// The scenario the robustness sweep runs (1-based).
    fn sweep_test() -> usize;
    /// The sweep's changes, percent.
    fn sweep_deltas() -> Vec<f64> {
        (0..=6).map(|i| 10.0 * i as f64).collect()
    }
}

/// Options of one study run; `Default` reproduces the study as tuned.
#[derive(Clone, Debug)]
pub struct StudyOptions<P, const NX: usize, const NU: usize, const NY: usize> {
    /// Seed of the measurement noise.
    pub seed: u64,
    /// Model parameters for controller, filter and plant; `None` uses the model's defaults.
    pub params: Option<P>,
    /// Change of the robustness parameter in the plant only, percent (`+60` = 1.6 x).
    pub delta_pct: f64,
    /// Measurement noise on (`false` makes the measurements exact).
    pub noise: bool,
    /// Controller settings replacing the study's tuned ones.
    pub controller: Option<ControllerParams<NX, NU>>,
    /// Filter settings replacing the study's tuned ones.
    pub filter: Option<HinfFilterParams<NX, NY>>,
    /// Duration replacing the scenario's, seconds.
    pub duration: Option<f64>,
    /// Plant RK4 sub-steps per period replacing the study's.
    pub plant_substeps: Option<usize>,
}

impl<P, const NX: usize, const NU: usize, const NY: usize> Default for StudyOptions<P, NX, NU, NY> {
    /// Seed 1, default parameters, no change, noise on, the study's tuning.
    fn default() -> Self {
        StudyOptions {
            seed: 1,
            params: None,
            delta_pct: 0.0,
            noise: true,
            controller: None,
            filter: None,
            duration: None,
            plant_substeps: None,
        }
    }
}

/// Why a study run failed.
#[derive(Clone, Debug, PartialEq)]
pub enum StudyError {
    /// There is no test `n`; the study has tests `1..=available`.
    UnknownTest { n: usize, available: usize },
    /// The robustness parameter is not a parameter of the model.
    UnknownParameter(ParamError),
    /// The change is not finite or makes the parameter non-positive.
    InvalidDelta { delta_pct: f64 },
    /// The closed loop failed.
    Simulation {
        test: String,
        error: SimulationError,
    },
}

impl fmt::Display for StudyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StudyError::UnknownTest { n, available } => {
                write!(f, "no test {n}: the study has tests 1 to {available}")
            }
            StudyError::UnknownParameter(e) => write!(f, "{e}"),
            StudyError::InvalidDelta { delta_pct } => {
                write!(f, "invalid parameter change {delta_pct} %")
            }
            StudyError::Simulation { test, error } => write!(f, "{test}: {error}"),
        }
    }
}

impl std::error::Error for StudyError {}

/// One point of the robustness sweep.
#[derive(Clone, Debug)]
pub struct SweepPoint<const NX: usize, const NU: usize> {
    /// Change of the robustness parameter, percent.
    pub delta_pct: f64,
    /// The run.
    pub trajectory: Trajectory<NX, NU>,
}

/// The closed-loop setup of test `n` (1-based) under `options`.
pub fn scenario_setup<S, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    n: usize,
    options: &StudyOptions<<S::Model as CraneModel<NQ, NX, NU>>::Params, NX, NU, NY>,
) -> Result<(Scenario<NQ, NX>, ClosedLoopSetup<S::Model, NQ, NX, NU, NY>), StudyError>
where
    S: Study<NQ, NX, NU, NY>,
{
    let mut scenarios = S::scenarios();
    let available = scenarios.len();
    if n == 0 || n > available {
        return Err(StudyError::UnknownTest { n, available });
    }
    let scenario = scenarios.swap_remove(n - 1);
    let model = options.params.clone().unwrap_or_default();
    let mut plant = model.clone();
    if options.delta_pct != 0.0 {
        let name = S::robustness_parameter();
        let nominal = plant.get(name).ok_or_else(|| {
            StudyError::UnknownParameter(ParamError::Unknown {
                name: ParamName::new(name),
                known: <S::Model as CraneModel<NQ, NX, NU>>::info().params,
            })
        })?;
        let changed = nominal * (1.0 + options.delta_pct / 100.0);
        if !(changed.is_finite() && changed > 0.0) {
            return Err(StudyError::InvalidDelta {
                delta_pct: options.delta_pct,
            });
        }
        plant
            .set(name, changed)
            .map_err(StudyError::UnknownParameter)?;
    }
    let sigma = if options.noise {
        S::noise_sigma()
    } else {
        [0.0; NY]
    };
    let setup = ClosedLoopSetup {
        model,
        plant,
        controller: options
            .controller
            .clone()
            .unwrap_or_else(S::controller_params),
        filter: options.filter.unwrap_or_else(S::filter_params),
        plant_substeps: options.plant_substeps.unwrap_or_else(S::plant_substeps),
        noise_sigma: sigma,
        seed: options.seed,
        duration: options.duration.unwrap_or(scenario.duration),
        x0: scenario.x0,
        initial_estimate: S::initial_estimate(),
        reference: scenario.reference.clone(),
        disturbances: scenario.disturbances.clone(),
    };
    Ok((scenario, setup))
}

/// Runs test `n` (1-based) of study `S`.
pub fn run_study_test<S, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    n: usize,
    options: &StudyOptions<<S::Model as CraneModel<NQ, NX, NU>>::Params, NX, NU, NY>,
) -> Result<Trajectory<NX, NU>, StudyError>
where
    S: Study<NQ, NX, NU, NY>,
{
    let (scenario, setup) = scenario_setup::<S, NQ, NX, NU, NY>(n, options)?;
    simulate_closed_loop(&setup, scenario.name).map_err(|error| StudyError::Simulation {
        test: scenario.name.to_string(),
        error,
    })
}

/// Runs every test of study `S`, in order.
pub fn run_study_all<S, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    options: &StudyOptions<<S::Model as CraneModel<NQ, NX, NU>>::Params, NX, NU, NY>,
) -> Result<Vec<Trajectory<NX, NU>>, StudyError>
where
    S: Study<NQ, NX, NU, NY>,
{
    (1..=S::scenarios().len())
        .map(|n| run_study_test::<S, NQ, NX, NU, NY>(n, options))
        .collect()
}

/// Runs the robustness sweep: test `S::sweep_test()` with the plant's robustness parameter
/// changed by each of `deltas` percent (controller and filter keep the nominal model).
pub fn run_study_sweep<S, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    deltas: &[f64],
    options: &StudyOptions<<S::Model as CraneModel<NQ, NX, NU>>::Params, NX, NU, NY>,
) -> Result<Vec<SweepPoint<NX, NU>>, StudyError>
where
    S: Study<NQ, NX, NU, NY>,
{
    deltas
        .iter()
        .map(|&delta_pct| {
            let opts = StudyOptions {
                delta_pct,
                ..options.clone()
            };
            let mut trajectory = run_study_test::<S, NQ, NX, NU, NY>(S::sweep_test(), &opts)?;
            trajectory.test = format!("{}_delta{}", trajectory.test, delta_pct);
            Ok(SweepPoint {
                delta_pct,
                trajectory,
            })
        })
        .collect()
}
