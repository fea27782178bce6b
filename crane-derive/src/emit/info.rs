//! The `ModelInfo` static: names, units, ranges, admissible sets, the model file's text and
//! the generated Rust as text.

use crate::parse::ast::{Admissible, Model};
use std::fmt::Write;

/// The name of the `ModelInfo` static of `ty`.
pub fn static_name(ty: &str) -> String {
    format!("__CRANE_MODEL_INFO_{}", ty.to_uppercase())
}

/// `crane_runtime::Admissible` as a constant expression.
fn admissible(a: Admissible) -> String {
    let path = "::crane_runtime::Admissible";
    match a {
        Admissible::Any => format!("{path}::Any"),
        Admissible::Positive => format!("{path}::Positive"),
        Admissible::Nonnegative => format!("{path}::Nonnegative"),
        Admissible::Range(lo, hi) => format!("{path}::Range {{ lo: {lo:?}, hi: {hi:?} }}"),
    }
}

/// `static __CRANE_MODEL_INFO_X: ModelInfo = ...;`, embedding `code` as `generated`.
pub fn emit(model: &Model, ty: &str, code: &str, source_abs: &str, source_path: &str) -> String {
    let mut w = String::new();
    let _ = writeln!(w, "#[doc(hidden)]");
    let _ = writeln!(w, "#[allow(non_upper_case_globals, clippy::all)]");
    let _ = writeln!(
        w,
        "static {}: ::crane_runtime::ModelInfo = ::crane_runtime::ModelInfo {{",
        static_name(ty)
    );
    let _ = writeln!(w, "    name: {:?},", model.name);
    let _ = writeln!(w, "    doc: {:?},", model.doc);
    let _ = writeln!(w, "    coordinates: &[");
    for c in &model.coordinates {
        let _ = writeln!(
            w,
            "        ::crane_runtime::CoordinateInfo {{ name: {:?}, velocity: {:?}, unit: {:?}, doc: {:?}, range: ({:?}, {:?}) }},",
            c.name, c.velocity, c.unit, c.doc, c.range.0, c.range.1
        );
    }
    let _ = writeln!(w, "    ],");
    let states: Vec<String> = model
        .coordinates
        .iter()
        .flat_map(|c| [format!("{:?}", c.name), format!("{:?}", c.velocity)])
        .collect();
    let _ = writeln!(w, "    states: &[{}],", states.join(", "));
    let _ = writeln!(w, "    inputs: &[");
    for i in &model.inputs {
        let limits = match i.limits {
            Some((lo, hi)) => format!("Some(({lo:?}, {hi:?}))"),
            None => "None".into(),
        };
        let _ = writeln!(
            w,
            "        ::crane_runtime::InputInfo {{ name: {:?}, drives: {}, unit: {:?}, doc: {:?}, limits: {limits} }},",
            i.name, i.drives, i.unit, i.doc
        );
    }
    let _ = writeln!(w, "    ],");
    let _ = writeln!(w, "    params: &[");
    for p in &model.params {
        let _ = writeln!(
            w,
            "        ::crane_runtime::ParamInfo {{ name: {:?}, default: {:?}, unit: {:?}, doc: {:?}, admissible: {} }},",
            p.name, p.default, p.unit, p.doc, admissible(p.admissible)
        );
    }
    let _ = writeln!(w, "    ],");
    let outputs: Vec<String> = model.outputs.iter().map(|o| o.to_string()).collect();
    let _ = writeln!(w, "    outputs: &[{}],", outputs.join(", "));
    let points: Vec<String> = model
        .points
        .iter()
        .map(|p| format!("{:?}", p.name))
        .collect();
    let _ = writeln!(w, "    points: &[{}],", points.join(", "));
    let _ = writeln!(w, "    source_path: {source_path:?},");
    let _ = writeln!(w, "    source: include_str!({source_abs:?}),");
    let _ = writeln!(w, "    generated: {code:?},");
    let _ = writeln!(w, "}};");
    // The bytes are what makes cargo re-run the macro when the model file changes.
    let _ = writeln!(w, "const _: &[u8] = include_bytes!({source_abs:?});");
    w
}
