//! The built-in studies as typed Rust values, for tests, benches and programs that drive a
//! study directly rather than through the command line: [`BuiltinStudy`] reads a study file
//! embedded at build time and runs its tests on any model with the matching states.

use super::clock::WallClock;
use super::disturbances::ExtraDisturbances;
use super::error::StudyError;
use super::file::StudyFile;
use super::laws::{build_controller, LawSettings};
use super::resolve::{
    parse, resolve, resolve_controller, resolve_disturbance_model, resolve_filter, Study,
};
use super::runner::{run_setup, LoopOverrides, RunSettings};
use super::scenario::Scenario;
use crane_runtime::control::{equilibrium_input, ControllerParams};
use crane_runtime::estimate::{
    FilterError, HinfFilterParams, HinfKalmanFilter, InputDisturbanceModel,
};
use crane_runtime::model::{CraneModel, Parameters};
use crane_runtime::simulate::{
    simulate_closed_loop_timed, ClosedLoopSetup, Reference, SimulationError, Trajectory,
};

/// Options of one run; `Default` runs the study as written (seed 1, default parameters).
#[derive(Clone, Debug)]
pub struct StudyOptions<P, const NX: usize, const NU: usize, const NY: usize> {
    /// Seed of the measurement noise.
    pub seed: u64,
    /// Model parameters for controller, filter and plant; `None` uses the model's defaults.
    pub params: Option<P>,
    /// Change of the sweep parameter in the plant only, percent (`+60` = 1.6 x).
    pub delta_pct: f64,
    /// Measurement noise on (`false` makes the measurements exact).
    pub noise: bool,
    /// Controller settings replacing the study's (the law stays the study's).
    pub controller: Option<ControllerParams<NX, NU>>,
    /// Filter settings replacing the study's.
    pub filter: Option<HinfFilterParams<NX, NY>>,
    /// Duration replacing the scenario's, seconds.
    pub duration: Option<f64>,
    /// Plant RK4 sub-steps per period replacing the study's.
    pub plant_substeps: Option<usize>,
    /// Disturbances added to every test's own.
    pub extra: ExtraDisturbances<NU>,
}

impl<P, const NX: usize, const NU: usize, const NY: usize> Default for StudyOptions<P, NX, NU, NY> {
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
            extra: ExtraDisturbances::default(),
        }
    }
}

/// One point of the robustness sweep.
#[derive(Clone, Debug)]
pub struct SweepPoint<const NX: usize, const NU: usize> {
    /// Change of the sweep parameter, percent.
    pub delta_pct: f64,
    /// The run.
    pub trajectory: Trajectory<NX, NU>,
}

