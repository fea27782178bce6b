//! serde mirror of a model file, as written (names unresolved, expressions as strings).
//!
//! The layout is documented for users in `model/README.md`; keep the two in step. The
//! serde names are what a user may write before a `(` (`Parameter(name: ...)`) and what
//! ron's messages quote.

use serde::de::{Deserializer, MapAccess, Visitor};
use serde::Deserialize;

/// The top level: `Crane(name: ..., ...)`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Crane {
    pub name: String,
    /// The command-line key (default: the file name, underscores as hyphens); read by the
    /// build script, checked here.
    #[serde(default)]
    pub key: Option<String>,
    /// The study file this model uses, beside the model file (default: `NAME.study.ron`).
    #[serde(default)]
    pub study: Option<String>,
    #[serde(default)]
    pub doc: String,
    #[serde(default)]
    pub parameters: Vec<ParamDecl>,
    pub coordinates: Vec<CoordDecl>,
    #[serde(default)]
    pub inputs: Vec<InputDecl>,
    #[serde(default)]
    pub outputs: Vec<String>,
    #[serde(default)]
    pub inertia: Option<Entries>,
    #[serde(default)]
    pub coriolis: Option<CoriolisDecl>,
    #[serde(default)]
    pub gravity: Option<GravityDecl>,
    #[serde(default)]
    pub potential: Option<String>,
    #[serde(default)]
    pub dissipation: Entries,
    #[serde(default)]
    pub energy: Option<EnergyDecl>,
    #[serde(default)]
    pub points: Option<PointsDecl>,
    #[serde(default)]
    pub checks: ChecksDecl,
}

/// `(name: "M", default: 2.0, unit: "kg", doc: "trolley mass", admissible: Positive)`.
#[derive(Debug, Deserialize)]
#[serde(rename = "Parameter")]
#[serde(deny_unknown_fields)]
pub struct ParamDecl {
    pub name: String,
    pub default: f64,
    #[serde(default)]
    pub unit: String,
    #[serde(default)]
    pub doc: String,
    #[serde(default)]
    pub admissible: AdmissibleDecl,
}

/// `Any` (default), `Positive`, `Nonnegative` or `Range(lo, hi)`.
#[derive(Debug, Default, Deserialize)]
#[serde(rename = "Admissible")]
pub enum AdmissibleDecl {
    #[default]
    Any,
    Positive,
    Nonnegative,
    Range(f64, f64),
}

/// `(name: "eta", unit: "m", doc: "...", range: (0.2, 3.0))`.
#[derive(Debug, Deserialize)]
#[serde(rename = "Coordinate")]
#[serde(deny_unknown_fields)]
pub struct CoordDecl {
    pub name: String,
    #[serde(default)]
    pub unit: String,
    #[serde(default)]
    pub doc: String,
    #[serde(default)]
    pub range: Option<(f64, f64)>,
}

/// `(name: "tau1", drives: "phi", unit: "N m", doc: "...", limits: (-50.0, 50.0))`.
#[derive(Debug, Deserialize)]
#[serde(rename = "Input")]
#[serde(deny_unknown_fields)]
pub struct InputDecl {
    pub name: String,
    pub drives: String,
    #[serde(default)]
    pub unit: String,
    #[serde(default)]
    pub doc: String,
    #[serde(default)]
    pub limits: Option<(f64, f64)>,
}

/// `coriolis: Derive` or `coriolis: Explicit({"c11": "...", ...})`.
#[derive(Debug, Deserialize)]
#[serde(rename = "Coriolis")]
pub enum CoriolisDecl {
    Derive,
    Explicit(Entries),
}

/// `gravity: FromPotential` or `gravity: Explicit({"G3": "...", ...})`.
#[derive(Debug, Deserialize)]
#[serde(rename = "Gravity")]
pub enum GravityDecl {
    FromPotential,
    Explicit(Entries),
}

/// `energy: (bodies: [...], kinetic: "...", gravity: "g")`.
#[derive(Debug, Deserialize)]
#[serde(rename = "Energy")]
#[serde(deny_unknown_fields)]
pub struct EnergyDecl {
    #[serde(default)]
    pub bodies: Vec<BodyDecl>,
    #[serde(default)]
    pub kinetic: Option<String>,
    #[serde(default)]
    pub gravity: Option<String>,
}

/// `points: (bodies: [...], kinetic: "...")`: the named points of a model declared by its
/// inertia entries, with the kinetic energy not carried by their masses.
#[derive(Debug, Deserialize)]
#[serde(rename = "Points")]
#[serde(deny_unknown_fields)]
pub struct PointsDecl {
    #[serde(default)]
    pub bodies: Vec<BodyDecl>,
    #[serde(default)]
    pub kinetic: Option<String>,
}

/// `(name: "payload", mass: "m", position: ("x", "y", "z"), frame: RotatingZ("phi"))`;
/// without `mass` a named point only.
#[derive(Debug, Deserialize)]
#[serde(rename = "Body")]
#[serde(deny_unknown_fields)]
pub struct BodyDecl {
    pub name: String,
    #[serde(default)]
    pub mass: Option<String>,
    pub position: (String, String, String),
    #[serde(default)]
    pub frame: FrameDecl,
}

/// `Inertial` (default) or `RotatingZ("phi")`.
#[derive(Debug, Default, Deserialize)]
#[serde(rename = "Frame")]
pub enum FrameDecl {
    #[default]
    Inertial,
    RotatingZ(String),
}

/// `checks: (positive_definite: false, samples: 200)`; anything left out stays on.
#[derive(Debug, Deserialize)]
#[serde(rename = "Checks")]
#[serde(deny_unknown_fields)]
pub struct ChecksDecl {
    #[serde(default = "yes")]
    pub positive_definite: bool,
    #[serde(default = "yes")]
    pub christoffel: bool,
    #[serde(default = "yes")]
    pub skew_symmetry: bool,
    #[serde(default = "yes")]
    pub potential_gradient: bool,
    #[serde(default = "yes")]
    pub point_inertia: bool,
    #[serde(default = "yes")]
    pub undriven_held: bool,
    #[serde(default = "default_samples")]
    pub samples: usize,
}

fn yes() -> bool {
    true
}

fn default_samples() -> usize {
    super::ast::Checks::default().samples
}

impl Default for ChecksDecl {
    fn default() -> Self {
        let c = super::ast::Checks::default();
        ChecksDecl {
            positive_definite: c.positive_definite,
            christoffel: c.christoffel,
            skew_symmetry: c.skew_symmetry,
            potential_gradient: c.potential_gradient,
            point_inertia: c.point_inertia,
            undriven_held: c.undriven_held,
            samples: c.samples,
        }
    }
}

/// A map `{"key": "expression", ...}` kept in file order, duplicates included, so that the
/// loader can report a key given twice (a plain map would silently keep one).
#[derive(Debug, Default)]
pub struct Entries(pub Vec<(String, String)>);

impl<'de> Deserialize<'de> for Entries {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Entries;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a map of \"key\": \"expression\" entries")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Entries, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = map.next_entry::<String, String>()? {
                    out.push((k, v));
                }
                Ok(Entries(out))
            }
        }
        d.deserialize_map(V)
    }
}
