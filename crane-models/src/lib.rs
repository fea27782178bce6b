//! The crane models, one per file in `model/` of the workspace, generated at build time by
//! `crane-derive`.
//!
//! The build script lists `model/` and declares, for each `model/NAME.ron`, a unit type with
//! `#[derive(CraneModel)]`, named after the file's `key:` (default `NAME` with underscores as
//! hyphens; `tower` -> `Tower`, `tower-hoist` -> `TowerHoist`). Edit a file and `cargo build`
//! regenerates it; add or remove one and the next build adds or removes the model.
//!
//! The models live in a crate of their own so that editing one rebuilds this small crate
//! and relinks, rather than recompiling the application: the generated trait methods are not
//! inlined across crates, so the code generic over the model that the application
//! instantiates does not change when a model's formulas or defaults do.
//!
//! The build script also hands the list of models (key, type, file, declared study) to the
//! crate that registers them, through cargo's `links` metadata (`DEP_CRANE_MODELS_LIST`:
//! entries `key|Type|file|study` separated by `;`, the study empty when none is declared).
//! A file the derive refuses fails this crate's build with the derive's error at its line and
//! column.

#![no_std]

include!(concat!(env!("OUT_DIR"), "/models.rs"));
