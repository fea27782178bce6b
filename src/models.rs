//! The crane models, one per file in `model/`, generated at build time by `crane-derive`.
//!
//! The build script lists `model/` and declares, for each `model/NAME.ron`, a unit type with
//! `#[derive(CraneModel)]` and its registry entry, under the file's `key:` (default `NAME`
//! with underscores as hyphens): `model/tower_crane.ron` declares `key: "tower"`. Edit a file
//! and `cargo build` regenerates it; add or remove one and the next build adds or removes the
//! model. No hand-written code names these types: it finds a model by key, with
//! [`crate::registry::find`] at run time or `with_model!("tower", M => ..., else ...)` where it
//! needs the type. `M::info().generated` holds the Rust that was emitted.

#[cfg(not(test))]
include!(concat!(env!("OUT_DIR"), "/models.rs"));

// The library's own unit tests (reports, metrics, study maps) need no crane: their build
// leaves the generated models out rather than compile them a second time.
#[cfg(test)]
pub static REGISTERED: &[Option<&dyn crate::registry::AnyModel>] = &[];
#[cfg(test)]
macro_rules! with_generated_model {
    ($key:literal, $m:ident => $body:expr, else $absent:expr) => {{
        $absent
    }};
}
