//! The paper's crane: the tower crane study (the study of the model `tower`) on the hand-written
//! tower crane, the benchmarks' baseline, as plain functions for tests and benches.

use super::error::StudyError;
use super::resolve::resolve_disturbance_model;
use super::typed::{tower_study, StudyOptions, SweepPoint};
use crane_runtime::control::ControllerParams;
use crane_runtime::estimate::{HinfFilterParams, InputDisturbanceModel};
use crane_runtime::simulate::Trajectory;
use crane_testkit::handwritten::{TowerCrane, TowerCraneParams};

/// Options of a run on the hand-written tower crane.
pub type TowerOptions = StudyOptions<TowerCraneParams, 8, 2, 4>;

/// Runs tower test `n` (1 to 8) on the hand-written tower crane.
pub fn run_test(n: usize, options: &TowerOptions) -> Result<Trajectory<8, 2>, StudyError> {
    tower_study::<TowerCrane>().run_test::<TowerCrane>(n, options)
}

/// The robustness sweep of the tower study on the hand-written tower crane.
pub fn sweep(deltas: &[f64], options: &TowerOptions) -> Result<Vec<SweepPoint<8, 2>>, StudyError> {
    tower_study::<TowerCrane>().sweep::<TowerCrane>(deltas, options)
}

/// The study's controller settings at the default parameters.
pub fn tower_controller_params() -> ControllerParams<8, 2> {
    tower_study::<TowerCrane>()
        .controller::<TowerCrane>(&TowerCraneParams::default())
        .expect("the embedded tower study resolves (checked by the tests)")
        .params()
        .expect("the tower study's law takes ControllerParams")
        .clone()
}

/// The study's filter settings.
pub fn tower_filter_params() -> HinfFilterParams<8, 4> {
    tower_study::<TowerCrane>()
        .filter::<TowerCrane>()
        .expect("the embedded tower study resolves (checked by the tests)")
}

/// The study's input-disturbance estimate (the filter's `disturbance`).
pub fn tower_disturbance_model() -> Option<InputDisturbanceModel<2>> {
    let study = tower_study::<TowerCrane>();
    resolve_disturbance_model::<TowerCrane, 4, 8, 2, 4>(study.study(), &study.study().file.filter)
        .expect("the embedded tower study resolves (checked by the tests)")
}
