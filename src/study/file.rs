//! The study file format (`model/NAME.study.ron`): scenarios, controller, filter, noise and the
//! robustness sweep of one model, as data. Documented in `model/README.md`.
//!
//! Everything is named, not indexed: states by the model's state names (`phi`, `dphi`, ...),
//! inputs by input name, outputs and forces by coordinate name, so a study reads like the
//! model file and survives a reordering of coordinates. A state left out of `x0` or of a
//! setpoint is 0.
//!
//! The controller and filter sections have only optional fields: the same types read the
//! command line's `--controller JSON` and `--filter JSON`, whose fields replace the study's
//! ([`ControllerSpec::overlay`]).

use super::unique::UniqueMap;
use serde::Deserialize;

/// One study file.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Study")]
pub struct StudyFile {
    /// One line describing the study.
    #[serde(default)]
    pub doc: String,
    /// Sampling period of controller and estimator, seconds.
    #[serde(default = "default_ts")]
    pub ts: f64,
    /// RK4 sub-steps of the plant per sampling period.
    #[serde(default = "default_substeps")]
    pub plant_substeps: usize,
    /// Standard deviation of the measurement noise per measured output (coordinate name).
    pub noise: UniqueMap<f64>,
    /// How the estimator starts.
    #[serde(default)]
    pub initial_estimate: InitialEstimateSpec,
    /// The control law and its settings.
    pub controller: ControllerSpec,
    /// The estimator's settings.
    pub filter: FilterSpec,
    /// The robustness sweep, if any.
    #[serde(default)]
    pub sweep: Option<SweepSpec>,
    /// The tests, test `n` being element `n - 1`.
    pub tests: Vec<TestSpec>,
}

fn default_ts() -> f64 {
    0.01
}

fn default_substeps() -> usize {
    2
}

/// How the estimator starts.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
pub enum InitialEstimateSpec {
    /// Measured states from the first measurement, the rest zero (what a real system knows at
    /// power-up).
    #[default]
    FirstMeasurement,
    /// The true initial state.
    TrueState,
}

/// The control law and its settings; every field optional (see the module docs).
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// The law's name (see [`super::laws::Law`]): `hinf` (the nonlinear H-infinity law with
    /// the options below), `paper` (the bare law of the paper: no error bound, no
    /// feedforward, no input limits).
    pub law: Option<String>,
    /// Diagonal of the state weight `Q`, by state name (every state needs a weight).
    pub q: Option<UniqueMap<f64>>,
    /// Input weight `r > 0`.
    pub r: Option<f64>,
    /// Attenuation level `rho > 0`.
    pub rho: Option<f64>,
    /// `rho = rho_factor * rho_min`, `rho_min` at the setpoint of test 1 (instead of `rho`).
    pub rho_factor: Option<f64>,
    /// Input limits `(lo, hi)` by input name; inputs left out use the model's limits.
    pub limits: Option<UniqueMap<(f64, f64)>>,
    /// Reference-following feedforward and consistent setpoints for moving references.
    pub feedforward: Option<bool>,
    /// Bound on the tracking error fed to the gain, by state name (states left out are not
    /// bounded).
    pub error_limits: Option<UniqueMap<f64>>,
    /// Integral action on the coordinate each input drives, with this integral time in seconds
    /// (`0` switches it off).
    pub integral_time: Option<f64>,
    /// Cancel the filter's input-disturbance estimate (default `true`; only acts when the
    /// filter has `disturbance`).
    pub disturbance_feedforward: Option<bool>,
    /// The input each step linearizes at: `last_input` (default, the paper's `u(t_{k-1})`) or
    /// `reference` (the setpoint's reference input).
    pub linearize_at: Option<String>,
    /// Where the disturbance of the H-infinity design enters: `identity` (default, the
    /// paper's `L = I`) or `wind` (a force on `disturbance_point`).
    pub disturbance_channel: Option<String>,
    /// The named point of the `wind` channel (default `payload`).
    pub disturbance_point: Option<String>,
    /// The input shaper of the law `shaped`: `zv` or `zvd` (default).
    pub shaper: Option<String>,
    /// The modes the shaper of the law `shaped` is designed for: `free` (default, the
    /// linearization with the drives free), `held` (the swing with the drives held at the
    /// setpoint) or `closed_loop` (the linearization under the law's LQR gain).
    pub shaper_modes: Option<String>,
    /// The prediction horizon of the law `nmpc`, seconds.
    pub horizon: Option<f64>,
    /// The shooting intervals of the law `nmpc`.
    pub intervals: Option<usize>,
    /// How the law `nmpc` solves each period: `rti` (default, one QP) or `sqp` (to
    /// convergence).
    pub mode: Option<String>,
    /// The SQP iterations of the law `nmpc` at most (per period with `sqp`, and for its first
    /// period).
    pub max_iterations: Option<usize>,
    /// The KKT residual at which the law `nmpc`'s SQP stops.
    pub tolerance: Option<f64>,
    /// The declared coordinate ranges as soft constraints of the law `nmpc`.
    pub soft_ranges: Option<bool>,
    /// The QP solver of the law `nmpc`: `riccati` (default) or `clarabel`.
    pub qp_solver: Option<String>,
    /// Settings of one law only, by law name, laid over the rest of the section when that
    /// law runs (each law its own weights, as `crane tune --retune` finds them). An entry
    /// cannot name a law or hold entries of its own.
    pub by_law: Option<UniqueMap<ControllerSpec>>,
}

