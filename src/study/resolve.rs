//! From a study file to the fixed-size settings of one model: names checked against the
//! model, every number checked, errors at `path:line:col`.

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::error::{Source, Step, StudyError};
use super::file::{
    ControllerSpec, FilterSpec, InitialEstimateSpec, ReferenceSpec, SensorFaultSpec, StudyFile,
    WindSpec,
};
use super::laws::{Law, LawSettings};
use super::scenario::{Scenario, WindSettings};
use super::unique::UniqueMap;
use crane_runtime::control::nmpc::{
    coordinate_ranges, NmpcMode, NmpcParams, QpSolverKind, MAX_INTERVALS,
};
use crane_runtime::control::shaping::{ModeSource, ShaperKind};
use crane_runtime::control::{
    equilibrium_input, ControllerParams, DisturbanceChannel, LinearizationInput, RhoBackoff,
};
use crane_runtime::estimate::{HinfFilterParams, InnovationGate, InputDisturbanceModel};
use crane_runtime::linalg::{rho_min, RhoMinParams, RiccatiParams};
use crane_runtime::model::ModelInfo;
use crane_runtime::simulate::{
    DisturbancePulse, Gust, InitialEstimate, Reference, SensorFault, SensorFaultKind, Sinusoid,
    Turbulence,
};
use crane_runtime::CraneModel;
use nalgebra::{SMatrix, SVector};
use std::fmt::Debug;

/// A study resolved for one model: scenarios as fixed-size data, the controller and filter
/// sections kept as specs (the command line may still overlay them).
#[derive(Clone, Debug)]
pub struct Study<const NQ: usize, const NX: usize, const NU: usize, const NY: usize> {
    /// Where the study came from (a path, or `default study`).
    pub path: String,
    /// Its text (empty for the built-in default study).
    pub text: String,
    /// The file as read.
    pub file: StudyFile,
    /// The tests.
    pub scenarios: Vec<Scenario<NQ, NX>>,
    /// Noise standard deviation per measured output.
    pub noise: [f64; NY],
    /// How the estimator starts.
    pub initial_estimate: InitialEstimate<NX>,
}

/// The longest measurement delay a study or the command line may ask for, periods.
pub const MAX_DELAY: usize = 100_000;

/// A sensor fault of a study or the command line, checked for model `info`; `at(field,
/// message)` makes the error at one of its fields.
pub fn resolve_sensor_fault(
    info: &ModelInfo,
    spec: &SensorFaultSpec,
    at: &dyn Fn(&str, String) -> StudyError,
) -> Result<SensorFault, StudyError> {
    let names = Names { info };
    let output = names.output(&spec.output).ok_or_else(|| {
        at(
            "output",
            format!(
                "the sensor fault names `{}`, which is not a measured output (the model measures: {}).",
                spec.output,
                names.outputs()
            ),
        )
    })?;
    let kind = match spec.kind.as_str() {
        "stuck" => SensorFaultKind::Stuck,
        "dead" => SensorFaultKind::Dead,
        "spike" if spec.size.is_finite() => SensorFaultKind::Spike { size: spec.size },
        "spike" => {
            return Err(at(
                "size",
                format!("a spike's `size` must be finite, got {}.", spec.size),
            ))
        }
        other => {
            return Err(at(
                "kind",
                format!(
                    "a sensor fault's `kind` must be `stuck`, `dead` or `spike`, got `{other}`."
                ),
            ))
        }
    };
    if !(spec.start.is_finite() && spec.start >= 0.0) {
        return Err(at(
            "start",
            format!(
                "a sensor fault's `start` must be a time >= 0, got {}.",
                spec.start
            ),
        ));
    }
    Ok(SensorFault::new(output, spec.start, kind))
}

