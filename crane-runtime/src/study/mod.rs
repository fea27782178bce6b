//! Simulation studies: scenario lists with tuned settings, and the runner. The tower crane
//! study reproduces the paper's Section 6.

pub mod runner;
pub mod scenario;
pub mod tower;

pub use runner::{
    run_study_all, run_study_sweep, run_study_test, scenario_setup, Study, StudyError,
    StudyOptions, SweepPoint,
};
pub use scenario::Scenario;
pub use tower::{
    run_all, run_all_with, run_test, run_test_with, sweep, sweep_with, tower_controller_params,
    tower_filter_params, tower_scenarios, TowerOptions, TowerOptionsFor, TowerStudy, ERROR_LIMITS,
    NOISE_SIGMA, SLEW_TORQUE_LIMIT, SWEEP_DELTAS, TROLLEY_FORCE_LIMIT,
};
