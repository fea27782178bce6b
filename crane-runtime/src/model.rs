//! The contract between generated (or hand-written) crane models and the runtime.
//!
//! A model is a unit type implementing [`CraneModel`]; its numbers live in `Params`
//! (constant model data), and every evaluation works on caller-owned fixed-size values, so
//! nothing here allocates.
//!
//! Conventions, for every model:
//!
//! ```text
//! M(q) q'' + C(q, q') q' + G(q) + d(q, q') = S u
//! x = [q1, q1', q2, q2', ..., qn, qn']     (interleaved, as in the paper)
//! x' = f(x) + g(x) u,   A = d(f + g u)/dx at (x, u),   B = g(x)   (paper eqs. 18-19)
//! ```

use crate::dual::Real;
use nalgebra::{SMatrix, SVector};
use std::fmt;

/// One generalized coordinate.
#[derive(Clone, Copy, Debug)]
pub struct CoordinateInfo {
    /// Name in the model file, e.g. `delta1`.
    pub name: &'static str,
    /// Name of its velocity, e.g. `ddelta1`.
    pub velocity: &'static str,
    /// Unit of the coordinate, e.g. `rad`.
    pub unit: &'static str,
    /// One-line description.
    pub doc: &'static str,
    /// Range sampled by the model checks and the test battery.
    pub range: (f64, f64),
}

/// One input.
#[derive(Clone, Copy, Debug)]
pub struct InputInfo {
    /// Name in the model file, e.g. `tau1`.
    pub name: &'static str,
    /// Index of the coordinate the input drives.
    pub drives: usize,
    /// Unit, e.g. `N m`.
    pub unit: &'static str,
    /// One-line description.
    pub doc: &'static str,
    /// Actuator limits `(lo, hi)`, if the model declares them.
    pub limits: Option<(f64, f64)>,
}

/// One parameter.
#[derive(Clone, Copy, Debug)]
pub struct ParamInfo {
    /// Name in the model file, e.g. `M`.
    pub name: &'static str,
    /// Default value.
    pub default: f64,
    /// Unit, e.g. `kg`.
    pub unit: &'static str,
    /// One-line description.
    pub doc: &'static str,
}

/// Everything static a model knows about itself.
#[derive(Clone, Copy, Debug)]
pub struct ModelInfo {
    /// Short name, e.g. `tower_crane`.
    pub name: &'static str,
    /// One-paragraph description.
    pub doc: &'static str,
    /// Generalized coordinates, in order.
    pub coordinates: &'static [CoordinateInfo],
    /// State names, interleaved `[q1, q1', ...]`.
    pub states: &'static [&'static str],
    /// Inputs, in order.
    pub inputs: &'static [InputInfo],
    /// Parameters, in declaration order (the order of [`Parameters::values`]).
    pub params: &'static [ParamInfo],
    /// Indices into the state of the measured outputs (`y = C x` selects them).
    pub outputs: &'static [usize],
    /// Path of the model file, relative to the crate that generated the model.
    pub source_path: &'static str,
    /// Text of the model file.
    pub source: &'static str,
    /// The Rust that was generated from it (empty for hand-written models).
    pub generated: &'static str,
}

/// Run-time parameters of a model: a plain struct with one `f64` field per parameter.
pub trait Parameters: Clone + Default + fmt::Debug + Send + Sync + 'static {
    /// Values in declaration order.
    fn values(&self) -> Vec<f64>;
    /// The value of the parameter called `name`.
    fn get(&self, name: &str) -> Option<f64>;
    /// Sets the parameter called `name`; fails on an unknown name.
    fn set(&mut self, name: &str, value: f64) -> Result<(), UnknownParameter>;
}

/// A parameter name the model does not declare.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownParameter {
    /// The name that was asked for.
    pub name: String,
    /// The names the model declares.
    pub known: Vec<&'static str>,
}

impl fmt::Display for UnknownParameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown parameter `{}` (the model has: {})",
            self.name,
            self.known.join(", ")
        )
    }
}

impl std::error::Error for UnknownParameter {}

/// Why an evaluation of the dynamics failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DynamicsError {
    /// The inertia matrix is not positive definite at this state: pivot `index` of its
    /// LDL' factorization was `pivot` (<= 0, or not finite).
    SingularInertia { index: usize, pivot: f64 },
    /// An input of the evaluation (state or input) is NaN or infinite.
    NonFinite,
}

impl fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DynamicsError::SingularInertia { index, pivot } => write!(
                f,
                "inertia matrix not positive definite: LDL' pivot {index} is {pivot:e}"
            ),
            DynamicsError::NonFinite => write!(f, "state or input is not finite"),
        }
    }
}

impl std::error::Error for DynamicsError {}

/// `x' = f(x) + g(x) u` and its Jacobians at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearization<const NX: usize, const NU: usize> {
    /// `x' = f(x) + g(x) u`.
    pub xdot: SVector<f64, NX>,
    /// `A = d(f + g u)/dx` (paper eq. 18).
    pub a: SMatrix<f64, NX, NX>,
    /// `B = g(x)` (paper eq. 19).
    pub b: SMatrix<f64, NX, NU>,
}

