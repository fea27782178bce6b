//! The simulation study of the overhead (gantry) crane (issue 4, `model/overhead.ron`).
//!
//! `x = [x, x', y, y', theta1, theta1', theta2, theta2']`, `Ts = 0.01 s`, default parameters
//! (Mx = 5 kg bridge and trolley, My = 2 kg trolley, m = 1 kg payload, L = 1 m rope):
//!
//! | test | start | setpoint | length |
//! |---|---|---|---|
//! | 1 | x 0, y 0 | x 1.0 m, y 0.5 m | 30 s |
//! | 2 | x 0.5, y -0.3, theta1 0.3, theta2 -0.2 | hold x 0.5, y -0.3 | 30 s |
//! | 3 | x -1.0, x' 0.3, y 1.0, y' -0.2, theta1 0.2, theta2 0.15 | x 1.2, y -0.8 | 30 s |
//! | 4 | x 0, y 0 | (1.5, 1.0) -> (-1.0, -0.5) at 10 s -> (0.5, 0.0) at 20 s | 30 s |
//!
//! Measured with the tuned settings on the generated model (seed 1; convergence time =
//! `report::metrics` definition, 5 % band with a 1e-3 floor; worst state in brackets):
//!
//! | test | x | x' | y | y' | theta1 | theta1' | theta2 | theta2' | worst |
//! |---|---|---|---|---|---|---|---|---|---|
//! | 1 | 3.3 | 4.1 | 2.7 | 3.2 | 4.2 | 3.4 | 3.4 | 2.6 | 4.2 s (theta1) |
//! | 2 | 2.3 | 2.5 | 3.3 | 2.6 | 2.0 | 2.2 | 2.3 | 1.8 | 3.3 s (y) |
//! | 3 | 3.5 | 5.6 | 2.8 | 4.7 | 4.5 | 4.7 | 4.9 | 5.2 | 5.6 s (x') |
//! | 4 (per jump) | 4.1 | 6.3 | 2.9 | 4.3 | 6.4 | 5.5 | 4.6 | 3.8 | 6.4 s (theta1) |
//!
//! Test 3 is actuator-bound: the bridge force sits at its limit while the bridge reverses its
//! 0.3 m/s start and covers 2.2 m; test 4's worst segment is the 2.5 m jump at 10 s.
//! Final errors are the same in tests 1-3 (e.g. 3.8e-5 m
//! on x): the dynamics do not depend on x and y, so once the transient has died out the same
//! noise sequence drives the same closed loop. No Riccati failure in any run.
//!
//! Sweep (test 2, payload mass +0..60 %): worst settle time 3.3 s at 0 %, 3.7-3.9 s from
//! +10 % to +60 % (the bridge position), final errors unchanged.
//!
//! The robustness sweep runs test 2 with the plant's payload mass `m` changed by 0, 10, ...,
//! 60 % (an unknown load is the uncertainty a gantry meets in service; the bridge mass is
//! known). Controller and filter keep the nominal model. No gravity loads an actuated joint,
//! so `u_eq = 0` and a wrong mass cannot cause a steady-state error.

use super::runner::{
    run_study_all, run_study_sweep, run_study_test, Study, StudyError, StudyOptions, SweepPoint,
};
use super::scenario::Scenario;
use crane_runtime::control::ControllerParams;
use crane_runtime::estimate::HinfFilterParams;
use crane_runtime::linalg::RiccatiParams;
use crane_runtime::model::CraneModel;
use crane_runtime::simulate::{Reference, Trajectory};
use nalgebra::{SMatrix, SVector};
use std::marker::PhantomData;

/// Bridge force limit `|Fx| <= 20 N`: a geared lab bridge drive; 3.3 m/s^2 on the 6 kg of
/// bridge, trolley and payload, a third of g (the payload then swings by at most ~0.3 rad).
pub const BRIDGE_FORCE_LIMIT: f64 = 20.0;
/// Trolley force limit `|Fy| <= 10 N`: a belt-driven lab trolley; 3.3 m/s^2 on the 3 kg of
/// trolley and payload, the same acceleration as the bridge.
pub const OVERHEAD_TROLLEY_FORCE_LIMIT: f64 = 10.0;

