//! Setpoints `x_d(t)` and their derivatives, as plain data.
//!
//! States are interleaved `[q1, q1', q2, q2', ...]`; every reference keeps the velocity
//! entries consistent with the positions (`d/dt x_d[2i] = x_d[2i+1]`), so the controller's
//! feedforward sees a physically possible motion.

use alloc::vec::Vec;
use nalgebra::SVector;

/// A sinusoid added to coordinate `coordinate`: `amplitude sin(2 pi t / period + phase)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid {
    /// Index of the generalized coordinate (the state index is `2 coordinate`).
    pub coordinate: usize,
    /// Amplitude, in the coordinate's unit.
    pub amplitude: f64,
    /// Period, seconds.
    pub period: f64,
    /// Phase, rad.
    pub phase: f64,
}

/// A setpoint schedule.
#[derive(Clone, Debug, PartialEq)]
pub enum Reference<const NX: usize> {
    /// One constant setpoint.
    Constant([f64; NX]),
    /// Piecewise-constant setpoints `(start time, x_d)`, sorted by start time; before the
    /// first start the first setpoint holds.
    Steps(Vec<(f64, [f64; NX])>),
    /// `base` plus sinusoids on positions, with the matching velocities.
    Sinusoids {
        /// Constant part (its velocity entries should be zero).
        base: [f64; NX],
        /// The sinusoids.
        waves: Vec<Sinusoid>,
    },
}

impl<const NX: usize> Reference<NX> {
    /// `(x_d(t), x_d'(t))`.
    pub fn at(&self, t: f64) -> (SVector<f64, NX>, SVector<f64, NX>) {
        let mut xd = SVector::<f64, NX>::zeros();
        let mut xdd = SVector::<f64, NX>::zeros();
        match self {
            Reference::Constant(x) => xd = SVector::from(*x),
            Reference::Steps(steps) => {
                let mut current = steps.first().map(|s| s.1);
                for (start, x) in steps {
                    if t >= *start {
                        current = Some(*x);
                    }
                }
                if let Some(x) = current {
                    xd = SVector::from(x);
                }
            }
            Reference::Sinusoids { base, waves } => {
                xd = SVector::from(*base);
                for w in waves {
                    let i = 2 * w.coordinate;
                    if i + 1 >= NX || w.period <= 0.0 {
                        continue;
                    }
                    let omega = 2.0 * core::f64::consts::PI / w.period;
                    let arg = omega * t + w.phase;
                    let (sin, cos) = (crane_math::sin(arg), crane_math::cos(arg));
                    xd[i] += w.amplitude * sin;
                    xd[i + 1] += w.amplitude * omega * cos;
                    xdd[i + 1] -= w.amplitude * omega * omega * sin;
                }
            }
        }
        for i in (0..NX.saturating_sub(1)).step_by(2) {
            xdd[i] = xd[i + 1];
        }
        (xd, xdd)
    }

    /// `(x_d(t), x_d'(t))` as known at the instant `now`, for a law that previews the
    /// reference: a planned motion (constant, sinusoids) is known ahead, so this is
    /// [`Self::at`]`(t)`; a step schedule is a sequence of commands, each issued at its start
    /// time, so the setpoint in force at `now` holds for every `t >= now`.
    pub fn known_at(&self, now: f64, t: f64) -> (SVector<f64, NX>, SVector<f64, NX>) {
        match self {
            Reference::Steps(_) => self.at(now.min(t)),
            Reference::Constant(_) | Reference::Sinusoids { .. } => self.at(t),
        }
    }

    /// The largest angular frequency of the motion, rad/s: that of the fastest sinusoid, 0
    /// for a schedule of setpoints at rest.
    pub fn fastest_frequency(&self) -> f64 {
        match self {
            Reference::Constant(_) | Reference::Steps(_) => 0.0,
            Reference::Sinusoids { waves, .. } => waves
                .iter()
                .filter(|w| w.period > 0.0 && w.amplitude != 0.0)
                .map(|w| 2.0 * core::f64::consts::PI / w.period)
                .fold(0.0, f64::max),
        }
    }

    /// True if every number in the schedule is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Reference::Constant(x) => x.iter().all(|v| v.is_finite()),
            Reference::Steps(s) => s
                .iter()
                .all(|(t, x)| t.is_finite() && x.iter().all(|v| v.is_finite())),
            Reference::Sinusoids { base, waves } => {
                base.iter().all(|v| v.is_finite())
                    && waves.iter().all(|w| {
                        w.amplitude.is_finite() && w.period.is_finite() && w.phase.is_finite()
                    })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoid_velocity_is_the_derivative_of_position() {
        let r = Reference::<4>::Sinusoids {
            base: [0.0, 0.0, 1.2, 0.0],
            waves: vec![
                Sinusoid {
                    coordinate: 0,
                    amplitude: 0.5,
                    period: 20.0,
                    phase: 0.0,
                },
                Sinusoid {
                    coordinate: 1,
                    amplitude: 0.4,
                    period: 15.0,
                    phase: 0.0,
                },
            ],
        };
        let h = 1e-5;
        for &t in &[0.0, 3.3, 11.0] {
            let (x0, d0) = r.at(t);
            let (xp, _) = r.at(t + h);
            let (xm, _) = r.at(t - h);
            let fd = (xp - xm) / (2.0 * h);
            for i in 0..4 {
                assert!((fd[i] - d0[i]).abs() < 1e-8, "t={t} i={i}");
            }
            assert!((fd[0] - x0[1]).abs() < 1e-8);
            assert!((fd[2] - x0[3]).abs() < 1e-8);
        }
    }

    #[test]
    fn a_preview_knows_a_planned_motion_but_no_step_before_its_start() {
        let steps = Reference::<2>::Steps(vec![(0.0, [1.0, 0.0]), (10.0, [2.0, 0.0])]);
        assert_eq!(steps.known_at(9.9, 10.5).0[0], 1.0);
        assert_eq!(steps.known_at(10.0, 10.5).0[0], 2.0);
        let wave = Reference::<2>::Sinusoids {
            base: [0.0, 0.0],
            waves: vec![Sinusoid {
                coordinate: 0,
                amplitude: 1.0,
                period: 4.0,
                phase: 0.0,
            }],
        };
        assert_eq!(wave.known_at(0.0, 1.0), wave.at(1.0));
        assert!((wave.known_at(0.0, 1.0).0[0] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn steps_switch_at_their_start_times() {
        let r = Reference::<2>::Steps(vec![(0.0, [1.0, 0.0]), (10.0, [2.0, 0.0])]);
        assert_eq!(r.at(9.999).0[0], 1.0);
        assert_eq!(r.at(10.0).0[0], 2.0);
        assert_eq!(r.at(-1.0).0[0], 1.0);
    }
}
