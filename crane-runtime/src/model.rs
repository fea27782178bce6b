//! The contract between generated (or hand-written) crane models and the runtime.
//!
//! A model is a unit type implementing [`CraneModel`]; its numbers live in `Params`
//! (constant model data), and every evaluation works on caller-owned fixed-size values, so
//! nothing here allocates, and nothing here needs `std` (only `core`).
//!
//! Conventions, for every model:
//!
//! ```text
//! M(q) q'' + C(q, q') q' + G(q) + d(q, q') = S u
//! x = [q1, q1', q2, q2', ..., qn, qn']     (interleaved, as in the paper)
//! x' = f(x) + g(x) u,   A = d(f + g u)/dx at (x, u),   B = g(x)   (paper eqs. 18-19)
//! ```
//!
//! Every evaluation is total: it returns `Ok` with finite values only, or a
//! [`DynamicsError`] saying which input, pivot or output was not finite.

use crate::dual::Real;
use core::fmt;
use nalgebra::{SMatrix, SVector};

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

/// The set of values a parameter may take, as declared in the model file. Every set holds
/// finite numbers only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Admissible {
    /// Any finite number.
    Any,
    /// `v > 0` (masses, lengths, inertias, gravity).
    Positive,
    /// `v >= 0` (friction and damping coefficients).
    Nonnegative,
    /// `lo <= v <= hi`, with finite `lo <= hi`.
    Range {
        /// Smallest admissible value.
        lo: f64,
        /// Largest admissible value.
        hi: f64,
    },
}

impl Admissible {
    /// Whether `value` is finite and in the set.
    pub fn contains(&self, value: f64) -> bool {
        value.is_finite()
            && match *self {
                Admissible::Any => true,
                Admissible::Positive => value > 0.0,
                Admissible::Nonnegative => value >= 0.0,
                Admissible::Range { lo, hi } => lo <= value && value <= hi,
            }
    }
}

impl fmt::Display for Admissible {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Admissible::Any => f.write_str("finite"),
            Admissible::Positive => f.write_str("positive"),
            Admissible::Nonnegative => f.write_str("nonnegative"),
            Admissible::Range { lo, hi } => write!(f, "in [{lo}, {hi}]"),
        }
    }
}

/// One parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamInfo {
    /// Name in the model file, e.g. `M`.
    pub name: &'static str,
    /// Default value (always admissible).
    pub default: f64,
    /// Unit, e.g. `kg`.
    pub unit: &'static str,
    /// One-line description.
    pub doc: &'static str,
    /// The values the parameter may take.
    pub admissible: Admissible,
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
    /// Parameters, in declaration order (the indices of [`Parameters::value`]).
    pub params: &'static [ParamInfo],
    /// Indices into the state of the measured outputs (`y = C x` selects them).
    pub outputs: &'static [usize],
    /// Names of the crane's named points (trolley, hook, payload, ...), in the order of
    /// [`CraneModel::points`]; empty for a model that declares none.
    pub points: &'static [&'static str],
    /// Path of the model file, relative to the crate that generated the model.
    pub source_path: &'static str,
    /// Text of the model file.
    pub source: &'static str,
    /// The Rust that was generated from it (empty for hand-written models).
    pub generated: &'static str,
}

/// Run-time parameters of a model: a plain struct with one `f64` field per parameter.
///
/// Implementors give the declared parameters and indexed access to the fields; name lookup,
/// checked assignment and validation against the declared [`Admissible`] sets are provided.
pub trait Parameters: Clone + Default + fmt::Debug + Send + Sync + 'static {
    /// The declared parameters, in field order (the same slice as [`ModelInfo::params`]).
    fn declared() -> &'static [ParamInfo];

    /// The value of parameter `index` (declaration order), `None` past the end.
    fn value(&self, index: usize) -> Option<f64>;

    /// The field of parameter `index`, `None` past the end. Writing through it is unchecked;
    /// [`Parameters::set`] checks.
    fn value_mut(&mut self, index: usize) -> Option<&mut f64>;

    /// The index of the parameter called `name`.
    fn index_of(name: &str) -> Option<usize> {
        Self::declared().iter().position(|p| p.name == name)
    }

    /// The value of the parameter called `name`.
    fn get(&self, name: &str) -> Option<f64> {
        Self::index_of(name).and_then(|i| self.value(i))
    }

    /// Sets the parameter called `name` to `value`; fails, leaving `self` unchanged, on an
    /// unknown name, a non-finite value or a value outside the declared set.
    fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        let declared = Self::declared();
        let index = Self::index_of(name).ok_or_else(|| ParamError::Unknown {
            name: ParamName::new(name),
            known: declared,
        })?;
        check_value(&declared[index], value)?;
        match self.value_mut(index) {
            Some(slot) => {
                *slot = value;
                Ok(())
            }
            None => Err(ParamError::Unknown {
                name: ParamName::new(name),
                known: declared,
            }),
        }
    }

    /// Checks that every parameter is finite and in its declared set; the error names the
    /// first that is not.
    fn validate(&self) -> Result<(), ParamError> {
        for (i, info) in Self::declared().iter().enumerate() {
            check_value(info, self.value(i).unwrap_or(f64::NAN))?;
        }
        Ok(())
    }
}

