//! The closed loop of paper Fig. 2: plant -> noisy measurement -> estimator -> controller ->
//! zero-order hold -> plant, for any [`Controller`] and [`Estimator`] (the paper's pair is the
//! H-infinity Kalman filter and the nonlinear H-infinity controller).
//!
//! At each sampling instant t_k = k Ts: measure `y_k = C x(t_k) + v_k` (seeded Gaussian `v`),
//! pass it through the measurement hooks of the disturbances (a faulty sensor, a delay),
//! update the filter, compute `u_k` from `x_hat(t_k)`, record the sample, then integrate the
//! plant over `[t_k, t_k+1)` with `u_k` plus what the disturbances' plant hooks add (input
//! offsets, generalized forces) held, and run the filter's time update with the same `u_k`. Every failure, including a non-finite plant state,
//! is returned as a typed [`SimulationError`] stamped with its time.
//!
//! With a controller that uses reference feedforward
//! ([`Controller::uses_reference_feedforward`]), the setpoint is first made consistent
//! ([`consistent_reference`]: the unactuated coordinates of a moving reference get the swing
//! its motion sustains, the quasi-static values plus the swing's own acceleration; a reference
//! at rest is unchanged), and that is the `x_d` recorded.
//!
//! A controller that previews the reference ([`Controller::uses_preview`]) is handed, before
//! each step, the schedule as known at `t_k` ([`Reference::known_at`]: a planned motion ahead,
//! a step schedule's setpoint in force), made consistent in the same way.

use super::disturbance::{Disturbance, PlantLoad};
use super::plant::{Plant, PlantError};
use super::reference::Reference;
use super::trajectory::{Divergence, DivergenceReason, Trajectory};
use crate::clock::{Clock, NoClock};
use crate::control::equilibrium::solve_consistent_setpoint;
use crate::control::{reference_input, ControlError, Controller, SetpointPreview};
use crate::estimate::{EstimateError, Estimator};
use crate::linalg::kernels::all_finite;
use crate::model::CraneModel;
use crate::random::GaussianNoise;
use crate::stats::StatsRecord;
use alloc::boxed::Box;
use alloc::string::ToString;
use alloc::vec::Vec;
use core::fmt;
use nalgebra::SVector;

/// How the filter's initial estimate is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InitialEstimate<const NX: usize> {
    /// The true initial state (a filter that starts converged).
    TrueState,
    /// The first measurement for the measured states, zero for the rest (what a real system
    /// knows at power-up: positions from encoders, no velocities).
    FirstMeasurement,
    /// A given state.
    Given([f64; NX]),
}

/// Everything that defines one closed-loop run.
#[derive(Clone, Debug)]
pub struct ClosedLoopSetup<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    /// The model the controller and the filter use.
    pub model: M::Params,
    /// The plant's parameters (may differ from `model`).
    pub plant: M::Params,
    /// Sampling period `Ts` of controller and estimator, seconds.
    pub ts: f64,
    /// RK4 sub-steps of the plant per sampling period.
    pub plant_substeps: usize,
    /// Standard deviation of the noise on each measured output.
    pub noise_sigma: [f64; NY],
    /// Seed of the measurement noise.
    pub seed: u64,
    /// Length of the run, seconds.
    pub duration: f64,
    /// Initial plant state.
    pub x0: [f64; NX],
    /// Initial filter estimate.
    pub initial_estimate: InitialEstimate<NX>,
    /// Setpoint schedule.
    pub reference: Reference<NX>,
    /// The disturbances of the run (force pulses, input loads, wind, sensor faults,
    /// measurement delay), in the order their hooks run (see [`super::disturbance`]); each
    /// is copied and reset at the start of a run.
    pub disturbances: Vec<Box<dyn Disturbance<M, NQ, NX, NU, NY>>>,
    /// The run is stopped as diverged when a coordinate of the plant leaves these bounds.
    pub coordinate_bounds: Option<[(f64, f64); NQ]>,
    /// The run is stopped as diverged when `|x_i - x_d,i|` exceeds `error_bound[i]`.
    pub error_bound: Option<[f64; NX]>,
}

