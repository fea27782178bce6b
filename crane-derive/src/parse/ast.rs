//! The parsed, name-resolved model: what the front end hands to the symbolic back end.
//!
//! Every expression and entry remembers where it stands in the model file, so that any later
//! stage (derive, check) can report `file:line:col`.

pub use crane_math::rules::Func;

/// A 1-based line and column (in characters) in the model file.
pub use crane_ron::Pos;

/// A name the expression may refer to, resolved at parse time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Symbol {
    /// Parameter `i` of [`Model::params`].
    Param(usize),
    /// Coordinate `i` (`q_i`).
    Coord(usize),
    /// Velocity of coordinate `i` (`q_i'`).
    Velocity(usize),
}

/// Binary operators of the expression language.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    /// `^`, right-associative, binds tighter than unary minus on its left (`-x^2 = -(x^2)`).
    Pow,
}

/// An expression of the model language, with the position of each node.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A literal (`1e-3`) or a named constant (`pi`).
    Num(f64, Pos),
    /// A declared identifier.
    Sym(Symbol, Pos),
    /// `-e`.
    Neg(Box<Expr>, Pos),
    /// `a op b`.
    Bin(BinOp, Box<Expr>, Box<Expr>, Pos),
    /// `f(e)`.
    Call(Func, Box<Expr>, Pos),
}

impl Expr {
    /// Where the expression starts in the model file.
    pub fn pos(&self) -> Pos {
        match self {
            Expr::Num(_, p)
            | Expr::Sym(_, p)
            | Expr::Neg(_, p)
            | Expr::Bin(_, _, _, p)
            | Expr::Call(_, _, p) => *p,
        }
    }
}

/// One matrix or vector entry given in the model file, e.g. inertia `m33` or gravity `G3`.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// 0-based row.
    pub row: usize,
    /// 0-based column (0 for vectors).
    pub col: usize,
    /// The name a user reads in messages: `m33`, `c14`, `G3` (1-based, as in the paper).
    pub label: String,
    /// The expression.
    pub expr: Expr,
    /// Where the entry's expression string starts.
    pub pos: Pos,
}

/// A parameter declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub name: String,
    pub default: f64,
    pub unit: String,
    pub doc: String,
    /// The values the parameter may take (the default is one of them).
    pub admissible: Admissible,
    pub pos: Pos,
}

/// The declared set of values of a parameter (mirrors `crane_runtime::Admissible`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Admissible {
    /// Any finite number.
    Any,
    /// `v > 0`.
    Positive,
    /// `v >= 0`.
    Nonnegative,
    /// `lo <= v <= hi`, finite `lo < hi`.
    Range(f64, f64),
}

impl Admissible {
    /// Whether the finite `v` is in the set.
    pub fn contains(self, v: f64) -> bool {
        match self {
            Admissible::Any => true,
            Admissible::Positive => v > 0.0,
            Admissible::Nonnegative => v >= 0.0,
            Admissible::Range(lo, hi) => lo <= v && v <= hi,
        }
    }
}

impl std::fmt::Display for Admissible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Admissible::Any => f.write_str("finite"),
            Admissible::Positive => f.write_str("positive"),
            Admissible::Nonnegative => f.write_str("nonnegative"),
            Admissible::Range(lo, hi) => write!(f, "in [{lo}, {hi}]"),
        }
    }
}

/// A generalized coordinate. Its velocity is named `d<name>` (e.g. `ddelta1`).
#[derive(Clone, Debug, PartialEq)]
pub struct Coordinate {
    pub name: String,
    pub velocity: String,
    pub unit: String,
    pub doc: String,
    /// Sampled by the model checks; defaults to (-1, 1).
    pub range: (f64, f64),
    pub pos: Pos,
}

/// An input and the coordinate it drives.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    pub name: String,
    /// Index into [`Model::coordinates`].
    pub drives: usize,
    pub unit: String,
    pub doc: String,
    pub limits: Option<(f64, f64)>,
    pub pos: Pos,
}

/// How the Coriolis matrix is given.
#[derive(Clone, Debug, PartialEq)]
pub enum Coriolis {
    /// Christoffel symbols of the first kind of the inertia matrix.
    Derive,
    /// Explicit entries `c_ij` (missing ones are zero).
    Explicit(Vec<Entry>),
}

/// How the gravity vector is given.
#[derive(Clone, Debug, PartialEq)]
pub enum Gravity {
    /// `G = dV/dq` of [`Model::potential`].
    FromPotential,
    /// Explicit entries `G_i` (missing ones are zero); checked against the potential if one
    /// is declared.
    Explicit(Vec<Entry>),
}

