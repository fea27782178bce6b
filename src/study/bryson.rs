//! Bryson's rule: the controller's weights from the model file's own data, for a crane that has
//! no hand-tuned study (the default study) and as the second opinion `crane tune` prints.
//!
//! Bryson's rule weights every state and input by the inverse square of its largest acceptable
//! value, so that each term of the cost `x'Qx + r u'u` is about 1 when its variable reaches
//! its scale:
//!
//! ```text
//! Q_ii = 1 / xbar_i^2        r = 1 / ubar^2
//! ```
//!
//! The scales come from the model file and the linearization `x' ~ A x + B u` at the operating
//! point `(x_op, u_op)` (for the default study: the setpoint of test 1 and the input that holds
//! it):
//!
//! - **positions**, swing angles included: a fixed fraction of the coordinate's declared
//!   `range`, `xbar_q = DEVIATION_FRACTION * (hi - lo)`;
//! - **natural frequency** `omega`: the smallest modulus `|lambda|` of the oscillatory
//!   eigenvalues (`Im lambda != 0`) of `A`, the slowest pendulum mode (for a payload on a rope
//!   of length `L` under a cart of mass `M` it is `sqrt(g (M + m) / (M L))`); without an
//!   oscillatory mode the largest `|lambda|`; 1 rad/s if every eigenvalue is zero;
//! - **rates**: `xbar_q' = omega * xbar_q`, the peak rate of an oscillation of amplitude
//!   `xbar_q` at `omega`;
//! - **inputs**: with `limits: (lo, hi)` (the model file's; in `crane tune` the limits in
//!   force, the study's where it sets them), the headroom the holding input leaves,
//!   `ubar_j = min(hi - u_op_j, u_op_j - lo)`. Without limits, the input that, held, tilts the
//!   payload by its acceptable swing: a constant input `u` drives the swing coordinates `s`
//!   (the unactuated ones) towards the quasi-static tilt `T u`, `T = K^-1 C`, with
//!   `K = -A` on the rows of their accelerations and the columns of their positions (the
//!   restoring stiffness of gravity) and `C = B` on those rows (the actuated coordinates
//!   where they are and every rate zero: the start of a move), so
//!   `ubar_j = min_s xbar_s / |T_sj|` (for a cart of mass `M` under a payload `m` that is
//!   `g (M + m) xbar_s`, the force that accelerates the whole crane at `g xbar_s`, whatever the
//!   rope's length). An input that tilts no swing coordinate (or a crane without any, or a
//!   singular `K`) takes the input that gives its coordinate `k` the peak acceleration of the
//!   oscillation above, `ubar_j = omega^2 xbar_k / |B_(2k+1, j)|`;
//! - the law has **one scalar** input weight for all inputs, so `ubar = min_j ubar_j`, the
//!   weakest actuator's scale, and `r = 1 / ubar^2`: every input is weighted at least as
//!   heavily as Bryson's rule asks for it, the weakest one exactly, so the input expected
//!   largest relative to its limit reaches about that limit and the others stay below theirs.
//!   (An `r` chosen instead so that the law's largest input over the states of unit cost
//!   `x'Qx <= 1` equals its scale is not used: that ellipsoid puts every position and rate at
//!   its scale at once, which makes the gains several times lower, and for a crane with an
//!   axis unstable under gravity, like the boom's luff, the demand need not fall to the scale
//!   at any `r`.)
//!
//! Then `rho = kappa * rho_min` at the operating point, `kappa = RHO_FACTOR`.
//!
//! **Normalization.** Only the ratios `Q_ii / r` shape the controller: with `Q -> c Q` and
//! `r -> c r` the Riccati equation `A'P + PA + Q - P((2/r) B B' - (1/rho^2) L L')P = 0` is
//! solved by `c P` at `sqrt(c) rho`, so `rho_min` scales by `sqrt(c)` and the gain
//! `K = (1/r) B'P` at `rho = kappa rho_min` is unchanged. The weights are kept literal,
//! `Q_ii = 1 / xbar_i^2` and `r = 1 / ubar^2`, so that `Q_ii / r = (ubar / xbar_i)^2` reads as
//! Bryson's ratio. Without limits every `ubar_j` is proportional to the position scales, so
//! the controller does not depend on `DEVIATION_FRACTION` at all: the fraction matters only
//! against limits.

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::unique::UniqueMap;
use crane_runtime::control::equilibrium_input;
use crane_runtime::linalg::{real_schur, schur_eigenvalues};
use crane_runtime::model::ModelInfo;
use crane_runtime::CraneModel;
use nalgebra::{DMatrix, SMatrix, SVector};

