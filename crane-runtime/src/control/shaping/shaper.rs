//! Zero-vibration input shapers (Singer and Seering, "Preshaping command inputs to reduce system
//! vibration", J. Dyn. Sys. Meas. Control 112, 1990).
//!
//! A shaper is a sequence of impulses `A_i delta(t - t_i)`, `sum A_i = 1`, convolved with the
//! command. For a mode `s^2 + 2 zeta omega s + omega^2` with damped frequency
//! `omega_d = omega sqrt(1 - zeta^2)` and `K = exp(-zeta pi / sqrt(1 - zeta^2))`:
//!
//! ```text
//! ZV:   A = [1, K] / (1 + K),               t = [0, T_d/2]
//! ZVD:  A = [1, 2K, K^2] / (1 + K)^2,       t = [0, T_d/2, T_d]        (T_d = 2 pi / omega_d)
//! ```
//!
//! ZV zeroes the residual vibration `V(omega, zeta)` (eq. 10 of the paper: the amplitude of the
//! vibration left after the last impulse, relative to that of an unshaped step) at the design
//! mode; ZVD also zeroes `dV/d omega` there, so it is less sensitive to a frequency error at
//! the price of a shaper twice as long. Several modes are shaped by convolving their shapers:
//! the convolution vanishes at each factor's mode.

use core::fmt;

/// Impulses a [`Shaper`] can hold: a ZVD shaper (3 impulses) for each of 4 modes.
pub const MAX_IMPULSES: usize = 81;

/// Modes one shaper can cancel.
pub const MAX_MODES: usize = 4;

/// Which shaper each mode gets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShaperKind {
    /// Zero vibration: two impulses over half a damped period.
    Zv,
    /// Zero vibration and derivative: three impulses over one damped period.
    #[default]
    Zvd,
}

impl ShaperKind {
    /// The name in study files: `zv` or `zvd`.
    pub fn name(self) -> &'static str {
        match self {
            ShaperKind::Zv => "zv",
            ShaperKind::Zvd => "zvd",
        }
    }

    /// Looks a kind up by name.
    pub fn from_name(name: &str) -> Option<ShaperKind> {
        match name {
            "zv" => Some(ShaperKind::Zv),
            "zvd" => Some(ShaperKind::Zvd),
            _ => None,
        }
    }
}

/// An oscillatory mode: natural frequency `omega` (rad/s) and damping ratio `zeta` in `[0, 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Natural frequency `omega_n = |lambda|`, rad/s.
    pub omega: f64,
    /// Damping ratio `zeta = -Re(lambda) / |lambda|`.
    pub zeta: f64,
}

impl Mode {
    /// The damped frequency `omega_d = omega sqrt(1 - zeta^2)`, rad/s.
    pub fn damped_frequency(&self) -> f64 {
        self.omega * crane_math::sqrt(1.0 - self.zeta * self.zeta)
    }

    /// The damped period `T_d = 2 pi / omega_d`, seconds.
    pub fn damped_period(&self) -> f64 {
        2.0 * core::f64::consts::PI / self.damped_frequency()
    }

    /// `K = exp(-zeta pi / sqrt(1 - zeta^2))`, the amplitude ratio of two half periods.
    pub fn half_period_decay(&self) -> f64 {
        crane_math::exp(
            -self.zeta * core::f64::consts::PI / crane_math::sqrt(1.0 - self.zeta * self.zeta),
        )
    }

    fn check(&self) -> Result<(), ShaperError> {
        if self.omega.is_finite() && self.omega > 0.0 && self.zeta >= 0.0 && self.zeta < 1.0 {
            Ok(())
        } else {
            Err(ShaperError::InvalidMode)
        }
    }
}

/// Why a shaper could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShaperError {
    /// A mode with `omega <= 0`, a non-finite value, or `zeta` outside `[0, 1)`.
    InvalidMode,
    /// The convolution would have more than [`MAX_IMPULSES`] impulses.
    TooManyImpulses,
    /// More than [`MAX_MODES`] modes to shape.
    TooManyModes,
}

impl fmt::Display for ShaperError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl core::error::Error for ShaperError {}

impl ShaperError {
    /// The error as a static sentence (for [`super::super::ControlError::InvalidParams`]).
    pub fn message(&self) -> &'static str {
        match self {
            ShaperError::InvalidMode => {
                "a shaped mode needs a finite frequency > 0 and a damping ratio in [0, 1)"
            }
            ShaperError::TooManyImpulses => "the shaper would have more than 81 impulses",
            ShaperError::TooManyModes => "more than 4 oscillatory modes to shape",
        }
    }
}

/// An impulse sequence `sum_i A_i delta(t - t_i)`, times ascending from 0, kept in place
/// (no allocation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shaper {
    times: [f64; MAX_IMPULSES],
    amplitudes: [f64; MAX_IMPULSES],
    len: usize,
}

impl Default for Shaper {
    fn default() -> Self {
        Shaper::identity()
    }
}

impl Shaper {
    /// The unit impulse at 0: the command passes unchanged.
    pub fn identity() -> Self {
        let mut s = Shaper {
            times: [0.0; MAX_IMPULSES],
            amplitudes: [0.0; MAX_IMPULSES],
            len: 1,
        };
        s.amplitudes[0] = 1.0;
        s
    }

