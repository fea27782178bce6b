//! The built-in crane models, generated at build time from `model/*.ron` by `crane-derive`.
//!
//! Each is a unit type implementing [`crane_runtime::CraneModel`]; edit the model file and
//! `cargo build` regenerates it. `X::info().generated` holds the Rust that was emitted.

use crane_derive::CraneModel;

/// The 4-DOF tower crane of the paper (Section 2.2, corrected), from `model/tower_crane.ron`.
#[derive(CraneModel)]
#[crane(model = "model/tower_crane.ron")]
pub struct TowerCrane;
