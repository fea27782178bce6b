//! PLACEHOLDER until the derive macro lands (helper B replaces this whole file with the
//! generated models): aliases the hand-written tower crane so the CLI compiles.
pub use crane_runtime::handwritten::TowerCrane;
