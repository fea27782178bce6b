//! The `XParams` struct: one `pub f64` field per parameter, `Default` from the model file,
//! and `crane_runtime::Parameters` (indexed access; the declared admissible sets come from
//! the `ModelInfo` static).

use super::names;
use crate::parse::ast::Model;
use std::fmt::Write;

/// `pub struct {params}`, its `Default` and its `Parameters` implementation.
pub fn emit(w: &mut String, model: &Model, params: &str, info_static: &str, source_path: &str) {
    let _ = writeln!(
        w,
        "/// Parameters of the `{}` model (defaults from `{source_path}`).",
        model.name
    );
    let _ = writeln!(w, "#[derive(Clone, Copy, Debug, PartialEq)]");
    let _ = writeln!(w, "#[allow(non_snake_case, clippy::all)]");
    let _ = writeln!(w, "pub struct {params} {{");
    for p in &model.params {
        let _ = writeln!(w, "    /// {} [{}], {}.", p.doc, p.unit, p.admissible);
        let _ = writeln!(w, "    pub {}: f64,", names::field(&p.name));
    }
    let _ = writeln!(w, "}}\n");

    let _ = writeln!(w, "impl ::core::default::Default for {params} {{");
    let _ = writeln!(w, "    fn default() -> Self {{");
    let _ = writeln!(w, "        {params} {{");
    for p in &model.params {
        let _ = writeln!(w, "            {}: {:?},", names::field(&p.name), p.default);
    }
    let _ = writeln!(w, "        }}\n    }}\n}}\n");

    let _ = writeln!(w, "#[allow(clippy::all)]");
    let _ = writeln!(w, "impl ::crane_runtime::Parameters for {params} {{");
    let _ = writeln!(
        w,
        "    fn declared() -> &'static [::crane_runtime::ParamInfo] {{\n        {info_static}.params\n    }}\n"
    );
    let _ = writeln!(
        w,
        "    fn value(&self, index: usize) -> ::core::option::Option<f64> {{"
    );
    let _ = writeln!(w, "        match index {{");
    for (i, p) in model.params.iter().enumerate() {
        let _ = writeln!(
            w,
            "            {i} => ::core::option::Option::Some(self.{}),",
            names::field(&p.name)
        );
    }
    let _ = writeln!(
        w,
        "            _ => ::core::option::Option::None,\n        }}\n    }}\n"
    );
    let _ = writeln!(
        w,
        "    fn value_mut(&mut self, index: usize) -> ::core::option::Option<&mut f64> {{"
    );
    let _ = writeln!(w, "        match index {{");
    for (i, p) in model.params.iter().enumerate() {
        let _ = writeln!(
            w,
            "            {i} => ::core::option::Option::Some(&mut self.{}),",
            names::field(&p.name)
        );
    }
    let _ = writeln!(
        w,
        "            _ => ::core::option::Option::None,\n        }}\n    }}\n}}\n"
    );
}