/// The largest acceptable deviation of a coordinate as a fraction of its declared range.
pub const DEVIATION_FRACTION: f64 = 0.1;

/// `rho = RHO_FACTOR * rho_min` at the operating point.
pub const RHO_FACTOR: f64 = 3.0;

/// Where the natural frequency `omega` came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Frequency {
    /// The slowest oscillatory eigenvalue of `A` (the pendulum mode).
    Oscillation,
    /// No oscillatory eigenvalue: the largest modulus of any eigenvalue of `A`.
    Fastest,
    /// Every eigenvalue of `A` is zero: 1 rad/s.
    Unit,
}

/// Where an input's scale `ubar_j` came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputScale {
    /// The limits, less the input that holds the operating point.
    Limits,
    /// No limits: the held input that tilts a swing coordinate to its deviation scale.
    Swing,
    /// No limits and no swing the input tilts: the input for the driven coordinate's peak
    /// acceleration `omega^2 xbar_k`.
    Acceleration,
}

/// Bryson's scales and weights at one operating point (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Bryson<const NX: usize, const NU: usize> {
    /// The natural frequency, rad/s.
    pub omega: f64,
    /// Where `omega` came from.
    pub frequency: Frequency,
    /// The largest acceptable deviation `xbar_i` of every state, in the state's unit.
    pub deviation: [f64; NX],
    /// The largest acceptable input deviation `ubar_j` from the operating input, per input.
    pub input: [f64; NU],
    /// Where each `ubar_j` came from.
    pub input_scale: [InputScale; NU],
    /// The input whose scale sets `r` (the smallest `ubar_j`).
    pub reference_input: usize,
    /// The diagonal of `Q`, `1 / xbar_i^2`.
    pub q: [f64; NX],
    /// The input weight, `1 / min_j ubar_j^2`.
    pub r: f64,
}

/// The natural frequency of `A` and where it came from (see the module docs).
pub fn natural_frequency<const NX: usize>(
    a: &SMatrix<f64, NX, NX>,
) -> Result<(f64, Frequency), String> {
    let mut t = a.as_slice().to_vec();
    real_schur(&mut t, None, NX).map_err(|_| {
        "the eigenvalues of A at the operating point could not be computed".to_string()
    })?;
    let mut eig = Vec::with_capacity(NX);
    schur_eigenvalues(&t, NX, |re, im| eig.push((re, im)));
    let modulus = |(re, im): (f64, f64)| re.hypot(im);
    let largest = eig.iter().copied().map(modulus).fold(0.0, f64::max);
    // A real pair from a 2x2 block can carry an imaginary part at rounding level.
    let tol = 1e-9 * largest.max(1.0);
    let slowest_oscillation = eig
        .iter()
        .copied()
        .filter(|(_, im)| im.abs() > tol)
        .map(modulus)
        .fold(f64::INFINITY, f64::min);
    if slowest_oscillation.is_finite() {
        Ok((slowest_oscillation, Frequency::Oscillation))
    } else if largest > tol {
        Ok((largest, Frequency::Fastest))
    } else {
        Ok((1.0, Frequency::Unit))
    }
}

/// The input limits the model file declares, `None` where it declares none.
pub fn declared_limits<const NU: usize>(info: &ModelInfo) -> [Option<(f64, f64)>; NU] {
    core::array::from_fn(|j| info.inputs.get(j).and_then(|i| i.limits))
}

