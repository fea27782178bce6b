//! The simulation study of the boom (slewing and luffing) crane (issue 4,
//! `model/boom.ron`).
//!
//! `x = [phi, phi', beta, beta', delta1, delta1', delta2, delta2']`, `Ts = 0.01 s`, default
//! parameters (J0 = 2 kg m^2, boom mb = 2 kg, lb = 2 m, Jb = mb lb^2 / 3, payload m = 1 kg on
//! L = 1 m of rope):
//!
//! | test | start | setpoint | length |
//! |---|---|---|---|
//! | 1 | phi 0, beta 0.6 | phi 0.8, beta 0.9 rad | 30 s |
//! | 2 | phi 0.3, beta 0.7, delta1 0.3, delta2 -0.2 | hold phi 0.3, beta 0.7 | 30 s |
//! | 3 | phi 0, beta 0.5 | beta 1.0 rad, then held (luff only) | 30 s |
//! | 4 | phi' 0.2, beta 0.6, beta' 0.1, delta1 0.2, delta2 0.15 | phi -1.0, beta 1.1 rad | 30 s |
//!
//! Every setpoint holds the boom against gravity: the controller's `u_eq(x_d)`
//! ([`crane_runtime::control::equilibrium_input`]) supplies the static luff torque
//! `(mb lb / 2 + m lb) g cos beta_d`, so the feedback only removes the error and `beta` settles
//! on its setpoint with no steady-state error (test 3 holds `beta = 1.0` for the last 20 s).
//!
//! Measured with the tuned settings on the generated model (seed 1; convergence time =
//! `report::metrics` definition, 5 % band with a 1e-3 floor; worst state in brackets):
//!
//! | test | phi | phi' | beta | beta' | delta1 | delta1' | delta2 | delta2' | worst |
//! |---|---|---|---|---|---|---|---|---|---|
//! | 1 | 2.3 | 3.1 | 2.3 | 3.5 | 4.7 | 4.2 | 3.5 | 2.1 | 4.7 s (delta1) |
//! | 2 | 1.2 | 1.4 | 4.7 | 4.3 | 3.4 | 3.8 | 1.2 | 1.4 | 4.7 s (beta) |
//! | 3 | 0.0 | 0.6 | 2.6 | 4.1 | 5.1 | 4.6 | 0.0 | 1.6 | 5.1 s (delta1) |
//! | 4 | 3.0 | 4.5 | 2.6 | 3.2 | 4.4 | 4.7 | 3.9 | 4.0 | 4.7 s (delta1') |
//!
//! In test 3 the `beta` error over the last 5 s stays below 1.1e-4 rad (noise only) and the
//! luff torque averages the static gravity torque at `beta = 1.0`, 21.2 N m; the move stays
//! planar (slew torque below 0.3 N m, out-of-plane swing below 1e-3 rad). In test 2 `beta`
//! starts on its setpoint and is only disturbed by the swing, so its 5 % band is tight. No Riccati failure in any run.
//!
//! The robustness sweep runs test 2 with the plant's payload mass `m` changed by 0, 10, ...,
//! 60 %; controller and filter keep the nominal model.
//!
//! Caveat, measured: `u_eq` is computed from the controller's (nominal) model and the law has
//! no integral action, so a heavier payload than modelled leaves a steady luff offset (the boom
//! sags by `Delta tau / k`, `Delta tau = Delta m g lb cos beta` the missing torque, `k` the
//! closed-loop static stiffness, ~175 N m/rad with this `Q`): 8.5e-3, 1.8e-2, 2.7e-2, 3.8e-2,
//! 4.8e-2, 6.0e-2 rad at +10 ... +60 %, and `beta` never settles in the 1e-3 band of the
//! metric. Every other state settles (worst 5.5 s at +60 %). Integral action on the luff joint
//! or a torque-bias state in the filter would remove the offset.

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

/// Slew torque limit `|tau1| <= 10 N m`: a geared lab slewing servo; the slewing inertia
/// `J0 + (Jb + m lb^2) cos^2 beta` is 5.7-7.1 kg m^2 at the tests' luff angles (0.5-1.0
/// rad), so 1.4-1.8 rad/s^2.
pub const BOOM_SLEW_TORQUE_LIMIT: f64 = 10.0;
/// Luff torque limit `|tau2| <= 50 N m`. The static gravity torque of boom and payload is
/// `(mb g lb / 2 + m g lb) cos beta = 39.24 cos beta N m`: 34.4 N m at the tests' lowest
/// angle (beta = 0.5), 39.0 N m at the model's lowest (0.1). 50 N m leaves 45 % (28 %) margin,
/// i.e. at least 15 N m (2.3 rad/s^2 on the 6.7 kg m^2 luff inertia `Jb + m lb^2`) to raise
/// the loaded boom.
pub const LUFF_TORQUE_LIMIT: f64 = 50.0;

