//! Simulation studies as data: a model's tests, controller and filter settings, noise and
//! robustness sweep, read from `model/NAME.study.ron` ([`mod@file`]), checked against the model
//! ([`mod@resolve`]) and run ([`runner`]). A model without a study file gets [`default_study`],
//! tuned by Bryson's rule ([`bryson`]).

pub mod bryson;
pub mod clock;
pub mod default;
pub mod disturbances;
pub mod error;
pub mod file;
pub mod laws;
pub mod resolve;
pub mod retune;
pub mod runner;
pub mod scenario;
pub mod tower;
pub mod typed;
pub mod unique;

pub use clock::WallClock;
pub use default::default_study;
pub use disturbances::{build_disturbances, ExtraDisturbances};
pub use error::StudyError;
pub use file::{ControllerSpec, FilterSpec, StudyFile};
pub use laws::{build_controller, Law, LawSettings};
pub use resolve::{
    parse, resolve, resolve_controller, resolve_disturbance_model, resolve_filter,
    rho_min_at_setpoint, Study,
};
pub use runner::{run_setup, run_test, LoopOverrides, RunSettings};
pub use scenario::{Scenario, WindSettings};
pub use tower::{
    run_test as run_tower_test, tower_controller_params, tower_disturbance_model,
    tower_filter_params, TowerOptions,
};
pub use typed::{
    boom_study, model_study, overhead_study, tower_study, BuiltinStudy, RunSetup, StudyOptions,
    SweepPoint,
};
pub use unique::UniqueMap;