/// Bryson's scales and weights of the model described by `info`, linearized at the operating
/// point as `(a, b)`, with `u_op` the input there and `limits` the input limits in force
/// (`None`, or an infinite bound, where an input has none).
pub fn from_linearization<const NX: usize, const NU: usize>(
    info: &ModelInfo,
    a: &SMatrix<f64, NX, NX>,
    b: &SMatrix<f64, NX, NU>,
    u_op: &SVector<f64, NU>,
    limits: &[Option<(f64, f64)>; NU],
) -> Result<Bryson<NX, NU>, String> {
    if info.coordinates.len() * 2 != NX || info.inputs.len() != NU || NU == 0 {
        return Err(format!(
            "Bryson's rule needs {} coordinates and {NU} inputs (at least one), the model has {} and {}",
            NX / 2,
            info.coordinates.len(),
            info.inputs.len()
        ));
    }
    let (omega, frequency) = natural_frequency(a)?;
    let position: Vec<f64> = info
        .coordinates
        .iter()
        .map(|c| DEVIATION_FRACTION * (c.range.1 - c.range.0))
        .collect();
    let deviation: [f64; NX] =
        core::array::from_fn(|i| position[i / 2] * if i % 2 == 0 { 1.0 } else { omega });
    let swing: Vec<usize> = (0..NX / 2)
        .filter(|&i| info.inputs.iter().all(|u| u.drives != i))
        .collect();
    let tilt = quasi_static_tilt(a, b, &swing);
    let mut input = [0.0; NU];
    let mut input_scale = [InputScale::Acceleration; NU];
    for (j, inp) in info.inputs.iter().enumerate() {
        let finite = limits[j].filter(|(lo, hi)| lo.is_finite() && hi.is_finite());
        let (ubar, source) = match finite {
            Some((lo, hi)) => {
                let headroom = (hi - u_op[j]).min(u_op[j] - lo);
                if !(headroom > 0.0) {
                    return Err(format!(
                        "the input `{}` needs {:.4} {} to hold the operating point, outside its declared limits ({lo}, {hi})",
                        inp.name, u_op[j], inp.unit
                    ));
                }
                (headroom, InputScale::Limits)
            }
            None => match swing_scale(&tilt, &swing, &position, j) {
                Some(u) => (u, InputScale::Swing),
                None => {
                    let k = inp.drives;
                    let gain = b[(2 * k + 1, j)].abs();
                    if !(gain > 0.0) {
                        return Err(format!(
                            "the input `{}` does not accelerate `{}` at the operating point",
                            inp.name, info.coordinates[k].name
                        ));
                    }
                    (omega * omega * position[k] / gain, InputScale::Acceleration)
                }
            },
        };
        input[j] = ubar;
        input_scale[j] = source;
    }
    let reference_input = (0..NU)
        .min_by(|&i, &j| input[i].total_cmp(&input[j]))
        .unwrap_or(0);
    let q = deviation.map(|d| 1.0 / (d * d));
    let r = 1.0 / (input[reference_input] * input[reference_input]);
    if q.iter().chain([&r]).any(|w| !(w.is_finite() && *w > 0.0)) {
        return Err(format!(
            "Bryson's weights are not finite and positive (Q = {q:?}, r = {r}): check the coordinates' ranges"
        ));
    }
    Ok(Bryson {
        omega,
        frequency,
        deviation,
        input,
        input_scale,
        reference_input,
        q,
        r,
    })
}

/// The quasi-static swing per unit of each input: `T = K^-1 C` with `K = -A` on the swing
/// coordinates' accelerations and positions and `C = B` on their accelerations, so that a held
/// input `u` tilts them to `T u`. `None` without swing coordinates, or when `K` is singular
/// (no restoring stiffness).
fn quasi_static_tilt<const NX: usize, const NU: usize>(
    a: &SMatrix<f64, NX, NX>,
    b: &SMatrix<f64, NX, NU>,
    swing: &[usize],
) -> Option<DMatrix<f64>> {
    if swing.is_empty() {
        return None;
    }
    let n = swing.len();
    let k = DMatrix::from_fn(n, n, |r, c| -a[(2 * swing[r] + 1, 2 * swing[c])]);
    let c = DMatrix::from_fn(n, NU, |r, j| b[(2 * swing[r] + 1, j)]);
    let t = k.lu().solve(&c)?;
    t.iter().all(|v| v.is_finite()).then_some(t)
}

