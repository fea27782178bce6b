//! Input shaping (Singer and Seering 1990): ZV and ZVD shapers on the setpoint, designed for
//! the oscillatory modes of the linearization at the setpoint, with the fixed-gain LQR tracking
//! the shaped setpoint (the law `shaped`).
//!
//! - [`shaper`]: impulse sequences (amplitudes, times, multi-mode convolution, residual
//!   vibration);
//! - [`modes`]: the oscillatory modes at the setpoint (frequency and damping from the
//!   eigenvalues of the linearization);
//! - [`reference`](mod@reference): the shaped setpoint as a delay line over the past setpoints;
//! - [`controller`]: the law, a [`super::Controller`] wrapping [`super::FixedGainLqr`].

#[cfg(feature = "alloc")]
pub mod controller;
pub mod modes;
#[cfg(feature = "alloc")]
pub mod reference;
pub mod shaper;

#[cfg(feature = "alloc")]
pub use controller::{ShapedLqr, ShaperParams};
pub use modes::{
    closed_loop_modes, held_modes, oscillatory_modes, rest_linearization, setpoint_modes,
    ModeSource, Modes, ModesError,
};
#[cfg(feature = "alloc")]
pub use reference::{DelayLine, DelayTooLong, ShapedReference};
pub use shaper::{Mode, Shaper, ShaperError, ShaperKind, MAX_IMPULSES, MAX_MODES};