    fn from_pairs(pairs: &[(f64, f64)]) -> Self {
        let mut s = Shaper {
            times: [0.0; MAX_IMPULSES],
            amplitudes: [0.0; MAX_IMPULSES],
            len: pairs.len(),
        };
        for (i, (t, a)) in pairs.iter().enumerate() {
            s.times[i] = *t;
            s.amplitudes[i] = *a;
        }
        s
    }

    /// The ZV shaper of `mode`: `[1, K] / (1 + K)` at `[0, T_d/2]`.
    pub fn zv(mode: Mode) -> Result<Self, ShaperError> {
        mode.check()?;
        let k = mode.half_period_decay();
        let half = 0.5 * mode.damped_period();
        Ok(Shaper::from_pairs(&[
            (0.0, 1.0 / (1.0 + k)),
            (half, k / (1.0 + k)),
        ]))
    }

    /// The ZVD shaper of `mode`: `[1, 2K, K^2] / (1 + K)^2` at `[0, T_d/2, T_d]`.
    pub fn zvd(mode: Mode) -> Result<Self, ShaperError> {
        mode.check()?;
        let k = mode.half_period_decay();
        let t_d = mode.damped_period();
        let d = (1.0 + k) * (1.0 + k);
        Ok(Shaper::from_pairs(&[
            (0.0, 1.0 / d),
            (0.5 * t_d, 2.0 * k / d),
            (t_d, k * k / d),
        ]))
    }

    /// The shaper of `kind` for `mode`.
    pub fn of_kind(kind: ShaperKind, mode: Mode) -> Result<Self, ShaperError> {
        match kind {
            ShaperKind::Zv => Shaper::zv(mode),
            ShaperKind::Zvd => Shaper::zvd(mode),
        }
    }

    /// The convolution of the shapers of `kind` for every mode in `modes` (the identity for
    /// none): zero residual vibration at each of them.
    pub fn for_modes(kind: ShaperKind, modes: &[Mode]) -> Result<Self, ShaperError> {
        if modes.len() > MAX_MODES {
            return Err(ShaperError::TooManyModes);
        }
        let mut s = Shaper::identity();
        for m in modes {
            s = s.convolve(&Shaper::of_kind(kind, *m)?)?;
        }
        Ok(s)
    }

    /// `self * other`: impulses at every sum of times with the product of amplitudes,
    /// coincident times (within `1e-12` s) merged, sorted by time.
    pub fn convolve(&self, other: &Shaper) -> Result<Self, ShaperError> {
        let mut out = Shaper {
            times: [0.0; MAX_IMPULSES],
            amplitudes: [0.0; MAX_IMPULSES],
            len: 0,
        };
        for (ta, aa) in self.impulses() {
            for (tb, ab) in other.impulses() {
                let t = ta + tb;
                let a = aa * ab;
                match out.times[..out.len]
                    .iter()
                    .position(|u| (u - t).abs() <= 1e-12)
                {
                    Some(i) => out.amplitudes[i] += a,
                    None => {
                        if out.len == MAX_IMPULSES {
                            return Err(ShaperError::TooManyImpulses);
                        }
                        // Insertion keeps the times sorted.
                        let mut i = out.len;
                        while i > 0 && out.times[i - 1] > t {
                            out.times[i] = out.times[i - 1];
                            out.amplitudes[i] = out.amplitudes[i - 1];
                            i -= 1;
                        }
                        out.times[i] = t;
                        out.amplitudes[i] = a;
                        out.len += 1;
                    }
                }
            }
        }
        Ok(out)
    }

    /// The impulses `(t_i, A_i)`, times ascending.
    pub fn impulses(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.times[..self.len]
            .iter()
            .copied()
            .zip(self.amplitudes[..self.len].iter().copied())
    }

    /// Number of impulses.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a shaper has at least one impulse.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The time of the last impulse: how long the shaper delays the end of a move.
    pub fn duration(&self) -> f64 {
        self.times[self.len - 1]
    }

    /// The residual vibration `V(omega, zeta)` of a mode under this shaper (Singer and Seering,
    /// eq. 10): the amplitude of the vibration after the last impulse relative to that of a
    /// single unit impulse (1 for the identity, 0 at a ZV or ZVD design point),
    ///
    /// ```text
    /// V = exp(-zeta omega t_n) sqrt( (sum A_i e^{zeta omega t_i} cos(omega_d t_i))^2
    ///                              + (sum A_i e^{zeta omega t_i} sin(omega_d t_i))^2 ).
    /// ```
    pub fn residual_vibration(&self, mode: Mode) -> f64 {
        let wd = mode.damped_frequency();
        let tn = self.duration();
        let (mut c, mut s) = (0.0, 0.0);
        for (t, a) in self.impulses() {
            // exp(-zeta omega (t_n - t_i)) folded in, so long shapers do not overflow.
            let w = a * crane_math::exp(-mode.zeta * mode.omega * (tn - t));
            c += w * crane_math::cos(wd * t);
            s += w * crane_math::sin(wd * t);
        }
        crane_math::sqrt(c * c + s * s)
    }
}