/// The filter's settings; every field optional.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    /// Diagonal of the process noise covariance `Q_f`, by state name.
    pub q_f: Option<UniqueMap<f64>>,
    /// Diagonal of the initial covariance `P0`, by state name.
    pub p0: Option<UniqueMap<f64>>,
    /// Diagonal of `R` by output; default: the squares of the study's noise.
    pub r: Option<UniqueMap<f64>>,
    /// Performance bound `theta >= 0` (`0`: the ordinary Kalman filter).
    pub theta: Option<f64>,
    /// Margin in `[0, 1)` of the existence condition.
    pub existence_margin: Option<f64>,
    /// Factor in `(0, 1)` by which `theta` is reduced when the condition fails.
    pub theta_backoff: Option<f64>,
    /// Reductions tried before `theta = 0` for the step.
    pub max_backoffs: Option<usize>,
    /// RK4 sub-steps of the prediction per period.
    pub substeps: Option<usize>,
    /// Sensor-fault gate on the normalized innovation `nu^2 / S` of each output (e.g. 36, a
    /// 6-sigma innovation; absent or 0: no monitoring).
    pub innovation_threshold: Option<f64>,
    /// Consecutive gated updates of one output that make a sensor fault (default 25).
    pub innovation_periods: Option<usize>,
    /// Estimate a constant disturbance on the inputs: by input name, how fast its standard
    /// deviation may grow, in input units per square root of a second (a random walk).
    pub disturbance: Option<UniqueMap<f64>>,
    /// Initial standard deviation of the disturbance estimate by input (default: 30 times the
    /// rate).
    pub disturbance_initial: Option<UniqueMap<f64>>,
}

/// The robustness sweep: one test with one plant parameter changed by each of `deltas` %.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// The plant parameter changed (the controller and filter keep the nominal value).
    pub parameter: String,
    /// The test run (1-based).
    pub test: usize,
    /// The changes, percent.
    pub deltas: Vec<f64>,
}

/// One closed-loop test.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TestSpec {
    /// Short name, used for file names (`test1.csv`).
    pub name: String,
    /// One line describing the test.
    #[serde(default)]
    pub description: String,
    /// Length of the run, seconds.
    pub duration: f64,
    /// Initial plant state by state name (states left out are 0).
    #[serde(default)]
    pub x0: UniqueMap<f64>,
    /// The setpoint schedule.
    pub reference: ReferenceSpec,
    /// External force pulses on the plant.
    #[serde(default)]
    pub disturbances: Vec<PulseSpec>,
    /// A constant load on the plant's inputs, by input name.
    #[serde(default)]
    pub load: Option<UniqueMap<f64>>,
    /// A faulty sensor.
    #[serde(default)]
    pub sensor_fault: Option<SensorFaultSpec>,
    /// Wind on a named point.
    #[serde(default)]
    pub wind: Option<WindSpec>,
    /// The measurements delivered this many whole sampling periods late.
    #[serde(default)]
    pub delay: Option<usize>,
    /// Parameters of the plant only, by name, on top of the run's: a plant that differs from
    /// the model the controller and filter use (a heavier payload, a longer rope).
    #[serde(default)]
    pub plant: Option<UniqueMap<f64>>,
}