/// What failed, and when.
#[derive(Clone, Debug, PartialEq)]
pub enum SimulationError {
    /// The setup is unusable (`what` says why).
    InvalidSetup { what: &'static str },
    /// The plant state became NaN or infinite at time `t`.
    NonFiniteState { t: f64 },
    /// The controller failed at time `t`.
    Control { t: f64, error: ControlError },
    /// The estimator failed at time `t`.
    Estimate { t: f64, error: EstimateError },
    /// The plant integration failed at time `t`.
    Plant { t: f64, error: PlantError },
}

impl fmt::Display for SimulationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimulationError::InvalidSetup { what } => write!(f, "invalid simulation setup: {what}"),
            SimulationError::NonFiniteState { t } => {
                write!(f, "plant state became non-finite at t = {t:.3} s")
            }
            SimulationError::Control { t, error } => write!(f, "at t = {t:.3} s: {error}"),
            SimulationError::Estimate { t, error } => write!(f, "at t = {t:.3} s: {error}"),
            SimulationError::Plant { t, error } => write!(f, "at t = {t:.3} s: {error}"),
        }
    }
}

impl core::error::Error for SimulationError {}

/// The consistent setpoint at `t`: the reference with its unactuated coordinates (the swing)
/// and their rates made to follow its actuated ones through the dynamics.
///
/// A reference at rest gets [`consistent_setpoint`](crate::control::consistent_setpoint)
/// (for a crane, zero swing: `x_d` unchanged). A moving one gets the swing its motion
/// excites, to second order:
///
/// ```text
/// q_0(s)  quasi-static: the unactuated acceleration rows of f + g u = x_d' solved with
///         zero unactuated acceleration (consistent_setpoint at the instant s)
/// q_1(s)  the same rows solved with the unactuated accelerations q_0''(s) and rates q_0'(s)
///         (central differences over +-DT of q_0)
/// x_d(t)  the reference with the unactuated coordinates q_1(t) and rates q_1'(t)
/// ```
///
/// For a pendulum of frequency `omega_p` whose suspension follows a motion of frequency
/// `omega`, `q_0` is short of the swing the motion sustains by the fraction
/// `(omega / omega_p)^2` (9 % for a 5 m rope and a 15 s period): the swing's own acceleration
/// is left out. `q_1 = q_0 (1 + (omega / omega_p)^2)` puts it in, which leaves
/// `(omega / omega_p)^4` of the exact `q_0 / (1 - (omega / omega_p)^2)`. The correction is
/// taken while `(omega / omega_p)^2 <= 1/2` (`omega` the reference's fastest frequency,
/// [`Reference::fastest_frequency`]; `omega_p^2` the swing's stiffness in the linearization);
/// for a motion nearer the pendulum's resonance or faster than the pendulum, and wherever
/// Newton fails at a point of the stencil, the swing stays quasi-static (`q_0` with the rates
/// of its differences). Costs eight Newton solves (`q_0` at `t`, `t +- DT`, `t +- 2 DT`;
/// `q_1` at `t`, `t +- DT`) and one linearization when the reference moves, one solve when it
/// is at rest.
pub fn consistent_reference<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    reference: &Reference<NX>,
    t: f64,
) -> Result<SVector<f64, NX>, crate::model::DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    consistent_schedule::<M, NQ, NX, NU>(
        p,
        &|s| reference.at(s),
        reference.fastest_frequency(),
        t,
        None,
    )
}

/// The step of the central differences of [`consistent_reference`], seconds: short against
/// a swing period (its truncation error is `(omega DT)^2 / 12` of the swing's acceleration),
/// long enough that the Newton solves' rounding (about 1e-15) stays below 1e-9 in it.
const DT: f64 = 0.05;

/// Entries of each table of a [`SolveMemo`].
const MEMO: usize = 64;

/// The Newton solves of [`consistent_reference`] by instant, kept over one preview: the
/// stages of a law's horizon (spaced by a multiple of `DT`, as the NMPC's 0.1 s intervals are)
/// share their neighbours' stencil points, about half the solves. Direct-mapped by the
/// instant in nanoseconds, so an entry is only ever the solve at that instant (to within the
/// rounding of the sums that name it); a collision overwrites.
struct SolveMemo<const NX: usize> {
    /// `q_0` by instant (`None`: Newton failed there).
    quasi_static: [(i64, Option<SVector<f64, NX>>); MEMO],
    /// `q_1` by instant (`None`: Newton failed there).
    corrected: [(i64, Option<SVector<f64, NX>>); MEMO],
}

impl<const NX: usize> SolveMemo<NX> {
    const EMPTY: i64 = i64::MIN;

    fn new() -> Self {
        SolveMemo {
            quasi_static: [(Self::EMPTY, None); MEMO],
            corrected: [(Self::EMPTY, None); MEMO],
        }
    }

