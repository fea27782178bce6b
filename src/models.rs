//! The crane models, one per file in `model/`: the types `crane-models` generates at build
//! time with `crane-derive`, and their registry entries.
//!
//! Each `model/NAME.ron` is a unit type with `#[derive(CraneModel)]`, registered under the
//! file's `key:` (default `NAME` with underscores as hyphens): `model/tower_crane.ron` declares
//! `key: "tower"`, its type is `Tower`. Edit a file and `cargo build` regenerates it; add or
//! remove one and the next build adds or removes the model. No hand-written code names these
//! types unconditionally: it finds a model by key, with [`crate::registry::find`] at run time
//! or `with_model!("tower", M => ..., else ...)` where it needs the type.
//! `M::info().generated` holds the Rust that was emitted.

pub use crane_models::*;

#[cfg(not(test))]
include!(concat!(env!("OUT_DIR"), "/models.rs"));

// The library's own unit tests (reports, metrics, study maps) need no crane: their build
// leaves the registry out rather than instantiate every operation for every model a second
// time.
#[cfg(test)]
pub static REGISTERED: &[&dyn crate::registry::AnyModel] = &[];
#[cfg(test)]
macro_rules! with_generated_model {
    ($key:literal, $m:ident => $body:expr, else $absent:expr) => {{
        $absent
    }};
}