/// A sensor fault (a test's `sensor_fault`, the command line's `--sensor-fault`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SensorFaultSpec {
    /// The measured output, by name (e.g. `eta`).
    pub output: String,
    /// `stuck`, `dead` or `spike`.
    pub kind: String,
    /// When the fault begins, seconds.
    pub start: f64,
    /// The spike's size (for `spike`).
    #[serde(default)]
    pub size: f64,
}

/// Wind on a named point (a test's `wind`, the command line's `--wind`): world-frame forces
/// `[x, y, z]` in N, z up.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// The named point the force acts on (default `payload`).
    #[serde(default = "default_wind_point")]
    pub point: String,
    /// The steady force.
    #[serde(default)]
    pub steady: Option<Vec<f64>>,
    /// 1-cosine gusts.
    #[serde(default)]
    pub gusts: Vec<GustSpec>,
    /// Coloured turbulence.
    #[serde(default)]
    pub turbulence: Option<TurbulenceSpec>,
}

fn default_wind_point() -> String {
    "payload".into()
}

/// A 1-cosine gust.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GustSpec {
    /// Start, seconds.
    pub start: f64,
    /// Duration, seconds.
    pub duration: f64,
    /// Peak force `[x, y, z]`, N.
    pub peak: Vec<f64>,
}

/// First-order Gauss-Markov turbulence.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TurbulenceSpec {
    /// Standard deviation per world axis `[x, y, z]`, N.
    pub intensity: Vec<f64>,
    /// Correlation time, seconds.
    pub time_constant: f64,
    /// Seed of its random sequence (default 1).
    #[serde(default = "default_turbulence_seed")]
    pub seed: u64,
}

fn default_turbulence_seed() -> u64 {
    1
}

/// A setpoint schedule; setpoints by state name (states left out are 0).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum ReferenceSpec {
    /// One constant setpoint.
    Constant(UniqueMap<f64>),
    /// Piecewise-constant setpoints `(start time, setpoint)`.
    Steps(Vec<(f64, UniqueMap<f64>)>),
    /// A constant base plus sinusoids on coordinates, with the matching velocities.
    Sinusoids {
        /// Constant part.
        base: UniqueMap<f64>,
        /// The sinusoids.
        waves: Vec<WaveSpec>,
    },
}

/// `amplitude sin(2 pi t / period + phase)` added to a coordinate.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WaveSpec {
    /// Coordinate name.
    pub coordinate: String,
    /// Amplitude, in the coordinate's unit.
    pub amplitude: f64,
    /// Period, seconds.
    pub period: f64,
    /// Phase, rad.
    #[serde(default)]
    pub phase: f64,
}

/// A generalized force on `[start, start + duration)`, by coordinate name.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PulseSpec {
    /// Start, seconds.
    pub start: f64,
    /// Duration, seconds.
    pub duration: f64,
    /// Force per coordinate (N m for angles, N for lengths).
    pub force: UniqueMap<f64>,
}