    fn clear(&mut self) {
        for e in self
            .quasi_static
            .iter_mut()
            .chain(self.corrected.iter_mut())
        {
            e.0 = Self::EMPTY;
        }
    }
}

/// The key of instant `s` in a [`SolveMemo`] and its slot (Fibonacci hashing of the key).
fn memo_slot(s: f64) -> (i64, usize) {
    // To the nearest nanosecond (the cast truncates; `round` needs `std`). Instants
    // within rounding of each other share a key, or at worst miss: a miss only solves again.
    let key = (s * 1e9 + 0.5) as i64;
    let hash = (key as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    (key, (hash >> 58) as usize % MEMO)
}

/// `table`'s value at `s`, else `solve()` stored there.
fn memoized<V: Copy, E>(
    table: Option<&mut [(i64, V); MEMO]>,
    s: f64,
    solve: impl FnOnce() -> Result<V, E>,
) -> Result<V, E> {
    let Some(table) = table else {
        return solve();
    };
    let (key, slot) = memo_slot(s);
    if table[slot].0 == key {
        return Ok(table[slot].1);
    }
    let v = solve()?;
    table[slot] = (key, v);
    Ok(v)
}

/// [`consistent_reference`] of the schedule `at` (`s -> (x_d(s), x_d'(s))`, moving at
/// angular frequencies up to `omega`), sharing the solves of `memo` if given (it must be
/// cleared whenever `at` changes).
fn consistent_schedule<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    at: &dyn Fn(f64) -> (SVector<f64, NX>, SVector<f64, NX>),
    omega: f64,
    t: f64,
    mut memo: Option<&mut SolveMemo<NX>>,
) -> Result<SVector<f64, NX>, crate::model::DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let (x_d, xdot_d) = at(t);
    let solved = solve_consistent_setpoint::<M, NQ, NX, NU>(p, &x_d, &xdot_d)?;
    // `consistent_setpoint`'s value: its fallback where Newton fails is `x_d` itself.
    let q0_t = solved.map_or(x_d, |(x, _)| x);
    if solved.is_none() || xdot_d.iter().all(|v| *v == 0.0) {
        return Ok(q0_t);
    }
    // q_0 at t - 2 DT, ..., t + 2 DT; the unactuated coordinates it moved at any of them
    // (an actuated one never moves: a solve shared with an instant one rounding away holds
    // that instant's actuated positions, which may differ in the last bit). Where Newton
    // fails at one of them, the quasi-static setpoint is all there is.
    let inputs = M::info().inputs;
    let mut q0 = [SVector::<f64, NX>::zeros(); 5];
    let mut moved = [false; NQ];
    for (k, slot) in q0.iter_mut().enumerate() {
        let s = t + (k as f64 - 2.0) * DT;
        let (raw, rate) = at(s);
        let q = if k == 2 {
            Some(q0_t)
        } else {
            memoized(memo.as_deref_mut().map(|m| &mut m.quasi_static), s, || {
                Ok(solve_consistent_setpoint::<M, NQ, NX, NU>(p, &raw, &rate)?.map(|(x, _)| x))
            })?
        };
        let Some(q) = q else {
            return Ok(q0_t);
        };
        *slot = q;
        for (c, m) in moved.iter_mut().enumerate() {
            *m |= q[2 * c] != raw[2 * c] && !inputs.iter().any(|i| i.drives == c);
        }
    }
    if !moved.iter().any(|m| *m) {
        return Ok(q0_t);
    }
    // The correction is `(omega / omega_p)^2` of the swing: taken while that is at most 1/2.
    // Nearer the pendulum's resonance the series converges too slowly, and above it (a motion
    // faster than the pendulum) it diverges: the swing changes sign there, and no expansion
    // about the quasi-static one holds. `omega_p^2` is the swing's stiffness at `t`,
    // `-d(q_c'')/d(q_c)` of the linearization (for a simple pendulum `g/L`; with a coupled
    // one, that of the mode the coordinate dominates).
    let u_t = solved.map_or(SVector::zeros(), |(_, u)| u);
    let a = M::linearize(p, &q0_t, &u_t)?.a;
    for (c, _) in moved.iter().enumerate().filter(|(_, m)| **m) {
        let stiffness = -a[(2 * c + 1, 2 * c)];
        let slow_enough = omega * omega <= 0.5 * stiffness;
        if !slow_enough {
            return Ok(first_order(q0_t, &q0, &moved));
        }
    }
    // q_1 at t - DT, t, t + DT; where Newton fails at one of them, q_0 with its rates.
    let mut q1 = [SVector::<f64, NX>::zeros(); 3];
    for (k, slot) in q1.iter_mut().enumerate() {
        let s = t + (k as f64 - 1.0) * DT;
        let q = memoized(memo.as_deref_mut().map(|m| &mut m.corrected), s, || {
            let (mut raw, mut rate) = at(s);
            for (c, _) in moved.iter().enumerate().filter(|(_, m)| **m) {
                let (lo, mid, hi) = (q0[k][2 * c], q0[k + 1][2 * c], q0[k + 2][2 * c]);
                raw[2 * c + 1] = (hi - lo) / (2.0 * DT);
                rate[2 * c + 1] = (hi - 2.0 * mid + lo) / (DT * DT);
            }
            Ok(solve_consistent_setpoint::<M, NQ, NX, NU>(p, &raw, &rate)?.map(|(x, _)| x))
        })?;
        match q {
            Some(q) => *slot = q,
            None => return Ok(first_order(q0_t, &q0, &moved)),
        }
    }
    let mut xc = q1[1];
    for (c, _) in moved.iter().enumerate().filter(|(_, m)| **m) {
        xc[2 * c + 1] = (q1[2][2 * c] - q1[0][2 * c]) / (2.0 * DT);
    }
    Ok(xc)
}