/// The input `j` that, held, tilts the first swing coordinate to reach it to its deviation
/// scale: `min_s xbar_s / |T_sj|`. `None` if input `j` tilts no swing coordinate.
fn swing_scale(
    tilt: &Option<DMatrix<f64>>,
    swing: &[usize],
    position: &[f64],
    j: usize,
) -> Option<f64> {
    let t = tilt.as_ref()?;
    let largest = t.amax();
    swing
        .iter()
        .enumerate()
        // Couplings at rounding level (a swing the input does not reach) do not count.
        .filter(|&(row, _)| t[(row, j)].abs() > 1e-9 * largest)
        .map(|(row, &s)| position[s] / t[(row, j)].abs())
        .reduce(f64::min)
}

/// Bryson's scales and weights of model `M` with parameters `params` at the state `x` and
/// input `u` (default: the input that holds `x`), with the model file's input limits.
pub fn at_operating_point<M, const NQ: usize, const NX: usize, const NU: usize>(
    params: &M::Params,
    x: &SVector<f64, NX>,
    u: Option<&SVector<f64, NU>>,
) -> Result<Bryson<NX, NU>, String>
where
    M: CraneModel<NQ, NX, NU>,
{
    let u = match u {
        Some(u) => *u,
        None => equilibrium_input::<M, NQ, NX, NU>(params, x).map_err(|e| {
            format!(
                "no input holds the operating point: {}",
                crate::error::clause(e)
            )
        })?,
    };
    let lin = M::linearize(params, x, &u).map_err(|e| {
        format!(
            "the model cannot be linearized at the operating point: {}",
            crate::error::clause(e)
        )
    })?;
    let info = M::info();
    from_linearization(info, &lin.a, &lin.b, &u, &declared_limits(info))
}

impl<const NX: usize, const NU: usize> Bryson<NX, NU> {
    /// The diagonal of `Q` by state name, as a study's `q`.
    pub fn q_map(&self, info: &ModelInfo) -> UniqueMap<f64> {
        info.states
            .iter()
            .zip(self.q)
            .map(|(s, w)| (s.to_string(), w))
            .collect()
    }

    /// The scales as comment lines (`// ...`) for a study file, indented by `indent`.
    pub fn describe(&self, info: &ModelInfo, indent: &str) -> String {
        let frequency = match self.frequency {
            Frequency::Oscillation => "the slowest oscillatory eigenvalue of A",
            Frequency::Fastest => "no oscillatory eigenvalue: the largest |eigenvalue| of A",
            Frequency::Unit => "every eigenvalue of A is zero: 1 rad/s",
        };
        let states: Vec<String> = info
            .states
            .iter()
            .zip(self.deviation)
            .map(|(s, d)| format!("{s} {}", significant(d)))
            .collect();
        let inputs: Vec<String> = info
            .inputs
            .iter()
            .enumerate()
            .map(|(j, i)| {
                let from = match self.input_scale[j] {
                    InputScale::Limits => "from the limits",
                    InputScale::Swing => "held, tilts a swing by its xbar",
                    InputScale::Acceleration => "omega^2 xbar / B",
                };
                format!(
                    "{} {} {} ({from})",
                    i.name,
                    significant(self.input[j]),
                    i.unit
                )
            })
            .collect();
        format!(
            "{indent}// Bryson's rule: Q_ii = 1/xbar_i^2, r = 1/ubar^2; xbar = {DEVIATION_FRACTION} of each range,\n\
             {indent}// rates omega xbar, omega = {} rad/s ({frequency}):\n\
             {indent}//   {}\n\
             {indent}// ubar per input: {}; r from the smallest, `{}`.\n",
            significant(self.omega),
            states.join(", "),
            inputs.join(", "),
            info.inputs
                .get(self.reference_input)
                .map_or("?", |i| i.name),
        )
    }
}

/// `v` rounded to 6 significant digits, printed shortest (`6.25`, not `6.249999999999999`).
pub fn significant(v: f64) -> f64 {
    format!("{v:.5e}").parse().unwrap_or(v)
}