/// Wind of a study or the command line, checked for model `info` (a named point of the
/// model; finite forces of three components; durations and intensities `>= 0`; a time
/// constant `> 0`); `at(path, message)` makes the error at a place inside it.
pub fn resolve_wind(
    info: &ModelInfo,
    spec: &WindSpec,
    at: &dyn Fn(&[Step<'_>], String) -> StudyError,
) -> Result<WindSettings, StudyError> {
    use Step::{Field, Item};
    if !info.points.contains(&spec.point.as_str()) {
        return Err(at(
            &[Field("point")],
            format!(
                "the wind acts on an unknown point `{}` (the model's named points: {}).",
                spec.point,
                if info.points.is_empty() {
                    "none".to_string()
                } else {
                    info.points.join(", ")
                }
            ),
        ));
    }
    let vector =
        |v: &[f64], path: &[Step<'_>], what: &str, nonneg: bool| -> Result<[f64; 3], StudyError> {
            if v.len() != 3 {
                return Err(at(
                    path,
                    format!(
                        "{what} must have three components [x, y, z], got {}.",
                        v.len()
                    ),
                ));
            }
            for (i, c) in v.iter().enumerate() {
                if !(c.is_finite() && (!nonneg || *c >= 0.0)) {
                    let mut p = path.to_vec();
                    p.push(Item(i));
                    let need = if nonneg { "finite and >= 0" } else { "finite" };
                    return Err(at(&p, format!("{what} must be {need}, got {c}.")));
                }
            }
            Ok([v[0], v[1], v[2]])
        };
    let steady = match &spec.steady {
        Some(v) => vector(v, &[Field("steady")], "the steady wind force", false)?,
        None => [0.0; 3],
    };
    let mut gusts = Vec::new();
    for (i, g) in spec.gusts.iter().enumerate() {
        let here = |f: &'static str| [Field("gusts"), Item(i), Field(f)];
        if !g.start.is_finite() {
            return Err(at(
                &here("start"),
                format!("a gust's start must be finite, got {}.", g.start),
            ));
        }
        if !(g.duration.is_finite() && g.duration >= 0.0) {
            return Err(at(
                &here("duration"),
                format!(
                    "a gust's duration must be a finite number of seconds >= 0, got {}.",
                    g.duration
                ),
            ));
        }
        let peak = vector(&g.peak, &here("peak"), "a gust's peak force", false)?;
        gusts.push(Gust {
            start: g.start,
            duration: g.duration,
            peak,
        });
    }
    let turbulence = match &spec.turbulence {
        Some(t) => {
            let intensity = vector(
                &t.intensity,
                &[Field("turbulence"), Field("intensity")],
                "the turbulence intensity",
                true,
            )?;
            if !(t.time_constant.is_finite() && t.time_constant > 0.0) {
                return Err(at(
                    &[Field("turbulence"), Field("time_constant")],
                    format!(
                        "the turbulence time constant must be a finite number of seconds > 0, got {}.",
                        t.time_constant
                    ),
                ));
            }
            Some(Turbulence {
                intensity,
                time_constant: t.time_constant,
                seed: t.seed,
            })
        }
        None => None,
    };
    Ok(WindSettings {
        point: spec.point.clone(),
        steady,
        gusts,
        turbulence,
    })
}

/// Reads a study file; RON and type errors at `path:line:col`.
pub fn parse(path: &str, text: &str) -> Result<StudyFile, StudyError> {
    // Optional fields are written plainly (`rho: 15.0`, not `rho: Some(15.0)`).
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str::<StudyFile>(text)
        .map_err(|e| {
            // ron counts the column in bytes; messages count characters.
            let mut at = crane_ron::char_column(text, e.position.line, e.position.col);
            // ron reports an unknown field or variant just past its name: the error is at
            // the name.
            if matches!(
                e.code,
                ron::Error::NoSuchStructField { .. } | ron::Error::NoSuchEnumVariant { .. }
            ) {
                let line: Vec<char> = text
                    .lines()
                    .nth(at.line - 1)
                    .unwrap_or("")
                    .chars()
                    .collect();
                while at.col > 1
                    && line
                        .get(at.col - 2)
                        .is_some_and(|c| c.is_alphanumeric() || *c == '_')
                {
                    at.col -= 1;
                }
            }
            // A map's own error (a key given twice) comes just past the key: it is at the key.
            if matches!(e.code, ron::Error::Message(_)) {
                if let Some(key) = crane_ron::scan(text).and_then(|root| key_ending_at(&root, at)) {
                    at = key;
                }
            }
            StudyError::Invalid {
                at: format!("{path}:{}:{}", at.line, at.col),
                message: sentence(&e.code.to_string()),
            }
        })
}

/// The start of the map key whose closing quote stands just before `after`.
fn key_ending_at(node: &crane_ron::Node, after: crane_ron::Pos) -> Option<crane_ron::Pos> {
    use crane_ron::Node;
    let ends_before = |n: &Node| match n {
        Node::Str { at, end, .. } => {
            (end.line == after.line && end.col + 1 == after.col).then_some(*at)
        }
        _ => None,
    };
    match node {
        Node::Str { .. } | Node::Atom { .. } => None,
        Node::Seq { items, .. } => items.iter().find_map(|n| key_ending_at(n, after)),
        Node::Fields { fields, .. } => fields.iter().find_map(|(_, _, n)| key_ending_at(n, after)),
        Node::Map { entries, .. } => entries
            .iter()
            .find_map(|(k, v)| ends_before(k).or_else(|| key_ending_at(v, after))),
    }
}

/// A message as a sentence: a capital first letter is left alone, a final period added.
fn sentence(msg: &str) -> String {
    let msg = msg.trim();
    if msg.ends_with('.') {
        msg.to_string()
    } else {
        format!("{msg}.")
    }
}

/// The names a study may use for a model.
struct Names<'a> {
    info: &'a ModelInfo,
}

impl Names<'_> {
    fn state(&self, name: &str) -> Option<usize> {
        self.info.states.iter().position(|s| *s == name)
    }
    fn coordinate(&self, name: &str) -> Option<usize> {
        self.info.coordinates.iter().position(|c| c.name == name)
    }
    fn input(&self, name: &str) -> Option<usize> {
        self.info.inputs.iter().position(|i| i.name == name)
    }
    fn output(&self, name: &str) -> Option<usize> {
        self.info
            .outputs
            .iter()
            .position(|&s| self.info.states.get(s) == Some(&name))
    }
    fn states(&self) -> String {
        self.info.states.join(", ")
    }
    fn coordinates(&self) -> String {
        self.info
            .coordinates
            .iter()
            .map(|c| c.name)
            .collect::<Vec<_>>()
            .join(", ")
    }
    fn inputs(&self) -> String {
        self.info
            .inputs
            .iter()
            .map(|c| c.name)
            .collect::<Vec<_>>()
            .join(", ")
    }
    fn outputs(&self) -> String {
        self.info
            .outputs
            .iter()
            .filter_map(|&s| self.info.states.get(s).copied())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// A place in a map: an entry's key, an entry's value, or the map as a whole.
#[derive(Clone, Copy, Debug)]
enum InMap<'a> {
    Key(&'a str),
    Value(&'a str),
    Whole,
}

/// The path of `place` in the map at `base`.
fn map_path<'a>(base: &[Step<'a>], place: InMap<'a>) -> Vec<Step<'a>> {
    let mut path = base.to_vec();
    match place {
        InMap::Key(k) => path.push(Step::Key(k)),
        InMap::Value(k) => path.push(Step::Value(k)),
        InMap::Whole => {}
    }
    path
}

/// True if `a` and `b` are the same value, NaN included (compared by their printed form,
/// which is exact for floats).
fn same<T: Debug>(a: &T, b: &T) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// Where the errors of the controller or filter section go: a value the study file gives, at
/// its place in the file; a value from the command line (which replaces the file's), at the
/// argument.
struct Section<'a> {
    src: Source<'a>,
    /// The section's field in the study (`controller`).
    name: &'static str,
    /// The command-line argument laid over it (`--controller`).
    arg: &'static str,
    /// The law whose `by_law` entry in the file is laid over the section, if any: a value the
    /// entry writes is pointed at there.
    law_entry: Option<&'static str>,
}

impl Section<'_> {
    /// An error at `path` inside the section if `from_file`, else at the argument.
    fn error(&self, from_file: bool, path: &[Step<'_>], message: String) -> StudyError {
        if from_file {
            let mut p = vec![Step::Field(self.name)];
            if let (Some(law), Some(first)) = (self.law_entry, path.first()) {
                let mut inside = vec![
                    Step::Field(self.name),
                    Step::Field("by_law"),
                    Step::Value(law),
                ];
                inside.push(*first);
                if self.src.reaches(&inside) {
                    p = inside;
                    p.extend_from_slice(&path[1..]);
                    return self.src.error(&p, message);
                }
            }
            p.extend_from_slice(path);
            self.src.error(&p, message)
        } else {
            StudyError::Invalid {
                at: self.arg.to_string(),
                message,
            }
        }
    }

    /// An error at the section itself (a setting it lacks).
    fn whole(&self, message: String) -> StudyError {
        self.error(true, &[], message)
    }

    /// An error at field `field`, whose value in the file is `file` and in force `now`.
    fn field<T: Debug>(&self, field: &str, file: &T, now: &T, message: String) -> StudyError {
        self.error(same(file, now), &[Step::Field(field)], message)
    }

    /// An error at `place` in map field `field`, whose entries in the file are `file` and in
    /// force `now`.
    fn entry<V: Debug>(
        &self,
        field: &str,
        file: Option<&UniqueMap<V>>,
        now: &UniqueMap<V>,
        place: InMap<'_>,
        message: String,
    ) -> StudyError {
        let from_file = match place {
            InMap::Key(k) => file.is_some_and(|m| m.get(k).is_some()),
            InMap::Value(k) => file.is_some_and(|m| match (m.get(k), now.get(k)) {
                (Some(a), Some(b)) => same(a, b),
                _ => false,
            }),
            InMap::Whole => file.is_some(),
        };
        self.error(from_file, &map_path(&[Step::Field(field)], place), message)
    }
}

/// Resolves `map` (state name -> value) into a state-sized array; `missing` fills states left
/// out, or (`None`) makes a missing state an error. `at` makes the error at a place in `map`.
fn states_array<const NX: usize>(
    names: &Names,
    what: &str,
    map: &UniqueMap<f64>,
    missing: Option<f64>,
    at: &dyn Fn(InMap<'_>, String) -> StudyError,
) -> Result<[f64; NX], StudyError> {
    let mut out = [f64::NAN; NX];
    for (k, v) in map.iter() {
        let i = names.state(k).ok_or_else(|| {
            at(
                InMap::Key(k),
                format!(
                    "{what} names an unknown state `{k}` (the model's states: {}).",
                    names.states()
                ),
            )
        })?;
        if !v.is_finite() {
            return Err(at(
                InMap::Value(k),
                format!("{what}: `{k}` must be a finite number, got {v}."),
            ));
        }
        out[i] = *v;
    }
    for (i, slot) in out.iter_mut().enumerate() {
        if slot.is_nan() {
            *slot = missing.ok_or_else(|| {
                at(
                    InMap::Whole,
                    format!(
                        "{what} has no value for state `{}`; every state needs one.",
                        names.info.states[i]
                    ),
                )
            })?;
        }
    }
    Ok(out)
}

/// Resolves the scenarios, noise and initial estimate of `file` for model `M`.
pub fn resolve<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    path: &str,
    text: &str,
    file: StudyFile,
) -> Result<Study<NQ, NX, NU, NY>, StudyError>
where
    M: CraneModel<NQ, NX, NU>,
{
    resolve_described::<NQ, NX, NU, NY>(M::info(), path, text, file)
}

/// [`resolve`] for the model `info` describes. The study reads nothing of a model but its
/// description, so this is compiled once per set of dimensions, not once per model.
pub fn resolve_described<const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    info: &'static ModelInfo,
    path: &str,
    text: &str,
    file: StudyFile,
) -> Result<Study<NQ, NX, NU, NY>, StudyError> {
    use Step::{Field, Item};
    let src = Source { path, text };
    let names = Names { info };
    let bad = |path: &[Step<'_>], message: String| src.error(path, message);
    // The errors at a place in the map at `base`.
    let in_map = |base: &[Step<'_>], place: InMap<'_>, message: String| {
        src.error(&map_path(base, place), message)
    };
    if !(file.ts.is_finite() && file.ts > 0.0) {
        return Err(bad(
            &[Field("ts")],
            format!(
                "`ts` must be a positive number of seconds, got {}.",
                file.ts
            ),
        ));
    }
    if !(1..=1000).contains(&file.plant_substeps) {
        return Err(bad(
            &[Field("plant_substeps")],
            format!(
                "`plant_substeps` must be 1 to 1000, got {}.",
                file.plant_substeps
            ),
        ));
    }
    let noise_at = [Field("noise")];
    let mut noise = [f64::NAN; NY];
    for (k, v) in file.noise.iter() {
        let i = names.output(k).ok_or_else(|| {
            in_map(
                &noise_at,
                InMap::Key(k),
                format!(
                    "`noise` names `{k}`, which is not a measured output (the model measures: {}).",
                    names.outputs()
                ),
            )
        })?;
        if !(v.is_finite() && *v >= 0.0) {
            return Err(in_map(
                &noise_at,
                InMap::Value(k),
                format!("the noise of `{k}` must be a finite standard deviation >= 0, got {v}."),
            ));
        }
        noise[i] = *v;
    }
    if let Some(i) = noise.iter().position(|v| v.is_nan()) {
        return Err(bad(
            &noise_at,
            format!(
                "`noise` has no value for the measured output `{}`.",
                names.info.states[names.info.outputs[i]]
            ),
        ));
    }
    if file.tests.is_empty() {
        return Err(bad(&[Field("tests")], "the study has no tests.".into()));
    }
    let mut scenarios = Vec::new();
    for (n, t) in file.tests.iter().enumerate() {
        let test = [Field("tests"), Item(n)];
        // The errors at `path` inside this test.
        let here = |path: &[Step<'_>], message: String| {
            let mut p = test.to_vec();
            p.extend_from_slice(path);
            src.error(&p, message)
        };
        let in_test_map = |path: &[Step<'_>], place: InMap<'_>, message: String| {
            here(&map_path(path, place), message)
        };
        if t.name.is_empty()
            || !t
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(here(&[Field("name")], format!("test {}: the name `{}` must be letters, digits, `_` or `-` (it names output files).", n + 1, t.name)));
        }
        if file.tests[..n].iter().any(|o| o.name == t.name) {
            return Err(here(
                &[Field("name")],
                format!("two tests are named `{}`.", t.name),
            ));
        }
        if !(t.duration.is_finite() && t.duration > 0.0 && t.duration <= 1e5) {
            return Err(here(
                &[Field("duration")],
                format!(
                    "test `{}`: `duration` must be in (0, 1e5] seconds, got {}.",
                    t.name, t.duration
                ),
            ));
        }
        let what = format!("test `{}`", t.name);
        let x0 = states_array::<NX>(&names, &format!("{what} x0"), &t.x0, Some(0.0), &|p, m| {
            in_test_map(&[Field("x0")], p, m)
        })?;
        let setpoint = format!("{what} setpoint");
        let reference = match &t.reference {
            ReferenceSpec::Constant(m) => Reference::Constant(states_array::<NX>(
                &names,
                &setpoint,
                m,
                Some(0.0),
                &|p, m| in_test_map(&[Field("reference"), Item(0)], p, m),
            )?),
            ReferenceSpec::Steps(steps) => {
                if steps.is_empty() {
                    return Err(here(
                        &[Field("reference"), Item(0)],
                        format!("{what}: `Steps` needs at least one setpoint."),
                    ));
                }
                let mut out = Vec::new();
                for (i, (start, m)) in steps.iter().enumerate() {
                    let step = [Field("reference"), Item(0), Item(i)];
                    if !start.is_finite() || (i > 0 && *start < steps[i - 1].0) {
                        return Err(here(
                            &[step[0], step[1], step[2], Item(0)],
                            format!("{what}: step start times must be finite and increasing, got {start}."),
                        ));
                    }
                    let x = states_array::<NX>(&names, &setpoint, m, Some(0.0), &|p, m| {
                        in_test_map(&[step[0], step[1], step[2], Item(1)], p, m)
                    })?;
                    out.push((*start, x));
                }
                Reference::Steps(out)
            }
            ReferenceSpec::Sinusoids { base, waves } => {
                let base = states_array::<NX>(
                    &names,
                    &format!("{what} base"),
                    base,
                    Some(0.0),
                    &|p, m| in_test_map(&[Field("reference"), Field("base")], p, m),
                )?;
                let mut out = Vec::new();
                for (i, w) in waves.iter().enumerate() {
                    let at = |field: &str, message: String| {
                        here(
                            &[Field("reference"), Field("waves"), Item(i), Field(field)],
                            message,
                        )
                    };
                    let coordinate = names.coordinate(&w.coordinate).ok_or_else(|| {
                        at("coordinate", format!("{what}: a wave names an unknown coordinate `{}` (the model's coordinates: {}).", w.coordinate, names.coordinates()))
                    })?;
                    if !w.amplitude.is_finite() {
                        return Err(at(
                            "amplitude",
                            format!(
                                "{what}: a wave's amplitude must be finite, got {}.",
                                w.amplitude
                            ),
                        ));
                    }
                    if !(w.period.is_finite() && w.period > 0.0) {
                        return Err(at(
                            "period",
                            format!(
                                "{what}: a wave's period must be a finite number of seconds > 0, got {}.",
                                w.period
                            ),
                        ));
                    }
                    if !w.phase.is_finite() {
                        return Err(at(
                            "phase",
                            format!("{what}: a wave's phase must be finite, got {}.", w.phase),
                        ));
                    }
                    out.push(Sinusoid {
                        coordinate,
                        amplitude: w.amplitude,
                        period: w.period,
                        phase: w.phase,
                    });
                }
                Reference::Sinusoids { base, waves: out }
            }
        };
        let mut disturbances = Vec::new();
        for (i, p) in t.disturbances.iter().enumerate() {
            let pulse = [Field("disturbances"), Item(i)];
            let at =
                |field: &str, message: String| here(&[pulse[0], pulse[1], Field(field)], message);
            let force_at = [pulse[0], pulse[1], Field("force")];
            let mut force = [0.0; NQ];
            for (k, v) in p.force.iter() {
                let i = names.coordinate(k).ok_or_else(|| {
                    in_test_map(&force_at, InMap::Key(k), format!("{what}: a disturbance names an unknown coordinate `{k}` (the model's coordinates: {}).", names.coordinates()))
                })?;
                if !v.is_finite() {
                    return Err(in_test_map(
                        &force_at,
                        InMap::Value(k),
                        format!("{what}: the disturbance on `{k}` must be finite, got {v}."),
                    ));
                }
                force[i] = *v;
            }
            if !p.start.is_finite() {
                return Err(at(
                    "start",
                    format!(
                        "{what}: a disturbance's start must be finite, got {}.",
                        p.start
                    ),
                ));
            }
            if !(p.duration.is_finite() && p.duration >= 0.0) {
                return Err(at(
                    "duration",
                    format!(
                        "{what}: a disturbance's duration must be a finite number of seconds >= 0, got {}.",
                        p.duration
                    ),
                ));
            }
            disturbances.push(DisturbancePulse {
                start: p.start,
                duration: p.duration,
                force,
            });
        }
        let mut load = Vec::new();
        if let Some(map) = &t.load {
            for (k, v) in map.iter() {
                let i = names.input(k).ok_or_else(|| {
                    in_test_map(
                        &[Field("load")],
                        InMap::Key(k),
                        format!(
                            "{what}: `load` names an unknown input `{k}` (the model's inputs: {}).",
                            names.inputs()
                        ),
                    )
                })?;
                if !v.is_finite() {
                    return Err(in_test_map(
                        &[Field("load")],
                        InMap::Value(k),
                        format!("{what}: the load on `{k}` must be finite, got {v}."),
                    ));
                }
                load.push((i, *v));
            }
        }
        let sensor_fault = t
            .sensor_fault
            .as_ref()
            .map(|f| {
                resolve_sensor_fault(names.info, f, &|field, m| {
                    here(
                        &[Field("sensor_fault"), Field(field)],
                        format!("{what}: {m}"),
                    )
                })
            })
            .transpose()?;
        let wind = t
            .wind
            .as_ref()
            .map(|w| {
                resolve_wind(names.info, w, &|path, m| {
                    let mut p = vec![Field("wind")];
                    p.extend_from_slice(path);
                    here(&p, format!("{what}: {m}"))
                })
            })
            .transpose()?;
        let delay = t.delay.unwrap_or(0);
        if delay > MAX_DELAY {
            return Err(here(
                &[Field("delay")],
                format!("{what}: the measurement delay must be at most {MAX_DELAY} periods, got {delay}."),
            ));
        }
        let mut plant = Vec::new();
        if let Some(map) = &t.plant {
            for (k, v) in map.iter() {
                let Some(i) = names.info.params.iter().position(|p| p.name == k.as_str()) else {
                    let known: Vec<_> = names.info.params.iter().map(|p| p.name).collect();
                    return Err(in_test_map(
                        &[Field("plant")],
                        InMap::Key(k),
                        format!(
                            "{what}: `plant` names an unknown parameter `{k}` (the model's parameters: {}).",
                            known.join(", ")
                        ),
                    ));
                };
                let info = &names.info.params[i];
                if !(v.is_finite() && info.admissible.contains(*v)) {
                    return Err(in_test_map(
                        &[Field("plant")],
                        InMap::Value(k),
                        format!(
                            "{what}: the plant's `{k}` = {v} is outside its admissible set ({}).",
                            info.admissible
                        ),
                    ));
                }
                plant.push((i, *v));
            }
        }
        scenarios.push(Scenario {
            name: t.name.clone(),
            description: t.description.clone(),
            duration: t.duration,
            x0,
            reference,
            disturbances,
            load,
            sensor_fault,
            wind,
            delay,
            plant,
        });
    }
    if let Some(s) = &file.sweep {
        if !names.info.params.iter().any(|p| p.name == s.parameter) {
            let known: Vec<_> = names.info.params.iter().map(|p| p.name).collect();
            return Err(bad(
                &[Field("sweep"), Field("parameter")],
                format!(
                    "the sweep changes `{}`, which is not a parameter of the model (it has: {}).",
                    s.parameter,
                    known.join(", ")
                ),
            ));
        }
        if s.test == 0 || s.test > scenarios.len() {
            return Err(bad(
                &[Field("sweep"), Field("test")],
                format!(
                    "the sweep runs test {}, but the study has tests 1 to {}.",
                    s.test,
                    scenarios.len()
                ),
            ));
        }
        if let Some((i, d)) = s
            .deltas
            .iter()
            .enumerate()
            .find(|(_, d)| !(d.is_finite() && **d > -100.0))
        {
            return Err(bad(
                &[Field("sweep"), Field("deltas"), Item(i)],
                format!("sweep changes must be finite and above -100 %, got {d}."),
            ));
        }
    }
    let initial_estimate = match file.initial_estimate {
        InitialEstimateSpec::FirstMeasurement => InitialEstimate::FirstMeasurement,
        InitialEstimateSpec::TrueState => InitialEstimate::TrueState,
    };
    // The controller and filter sections must resolve too, so that a bad file fails here.
    let study = Study {
        path: path.to_string(),
        text: text.to_string(),
        file,
        scenarios,
        noise,
        initial_estimate,
    };
    resolve_filter_described::<NQ, NX, NU, NY>(info, &study, &study.file.filter)?;
    Ok(study)
}

impl<const NQ: usize, const NX: usize, const NU: usize, const NY: usize> Study<NQ, NX, NU, NY> {
    fn source(&self) -> Source<'_> {
        Source {
            path: &self.path,
            text: &self.text,
        }
    }

    /// Test `n` (1-based).
    pub fn scenario(&self, n: usize) -> Result<&Scenario<NQ, NX>, StudyError> {
        n.checked_sub(1)
            .and_then(|i| self.scenarios.get(i))
            .ok_or(StudyError::UnknownTest {
                n,
                available: self.scenarios.len(),
            })
    }
}

/// Every `by_law` entry (of the file and of the command line) names a known law and sets
/// neither `law` nor `by_law` itself.
fn check_by_law(
    sec: &Section<'_>,
    file: &ControllerSpec,
    spec: &ControllerSpec,
) -> Result<(), StudyError> {
    let Some(entries) = &spec.by_law else {
        return Ok(());
    };
    let file_entries = file.by_law.as_ref();
    for (name, entry) in entries.iter() {
        let at = |place: InMap<'_>, message: String| {
            sec.entry("by_law", file_entries, entries, place, message)
        };
        if Law::from_name(name).is_none() {
            return Err(at(
                InMap::Key(name),
                format!(
                    "`by_law` names an unknown law `{name}` (known: {}).",
                    Law::names()
                ),
            ));
        }
        if entry.law.is_some() || entry.by_law.is_some() {
            return Err(at(
                InMap::Value(name),
                format!(
                    "the `by_law` entry of `{name}` holds settings of that law only: it cannot set `law` or `by_law`."
                ),
            ));
        }
    }
    Ok(())
}

