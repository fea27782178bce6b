//! The crane models, one per file in `model/`, generated at build time by `crane-derive`.
//!
//! The build script lists `model/` and declares, for `model/NAME.ron`, a unit type `Name`
//! (CamelCase) with `#[derive(CraneModel)]`, registered under the key `NAME` (underscores as
//! hyphens): `model/tower.ron` is [`Tower`], key `tower`. Edit a file and `cargo build`
//! regenerates it; add or remove one and the next build adds or removes the model.
//! `X::info().generated` holds the Rust that was emitted.

include!(concat!(env!("OUT_DIR"), "/models.rs"));
