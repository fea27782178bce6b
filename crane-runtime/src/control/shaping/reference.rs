//! The shaped setpoint: the setpoint's jumps convolved with a [`Shaper`], on a delay line.
//!
//! The setpoint is split into the part its derivative explains and its jumps. With
//! `J(t_k) = J(t_{k-1}) + x_d(t_k) - x_d(t_{k-1}) - Ts/2 (x_d'(t_k) + x_d'(t_{k-1}))` (zero for
//! a reference that moves smoothly with its derivative, up to the trapezoid rule's `O(Ts^3)`
//! per period; each step of a piecewise-constant setpoint adds its height), the shaped
//! setpoint is
//!
//! ```text
//! x_s(t) = x_d(t) - J(t) + sum_i A_i J(t - t_i),      x_s'(t) = x_d'(t),
//! ```
//!
//! so a setpoint jump becomes the shaper's staircase, while a smoothly moving reference passes
//! unshaped: its spectrum lies far below the pendulum modes, and shaping it would only delay
//! it by the shaper's mean delay `sum_i A_i t_i`. Only the driven coordinates (positions and
//! rates) are shaped; the others keep the setpoint's values (the quasi-static swing the loop
//! gives a moving reference, zero at rest).
//!
//! The past `J` is kept in a ring buffer allocated once, when the line is built; a step writes
//! one entry and reads two per impulse. Impulse times between two sampling instants read `J`
//! linearly interpolated between them (a step then rises over one period instead of jumping,
//! which moves the shaper's times by at most `Ts / 2`).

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

/// The past values of a vector signal sampled every `Ts`, newest first, over a fixed number of
/// sampling periods.
#[derive(Clone, Debug)]
pub struct DelayLine<const NX: usize> {
    ts: f64,
    samples: Vec<SVector<f64, NX>>,
    /// Index of the newest sample.
    head: usize,
}

impl<const NX: usize> DelayLine<NX> {
    /// A line reading delays up to `max_delay` seconds at sampling period `ts` (both finite
    /// and positive; checked by the caller), filled with zeros.
    pub fn new(ts: f64, max_delay: f64) -> Self {
        // One extra entry for the interpolation past the longest delay, one for rounding.
        let n = crane_math::ceil(max_delay / ts) as usize + 2;
        DelayLine {
            ts,
            samples: vec![SVector::zeros(); n],
            head: 0,
        }
    }

    /// The longest delay the line can read, seconds.
    pub fn max_delay(&self) -> f64 {
        (self.samples.len() - 2) as f64 * self.ts
    }

    /// Fills the whole past with `v`.
    pub fn fill(&mut self, v: &SVector<f64, NX>) {
        for s in self.samples.iter_mut() {
            *s = *v;
        }
    }

    /// Records the value of a new sampling instant.
    pub fn push(&mut self, v: &SVector<f64, NX>) {
        self.head = (self.head + 1) % self.samples.len();
        self.samples[self.head] = *v;
    }

    /// The sample `j` instants ago (`j < capacity`).
    fn ago(&self, j: usize) -> &SVector<f64, NX> {
        let n = self.samples.len();
        &self.samples[(self.head + n - j) % n]
    }

    /// The signal `delay` seconds before the newest instant, interpolated linearly between
    /// instants.
    pub fn delayed(&self, delay: f64) -> Result<SVector<f64, NX>, DelayTooLong> {
        let steps = delay / self.ts;
        let j = crane_math::floor(steps);
        if delay.is_nan() || delay < 0.0 || j as usize + 1 >= self.samples.len() {
            return Err(DelayTooLong {
                needed: delay,
                capacity: self.max_delay(),
            });
        }
        let frac = steps - j;
        let j = j as usize;
        let v0 = self.ago(j);
        if frac == 0.0 {
            return Ok(*v0);
        }
        Ok(v0 * (1.0 - frac) + self.ago(j + 1) * frac)
    }

    /// `sum_i A_i v(t - t_i)` at the newest instant `t`.
    pub fn shaped(&self, shaper: &Shaper) -> Result<SVector<f64, NX>, DelayTooLong> {
        let mut out = SVector::zeros();
        for (t, a) in shaper.impulses() {
            out += self.delayed(t)? * a;
        }
        Ok(out)
    }
}

/// The shaped setpoint of the module docs: the jump accumulator `J`, its delay line and the
/// last setpoint.
#[derive(Clone, Debug)]
pub struct ShapedReference<const NX: usize> {
    ts: f64,
    line: DelayLine<NX>,
    jumps: SVector<f64, NX>,
    /// The last instant's setpoint and derivative.
    last: Option<(SVector<f64, NX>, SVector<f64, NX>)>,
    /// The setpoint held just before the next instant, after a restart.
    before: Option<SVector<f64, NX>>,
}

impl<const NX: usize> ShapedReference<NX> {
    /// A reference for shapers up to `max_delay` seconds at sampling period `ts`.
    pub fn new(ts: f64, max_delay: f64) -> Self {
        ShapedReference {
            ts,
            line: DelayLine::new(ts, max_delay),
            jumps: SVector::zeros(),
            last: None,
            before: None,
        }
    }

    /// The longest shaper the line can apply, seconds.
    pub fn max_delay(&self) -> f64 {
        self.line.max_delay()
    }

    /// Starts over with the setpoint `before` held until just before the next instant: the
    /// step from `before` to the next setpoint is a jump (`J = x_d - before` there).
    pub fn restart(&mut self, before: &SVector<f64, NX>) {
        self.jumps = SVector::zeros();
        self.line.fill(&self.jumps);
        self.last = None;
        self.before = Some(*before);
    }

    /// Takes the setpoint of a new instant and returns the shaped setpoint and its derivative;
    /// entries `i` with `shaped[i]` false pass unchanged. Without a [`Self::restart`] the
    /// first setpoint is taken as held since ever.
    pub fn update(
        &mut self,
        x_d: &SVector<f64, NX>,
        xdot_d: &SVector<f64, NX>,
        shaper: &Shaper,
        shaped: &[bool; NX],
    ) -> Result<(SVector<f64, NX>, SVector<f64, NX>), DelayTooLong> {
        match (self.before.take(), &self.last) {
            (Some(before), _) => self.jumps += x_d - before,
            (None, Some((x_prev, v_prev))) => {
                self.jumps += x_d - x_prev - (xdot_d + v_prev) * (0.5 * self.ts)
            }
            (None, None) => {}
        }
        self.line.push(&self.jumps);
        self.last = Some((*x_d, *xdot_d));
        let delayed = self.line.shaped(shaper)?;
        let mut x_s = *x_d;
        for i in 0..NX {
            if shaped[i] {
                x_s[i] += delayed[i] - self.jumps[i];
            }
        }
        Ok((x_s, *xdot_d))
    }
}