/// The controller settings of `spec` for model `M` with parameters `params` (used for
/// `rho_factor` and the equilibrium input at the setpoint of test 1).
///
/// The four laws of the H-infinity family read [`ControllerParams`] from the section; a law
/// with a parameter type of its own reads its fields here, after the law's name is known,
/// and returns its [`LawSettings`] variant. The `by_law` entries of the other laws are
/// resolved too (and dropped), so that a bad entry fails whichever law runs.
pub fn resolve_controller<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    study: &Study<NQ, NX, NU, NY>,
    spec: &ControllerSpec,
    params: &M::Params,
) -> Result<LawSettings<NX, NU>, StudyError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let settings = resolve_law::<M, NQ, NX, NU, NY>(study, spec, params)?;
    for (name, _) in spec.by_law.iter().flat_map(|m| m.iter()) {
        if name != settings.law().name() {
            let mut other = spec.clone();
            other.law = Some(name.clone());
            resolve_law::<M, NQ, NX, NU, NY>(study, &other, params)?;
        }
    }
    Ok(settings)
}

/// [`resolve_controller`] for the law `spec` names only.
fn resolve_law<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    study: &Study<NQ, NX, NU, NY>,
    spec: &ControllerSpec,
    params: &M::Params,
) -> Result<LawSettings<NX, NU>, StudyError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let names = Names { info: M::info() };
    let whole_file = &study.file.controller;
    let mut sec = Section {
        src: study.source(),
        name: "controller",
        arg: "--controller",
        law_entry: None,
    };
    let law_name = spec.law.as_deref().unwrap_or("hinf");
    let law = Law::from_name(law_name).ok_or_else(|| {
        sec.field(
            "law",
            &whole_file.law,
            &spec.law,
            format!(
                "unknown control law `{law_name}` (known: {}).",
                Law::names()
            ),
        )
    })?;
    check_by_law(&sec, whole_file, spec)?;
    // From here on the settings are the law's own: its `by_law` entry laid over the rest,
    // and an error in a value the entry gives points at the entry.
    let file = &whole_file.for_law(law.name());
    let spec = &spec.for_law(law.name());
    sec.law_entry = whole_file
        .by_law
        .as_ref()
        .and_then(|m| m.get(law.name()))
        .map(|_| law.name());
    // The shaper of the law `shaped`; read (and checked) whatever the law, so that a study
    // naming a bad shaper fails for every law `crane compare` runs on it.
    let shaper_kind = spec
        .shaper
        .as_deref()
        .map(|name| {
            ShaperKind::from_name(name).ok_or_else(|| {
                sec.field(
                    "shaper",
                    &file.shaper,
                    &spec.shaper,
                    format!("`shaper` must be \"zv\" or \"zvd\", got \"{name}\"."),
                )
            })
        })
        .transpose()?;
    let shaper_modes = spec
        .shaper_modes
        .as_deref()
        .map(|name| {
            ModeSource::from_name(name).ok_or_else(|| {
                sec.field(
                    "shaper_modes",
                    &file.shaper_modes,
                    &spec.shaper_modes,
                    format!(
                        "`shaper_modes` must be \"free\", \"held\" or \"closed_loop\", got \"{name}\"."
                    ),
                )
            })
        })
        .transpose()?;
    let q_map = spec.q.as_ref().ok_or_else(|| {
        sec.whole("the controller needs `q`, the diagonal of the state weight.".into())
    })?;
    let q_at =
        |place: InMap<'_>, message: String| sec.entry("q", file.q.as_ref(), q_map, place, message);
    let q = states_array::<NX>(&names, "`q`", q_map, None, &q_at)?;
    if let Some((k, v)) = q_map.iter().find(|(_, v)| **v < 0.0) {
        return Err(q_at(
            InMap::Value(k),
            format!("the weights in `q` must be >= 0, got {v}."),
        ));
    }
    let r = spec
        .r
        .ok_or_else(|| sec.whole("the controller needs `r`, the input weight.".into()))?;
    if !(r.is_finite() && r > 0.0) {
        return Err(sec.field(
            "r",
            &file.r,
            &spec.r,
            format!("`r` must be a finite number > 0, got {r}."),
        ));
    }
    let q = SMatrix::from_diagonal(&SVector::<f64, NX>::from(q));
    let l = SMatrix::<f64, NX, NX>::identity();
    let point = match &spec.disturbance_point {
        Some(name) => Some(
            names
                .info
                .points
                .iter()
                .position(|p| p == name)
                .ok_or_else(|| {
                    sec.field(
                        "disturbance_point",
                        &file.disturbance_point,
                        &spec.disturbance_point,
                        format!(
                            "`disturbance_point` names an unknown point `{name}` (the model's named points: {}).",
                            if names.info.points.is_empty() {
                                "none".to_string()
                            } else {
                                names.info.points.join(", ")
                            }
                        ),
                    )
                })?,
        ),
        None => None,
    };
    let channel = match spec.disturbance_channel.as_deref() {
        None | Some("identity") => DisturbanceChannel::Fixed,
        Some("wind") => {
            let at = |message| {
                sec.field(
                    "disturbance_channel",
                    &file.disturbance_channel,
                    &spec.disturbance_channel,
                    message,
                )
            };
            let point = match point {
                Some(p) => p,
                None => names
                    .info
                    .points
                    .iter()
                    .position(|p| *p == "payload")
                    .ok_or_else(|| {
                        at("the `wind` channel acts on the point `payload`, which the model does not name; give `disturbance_point`.".to_string())
                    })?,
            };
            if names.info.points.len() > crane_runtime::control::channel::MAX_POINTS {
                return Err(at(format!(
                    "the `wind` channel supports models with at most {} named points.",
                    crane_runtime::control::channel::MAX_POINTS
                )));
            }
            DisturbanceChannel::PointForce { point }
        }
        Some(other) => {
            return Err(sec.field(
                "disturbance_channel",
                &file.disturbance_channel,
                &spec.disturbance_channel,
                format!("`disturbance_channel` must be \"identity\" or \"wind\", got \"{other}\"."),
            ))
        }
    };
    let rho = match (spec.rho, spec.rho_factor) {
        _ if law.is_lqr() => f64::INFINITY,
        (Some(_), Some(_)) => {
            return Err(sec.field(
                "rho_factor",
                &file.rho_factor,
                &spec.rho_factor,
                "give either `rho` or `rho_factor`, not both.".into(),
            ))
        }
        (None, None) => {
            return Err(sec.whole("the controller needs `rho` (or `rho_factor`).".into()))
        }
        (Some(rho), None) => {
            if !(rho.is_finite() && rho > 0.0) {
                return Err(sec.field(
                    "rho",
                    &file.rho,
                    &spec.rho,
                    format!("`rho` must be a finite number > 0, got {rho}."),
                ));
            }
            rho
        }
        (None, Some(k)) => {
            let at = |message| sec.field("rho_factor", &file.rho_factor, &spec.rho_factor, message);
            if !(k.is_finite() && k > 1.0) {
                return Err(at(format!(
                    "`rho_factor` must be a finite number > 1, got {k}."
                )));
            }
            let rho0 = rho_min_at_setpoint::<M, NQ, NX, NU, NY>(study, params, &q, r, channel)
                .map_err(at)?;
            k * rho0
        }
    };
    let mut limits: [(f64, f64); NU] = core::array::from_fn(|i| {
        names
            .info
            .inputs
            .get(i)
            .and_then(|inp| inp.limits)
            .unwrap_or((f64::NEG_INFINITY, f64::INFINITY))
    });
    if let Some(map) = &spec.limits {
        let at = |place: InMap<'_>, message: String| {
            sec.entry("limits", file.limits.as_ref(), map, place, message)
        };
        for (k, (lo, hi)) in map.iter() {
            let i = names.input(k).ok_or_else(|| {
                at(
                    InMap::Key(k),
                    format!(
                        "`limits` names an unknown input `{k}` (the model's inputs: {}).",
                        names.inputs()
                    ),
                )
            })?;
            if lo.is_nan() || hi.is_nan() || lo >= hi {
                return Err(at(
                    InMap::Value(k),
                    format!("the limits of `{k}` must satisfy lo < hi, got ({lo}, {hi})."),
                ));
            }
            limits[i] = (*lo, *hi);
        }
    }
    let error_limits = match &spec.error_limits {
        Some(map) => {
            let at = |place: InMap<'_>, message: String| {
                sec.entry(
                    "error_limits",
                    file.error_limits.as_ref(),
                    map,
                    place,
                    message,
                )
            };
            let e = states_array::<NX>(&names, "`error_limits`", map, Some(f64::INFINITY), &at)?;
            if let Some((k, v)) = map.iter().find(|(_, v)| !(**v > 0.0)) {
                return Err(at(
                    InMap::Value(k),
                    format!("error limits must be > 0, got {v}."),
                ));
            }
            Some(e)
        }
        None => None,
    };
    let mut params = ControllerParams {
        q,
        r,
        rho,
        l,
        ts: study.file.ts,
        limits: Some(limits),
        feedforward: spec.feedforward.unwrap_or(false),
        error_limits,
        integral_time: match spec.integral_time {
            Some(0.0) => None,
            Some(t) if !(t.is_finite() && t > 0.0) => {
                return Err(sec.field(
                    "integral_time",
                    &file.integral_time,
                    &spec.integral_time,
                    format!(
                        "`integral_time` must be a number of seconds > 0 (or 0 for none), got {t}."
                    ),
                ));
            }
            t => t,
        },
        disturbance_feedforward: spec.disturbance_feedforward.unwrap_or(true),
        linearize_at: match spec.linearize_at.as_deref() {
            None | Some("last_input") => LinearizationInput::LastInput,
            Some("reference") => LinearizationInput::Reference,
            Some(other) => {
                return Err(sec.field(
                    "linearize_at",
                    &file.linearize_at,
                    &spec.linearize_at,
                    format!(
                        "`linearize_at` must be \"last_input\" or \"reference\", got \"{other}\"."
                    ),
                ))
            }
        },
        riccati: RiccatiParams::default(),
        rho_backoff: RhoBackoff::default(),
        disturbance_channel: DisturbanceChannel::Fixed,
    };
    params.disturbance_channel = channel;
    if law == Law::Paper {
        params.disturbance_feedforward = false;
        params.linearize_at = LinearizationInput::LastInput;
        params.error_limits = None;
        params.feedforward = false;
        params.integral_time = None;
        params.limits = Some([(f64::NEG_INFINITY, f64::INFINITY); NU]);
    }
    if law == Law::Nmpc {
        return Ok(LawSettings::Nmpc(nmpc_params::<M, NQ, NX, NU>(
            &params, spec, file, &sec,
        )?));
    }
    let mut settings = LawSettings::with_params(law, params);
    if let LawSettings::Shaped(_, shaper) = &mut settings {
        if let Some(kind) = shaper_kind {
            shaper.kind = kind;
        }
        if let Some(source) = shaper_modes {
            shaper.source = source;
        }
    }
    Ok(settings)
}