/// Which generation-time checks run; each can be switched off in the model file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Checks {
    /// Inertia positive definite at sampled points.
    pub positive_definite: bool,
    /// Explicit Coriolis `C q'` equals the Christoffel `C q'`.
    pub christoffel: bool,
    /// `M' - 2C` skew-symmetric.
    pub skew_symmetry: bool,
    /// Explicit gravity equals the gradient of the potential.
    pub potential_gradient: bool,
    /// The inertia entries equal the inertia of the `points` section's masses and kinetic
    /// energy.
    pub point_inertia: bool,
    /// Every coordinate no input drives is held at rest by the potential forces.
    pub undriven_held: bool,
    /// Number of sample points.
    pub samples: usize,
}

impl Default for Checks {
    fn default() -> Self {
        Checks {
            positive_definite: true,
            christoffel: true,
            skew_symmetry: true,
            potential_gradient: true,
            point_inertia: true,
            undriven_held: true,
            samples: 64,
        }
    }
}

/// The frame a body's position is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Frame {
    /// The fixed (inertial) frame, z up.
    Inertial,
    /// A frame turning about the vertical z axis by coordinate `i` (e.g. the jib frame by phi).
    RotatingZ(usize),
}

/// A named point of the crane, a point mass if it has a mass: a body of a geometry-declared
/// model, or a point of the `points` section of a model declared by its inertia entries.
#[derive(Clone, Debug, PartialEq)]
pub struct PointMass {
    pub name: String,
    /// `None` for a point that carries no mass (e.g. a trolley whose mass is given as
    /// kinetic energy, or a boom tip).
    pub mass: Option<Expr>,
    /// Position `(x, y, z)` in `frame`, z up.
    pub position: [Expr; 3],
    pub frame: Frame,
    pub pos: Pos,
}

/// A crane declared by its geometry or energies instead of matrix entries.
///
/// `T = sum 1/2 m |v|^2 + kinetic`, `V = sum m g z + Model::potential`; the generator then
/// derives `M = d2T/dq'dq'`, the Christoffel `C` and `G = dV/dq`.
#[derive(Clone, Debug, PartialEq)]
pub struct Energy {
    pub bodies: Vec<PointMass>,
    /// Extra kinetic energy (rigid bodies' rotation), if any.
    pub kinetic: Option<Expr>,
    /// Gravitational acceleration along -z for the bodies (e.g. the parameter `g`).
    pub gravity: Option<Expr>,
    pub pos: Pos,
}

/// A whole, resolved model file.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Path of the file, as the user wrote it (used in messages).
    pub path: String,
    /// Text of the file.
    pub source: String,
    pub name: String,
    /// The study file named by `study:` (a file name beside the model file), with the place
    /// of its value; the generator checks that it exists.
    pub study: Option<(String, Pos)>,
    pub doc: String,
    pub params: Vec<Param>,
    pub coordinates: Vec<Coordinate>,
    pub inputs: Vec<Input>,
    /// Indices into the interleaved state of the measured outputs.
    pub outputs: Vec<usize>,
    /// Geometry/energy declaration; when set, `inertia` is empty, `coriolis` is `Derive` and
    /// `gravity` is `FromPotential`.
    pub energy: Option<Energy>,
    /// Inertia entries, each (row <= col) once: an entry given in both triangles with the
    /// same expression is merged, with different expressions it is a parse error.
    pub inertia: Vec<Entry>,
    pub coriolis: Coriolis,
    pub gravity: Gravity,
    /// `V(q)`, if declared.
    pub potential: Option<Expr>,
    /// Dissipative force per coordinate (`None` = 0), on the left-hand side.
    pub dissipation: Vec<Option<Expr>>,
    /// The named points, in declaration order: the bodies of [`Model::energy`], or those of
    /// [`Model::point_section`].
    pub points: Vec<PointMass>,
    /// The `points` section of a model declared by its inertia entries.
    pub point_section: Option<PointSection>,
    pub checks: Checks,
}

/// The `points` section of a model declared by its inertia entries (its points are in
/// [`Model::points`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PointSection {
    /// Kinetic energy not carried by the points' masses (a rigid body's rotation), if any.
    pub kinetic: Option<Expr>,
    /// Where the section starts.
    pub pos: Pos,
}

/// An error located in the model file; becomes a `compile_error!` naming `path:line:col`.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError {
    pub path: String,
    pub pos: Pos,
    pub message: String,
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}",
            self.path, self.pos.line, self.pos.col, self.message
        )
    }
}
