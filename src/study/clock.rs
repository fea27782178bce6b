//! The wall clock the application hands the closed loop, which reads it around each call of
//! the controller and the estimator (the laws themselves never read a clock).

use crane_runtime::clock::Clock;
use std::time::Instant;

/// Seconds since the clock was made, from [`Instant`] (monotonic).
#[derive(Clone, Copy, Debug)]
pub struct WallClock {
    origin: Instant,
}

impl WallClock {
    /// A clock reading 0 now.
    pub fn new() -> Self {
        WallClock {
            origin: Instant::now(),
        }
    }
}

impl Default for WallClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for WallClock {
    fn now(&self) -> f64 {
        self.origin.elapsed().as_secs_f64()
    }
}