/// The settings of the law `nmpc`: the weights, limits, period and disturbance cancellation of
/// `base` (the section's common settings), its own fields of `spec`, the defaults of
/// [`NmpcParams`] for the rest.
fn nmpc_params<M, const NQ: usize, const NX: usize, const NU: usize>(
    base: &ControllerParams<NX, NU>,
    spec: &ControllerSpec,
    file: &ControllerSpec,
    sec: &Section<'_>,
) -> Result<NmpcParams<NX, NU>, StudyError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut p = NmpcParams::<NX, NU> {
        q: base.q,
        r: base.r,
        limits: base.limits,
        ts: base.ts,
        disturbance_feedforward: base.disturbance_feedforward,
        ..NmpcParams::default()
    };
    if let Some(h) = spec.horizon {
        if !(h.is_finite() && h > 0.0) {
            return Err(sec.field(
                "horizon",
                &file.horizon,
                &spec.horizon,
                format!("`horizon` must be a number of seconds > 0, got {h}."),
            ));
        }
        p.horizon = h;
    }
    if let Some(n) = spec.intervals {
        if !(1..=MAX_INTERVALS).contains(&n) {
            return Err(sec.field(
                "intervals",
                &file.intervals,
                &spec.intervals,
                format!("`intervals` must be 1 to {MAX_INTERVALS}, got {n}."),
            ));
        }
        p.intervals = n;
    }
    if let Some(name) = spec.mode.as_deref() {
        p.mode = NmpcMode::from_name(name).ok_or_else(|| {
            sec.field(
                "mode",
                &file.mode,
                &spec.mode,
                format!("`mode` must be \"rti\" or \"sqp\", got \"{name}\"."),
            )
        })?;
    }
    if let Some(n) = spec.max_iterations {
        if n == 0 {
            return Err(sec.field(
                "max_iterations",
                &file.max_iterations,
                &spec.max_iterations,
                "`max_iterations` must be at least 1.".into(),
            ));
        }
        p.max_iterations = n;
    }
    if let Some(t) = spec.tolerance {
        if !(t.is_finite() && t > 0.0) {
            return Err(sec.field(
                "tolerance",
                &file.tolerance,
                &spec.tolerance,
                format!("`tolerance` must be > 0, got {t}."),
            ));
        }
        p.tolerance = t;
    }
    if spec.soft_ranges == Some(true) {
        p.soft = Some(coordinate_ranges::<M, NQ, NX, NU>(
            crate::ocp::SOFT_L1,
            crate::ocp::SOFT_L2,
        ));
    }
    if let Some(name) = spec.qp_solver.as_deref() {
        p.qp_solver = QpSolverKind::from_name(name).ok_or_else(|| {
            sec.field(
                "qp_solver",
                &file.qp_solver,
                &spec.qp_solver,
                format!("`qp_solver` must be \"riccati\" or \"clarabel\", got \"{name}\"."),
            )
        })?;
    }
    p.validate::<M, NQ>().map_err(|e| {
        sec.whole(format!(
            "the NMPC settings are unusable: {}.",
            crate::error::clause(e)
        ))
    })?;
    Ok(p)
}