/// Measurement noise: 1e-4 rad on the slew and luff encoders, 5e-4 rad on each swing angle.
pub const BOOM_NOISE_SIGMA: [f64; 4] = [1e-4, 1e-4, 5e-4, 5e-4];

/// Bound on the tracking error fed to the gain: 0.5 rad on the slew, 0.2 rad on the luff,
/// 1 rad/s on their rates, 1 rad and 10 rad/s on the swing (never reached); see
/// [`ControllerParams::error_limits`]. With 0.5 rad on the luff, the 0.5 rad step of test 3
/// drove the `u(t_{k-1})`-dependent cross-gains into a bang-bang slew torque (+-10 N m for
/// 0.7 s) and an out-of-plane swing of 0.07 rad in a purely planar move; with 0.2 the slew
/// torque stays below 0.3 N m, the out-of-plane swing below 1e-3 rad, the in-plane swing
/// drops from 0.32 to 0.22 rad, and the luff torque still saturates (settle time 4.2 -> 5.1 s).
pub const BOOM_ERROR_LIMITS: [f64; 8] = [0.5, 1.0, 0.2, 1.0, 1.0, 10.0, 1.0, 10.0];

/// The boom crane study on model `M`, a 4-DOF boom crane in the state order above that
/// measures `[phi, beta, delta1, delta2]` and calls its payload mass `m` (the generated
/// `crane::models::BoomCrane`).
#[derive(Clone, Copy, Debug, Default)]
pub struct BoomStudy<M>(PhantomData<M>);

/// Options of a boom-crane run on model `M`.
pub type BoomOptionsFor<M> = StudyOptions<<M as CraneModel<4, 8, 2>>::Params, 8, 2, 4>;

/// The tuned controller.
///
/// `Q = diag(20, 2, 1000, 10, 40, 5, 40, 5)`: the tower crane's weights except on the luff
/// angle. The luff joint carries the gravity torque, whose slope `dtau_g/dbeta = -39 sin beta`
/// N m/rad is a negative stiffness the gain must overcome, and any error in the modelled load
/// shows up as an offset inversely proportional to the luff gain. For a 10 % heavier payload
/// `Q_beta = 20` left 0.25 rad of offset and 200 left 0.035 rad (with the tower's filter);
/// with the filter below, 200 leaves 0.022 rad and 1000 0.0085 rad, and the nominal settle
/// times are shorter (worst 4.7 s against 6.6 s with 20).
/// `r = 0.02`. `rho = 30`: the stiffer weights raise `rho_min` to 12.4-14.3 at the tests'
/// setpoints and 18.2 at the swinging start of test 2 (by bisection,
/// [`crane_runtime::linalg::rho_min`]); rho = 15 failed 10 solves in test 1 (measured with a 0.5 rad luff error bound), 30 fails
/// none.
/// Feedforward on: `u_eq = (0, (mb lb/2 + m lb) g cos beta_d)`. Input limits
/// [`BOOM_SLEW_TORQUE_LIMIT`], [`LUFF_TORQUE_LIMIT`]; error bound [`BOOM_ERROR_LIMITS`].
pub fn boom_controller_params() -> ControllerParams<8, 2> {
    ControllerParams {
        q: SMatrix::from_diagonal(&SVector::<f64, 8>::from([
            20.0, 2.0, 1000.0, 10.0, 40.0, 5.0, 40.0, 5.0,
        ])),
        r: 0.02,
        rho: 30.0,
        l: SMatrix::identity(),
        ts: 0.01,
        limits: Some([
            (-BOOM_SLEW_TORQUE_LIMIT, BOOM_SLEW_TORQUE_LIMIT),
            (-LUFF_TORQUE_LIMIT, LUFF_TORQUE_LIMIT),
        ]),
        feedforward: true,
        error_limits: Some(BOOM_ERROR_LIMITS),
        riccati: RiccatiParams::default(),
    }
}

