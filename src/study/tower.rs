//! The paper's simulation study of the tower crane (Section 6, Tables 1-4), re-tuned for a
//! lab-scale crane with realistic actuators.
//!
//! Scenarios (issue 3), `x = [phi, phi', eta, eta', delta1, delta1', delta2, delta2']`,
//! `Ts = 0.01 s`, default parameters (M = 2 kg, m = 1 kg, L = 1 m, J = 5 kg m^2):
//!
//! | test | start | setpoint | length |
//! |---|---|---|---|
//! | 1 | phi 0, eta 1.0 | phi 0.5, eta 1.5 | 30 s |
//! | 2 | phi 0, eta 1.5 | phi -0.8, eta 0.8 | 30 s |
//! | 3 | phi 0, eta 1.0 | phi pi/2, eta 1.0 (slew only) | 30 s |
//! | 4 | phi 0, eta 0.5 | phi 0, eta 2.0 (trolley only) | 30 s |
//! | 5 | phi 0.3, eta 1.2, delta1 0.3, delta2 -0.2 | hold phi 0.3, eta 1.2 | 30 s |
//! | 6 | phi 0, eta 1.0 | (0.6, 1.8) -> (-0.3, 0.6) at 10 s -> (0.2, 1.2) at 20 s | 30 s |
//! | 7 | rest at phi 0, eta 1.2 | phi 0.5 sin(2 pi t/20), eta 1.2 + 0.4 sin(2 pi t/15) | 40 s |
//! | 8 | phi' 0.2, eta 2.0, eta' -0.1, delta1 0.2, delta2 0.15 | phi -1.2, eta 0.5 | 30 s |
//!
//! Measured with the tuned settings (seed 1; convergence time = `report::metrics` definition,
//! 5 % band with a 1e-3 floor, worst state; the paper's Table 4 reports 7-12 s):
//!
//! | test | 1 | 2 | 3 | 4 | 5 | 6 (per jump) | 7 | 8 |
//! |---|---|---|---|---|---|---|---|---|
//! | worst settle, s | 5.4 | 5.0 | 6.5 | 5.2 | 4.5 | 5.8 | 5.5 | 6.1 |
//!
//! Sweep (test 5, trolley mass +0..60 %): 4.5 s up to +30 %, 5.5 / 5.7 / 5.8 s at +40 / 50 /
//! 60 %. No Riccati failure in any run.
//!
//! Test 7's recorded `x_d` carries the quasi-static swing of the commanded motion (below
//! 0.01 rad; see [`crane_runtime::control::consistent_setpoint`]): with zero swing setpoints the
//! payload physically cannot accelerate with the trolley, and the error could not vanish.
//!
//! The robustness sweep (paper Table 2) runs test 5 (Table 2's 0 % row is Table 1's test 5)
//! with the plant's trolley mass `M` changed by 0, 10, ..., 60 %; controller and filter keep
//! the nominal model.

use super::runner::{
    run_study_all, run_study_sweep, run_study_test, Study, StudyError, StudyOptions, SweepPoint,
};
use super::scenario::Scenario;
use crane_runtime::control::ControllerParams;
use crane_runtime::estimate::HinfFilterParams;
use crane_runtime::linalg::RiccatiParams;
use crane_runtime::model::CraneModel;
use crane_runtime::simulate::{Reference, Sinusoid, Trajectory};
use crane_testkit::handwritten::{TowerCrane, TowerCraneParams};
use nalgebra::{SMatrix, SVector};
use std::f64::consts::PI;
use std::marker::PhantomData;

/// Slew torque limit `|tau1| <= 10 N m`: a geared 100-200 W servo on a lab jib; with the
/// jib inertia J = 5 kg m^2 plus the trolley and payload at 1-2 m this is 0.6-1.2 rad/s^2.
pub const SLEW_TORQUE_LIMIT: f64 = 10.0;
/// Trolley force limit `|tau2| <= 10 N`: a belt-driven lab trolley; 3.3 m/s^2 on the 3 kg
/// of trolley and payload, about a third of g (the payload then swings by at most ~0.3 rad).
pub const TROLLEY_FORCE_LIMIT: f64 = 10.0;

/// Measurement noise: 1e-4 rad slew encoder, 1e-4 m trolley encoder, 5e-4 rad on each swing
/// angle (a two-axis rope-angle sensor or a camera).
pub const NOISE_SIGMA: [f64; 4] = [1e-4, 1e-4, 5e-4, 5e-4];

/// The tower crane study of the paper, on model `M` (default: the hand-written
/// [`TowerCrane`]; the generated tower crane plugs in the same way). `M` must be a 4-DOF
/// tower crane in the paper's state order, measure `[phi, eta, delta1, delta2]` and call its
/// trolley mass `M`.
#[derive(Clone, Copy, Debug, Default)]
pub struct TowerStudy<M = TowerCrane>(PhantomData<M>);

/// Options of a tower-crane run.
pub type TowerOptions = StudyOptions<TowerCraneParams, 8, 2, 4>;