/// `rho_min` at the setpoint of test 1 with its equilibrium input.
pub fn rho_min_at_setpoint<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    study: &Study<NQ, NX, NU, NY>,
    params: &M::Params,
    q: &SMatrix<f64, NX, NX>,
    r: f64,
    channel: DisturbanceChannel,
) -> Result<f64, String>
where
    M: CraneModel<NQ, NX, NU>,
{
    let first = study.scenarios.first().ok_or("the study has no tests")?;
    let x = first.reference.at(0.0).0;
    let u = equilibrium_input::<M, NQ, NX, NU>(params, &x).map_err(|e| {
        format!(
            "no equilibrium input at the setpoint of test 1: {}.",
            crate::error::clause(e)
        )
    })?;
    let lin = M::linearize(params, &x, &u).map_err(|e| {
        format!(
            "the model cannot be linearized at the setpoint of test 1: {}.",
            crate::error::clause(e)
        )
    })?;
    let l = ControllerParams::<NX, NU> {
        disturbance_channel: channel,
        ..ControllerParams::default()
    }
    .channel_at::<M, NQ>(params, &SVector::from(x))
    .map_err(|e| {
        format!(
            "the disturbance channel cannot be formed at the setpoint of test 1: {}.",
            crate::error::clause(e)
        )
    })?;
    rho_min(&lin.a, &lin.b, q, r, &l, &RhoMinParams::default()).map_err(|e| {
        format!(
            "rho_min could not be found at the setpoint of test 1: {}.",
            crate::error::clause(e)
        )
    })
}