/// The tuned filter: the tower crane's ([`crate::study::tower_filter_params`]: `R` from
/// [`BOOM_NOISE_SIGMA`], `Q_f = 1e-10` on positions and `1e-7` on rates, `theta = 10`) except
/// `Q_f = 1e-5` on the luff rate. The luff acceleration carries the gravity torque, and an
/// error in the modelled load is a persistent unmodelled acceleration; with `1e-7` the filter
/// trusted the model so much that its `beta'` estimate stayed biased (estimation RMSE 2.4e-2
/// rad/s at +10 % payload against 6.6e-3 with `1e-5`), and the gain turned that bias into a
/// larger offset. The nominal runs do not change (worst settle time within 0.05 s).
pub fn boom_filter_params() -> HinfFilterParams<8, 4> {
    HinfFilterParams::diagonal(
        [1e-10, 1e-7, 1e-10, 1e-5, 1e-10, 1e-7, 1e-10, 1e-7],
        BOOM_NOISE_SIGMA,
        [1e-6, 0.1, 1e-6, 0.1, 1e-6, 0.1, 1e-6, 0.1],
    )
}

fn setpoint(phi: f64, beta: f64) -> [f64; 8] {
    [phi, 0.0, beta, 0.0, 0.0, 0.0, 0.0, 0.0]
}

/// The boom crane's four tests, in order.
pub fn boom_scenarios() -> Vec<Scenario<4, 8>> {
    vec![
        Scenario {
            name: "test1",
            description: "slew and luff: phi 0 -> 0.8 rad, beta 0.6 -> 0.9 rad",
            duration: 30.0,
            x0: setpoint(0.0, 0.6),
            reference: Reference::Constant(setpoint(0.8, 0.9)),
            disturbances: vec![],
        },
        Scenario {
            name: "test2",
            description: "swing suppression: delta1 0.3, delta2 -0.2 rad at phi 0.3, beta 0.7",
            duration: 30.0,
            x0: [0.3, 0.0, 0.7, 0.0, 0.3, 0.0, -0.2, 0.0],
            reference: Reference::Constant(setpoint(0.3, 0.7)),
            disturbances: vec![],
        },
        Scenario {
            name: "test3",
            description: "luff change held: beta 0.5 -> 1.0 rad, phi stays 0, 30 s",
            duration: 30.0,
            x0: setpoint(0.0, 0.5),
            reference: Reference::Constant(setpoint(0.0, 1.0)),
            disturbances: vec![],
        },
        Scenario {
            name: "test4",
            description:
                "large manoeuvre from a slewing, luffing, swinging start to phi -1.0, beta 1.1",
            duration: 30.0,
            x0: [0.0, 0.2, 0.6, 0.1, 0.2, 0.0, 0.15, 0.0],
            reference: Reference::Constant(setpoint(-1.0, 1.1)),
            disturbances: vec![],
        },
    ]
}

impl<M: CraneModel<4, 8, 2>> Study<4, 8, 2, 4> for BoomStudy<M> {
    type Model = M;
    fn name() -> &'static str {
        "boom"
    }
    fn scenarios() -> Vec<Scenario<4, 8>> {
        boom_scenarios()
    }
    fn controller_params() -> ControllerParams<8, 2> {
        boom_controller_params()
    }
    fn filter_params() -> HinfFilterParams<8, 4> {
        boom_filter_params()
    }
    fn noise_sigma() -> [f64; 4] {
        BOOM_NOISE_SIGMA
    }
    fn robustness_parameter() -> &'static str {
        "m"
    }
    fn sweep_test() -> usize {
        2
    }
}

/// Runs boom test `n` (1-based) on model `M`.
pub fn run_boom_test<M: CraneModel<4, 8, 2>>(
    n: usize,
    options: &BoomOptionsFor<M>,
) -> Result<Trajectory<8, 2>, StudyError> {
    run_study_test::<BoomStudy<M>, 4, 8, 2, 4>(n, options)
}

/// Runs every boom test on model `M`.
pub fn run_boom_all<M: CraneModel<4, 8, 2>>(
    options: &BoomOptionsFor<M>,
) -> Result<Vec<Trajectory<8, 2>>, StudyError> {
    run_study_all::<BoomStudy<M>, 4, 8, 2, 4>(options)
}

/// The robustness sweep on model `M`: test 2, payload mass `m` changed by `deltas` percent.
pub fn boom_sweep<M: CraneModel<4, 8, 2>>(
    deltas: &[f64],
    options: &BoomOptionsFor<M>,
) -> Result<Vec<SweepPoint<8, 2>>, StudyError> {
    run_study_sweep::<BoomStudy<M>, 4, 8, 2, 4>(deltas, options)
}
