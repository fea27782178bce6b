//! Rust identifiers for model names.

use crate::ir::Var;
use crate::parse::ast::Model;

const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen", "f64",
];

/// Names the generated functions use for their own arguments and outputs (`T`: the scalar
/// type parameter of the generic functions).
const RESERVED: &[&str] = &[
    "p", "x", "u", "q", "qd", "out", "out_x", "out_a", "out_b", "i", "j", "v", "T",
];

/// A local variable name for a model identifier: the name itself unless it collides with a
/// keyword, an argument of the generated functions or a temporary (`t12`).
pub fn local(name: &str) -> String {
    let temp =
        name.len() > 1 && name.starts_with('t') && name[1..].chars().all(|c| c.is_ascii_digit());
    if KEYWORDS.contains(&name) || RESERVED.contains(&name) || temp {
        format!("{name}_")
    } else {
        name.to_string()
    }
}

/// A field name for a parameter.
pub fn field(name: &str) -> String {
    if KEYWORDS.contains(&name) {
        format!("{name}_")
    } else {
        name.to_string()
    }
}

/// The local name of leaf `v`.
pub fn leaf_name(model: &Model, v: Var) -> String {
    local(match v {
        Var::Param(i) => &model.params[i].name,
        Var::Coord(i) => &model.coordinates[i].name,
        Var::Vel(i) => &model.coordinates[i].velocity,
        Var::Input(i) => &model.inputs[i].name,
    })
}