fn check_value(info: &ParamInfo, value: f64) -> Result<(), ParamError> {
    if !value.is_finite() {
        Err(ParamError::NonFinite {
            name: info.name,
            value,
            admissible: info.admissible,
        })
    } else if !info.admissible.contains(value) {
        Err(ParamError::Inadmissible {
            name: info.name,
            value,
            admissible: info.admissible,
        })
    } else {
        Ok(())
    }
}

/// A parameter name as asked for, kept without allocating: at most
/// [`ParamName::CAPACITY`] bytes, longer names are cut at a character boundary.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct ParamName {
    bytes: [u8; ParamName::CAPACITY],
    len: u8,
    truncated: bool,
}

impl ParamName {
    /// Bytes kept of a name.
    pub const CAPACITY: usize = 48;

    /// Keeps (a prefix of) `name`.
    pub fn new(name: &str) -> Self {
        let mut len = name.len().min(Self::CAPACITY);
        while !name.is_char_boundary(len) {
            len -= 1;
        }
        let mut bytes = [0; Self::CAPACITY];
        bytes[..len].copy_from_slice(&name.as_bytes()[..len]);
        ParamName {
            bytes,
            len: len as u8,
            truncated: len < name.len(),
        }
    }

    /// The kept text.
    pub fn as_str(&self) -> &str {
        // Cut at a character boundary of a `&str`, so always UTF-8.
        core::str::from_utf8(&self.bytes[..self.len as usize]).unwrap_or("")
    }
}

impl fmt::Display for ParamName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())?;
        if self.truncated {
            f.write_str("...")?;
        }
        Ok(())
    }
}

impl fmt::Debug for ParamName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

/// Why a parameter value was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamError {
    /// The model declares no parameter of that name.
    Unknown {
        /// The name that was asked for.
        name: ParamName,
        /// The parameters the model declares.
        known: &'static [ParamInfo],
    },
    /// The value is NaN or infinite.
    NonFinite {
        /// The parameter.
        name: &'static str,
        /// The value refused.
        value: f64,
        /// Its declared set.
        admissible: Admissible,
    },
    /// The value is finite but outside the declared set.
    Inadmissible {
        /// The parameter.
        name: &'static str,
        /// The value refused.
        value: f64,
        /// Its declared set.
        admissible: Admissible,
    },
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamError::Unknown { name, known } => {
                write!(
                    f,
                    "the model has no parameter `{name}`; its parameters are "
                )?;
                for (i, p) in known.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "`{}`", p.name)?;
                }
                if known.is_empty() {
                    f.write_str("none")?;
                }
                Ok(())
            }
            ParamError::NonFinite {
                name,
                value,
                admissible: Admissible::Any,
            } => write!(f, "parameter `{name}` must be finite, got {value}"),
            ParamError::NonFinite {
                name,
                value,
                admissible,
            } => write!(
                f,
                "parameter `{name}` must be finite and {admissible}, got {value}"
            ),
            ParamError::Inadmissible {
                name,
                value,
                admissible,
            } => write!(f, "parameter `{name}` must be {admissible}, got {value}"),
        }
    }
}

impl core::error::Error for ParamError {}

/// Why an evaluation of the dynamics failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DynamicsError {
    /// The inertia matrix is not positive definite at this state: pivot `index` of its
    /// LDL' factorization was `pivot` (<= 0, or not finite).
    SingularInertia {
        /// Index of the pivot.
        index: usize,
        /// Its value.
        pivot: f64,
    },
    /// An input of the evaluation (state, coordinates, velocities or input) is NaN or infinite.
    NonFiniteInput,
    /// The inputs were finite but the result was not (overflow, or a parameter that is not
    /// finite): `what` names the quantity, e.g. `"M"`, `"f"`, `"A"`.
    NonFiniteOutput {
        /// The quantity: `M`, `C q'`, `G`, `d`, `f`, `g`, `x'`, `A`, `B`, `points` or
        /// `point Jacobian`.
        what: &'static str,
    },
    /// A caller-owned output slice has the wrong length (e.g. the buffer handed to
    /// [`CraneModel::points`] does not hold one entry per named point).
    OutputLength {
        /// The length the model writes.
        expected: usize,
        /// The length given.
        got: usize,
    },
}

