//! The crane models, one per file in `model/`, generated at build time by `crane-derive`.
//!
//! The build script lists `model/` and declares, for each `model/NAME.ron`, a unit type with
//! `#[derive(CraneModel)]` and its registry entry, under the file's `key:` (default `NAME`
//! with underscores as hyphens): `model/tower_crane.ron` declares `key: "tower"`. Edit a file
//! and `cargo build` regenerates it; add or remove one and the next build adds or removes the
//! model. No hand-written code names these types: it finds a model by key, with
//! [`crate::registry::find`] at run time or `with_model!("tower", M => ..., else ...)` where it
//! needs the type. `M::info().generated` holds the Rust that was emitted.

include!(concat!(env!("OUT_DIR"), "/models.rs"));