/// Measurement noise: 1e-4 m on both position encoders, 5e-4 rad on each swing angle (a
/// two-axis rope-angle sensor or a camera), as for the tower crane.
pub const OVERHEAD_NOISE_SIGMA: [f64; 4] = [1e-4, 1e-4, 5e-4, 5e-4];

/// Bound on the tracking error fed to the gain: 0.5 m on the positions, 1 m/s on their rates,
/// 1 rad and 10 rad/s on the swing (never reached); see [`ControllerParams::error_limits`].
pub const OVERHEAD_ERROR_LIMITS: [f64; 8] = [0.5, 1.0, 0.5, 1.0, 1.0, 10.0, 1.0, 10.0];

/// The overhead crane study on model `M`, a 4-DOF gantry in the state order above that
/// measures `[x, y, theta1, theta2]` and calls its payload mass `m` (the generated
/// `crane::models::OverheadCrane`).
#[derive(Clone, Copy, Debug, Default)]
pub struct OverheadStudy<M>(PhantomData<M>);

/// Options of an overhead-crane run on model `M`.
pub type OverheadOptionsFor<M> = StudyOptions<<M as CraneModel<4, 8, 2>>::Params, 8, 2, 4>;

/// The tuned controller.
///
/// `Q = diag(40, 4, 40, 4, 40, 5, 40, 5)`: bridge and trolley positions weighted like the
/// swing angles, their rates lightly (the swing rates a little more, for damping); twice the
/// tower crane's position weights, because here the swing is excited only through the two
/// translations and a stiffer position loop settled faster without more swing (the tower's
/// `Q` gives 4.9 / 4.9 / 6.5 s worst in tests 1-3). `r = 0.02`. `rho = 15`: `rho_min` (by
/// bisection, [`crane_runtime::linalg::rho_min`]) is 5.3-5.4 at the tests' setpoints and starting
/// states (it does not depend on x, y), a factor 2.8 of margin; no solve fails. Feedforward
/// on (`u_eq = 0` here: nothing gravity-loaded is actuated). Input limits
/// [`BRIDGE_FORCE_LIMIT`], [`OVERHEAD_TROLLEY_FORCE_LIMIT`]; error bound
/// [`OVERHEAD_ERROR_LIMITS`].
pub fn overhead_controller_params() -> ControllerParams<8, 2> {
    ControllerParams {
        q: SMatrix::from_diagonal(&SVector::<f64, 8>::from([
            40.0, 4.0, 40.0, 4.0, 40.0, 5.0, 40.0, 5.0,
        ])),
        r: 0.02,
        rho: 15.0,
        l: SMatrix::identity(),
        ts: 0.01,
        limits: Some([
            (-BRIDGE_FORCE_LIMIT, BRIDGE_FORCE_LIMIT),
            (-OVERHEAD_TROLLEY_FORCE_LIMIT, OVERHEAD_TROLLEY_FORCE_LIMIT),
        ]),
        feedforward: true,
        error_limits: Some(OVERHEAD_ERROR_LIMITS),
        riccati: RiccatiParams::default(),
    }
}

/// The tuned filter: `R = diag(sigma^2)` of [`OVERHEAD_NOISE_SIGMA`], `Q_f = 1e-10` on
/// positions and `1e-7` on rates, `P0` large on the unmeasured rates, `theta = 10`, `W = I`
/// (the tower crane's filter: the same sensors, and the swing pendulum is the same).
pub fn overhead_filter_params() -> HinfFilterParams<8, 4> {
    HinfFilterParams::diagonal(
        [1e-10, 1e-7, 1e-10, 1e-7, 1e-10, 1e-7, 1e-10, 1e-7],
        OVERHEAD_NOISE_SIGMA,
        [1e-6, 0.1, 1e-6, 0.1, 1e-6, 0.1, 1e-6, 0.1],
    )
}