/// The input-disturbance estimate of `spec` (`None` unless `disturbance` is given): a random
/// walk per input with standard deviation growing by `disturbance[j]` per square root of a
/// second, starting from `disturbance_initial[j]` (default: 30 times the rate). Inputs
/// left out are not estimated (rate 0, a negligible initial variance).
pub fn resolve_disturbance_model<
    M,
    const NQ: usize,
    const NX: usize,
    const NU: usize,
    const NY: usize,
>(
    study: &Study<NQ, NX, NU, NY>,
    spec: &FilterSpec,
) -> Result<Option<InputDisturbanceModel<NU>>, StudyError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let file = &study.file.filter;
    let sec = Section {
        src: study.source(),
        name: "filter",
        arg: "--filter",
        law_entry: None,
    };
    let Some(rates) = &spec.disturbance else {
        if spec.disturbance_initial.is_some() {
            return Err(sec.field(
                "disturbance_initial",
                &file.disturbance_initial,
                &spec.disturbance_initial,
                "`disturbance_initial` needs `disturbance` (the rates).".into(),
            ));
        }
        return Ok(None);
    };
    let inputs = M::info().inputs;
    let by_input = |what: &str,
                    in_file: Option<&UniqueMap<f64>>,
                    m: &UniqueMap<f64>|
     -> Result<[Option<f64>; NU], StudyError> {
        let mut out = [None; NU];
        for (k, v) in m.iter() {
            let j = inputs.iter().position(|u| u.name == k).ok_or_else(|| {
                sec.entry(
                    what,
                    in_file,
                    m,
                    InMap::Key(k),
                    format!(
                        "`{what}` names `{k}`, which is not an input (the model's inputs: {}).",
                        inputs.iter().map(|u| u.name).collect::<Vec<_>>().join(", ")
                    ),
                )
            })?;
            if !(v.is_finite() && *v >= 0.0) {
                return Err(sec.entry(
                    what,
                    in_file,
                    m,
                    InMap::Value(k),
                    format!("`{what}` of `{k}` must be a finite number >= 0, got {v}."),
                ));
            }
            out[j] = Some(*v);
        }
        Ok(out)
    };
    let rate = by_input("disturbance", file.disturbance.as_ref(), rates)?;
    let initial = match &spec.disturbance_initial {
        Some(m) => by_input("disturbance_initial", file.disturbance_initial.as_ref(), m)?,
        None => [None; NU],
    };
    let rate_j = |j: usize| rate[j].unwrap_or(0.0);
    let initial_j = |j: usize| match initial[j].or(rate[j].map(|r| 30.0 * r)) {
        Some(s) if s > 0.0 => s,
        _ => 1e-6,
    };
    Ok(Some(InputDisturbanceModel::from_rates(
        core::array::from_fn(rate_j),
        core::array::from_fn(initial_j),
        study.file.ts,
    )))
}

