//! Simulation studies: scenario lists with tuned settings, and the runner. The tower crane
//! study reproduces the paper's Section 6.

pub mod boom;
pub mod overhead;
pub mod runner;
pub mod scenario;
pub mod tower;

pub use boom::{
    boom_controller_params, boom_filter_params, boom_scenarios, boom_sweep, run_boom_all,
    run_boom_test, BoomOptionsFor, BoomStudy, BOOM_ERROR_LIMITS, BOOM_NOISE_SIGMA,
    BOOM_SLEW_TORQUE_LIMIT, LUFF_TORQUE_LIMIT,
};
pub use overhead::{
    overhead_controller_params, overhead_filter_params, overhead_scenarios, overhead_sweep,
    run_overhead_all, run_overhead_test, OverheadOptionsFor, OverheadStudy, BRIDGE_FORCE_LIMIT,
    OVERHEAD_ERROR_LIMITS, OVERHEAD_NOISE_SIGMA, OVERHEAD_TROLLEY_FORCE_LIMIT,
};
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
