//! Registers the crane models. `crane-models` generates one type per `model/NAME.ron` and
//! hands their list over (`DEP_CRANE_MODELS_LIST`: `key|Type|file|study` entries separated by
//! `;`); this writes, for the library, each model's registry entry, the `with_model!` and
//! `for_each_model!` macros, and sets every key as a cfg: code that needs one particular crane
//! is compiled only where it exists (`#[cfg(model = "tower")]`) or finds it with
//! `with_model!`, so renaming, adding or removing a model file never breaks the build.
//! Studies are read when a command runs, not here.

use std::fmt::Write as _;
use std::path::Path;

fn main() {
    // `#[cfg(model = "key")]`: code for one particular crane, compiled where it exists.
    println!("cargo::rustc-check-cfg=cfg(model, values(any()))");
    println!("cargo:rerun-if-changed=build.rs");
    let list = std::env::var("DEP_CRANE_MODELS_LIST")
        .expect("crane-models, a dependency with `links`, hands over the list of models");
    let mut entries = String::new();
    let mut arms = String::new();
    let mut each = String::new();
    let mut local_arms = String::new();
    let mut keys: Vec<String> = Vec::new();
    for entry in list.split(';').filter(|e| !e.is_empty()) {
        let fields: Vec<&str> = entry.split('|').collect();
        let [key, ty, file, study] = fields[..] else {
            panic!("crane-models handed over a malformed entry `{entry}`");
        };
        let declared = if study.is_empty() {
            "None".to_string()
        } else {
            format!("Some({study:?})")
        };
        println!("cargo:rustc-cfg=model=\"{key}\"");
        keys.push(format!("`{key}`"));
        writeln!(
            entries,
            "    &crate::registry::Registered::<{ty}, {{ {ty}::NQ }}, {{ {ty}::NX }}, {{ {ty}::NU }}, {{ {ty}::NY }}>::new({key:?}, {file:?}, {declared}),"
        )
        .unwrap();
        writeln!(
            local_arms,
            "    ({key:?}, $m:ident => $body:expr, else $absent:expr) => {{{{ #[allow(dead_code)] type $m = crate::models::{ty}; $body }}}};"
        )
        .unwrap();
        writeln!(each, "        $callback!({key:?}, $crate::models::{ty});").unwrap();
        writeln!(
            arms,
            "    ({key:?}, $m:ident => $body:expr, else $absent:expr) => {{{{ #[allow(dead_code)] type $m = $crate::models::{ty}; $body }}}};"
        )
        .unwrap();
    }
    let mut code = String::new();
    writeln!(
        code,
        "/// Every model of `model/`, in file-name order.\n\
         pub static REGISTERED: &[&dyn crate::registry::AnyModel] = &[\n{entries}];\n"
    )
    .unwrap();
    writeln!(
        code,
        "/// `with_model!(\"key\", M => expr, else absent)`: `expr` with `M` the generated type of the\n\
         /// model whose command-line key is `key`, or `absent` if `model/` has no such model\n\
         /// (today's keys: {}). Code that needs one particular crane finds it this way, by key,\n\
         /// so that renaming or removing its file never breaks the build.\n\
         #[macro_export]\n\
         macro_rules! with_model {{\n{arms}    ($key:literal, $m:ident => $body:expr, else $absent:expr) => {{{{ $absent }}}};\n}}",
        keys.join(", ")
    )
    .unwrap();
    writeln!(
        code,
        "\n/// `for_each_model!(m)` invokes `m!(\"key\", Type)` for every model of `model/`, in\n\
         /// file-name order: code generic over the model type that should cover every crane.\n\
         #[macro_export]\n\
         macro_rules! for_each_model {{\n    ($callback:ident) => {{\n{each}    }};\n}}"
    )
    .unwrap();
    writeln!(
        code,
        "\n/// `with_model!` inside this crate.\n\
         macro_rules! with_generated_model {{\n{local_arms}    ($key:literal, $m:ident => $body:expr, else $absent:expr) => {{ $absent }};\n}}"
    )
    .unwrap();
    let out = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("models.rs");
    std::fs::write(&out, code).expect("OUT_DIR is writable");
}