fn setpoint(x: f64, y: f64) -> [f64; 8] {
    [x, 0.0, y, 0.0, 0.0, 0.0, 0.0, 0.0]
}

/// The overhead crane's four tests, in order.
pub fn overhead_scenarios() -> Vec<Scenario<4, 8>> {
    vec![
        Scenario {
            name: "test1",
            description: "positioning: x 0 -> 1.0 m, y 0 -> 0.5 m",
            duration: 30.0,
            x0: setpoint(0.0, 0.0),
            reference: Reference::Constant(setpoint(1.0, 0.5)),
            disturbances: vec![],
        },
        Scenario {
            name: "test2",
            description: "swing suppression: theta1 0.3, theta2 -0.2 rad at x 0.5, y -0.3 m",
            duration: 30.0,
            x0: [0.5, 0.0, -0.3, 0.0, 0.3, 0.0, -0.2, 0.0],
            reference: Reference::Constant(setpoint(0.5, -0.3)),
            disturbances: vec![],
        },
        Scenario {
            name: "test3",
            description: "diagonal move from a moving, swinging start to x 1.2, y -0.8 m",
            duration: 30.0,
            x0: [-1.0, 0.3, 1.0, -0.2, 0.2, 0.0, 0.15, 0.0],
            reference: Reference::Constant(setpoint(1.2, -0.8)),
            disturbances: vec![],
        },
        Scenario {
            name: "test4",
            description: "setpoint jumps every 10 s: (1.5, 1.0) -> (-1.0, -0.5) -> (0.5, 0.0) m",
            duration: 30.0,
            x0: setpoint(0.0, 0.0),
            reference: Reference::Steps(vec![
                (0.0, setpoint(1.5, 1.0)),
                (10.0, setpoint(-1.0, -0.5)),
                (20.0, setpoint(0.5, 0.0)),
            ]),
            disturbances: vec![],
        },
    ]
}

impl<M: CraneModel<4, 8, 2>> Study<4, 8, 2, 4> for OverheadStudy<M> {
    type Model = M;
    fn name() -> &'static str {
        "overhead"
    }
    fn scenarios() -> Vec<Scenario<4, 8>> {
        overhead_scenarios()
    }
    fn controller_params() -> ControllerParams<8, 2> {
        overhead_controller_params()
    }
    fn filter_params() -> HinfFilterParams<8, 4> {
        overhead_filter_params()
    }
    fn noise_sigma() -> [f64; 4] {
        OVERHEAD_NOISE_SIGMA
    }
    fn robustness_parameter() -> &'static str {
        "m"
    }
    fn sweep_test() -> usize {
        2
    }
}

/// Runs overhead test `n` (1-based) on model `M`.
pub fn run_overhead_test<M: CraneModel<4, 8, 2>>(
    n: usize,
    options: &OverheadOptionsFor<M>,
) -> Result<Trajectory<8, 2>, StudyError> {
    run_study_test::<OverheadStudy<M>, 4, 8, 2, 4>(n, options)
}

/// Runs every overhead test on model `M`.
pub fn run_overhead_all<M: CraneModel<4, 8, 2>>(
    options: &OverheadOptionsFor<M>,
) -> Result<Vec<Trajectory<8, 2>>, StudyError> {
    run_study_all::<OverheadStudy<M>, 4, 8, 2, 4>(options)
}

/// The robustness sweep on model `M`: test 2, payload mass `m` changed by `deltas` percent.
pub fn overhead_sweep<M: CraneModel<4, 8, 2>>(
    deltas: &[f64],
    options: &OverheadOptionsFor<M>,
) -> Result<Vec<SweepPoint<8, 2>>, StudyError> {
    run_study_sweep::<OverheadStudy<M>, 4, 8, 2, 4>(deltas, options)
}
