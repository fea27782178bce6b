//! The clock the closed loop reads around each call of a law, to record its computation time.
//! A law never reads a clock itself: its results do not depend on one, and the library needs
//! no operating system. The application passes a wall clock; [`NoClock`] records zeros.

/// A monotonic clock.
pub trait Clock {
    /// Seconds since an arbitrary fixed origin.
    fn now(&self) -> f64;
}

/// No clock: every reading is 0, so every recorded time is 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoClock;

impl Clock for NoClock {
    fn now(&self) -> f64 {
        0.0
    }
}
