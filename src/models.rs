//! The built-in crane models, generated at build time from `model/*.ron` by `crane-derive`.
//!
//! Each is a unit type implementing [`crane_runtime::CraneModel`]; edit the model file and
//! `cargo build` regenerates it. `X::info().generated` holds the Rust that was emitted.

use crane_derive::CraneModel;

/// The 4-DOF tower crane of the paper (Section 2.2, corrected), from `model/tower.ron`.
#[derive(CraneModel)]
#[crane(model = "model/tower.ron")]
pub struct TowerCrane;

/// The tower crane declared by its geometry (bodies and energies), from
/// `model/tower_geometry.ron`; the same dynamics as [`TowerCrane`].
#[derive(CraneModel)]
#[crane(model = "model/tower_geometry.ron")]
pub struct TowerCraneGeometry;

/// The overhead (gantry) crane, from `model/overhead.ron`.
#[derive(CraneModel)]
#[crane(model = "model/overhead.ron")]
pub struct OverheadCrane;

/// The boom (slewing and luffing) crane, from `model/boom.ron`.
#[derive(CraneModel)]
#[crane(model = "model/boom.ron")]
pub struct BoomCrane;

/// The tower crane with hoisting (rope length a coordinate), from `model/tower_hoist.ron`.
#[derive(CraneModel)]
#[crane(model = "model/tower_hoist.ron")]
pub struct TowerHoist;

/// The planar overhead crane with hook and payload (a double pendulum on a cart), from
/// `model/double_pendulum.ron`.
#[derive(CraneModel)]
#[crane(model = "model/double_pendulum.ron")]
pub struct DoublePendulum;