impl ControllerSpec {
    /// `self` with every field that `over` sets replaced by `over`'s. Maps merge key by key.
    pub fn overlay(&self, over: &ControllerSpec) -> ControllerSpec {
        ControllerSpec {
            law: over.law.clone().or_else(|| self.law.clone()),
            q: merge(&self.q, &over.q),
            r: over.r.or(self.r),
            rho: over.rho.or(if over.rho_factor.is_some() {
                None
            } else {
                self.rho
            }),
            rho_factor: over.rho_factor.or(if over.rho.is_some() {
                None
            } else {
                self.rho_factor
            }),
            limits: merge(&self.limits, &over.limits),
            feedforward: over.feedforward.or(self.feedforward),
            error_limits: merge(&self.error_limits, &over.error_limits),
            integral_time: over.integral_time.or(self.integral_time),
            disturbance_feedforward: over
                .disturbance_feedforward
                .or(self.disturbance_feedforward),
            linearize_at: over
                .linearize_at
                .clone()
                .or_else(|| self.linearize_at.clone()),
            disturbance_channel: over
                .disturbance_channel
                .clone()
                .or_else(|| self.disturbance_channel.clone()),
            disturbance_point: over
                .disturbance_point
                .clone()
                .or_else(|| self.disturbance_point.clone()),
            shaper: over.shaper.clone().or_else(|| self.shaper.clone()),
            shaper_modes: over
                .shaper_modes
                .clone()
                .or_else(|| self.shaper_modes.clone()),
            horizon: over.horizon.or(self.horizon),
            intervals: over.intervals.or(self.intervals),
            mode: over.mode.clone().or_else(|| self.mode.clone()),
            max_iterations: over.max_iterations.or(self.max_iterations),
            tolerance: over.tolerance.or(self.tolerance),
            soft_ranges: over.soft_ranges.or(self.soft_ranges),
            qp_solver: over.qp_solver.clone().or_else(|| self.qp_solver.clone()),
            by_law: match (&self.by_law, &over.by_law) {
                (Some(b), Some(o)) => {
                    let mut m = b.clone();
                    for (law, entry) in o.iter() {
                        let merged = match b.get(law) {
                            Some(own) => own.overlay(entry),
                            None => entry.clone(),
                        };
                        m.insert(law.clone(), merged);
                    }
                    Some(m)
                }
                (b, o) => o.clone().or_else(|| b.clone()),
            },
        }
    }

    /// The settings `law` runs with: `self` with its `by_law` entry for `law` laid over it
    /// (and no entries left).
    pub fn for_law(&self, law: &str) -> ControllerSpec {
        let mut own = match self.by_law.as_ref().and_then(|m| m.get(law)) {
            Some(entry) => self.overlay(entry),
            None => self.clone(),
        };
        own.by_law = None;
        own
    }

    /// Sets the input weight `law` runs with to `r`, in its `by_law` entry as well if it has
    /// one (which would otherwise replace it).
    pub fn set_r_for(&mut self, law: &str, r: f64) {
        self.r = Some(r);
        if let Some(entry) = self.by_law.as_mut().and_then(|m| m.get_mut(law)) {
            entry.r = Some(r);
        }
    }
}

impl FilterSpec {
    /// `self` with every field that `over` sets replaced by `over`'s. Maps merge key by key.
    pub fn overlay(&self, over: &FilterSpec) -> FilterSpec {
        FilterSpec {
            q_f: merge(&self.q_f, &over.q_f),
            p0: merge(&self.p0, &over.p0),
            r: merge(&self.r, &over.r),
            theta: over.theta.or(self.theta),
            existence_margin: over.existence_margin.or(self.existence_margin),
            theta_backoff: over.theta_backoff.or(self.theta_backoff),
            max_backoffs: over.max_backoffs.or(self.max_backoffs),
            substeps: over.substeps.or(self.substeps),
            innovation_threshold: over.innovation_threshold.or(self.innovation_threshold),
            innovation_periods: over.innovation_periods.or(self.innovation_periods),
            disturbance: merge(&self.disturbance, &over.disturbance),
            disturbance_initial: merge(&self.disturbance_initial, &over.disturbance_initial),
        }
    }
}

fn merge<V: Clone>(
    base: &Option<UniqueMap<V>>,
    over: &Option<UniqueMap<V>>,
) -> Option<UniqueMap<V>> {
    match (base, over) {
        (Some(b), Some(o)) => {
            let mut m = b.clone();
            for (k, v) in o.iter() {
                m.insert(k.clone(), v.clone());
            }
            Some(m)
        }
        (b, None) => b.clone(),
        (None, o) => o.clone(),
    }
}