/// The quasi-static setpoint `q0_t` with the rates of its moved coordinates differenced from
/// the stencil `q0` (at `t - 2 DT, ..., t + 2 DT`): the swing to first order.
fn first_order<const NQ: usize, const NX: usize>(
    q0_t: SVector<f64, NX>,
    q0: &[SVector<f64, NX>; 5],
    moved: &[bool; NQ],
) -> SVector<f64, NX> {
    let mut x = q0_t;
    for (c, _) in moved.iter().enumerate().filter(|(_, m)| **m) {
        x[2 * c + 1] = (q0[3][2 * c] - q0[1][2 * c]) / (2.0 * DT);
    }
    x
}

/// The reference as a law previews it at the instant `now` ([`Reference::known_at`]), made
/// consistent as the loop's `x_d` when `consistent`; a setpoint at rest shares the loop's
/// cache of its consistent form.
struct LoopPreview<'a, M, const NQ: usize, const NX: usize, const NU: usize>
where
    M: CraneModel<NQ, NX, NU>,
{
    model: &'a M::Params,
    reference: &'a Reference<NX>,
    now: f64,
    consistent: bool,
    cache: &'a mut Option<(SVector<f64, NX>, SVector<f64, NX>)>,
    /// The solves of this preview (cleared when it is made).
    memo: &'a mut SolveMemo<NX>,
}

impl<M, const NQ: usize, const NX: usize, const NU: usize> SetpointPreview<NX>
    for LoopPreview<'_, M, NQ, NX, NU>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn at(&mut self, t: f64) -> Result<(SVector<f64, NX>, SVector<f64, NX>), ControlError> {
        let (reference, now) = (self.reference, self.now);
        let (x_d, xdot_d) = reference.known_at(now, t);
        if !self.consistent {
            return Ok((x_d, xdot_d));
        }
        let at_rest = xdot_d.iter().all(|v| *v == 0.0);
        if let Some((raw, consistent)) = *self.cache {
            if at_rest && raw == x_d {
                return Ok((consistent, xdot_d));
            }
        }
        let c = consistent_schedule::<M, NQ, NX, NU>(
            self.model,
            &|s| reference.known_at(now, s),
            reference.fastest_frequency(),
            t,
            Some(self.memo),
        )?;
        if at_rest {
            *self.cache = Some((x_d, c));
        }
        Ok((c, xdot_d))
    }
}

/// Runs the closed loop with `controller` and `estimator` (both reset here) and records it as
/// a [`Trajectory`] named `model`/`test`, without a clock (every recorded computation time
/// is 0): [`simulate_closed_loop_timed`] with [`NoClock`].
pub fn simulate_closed_loop<
    M,
    C,
    E,
    const NQ: usize,
    const NX: usize,
    const NU: usize,
    const NY: usize,
>(
    setup: &ClosedLoopSetup<M, NQ, NX, NU, NY>,
    controller: &mut C,
    estimator: &mut E,
    test: &str,
) -> Result<Trajectory<NX, NU>, SimulationError>
where
    M: CraneModel<NQ, NX, NU>,
    C: Controller<M, NQ, NX, NU> + ?Sized,
    E: Estimator<M, NQ, NX, NU, NY> + ?Sized,
{
    simulate_closed_loop_timed(setup, controller, estimator, test, &NoClock)
}