/// A crane: Lagrangian dynamics with `NQ` coordinates, `NX = 2 NQ` states and `NU` inputs.
///
/// Implemented by `#[derive(CraneModel)]` (see `crane-derive`) and by hand-written models.
/// Every function is pure and allocation-free.
pub trait CraneModel<const NQ: usize, const NX: usize, const NU: usize>:
    Copy + Default + fmt::Debug + Send + Sync + 'static
{
    /// Run-time parameters.
    type Params: Parameters;

    /// Static description.
    fn info() -> &'static ModelInfo;

    /// `M(q)`, symmetric positive definite.
    fn mass_matrix(p: &Self::Params, q: &SVector<f64, NQ>) -> SMatrix<f64, NQ, NQ>;
    /// `C(q, q') q'`.
    fn coriolis_qd(
        p: &Self::Params,
        q: &SVector<f64, NQ>,
        qd: &SVector<f64, NQ>,
    ) -> SVector<f64, NQ>;
    /// `G(q)`.
    fn gravity(p: &Self::Params, q: &SVector<f64, NQ>) -> SVector<f64, NQ>;
    /// `d(q, q')`, the dissipative generalized forces (on the left-hand side).
    fn dissipation(
        p: &Self::Params,
        q: &SVector<f64, NQ>,
        qd: &SVector<f64, NQ>,
    ) -> SVector<f64, NQ>;
    /// The potential energy `V(q)`, if the model declares one.
    fn potential(p: &Self::Params, q: &SVector<f64, NQ>) -> Option<f64>;
    /// `S`, the constant map from inputs to generalized forces.
    fn input_map() -> SMatrix<f64, NQ, NU>;

    /// The drift `f(x)`.
    fn f(p: &Self::Params, x: &SVector<f64, NX>) -> Result<SVector<f64, NX>, DynamicsError>;
    /// The input matrix `g(x)`.
    fn g(p: &Self::Params, x: &SVector<f64, NX>) -> Result<SMatrix<f64, NX, NU>, DynamicsError>;
    /// `x' = f(x) + g(x) u`.
    fn xdot(
        p: &Self::Params,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
    ) -> Result<SVector<f64, NX>, DynamicsError>;
    /// `x'`, `A` and `B` at `(x, u)` in one pass (paper eqs. 18-19).
    fn linearize(
        p: &Self::Params,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
    ) -> Result<Linearization<NX, NU>, DynamicsError>;
}

/// The Lagrangian terms of a [`CraneModel`] as functions generic over the scalar: an
/// evaluation path independent of the model's own `f`, `g` and Jacobian code.
///
/// Evaluated on [`Dual`](crate::dual::Dual) numbers and combined with a generic solve of
/// `M q'' = S u - C q' - G - d`, it gives `A` and `B` by forward-mode differentiation at run
/// time (`testing::dual_linearize`), to compare with [`CraneModel::linearize`].
/// `#[derive(CraneModel)]` implements it by straight-line code over `T` from the same `M`,
/// `C q'`, `G`, `d` expressions, but none of the generator's derivatives or solves.
/// Caveat: meant for tests and tools, not for hot paths (no non-finite or pivot checks).
pub trait GenericLagrangian<const NQ: usize, const NX: usize, const NU: usize>:
    CraneModel<NQ, NX, NU>
{
    /// `M(q)`, row-major.
    fn mass_matrix_generic<T: Real>(p: &Self::Params, q: &[T; NQ]) -> [[T; NQ]; NQ];
    /// `C(q, q') q'`.
    fn coriolis_qd_generic<T: Real>(p: &Self::Params, q: &[T; NQ], qd: &[T; NQ]) -> [T; NQ];
    /// `G(q)`.
    fn gravity_generic<T: Real>(p: &Self::Params, q: &[T; NQ]) -> [T; NQ];
    /// `d(q, q')`.
    fn dissipation_generic<T: Real>(p: &Self::Params, q: &[T; NQ], qd: &[T; NQ]) -> [T; NQ];
}

/// Splits an interleaved state into `(q, q')`.
pub fn split_state<const NQ: usize, const NX: usize>(
    x: &SVector<f64, NX>,
) -> (SVector<f64, NQ>, SVector<f64, NQ>) {
    debug_assert_eq!(NX, 2 * NQ);
    let q = SVector::<f64, NQ>::from_fn(|i, _| x[2 * i]);
    let qd = SVector::<f64, NQ>::from_fn(|i, _| x[2 * i + 1]);
    (q, qd)
}

/// Joins `(q, q')` into an interleaved state.
pub fn join_state<const NQ: usize, const NX: usize>(
    q: &SVector<f64, NQ>,
    qd: &SVector<f64, NQ>,
) -> SVector<f64, NX> {
    debug_assert_eq!(NX, 2 * NQ);
    SVector::<f64, NX>::from_fn(|i, _| if i % 2 == 0 { q[i / 2] } else { qd[i / 2] })
}