/// The sensor-fault gate of a study that does not set `innovation_threshold`: a normalized
/// innovation of 1000 (a 32-sigma innovation) for 25 periods. A stuck or dead sensor on a
/// moving crane passes it within a second; the innovations of a plant that differs from the
/// model (a payload 50 % heavier, a load disturbance the filter is still taking up) stay
/// below it, while a 6-sigma gate (36) mistakes such a mismatch for a fault.
pub const DEFAULT_INNOVATION_THRESHOLD: f64 = 1000.0;

/// The filter settings of `spec`.
pub fn resolve_filter<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>(
    study: &Study<NQ, NX, NU, NY>,
    spec: &FilterSpec,
) -> Result<HinfFilterParams<NX, NY>, StudyError>
where
    M: CraneModel<NQ, NX, NU>,
{
    resolve_filter_described::<NQ, NX, NU, NY>(M::info(), study, spec)
}

/// [`resolve_filter`] for the model `info` describes (compiled once per set of dimensions).
pub fn resolve_filter_described<
    const NQ: usize,
    const NX: usize,
    const NU: usize,
    const NY: usize,
>(
    info: &'static ModelInfo,
    study: &Study<NQ, NX, NU, NY>,
    spec: &FilterSpec,
) -> Result<HinfFilterParams<NX, NY>, StudyError> {
    let names = Names { info };
    let file = &study.file.filter;
    let sec = Section {
        src: study.source(),
        name: "filter",
        arg: "--filter",
        law_entry: None,
    };
    let diagonal = |field: &str,
                    in_file: &Option<UniqueMap<f64>>,
                    map: &UniqueMap<f64>,
                    ok: fn(f64) -> bool,
                    rule: &str|
     -> Result<[f64; NX], StudyError> {
        let at = |place: InMap<'_>, message: String| {
            sec.entry(field, in_file.as_ref(), map, place, message)
        };
        let d = states_array::<NX>(&names, &format!("`{field}`"), map, None, &at)?;
        if let Some((k, v)) = map.iter().find(|(_, v)| !ok(**v)) {
            return Err(at(
                InMap::Value(k),
                format!("`{field}` must be {rule}, got {v}."),
            ));
        }
        Ok(d)
    };
    let q_f = match &spec.q_f {
        Some(m) => diagonal("q_f", &file.q_f, m, |v| v >= 0.0, ">= 0")?,
        None => core::array::from_fn(|k| if k % 2 == 0 { 1e-10 } else { 1e-7 }),
    };
    let p0 = match &spec.p0 {
        Some(m) => diagonal("p0", &file.p0, m, |v| v > 0.0, "> 0")?,
        None => core::array::from_fn(|k| if k % 2 == 0 { 1e-6 } else { 0.1 }),
    };
    let mut f = HinfFilterParams::diagonal(q_f, study.noise, p0);
    if let Some(m) = &spec.r {
        let at =
            |place: InMap<'_>, message: String| sec.entry("r", file.r.as_ref(), m, place, message);
        for (k, v) in m.iter() {
            let i = names.output(k).ok_or_else(|| {
                at(
                    InMap::Key(k),
                    format!(
                        "`r` names `{k}`, which is not a measured output (the model measures: {}).",
                        names.outputs()
                    ),
                )
            })?;
            if !(v.is_finite() && *v > 0.0) {
                return Err(at(
                    InMap::Value(k),
                    format!("`r` of `{k}` must be > 0, got {v}."),
                ));
            }
            f.r[(i, i)] = *v;
        }
    }
    if let Some(i) = (0..NY).find(|&i| !(f.r[(i, i)] > 0.0)) {
        // Only a zero noise leaves R without a positive entry: the error is at that noise.
        let output = names.info.states[names.info.outputs[i]];
        return Err(sec.src.error(
            &[Step::Field("noise"), Step::Value(output)],
            format!("the measurement noise covariance R must be positive: give a noise > 0 for `{output}`, or `filter.r`."),
        ));
    }
    if let Some(t) = spec.theta {
        if !(t.is_finite() && t >= 0.0) {
            return Err(sec.field(
                "theta",
                &file.theta,
                &spec.theta,
                format!("`theta` must be a finite number >= 0, got {t}."),
            ));
        }
        f.theta = t;
    }
    if let Some(m) = spec.existence_margin {
        if !(0.0..1.0).contains(&m) {
            return Err(sec.field(
                "existence_margin",
                &file.existence_margin,
                &spec.existence_margin,
                format!("`existence_margin` must lie in [0, 1), got {m}."),
            ));
        }
        f.existence_margin = m;
    }
    if let Some(b) = spec.theta_backoff {
        if !(b > 0.0 && b < 1.0) {
            return Err(sec.field(
                "theta_backoff",
                &file.theta_backoff,
                &spec.theta_backoff,
                format!("`theta_backoff` must lie in (0, 1), got {b}."),
            ));
        }
        f.theta_backoff = b;
    }
    if let Some(n) = spec.max_backoffs {
        if n > 1000 {
            return Err(sec.field(
                "max_backoffs",
                &file.max_backoffs,
                &spec.max_backoffs,
                format!("`max_backoffs` must be at most 1000, got {n}."),
            ));
        }
        f.max_backoffs = n;
    }
    let gate = InnovationGate::default();
    let threshold = spec
        .innovation_threshold
        .unwrap_or(DEFAULT_INNOVATION_THRESHOLD);
    let periods = spec.innovation_periods.unwrap_or(gate.periods);
    if !(threshold.is_finite() && threshold >= 0.0) {
        return Err(sec.field(
            "innovation_threshold",
            &file.innovation_threshold,
            &spec.innovation_threshold,
            format!("`innovation_threshold` must be a number >= 0 (0: off), got {threshold}."),
        ));
    }
    if !(1..=100_000).contains(&periods) {
        return Err(sec.field(
            "innovation_periods",
            &file.innovation_periods,
            &spec.innovation_periods,
            format!("`innovation_periods` must be 1 to 100000, got {periods}."),
        ));
    }
    f.innovation_gate = (threshold > 0.0).then_some(InnovationGate { threshold, periods });
    if let Some(n) = spec.substeps {
        if !(1..=1000).contains(&n) {
            return Err(sec.field(
                "substeps",
                &file.substeps,
                &spec.substeps,
                format!("`substeps` must be 1 to 1000, got {n}."),
            ));
        }
        f.substeps = n;
    }
    Ok(f)
}