impl fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DynamicsError::SingularInertia { index, pivot } => write!(
                f,
                "the inertia matrix is not positive definite: LDL' pivot {index} is {pivot:e}"
            ),
            DynamicsError::NonFiniteInput => f.write_str("the state or input is not finite"),
            DynamicsError::NonFiniteOutput { what } => write!(
                f,
                "the state and input are finite but the computed {what} is not"
            ),
            DynamicsError::OutputLength { expected, got } => write!(
                f,
                "the output buffer has {got} entries, but the model writes {expected}"
            ),
        }
    }
}

impl core::error::Error for DynamicsError {}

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
/// Every function is pure and allocation-free; a `Result` is `Ok` only with finite values.
pub trait CraneModel<const NQ: usize, const NX: usize, const NU: usize>:
    Sized + Send + Sync + 'static
{
    /// Run-time parameters.
    type Params: Parameters;

    /// Static description.
    fn info() -> &'static ModelInfo;

    /// `M(q)`, symmetric positive definite.
    fn mass_matrix(
        p: &Self::Params,
        q: &SVector<f64, NQ>,
    ) -> Result<SMatrix<f64, NQ, NQ>, DynamicsError>;
    /// `C(q, q') q'`.
    fn coriolis_qd(
        p: &Self::Params,
        q: &SVector<f64, NQ>,
        qd: &SVector<f64, NQ>,
    ) -> Result<SVector<f64, NQ>, DynamicsError>;
    /// `G(q)`.
    fn gravity(p: &Self::Params, q: &SVector<f64, NQ>) -> Result<SVector<f64, NQ>, DynamicsError>;
    /// `d(q, q')`, the dissipative generalized forces (on the left-hand side).
    fn dissipation(
        p: &Self::Params,
        q: &SVector<f64, NQ>,
        qd: &SVector<f64, NQ>,
    ) -> Result<SVector<f64, NQ>, DynamicsError>;
    /// The potential energy `V(q)`: `Ok(None)` if the model declares none.
    fn potential(p: &Self::Params, q: &SVector<f64, NQ>) -> Result<Option<f64>, DynamicsError>;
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

    /// The named points [`ModelInfo::points`] at `q`, in the world frame (z up):
    /// `out[i] = r_i(q) = [x, y, z]`. `out` must hold exactly one entry per named point, else
    /// [`DynamicsError::OutputLength`].
    ///
    /// The provided method is that of a model without named points: it accepts only an empty
    /// `out`. A model that lists points in its [`ModelInfo`] implements this and
    /// [`CraneModel::point_jacobian`].
    fn points(
        p: &Self::Params,
        q: &SVector<f64, NQ>,
        out: &mut [[f64; 3]],
    ) -> Result<(), DynamicsError> {
        let _ = (p, q);
        no_points(out.len())
    }

    /// The position Jacobians of the named points at `q`: `out[i][a][j] = d r_{i,a} / d q_j`,
    /// so that the point's velocity is `r_i' = J_i(q) q'` and its kinetic energy, for a mass
    /// `m_i`, is `1/2 m_i |J_i q'|^2`. Same length rule and provided method as
    /// [`CraneModel::points`].
    fn point_jacobian(
        p: &Self::Params,
        q: &SVector<f64, NQ>,
        out: &mut [[[f64; NQ]; 3]],
    ) -> Result<(), DynamicsError> {
        let _ = (p, q);
        no_points(out.len())
    }
}

/// The outcome of [`CraneModel::points`] for a model without named points.
fn no_points(got: usize) -> Result<(), DynamicsError> {
    if got == 0 {
        Ok(())
    } else {
        Err(DynamicsError::OutputLength { expected: 0, got })
    }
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

/// `Ok(())` if every value is finite, else [`DynamicsError::NonFiniteInput`]: the input
/// check of hand-written models.
pub fn check_inputs(values: &[f64]) -> Result<(), DynamicsError> {
    if crate::linalg::kernels::all_finite(values) {
        Ok(())
    } else {
        Err(DynamicsError::NonFiniteInput)
    }
}

/// `Ok(m)` if every entry of `m` is finite, else [`DynamicsError::NonFiniteOutput`] naming
/// `what`: the output check of hand-written models.
pub fn finite_output<const R: usize, const C: usize>(
    what: &'static str,
    m: SMatrix<f64, R, C>,
) -> Result<SMatrix<f64, R, C>, DynamicsError> {
    if crate::linalg::kernels::all_finite(m.as_slice()) {
        Ok(m)
    } else {
        Err(DynamicsError::NonFiniteOutput { what })
    }
}