/// A closed-loop run, fully specified: what the closed loop needs plus the parts.
#[derive(Clone, Debug)]
pub struct RunSetup<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// The scenario.
    pub scenario: Scenario<NQ, NX>,
    /// The loop.
    pub setup: ClosedLoopSetup<M, NQ, NX, NU, NY>,
    /// The control law.
    pub controller: LawSettings<NX, NU>,
    /// The filter.
    pub filter: HinfFilterParams<NX, NY>,
    /// The filter's input-disturbance estimate, if any.
    pub disturbance_model: Option<InputDisturbanceModel<NU>>,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    RunSetup<M, NQ, NX, NU, NY>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// Checks that the crane can be held where the test starts and at every constant
    /// setpoint: the equilibrium inputs (on the controller's model) within the controller's
    /// input limits. At the start the driven coordinates are taken where they are and the
    /// others (the swing) where the first setpoint has them, at rest: a payload released from
    /// a swing need not be held there. A crane that cannot be held (a payload too heavy for
    /// the luff drive) would otherwise fall and be reported as diverged after the fact.
    pub fn check_feasible(&self) -> Result<(), StudyError> {
        let mut points: Vec<(String, [f64; NX])> = Vec::new();
        let at = |t: f64| format!("the setpoint from t = {t} s");
        match &self.scenario.reference {
            Reference::Constant(x) => points.push((at(0.0), *x)),
            Reference::Steps(steps) => points.extend(steps.iter().map(|(t, x)| (at(*t), *x))),
            Reference::Sinusoids { base, .. } => points.push((at(0.0), *base)),
        }
        let info = M::info();
        if let Some((_, first)) = points.first() {
            let x0 = self.scenario.x0;
            let start: [f64; NX] = core::array::from_fn(|k| {
                let driven = info.inputs.iter().any(|u| 2 * u.drives == k);
                match (k % 2, driven) {
                    (1, _) => 0.0,
                    (_, true) => x0[k],
                    (_, false) => first[k],
                }
            });
            points.insert(0, ("the start".into(), start));
        }
        // The limits in force (the controller's own, else the model's); settings the
        // controller refuses are reported when it is built.
        let Ok(limits) = self.controller.limits::<M, NQ>() else {
            return Ok(());
        };
        for (what, x_d) in points {
            let Ok(u) = equilibrium_input::<M, NQ, NX, NU>(
                &self.setup.model,
                &nalgebra::SVector::from(x_d),
            ) else {
                continue;
            };
            for (j, (lo, hi)) in limits
                .iter()
                .enumerate()
                .filter_map(|(j, l)| l.map(|l| (j, l)))
            {
                if !(u[j] >= lo && u[j] <= hi) {
                    let input = info.inputs.get(j);
                    return Err(StudyError::Infeasible {
                        test: self.scenario.name.clone(),
                        message: format!(
                            "{what} needs {} = {:.4} {} to hold at rest, beyond its limits [{lo}, {hi}]; the crane cannot hold it.",
                            input.map_or("?", |i| i.name),
                            u[j],
                            input.map_or("", |i| i.unit),
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// Builds the parts and runs the loop.
    pub fn run(&self) -> Result<Trajectory<NX, NU>, SimulationError> {
        let mut controller = build_controller::<M, NQ, NX, NU>(&self.controller)
            .map_err(|error| SimulationError::Control { t: 0.0, error })?;
        let filter_error = |error: FilterError| SimulationError::Estimate {
            t: 0.0,
            error: error.into(),
        };
        let mut filter =
            HinfKalmanFilter::<M, NQ, NX, NU, NY>::new(self.filter, nalgebra::SVector::zeros())
                .map_err(filter_error)?;
        if let Some(d) = self.disturbance_model {
            filter = filter.with_input_disturbance(d).map_err(filter_error)?;
        }
        simulate_closed_loop_timed(
            &self.setup,
            controller.as_mut(),
            &mut filter,
            &self.scenario.name,
            &WallClock::new(),
        )
    }
}

/// A study file embedded in the binary, read for model `M`.
pub struct BuiltinStudy<const NQ: usize, const NX: usize, const NU: usize, const NY: usize> {
    study: Study<NQ, NX, NU, NY>,
}

impl<const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    BuiltinStudy<NQ, NX, NU, NY>
{
    /// Reads `text` (from `path`) for model `M`.
    pub fn new<M: CraneModel<NQ, NX, NU>>(path: &str, text: &str) -> Result<Self, StudyError> {
        let file: StudyFile = parse(path, text)?;
        Ok(BuiltinStudy {
            study: resolve::<M, NQ, NX, NU, NY>(path, text, file)?,
        })
    }

    /// The resolved study.
    pub fn study(&self) -> &Study<NQ, NX, NU, NY> {
        &self.study
    }

    /// The tests.
    pub fn scenarios(&self) -> &[Scenario<NQ, NX>] {
        &self.study.scenarios
    }

    /// The controller settings with model parameters `p`.
    pub fn controller<M: CraneModel<NQ, NX, NU>>(
        &self,
        p: &M::Params,
    ) -> Result<LawSettings<NX, NU>, StudyError> {
        resolve_controller::<M, NQ, NX, NU, NY>(&self.study, &self.study.file.controller, p)
    }

    /// The filter settings.
    pub fn filter<M: CraneModel<NQ, NX, NU>>(
        &self,
    ) -> Result<HinfFilterParams<NX, NY>, StudyError> {
        resolve_filter::<M, NQ, NX, NU, NY>(&self.study, &self.study.file.filter)
    }

    /// The full setup of test `n` (1-based) under `options`.
    pub fn setup<M: CraneModel<NQ, NX, NU>>(
        &self,
        n: usize,
        options: &StudyOptions<M::Params, NX, NU, NY>,
    ) -> Result<RunSetup<M, NQ, NX, NU, NY>, StudyError> {
        let model = options.params.clone().unwrap_or_default();
        let mut plant = model.clone();
        if options.delta_pct != 0.0 {
            let sweep = self.study.file.sweep.as_ref().ok_or(StudyError::Invalid {
                at: self.study.path.clone(),
                message: "the study has no sweep parameter to change.".into(),
            })?;
            let nominal = plant.get(&sweep.parameter).unwrap_or(f64::NAN);
            let changed = nominal * (1.0 + options.delta_pct / 100.0);
            if !(changed.is_finite() && changed > 0.0) {
                return Err(StudyError::Invalid {
                    at: "delta".into(),
                    message: format!(
                        "a change of {} % makes `{}` {changed}, which is not a positive number.",
                        options.delta_pct, sweep.parameter
                    ),
                });
            }
            plant
                .set(&sweep.parameter, changed)
                .map_err(|e| StudyError::Invalid {
                    at: "delta".into(),
                    message: e.to_string(),
                })?;
        }
        let controller = match &options.controller {
            Some(params) => LawSettings::Hinf(params.clone()),
            None => self.controller::<M>(&model)?,
        };
        let filter = match options.filter {
            Some(f) => f,
            None => self.filter::<M>()?,
        };
        let disturbance_model =
            resolve_disturbance_model::<M, NQ, NX, NU, NY>(&self.study, &self.study.file.filter)?;
        let run = RunSettings {
            model,
            plant,
            controller,
            filter,
            disturbance_model,
            seed: options.seed,
            noise: options.noise,
            extra: options.extra.clone(),
        };
        run_setup::<M, NQ, NX, NU, NY>(
            &self.study,
            n,
            &run,
            LoopOverrides {
                duration: options.duration,
                plant_substeps: options.plant_substeps,
            },
        )
    }

    /// Runs test `n` (1-based) on model `M`.
    pub fn run_test<M: CraneModel<NQ, NX, NU>>(
        &self,
        n: usize,
        options: &StudyOptions<M::Params, NX, NU, NY>,
    ) -> Result<Trajectory<NX, NU>, StudyError> {
        let s = self.setup::<M>(n, options)?;
        s.check_feasible()?;
        s.run().map_err(|error| StudyError::Simulation {
            test: s.scenario.name.clone(),
            error,
        })
    }

    /// Runs the sweep's test with the plant's sweep parameter changed by each of `deltas` %.
    pub fn sweep<M: CraneModel<NQ, NX, NU>>(
        &self,
        deltas: &[f64],
        options: &StudyOptions<M::Params, NX, NU, NY>,
    ) -> Result<Vec<SweepPoint<NX, NU>>, StudyError> {
        let test = self.study.file.sweep.as_ref().map_or(1, |s| s.test);
        deltas
            .iter()
            .map(|&delta_pct| {
                let opts = StudyOptions {
                    delta_pct,
                    ..options.clone()
                };
                let mut trajectory = self.run_test::<M>(test, &opts)?;
                trajectory.test = format!("{}_delta{}", trajectory.test, delta_pct);
                Ok(SweepPoint {
                    delta_pct,
                    trajectory,
                })
            })
            .collect()
    }
}

/// The study of the model with command-line key `key` (its own study file, or the one its
/// model file names), read now, for model `M`.
pub fn model_study<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    key: &str,
) -> Result<BuiltinStudy<NQ, NX, NU, NY>, StudyError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let invalid = |message: String| StudyError::Invalid {
        at: format!("model `{key}`"),
        message,
    };
    let model = crate::registry::find(key).map_err(|e| invalid(e.to_string()))?;
    let path = model
        .study_path()
        .ok_or_else(|| invalid("the model has no study file.".to_string()))?;
    let source = crate::registry::read_study(&path).map_err(|e| invalid(e.to_string()))?;
    BuiltinStudy::new::<M>(&source.path, &source.text)
}

/// The tower crane's study (the study of the model `tower`) for a 4-DOF tower model `M`.
///
/// # Panics
///
/// If `model/` has no model `tower` or its study does not resolve (the tests check both).
pub fn tower_study<M: CraneModel<4, 8, 2>>() -> BuiltinStudy<4, 8, 2, 4> {
    model_study::<M, 4, 8, 2, 4>("tower").unwrap_or_else(|e| panic!("{e}"))
}

/// The overhead crane's study (of the model `overhead`) for model `M`.
///
/// # Panics
///
/// If `model/` has no model `overhead` or its study does not resolve.
pub fn overhead_study<M: CraneModel<4, 8, 2>>() -> BuiltinStudy<4, 8, 2, 4> {
    model_study::<M, 4, 8, 2, 4>("overhead").unwrap_or_else(|e| panic!("{e}"))
}

/// The boom crane's study (of the model `boom`) for model `M`.
///
/// # Panics
///
/// If `model/` has no model `boom` or its study does not resolve.
pub fn boom_study<M: CraneModel<4, 8, 2>>() -> BuiltinStudy<4, 8, 2, 4> {
    model_study::<M, 4, 8, 2, 4>("boom").unwrap_or_else(|e| panic!("{e}"))
}
