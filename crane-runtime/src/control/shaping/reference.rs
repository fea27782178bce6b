//! The shaped setpoint: the convolution `x_s(t) = sum_i A_i x_d(t - t_i)` of the setpoint with
//! a [`Shaper`], evaluated on a delay line of the past setpoints.
//!
//! The line holds the setpoint and its derivative at the last `capacity` sampling instants, in
//! a ring buffer allocated once, when the line is built; a step writes one entry and reads
//! two per impulse. Impulse times between two sampling instants read the setpoint linearly
//! interpolated between them (exact for a piecewise linear setpoint; a step then rises over
//! one period instead of jumping, which moves the shaper's times by at most `Ts / 2`).

use super::shaper::Shaper;
use alloc::vec;
use alloc::vec::Vec;
use nalgebra::SVector;

/// The shaper is longer than the past the delay line keeps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelayTooLong {
    /// The shaper's duration, seconds.
    pub needed: f64,
    /// The longest delay the line can read, seconds.
    pub capacity: f64,
}

/// The past setpoints, newest first, over a fixed number of sampling periods.
#[derive(Clone, Debug)]
pub struct DelayLine<const NX: usize> {
    ts: f64,
    /// `(x_d, x_d')` per sampling instant; `head` is the newest.
    samples: Vec<(SVector<f64, NX>, SVector<f64, NX>)>,
    head: usize,
}

impl<const NX: usize> DelayLine<NX> {
    /// A line reading delays up to `max_delay` seconds at sampling period `ts` (both finite
    /// and positive; checked by the caller), filled with zeros.
    pub fn new(ts: f64, max_delay: f64) -> Self {
        // One extra entry for the interpolation past the longest delay, one for rounding.
        let n = (max_delay / ts).ceil() as usize + 2;
        DelayLine {
            ts,
            samples: vec![(SVector::zeros(), SVector::zeros()); n],
            head: 0,
        }
    }

    /// The longest delay the line can read, seconds.
    pub fn max_delay(&self) -> f64 {
        (self.samples.len() - 2) as f64 * self.ts
    }

    /// Fills the whole past with `(x, xdot)`: the setpoint held before the first instant.
    pub fn fill(&mut self, x: &SVector<f64, NX>, xdot: &SVector<f64, NX>) {
        for s in self.samples.iter_mut() {
            *s = (*x, *xdot);
        }
    }

    /// Records the setpoint of a new sampling instant.
    pub fn push(&mut self, x: &SVector<f64, NX>, xdot: &SVector<f64, NX>) {
        self.head = (self.head + 1) % self.samples.len();
        self.samples[self.head] = (*x, *xdot);
    }

    /// The entry `j` instants ago (`j < capacity`).
    fn ago(&self, j: usize) -> &(SVector<f64, NX>, SVector<f64, NX>) {
        let n = self.samples.len();
        &self.samples[(self.head + n - j) % n]
    }

    /// The setpoint and its derivative `delay` seconds before the newest instant, interpolated
    /// linearly between instants.
    pub fn delayed(
        &self,
        delay: f64,
    ) -> Result<(SVector<f64, NX>, SVector<f64, NX>), DelayTooLong> {
        let steps = delay / self.ts;
        let j = steps.floor();
        if !(delay >= 0.0) || j as usize + 1 >= self.samples.len() {
            return Err(DelayTooLong {
                needed: delay,
                capacity: self.max_delay(),
            });
        }
        let frac = steps - j;
        let j = j as usize;
        let (x0, v0) = self.ago(j);
        if frac == 0.0 {
            return Ok((*x0, *v0));
        }
        let (x1, v1) = self.ago(j + 1);
        Ok((x0 * (1.0 - frac) + x1 * frac, v0 * (1.0 - frac) + v1 * frac))
    }

    /// `sum_i A_i (x_d, x_d')(t - t_i)` at the newest instant `t`.
    pub fn shaped(
        &self,
        shaper: &Shaper,
    ) -> Result<(SVector<f64, NX>, SVector<f64, NX>), DelayTooLong> {
        let mut x = SVector::zeros();
        let mut v = SVector::zeros();
        for (t, a) in shaper.impulses() {
            let (xi, vi) = self.delayed(t)?;
            x += xi * a;
            v += vi * a;
        }
        Ok((x, v))
    }
}