/// Runs the closed loop as [`simulate_closed_loop`], reading `clock` around each call of the
/// controller and the estimator: the trajectory's `control_time` and `estimate_time` hold the
/// computation time of every step. The results do not depend on the clock.
pub fn simulate_closed_loop_timed<
    M,
    C,
    E,
    const NQ: usize,
    const NX: usize,
    const NU: usize,
    const NY: usize,
>(
    setup: &ClosedLoopSetup<M, NQ, NX, NU, NY>,
    controller: &mut C,
    estimator: &mut E,
    test: &str,
    clock: &dyn Clock,
) -> Result<Trajectory<NX, NU>, SimulationError>
where
    M: CraneModel<NQ, NX, NU>,
    C: Controller<M, NQ, NX, NU> + ?Sized,
    E: Estimator<M, NQ, NX, NU, NY> + ?Sized,
{
    let ts = setup.ts;
    if !(ts.is_finite() && ts > 0.0) {
        return Err(SimulationError::InvalidSetup {
            what: "Ts must be finite and > 0",
        });
    }
    if !(setup.duration.is_finite() && setup.duration >= 0.0) {
        return Err(SimulationError::InvalidSetup {
            what: "duration must be finite and >= 0",
        });
    }
    if !setup.reference.is_finite() {
        return Err(SimulationError::InvalidSetup {
            what: "reference must be finite",
        });
    }
    if !setup.noise_sigma.iter().all(|s| s.is_finite() && *s >= 0.0) {
        return Err(SimulationError::InvalidSetup {
            what: "noise sigma must be finite and >= 0",
        });
    }
    let x0 = SVector::<f64, NX>::from(setup.x0);
    if !x0.iter().all(|v| v.is_finite()) {
        return Err(SimulationError::NonFiniteState { t: 0.0 });
    }
    let steps = crane_math::round(setup.duration / ts) as usize;
    let sigma = SVector::<f64, NY>::from(setup.noise_sigma);
    let mut noise = GaussianNoise::new(setup.seed);
    let mut plant = Plant::<M, NQ, NX, NU>::new(setup.plant.clone(), x0, setup.plant_substeps);
    let feedforward = controller.uses_reference_feedforward();
    let preview = controller.uses_preview();
    let c = *estimator.output_matrix();
    let mut y = c * x0 + noise.normal_vector(&sigma);
    let x_hat0 = match setup.initial_estimate {
        InitialEstimate::TrueState => x0,
        InitialEstimate::FirstMeasurement => c.transpose() * y,
        InitialEstimate::Given(x) => SVector::from(x),
    };
    if !x_hat0.iter().all(|v| v.is_finite()) {
        return Err(SimulationError::Estimate {
            t: 0.0,
            error: EstimateError::NonFiniteInput,
        });
    }
    estimator.reset(&x_hat0);

    let (xd0, xdd0) = setup.reference.at(0.0);
    let u0 = reference_input::<M, NQ, NX, NU>(&setup.model, &xd0, &xdd0).map_err(|e| {
        SimulationError::Control {
            t: 0.0,
            error: ControlError::Dynamics(e),
        }
    })?;
    controller.reset(&u0);

    let info = M::info();
    let mut traj = Trajectory::<NX, NU> {
        model: info.name.to_string(),
        test: test.to_string(),
        state_names: info.states.iter().map(|s| s.to_string()).collect(),
        input_names: info.inputs.iter().map(|i| i.name.to_string()).collect(),
        t: Vec::with_capacity(steps + 1),
        x: Vec::with_capacity(steps + 1),
        x_hat: Vec::with_capacity(steps + 1),
        x_d: Vec::with_capacity(steps + 1),
        u: Vec::with_capacity(steps + 1),
        status: Vec::with_capacity(steps + 1),
        control_time: Vec::with_capacity(steps + 1),
        estimate_time: Vec::with_capacity(steps + 1),
        ..Trajectory::default()
    };

    let mut consistent_cache: Option<(SVector<f64, NX>, SVector<f64, NX>)> = None;
    let mut memo = SolveMemo::<NX>::new();
    let mut disturbances = setup.disturbances.clone();
    for d in &mut disturbances {
        d.reset(ts);
    }
    for k in 0..=steps {
        let t = k as f64 * ts;
        let x = *plant.state();
        if !all_finite(x.as_slice()) {
            return Err(SimulationError::NonFiniteState { t });
        }
        if let Some(bounds) = &setup.coordinate_bounds {
            let left = bounds.iter().enumerate().find(|(i, (lo, hi))| {
                let q = x[2 * i];
                !(q >= *lo && q <= *hi)
            });
            if let Some((coordinate, _)) = left {
                traj.divergence = Some(Divergence {
                    t,
                    reason: DivergenceReason::LeftRange {
                        coordinate,
                        value: x[2 * coordinate],
                    },
                });
                break;
            }
        }
        if k > 0 {
            y = c * x + noise.normal_vector(&sigma);
        }
        for d in &mut disturbances {
            d.measure(t, ts, &mut y);
        }
        let estimate_start = clock.now();
        estimator
            .update(&y)
            .map_err(|error| SimulationError::Estimate { t, error })?;
        let mut estimate_time = clock.now() - estimate_start;
        let x_hat = *estimator.estimate();
        if let Some(d) = estimator.input_disturbance() {
            controller.set_input_disturbance(d);
        }
        let (mut x_d, xdot_d) = setup.reference.at(t);
        if feedforward {
            // A setpoint at rest that did not change keeps its consistent form: saves the
            // Newton solve at almost every step of the step-setpoint tests.
            let at_rest = xdot_d.iter().all(|v| *v == 0.0);
            x_d = match consistent_cache {
                Some((raw, consistent)) if at_rest && raw == x_d => consistent,
                _ => {
                    let c =
                        consistent_reference::<M, NQ, NX, NU>(&setup.model, &setup.reference, t)
                            .map_err(|e| SimulationError::Control {
                                t,
                                error: ControlError::Dynamics(e),
                            })?;
                    consistent_cache = if at_rest { Some((x_d, c)) } else { None };
                    c
                }
            };
        }
        if let Some(bound) = &setup.error_bound {
            // NaN-safe: an error that is not provably within the bound counts as beyond it.
            let within = |i: usize| (x[i] - x_d[i]).abs() <= bound[i];
            let beyond = (0..NX).find(|&i| !within(i));
            if let Some(state) = beyond {
                traj.divergence = Some(Divergence {
                    t,
                    reason: DivergenceReason::ErrorBound {
                        state,
                        error: x[state] - x_d[state],
                        bound: bound[state],
                    },
                });
                break;
            }
        }
        let control_start = clock.now();
        if preview {
            // The schedule as known now: the solves of the last preview may not hold.
            memo.clear();
            let mut schedule = LoopPreview::<M, NQ, NX, NU> {
                model: &setup.model,
                reference: &setup.reference,
                now: t,
                consistent: feedforward,
                cache: &mut consistent_cache,
                memo: &mut memo,
            };
            controller
                .preview(&setup.model, t, &mut schedule)
                .map_err(|error| SimulationError::Control { t, error })?;
        }
        let step = controller
            .step(&setup.model, &x_hat, &x_d, &xdot_d)
            .map_err(|error| SimulationError::Control { t, error })?;
        traj.control_time.push(clock.now() - control_start);
        traj.t.push(t);
        traj.x.push(x.into());
        traj.x_hat.push(x_hat.into());
        traj.x_d.push(x_d.into());
        traj.u.push(step.u.into());
        traj.status.push(step.status);
        if let Some((name, value)) = controller.step_trace() {
            traj.trace_name = Some(name);
            traj.trace.push(value);
        }
        if k == steps {
            traj.estimate_time.push(estimate_time);
            break;
        }
        let mut load = PlantLoad::<NQ, NU>::zero();
        for d in &mut disturbances {
            d.plant(t, ts, &x, &setup.plant, &mut load)
                .map_err(|error| SimulationError::Plant {
                    t,
                    error: PlantError::Dynamics(error),
                })?;
        }
        plant
            .step(&(step.u + load.du), &load.tau, ts)
            .map_err(|error| match error {
                PlantError::Dynamics(
                    crate::model::DynamicsError::NonFiniteInput
                    | crate::model::DynamicsError::NonFiniteOutput { .. },
                ) => SimulationError::NonFiniteState { t: t + ts },
                error => SimulationError::Plant { t, error },
            })?;
        let predict_start = clock.now();
        estimator
            .predict(&setup.model, &step.u, ts)
            .map_err(|error| SimulationError::Estimate { t, error })?;
        estimate_time += clock.now() - predict_start;
        traj.estimate_time.push(estimate_time);
    }
    traj.controller_stats = StatsRecord::of(controller.stats());
    traj.estimator_stats = StatsRecord::of(estimator.stats());
    Ok(traj)
}
