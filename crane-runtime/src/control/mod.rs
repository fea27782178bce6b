//! Nonlinear H-infinity control (paper Section 4).

pub mod equilibrium;

pub use equilibrium::{equilibrium_input, reference_input};