/// The tuned controller.
///
/// `Q = diag(20, 2, 20, 2, 40, 5, 40, 5)`: positions and, twice as much, the swing angles;
/// rates weighted lightly (the swing rates more, for damping). `r = 0.02`. `rho = 15`: the
/// smallest attenuation with a stabilizing solution (`rho_min`, by bisection) is 4.8-6.4 over
/// the operating points of the tests (largest with the trolley close in, eta = 0.5 m), so 15
/// leaves a factor > 2 and no solve fails in any test. Feedforward on: the moving reference of
/// test 7 gets its friction/inertia input and its quasi-static swing; for the constant
/// setpoints of the other tests this is exactly `u_eq = 0` and zero swing. Input limits:
/// [`SLEW_TORQUE_LIMIT`], [`TROLLEY_FORCE_LIMIT`]; error bound [`ERROR_LIMITS`].
pub fn tower_controller_params() -> ControllerParams<8, 2> {
    ControllerParams {
        q: SMatrix::from_diagonal(&SVector::<f64, 8>::from([
            20.0, 2.0, 20.0, 2.0, 40.0, 5.0, 40.0, 5.0,
        ])),
        r: 0.02,
        rho: 15.0,
        l: SMatrix::identity(),
        ts: 0.01,
        limits: Some([
            (-SLEW_TORQUE_LIMIT, SLEW_TORQUE_LIMIT),
            (-TROLLEY_FORCE_LIMIT, TROLLEY_FORCE_LIMIT),
        ]),
        feedforward: true,
        error_limits: Some(ERROR_LIMITS),
        riccati: RiccatiParams::default(),
    }
}

/// Bound on the tracking error fed to the gain: 0.5 rad / 0.5 m on the positions, 1 rad/s or
/// m/s on their rates, 1 rad and 10 rad/s on the swing (never reached). Large setpoint jumps
/// (test 4: 1.5 m) otherwise let the `u(t_{k-1})`-dependent cross-gains flip the saturated
/// slew torque every period; see [`ControllerParams::error_limits`].
pub const ERROR_LIMITS: [f64; 8] = [0.5, 1.0, 0.5, 1.0, 1.0, 10.0, 1.0, 10.0];

/// The tuned filter: `R = diag(sigma^2)` of [`NOISE_SIGMA`]; `Q_f = 1e-10` on positions and
/// `1e-7` on rates (unmodelled accelerations of ~0.03 m/s^2 per period; 1e-5 made the rate
/// estimates so noisy that the slew torque chattered); `P0` large on the unmeasured rates
/// (the filter starts from zero velocity). One RK4 step per period for the prediction (its
/// error, ~1e-8, is far below the noise). `theta = 10`, `W = I`, margin 0.1: a mild
/// H-infinity bound (a scan gave the same settle times for theta = 1 to 1e3, with swing-rate
/// estimation RMSE 1.6e-3 at theta = 1, 2.1e-3 at 1e2, 7e-3 at 1e3; from 1e4 on the covariance
/// grows every step and the filter diverges, which the filter reports as
/// [`crane_runtime::estimate::FilterError::Diverged`]).
pub fn tower_filter_params() -> HinfFilterParams<8, 4> {
    HinfFilterParams::diagonal(
        [1e-10, 1e-7, 1e-10, 1e-7, 1e-10, 1e-7, 1e-10, 1e-7],
        NOISE_SIGMA,
        [1e-6, 0.1, 1e-6, 0.1, 1e-6, 0.1, 1e-6, 0.1],
    )
}

fn setpoint(phi: f64, eta: f64) -> [f64; 8] {
    [phi, 0.0, eta, 0.0, 0.0, 0.0, 0.0, 0.0]
}

/// The eight tests of issue 3, in order.
pub fn tower_scenarios() -> Vec<Scenario<4, 8>> {
    vec![
        Scenario {
            name: "test1",
            description: "phi 0 -> 0.5 rad, eta 1.0 -> 1.5 m",
            duration: 30.0,
            x0: setpoint(0.0, 1.0),
            reference: Reference::Constant(setpoint(0.5, 1.5)),
            disturbances: vec![],
        },
        Scenario {
            name: "test2",
            description: "phi 0 -> -0.8 rad, eta 1.5 -> 0.8 m",
            duration: 30.0,
            x0: setpoint(0.0, 1.5),
            reference: Reference::Constant(setpoint(-0.8, 0.8)),
            disturbances: vec![],
        },
        Scenario {
            name: "test3",
            description: "slew only: phi 0 -> pi/2, eta stays 1.0 m",
            duration: 30.0,
            x0: setpoint(0.0, 1.0),
            reference: Reference::Constant(setpoint(PI / 2.0, 1.0)),
            disturbances: vec![],
        },
        Scenario {
            name: "test4",
            description: "trolley only: eta 0.5 -> 2.0 m, phi stays 0",
            duration: 30.0,
            x0: setpoint(0.0, 0.5),
            reference: Reference::Constant(setpoint(0.0, 2.0)),
            disturbances: vec![],
        },
        Scenario {
            name: "test5",
            description: "swing suppression: delta1 0.3, delta2 -0.2 rad at phi 0.3, eta 1.2",
            duration: 30.0,
            x0: [0.3, 0.0, 1.2, 0.0, 0.3, 0.0, -0.2, 0.0],
            reference: Reference::Constant(setpoint(0.3, 1.2)),
            disturbances: vec![],
        },
        Scenario {
            name: "test6",
            description: "setpoint jumps every 10 s: (0.6, 1.8) -> (-0.3, 0.6) -> (0.2, 1.2)",
            duration: 30.0,
            x0: setpoint(0.0, 1.0),
            reference: Reference::Steps(vec![
                (0.0, setpoint(0.6, 1.8)),
                (10.0, setpoint(-0.3, 0.6)),
                (20.0, setpoint(0.2, 1.2)),
            ]),
            disturbances: vec![],
        },
        Scenario {
            name: "test7",
            description: "smooth tracking: phi 0.5 sin(2 pi t/20), eta 1.2 + 0.4 sin(2 pi t/15)",
            duration: 40.0,
            x0: setpoint(0.0, 1.2),
            reference: Reference::Sinusoids {
                base: setpoint(0.0, 1.2),
                waves: vec![
                    Sinusoid {
                        coordinate: 0,
                        amplitude: 0.5,
                        period: 20.0,
                        phase: 0.0,
                    },
                    Sinusoid {
                        coordinate: 1,
                        amplitude: 0.4,
                        period: 15.0,
                        phase: 0.0,
                    },
                ],
            },
            disturbances: vec![],
        },
        Scenario {
            name: "test8",
            description: "large manoeuvre from a moving, swinging start to phi -1.2, eta 0.5",
            duration: 30.0,
            x0: [0.0, 0.2, 2.0, -0.1, 0.2, 0.0, 0.15, 0.0],
            reference: Reference::Constant(setpoint(-1.2, 0.5)),
            disturbances: vec![],
        },
    ]
}

impl<M: CraneModel<4, 8, 2>> Study<4, 8, 2, 4> for TowerStudy<M> {
    type Model = M;
    fn name() -> &'static str {
        "tower"
    }
    fn scenarios() -> Vec<Scenario<4, 8>> {
        tower_scenarios()
    }
    fn controller_params() -> ControllerParams<8, 2> {
        tower_controller_params()
    }
    fn filter_params() -> HinfFilterParams<8, 4> {
        tower_filter_params()
    }
    fn noise_sigma() -> [f64; 4] {
        NOISE_SIGMA
    }
    fn robustness_parameter() -> &'static str {
        "M"
    }
    fn sweep_test() -> usize {
        5
    }
}

/// The paper's sweep of the trolley mass, percent (Table 2).
pub const SWEEP_DELTAS: [f64; 7] = [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0];

/// Options of a tower-crane run on model `M`.
pub type TowerOptionsFor<M> = StudyOptions<<M as CraneModel<4, 8, 2>>::Params, 8, 2, 4>;

/// Runs tower test `n` (1 to 8) on the hand-written model.
pub fn run_test(n: usize, options: &TowerOptions) -> Result<Trajectory<8, 2>, StudyError> {
    run_study_test::<TowerStudy, 4, 8, 2, 4>(n, options)
}

/// Runs tower test `n` (1 to 8) on model `M` (e.g. the generated tower crane).
pub fn run_test_with<M: CraneModel<4, 8, 2>>(
    n: usize,
    options: &TowerOptionsFor<M>,
) -> Result<Trajectory<8, 2>, StudyError> {
    run_study_test::<TowerStudy<M>, 4, 8, 2, 4>(n, options)
}

/// Runs the eight tower tests on the hand-written model.
pub fn run_all(options: &TowerOptions) -> Result<Vec<Trajectory<8, 2>>, StudyError> {
    run_study_all::<TowerStudy, 4, 8, 2, 4>(options)
}

/// Runs the eight tower tests on model `M`.
pub fn run_all_with<M: CraneModel<4, 8, 2>>(
    options: &TowerOptionsFor<M>,
) -> Result<Vec<Trajectory<8, 2>>, StudyError> {
    run_study_all::<TowerStudy<M>, 4, 8, 2, 4>(options)
}

/// Runs the robustness sweep (test 5, trolley mass +`deltas` %); the paper's is
/// [`SWEEP_DELTAS`].
pub fn sweep(deltas: &[f64], options: &TowerOptions) -> Result<Vec<SweepPoint<8, 2>>, StudyError> {
    run_study_sweep::<TowerStudy, 4, 8, 2, 4>(deltas, options)
}

/// The robustness sweep on model `M`.
pub fn sweep_with<M: CraneModel<4, 8, 2>>(
    deltas: &[f64],
    options: &TowerOptionsFor<M>,
) -> Result<Vec<SweepPoint<8, 2>>, StudyError> {
    run_study_sweep::<TowerStudy<M>, 4, 8, 2, 4>(deltas, options)
}
