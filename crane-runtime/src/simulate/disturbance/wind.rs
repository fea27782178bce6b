//! Wind on a named point of the crane.
//!
//! The world-frame force on the point over `[t_k, t_k+1)` is
//!
//! ```text
//! F_k = F_steady + sum_gusts mean_{[t_k, t_k+1)} g(t) + w_k
//! g(t) = peak/2 (1 - cos(2 pi (t - start) / duration))   on [start, start + duration], else 0
//! w_(k+1) = a w_k + sigma sqrt(1 - a^2) n_k,   a = exp(-Ts / T),   w_0 ~ N(0, sigma^2)
//! ```
//!
//! The 1-cosine gust (the discrete gust of the aeronautical standards) enters through its
//! exact mean over each period, so the impulse it gives the plant is `peak duration / 2`
//! whatever the period. The turbulence `w` is the exact sampling of a first-order
//! Gauss-Markov process (stationary standard deviation `sigma` per world axis, correlation
//! `exp(-|s| / T)`), a Dryden-like coloured noise, drawn from the project's one PRNG
//! ([`crate::random::GaussianNoise`]) from its own seed. `F_k` acts on the point as the
//! generalized force `tau = J_p(q_k)' F_k` (virtual work `delta W = F' J_p delta q`), with the
//! Jacobian taken at the true state at `t_k`: force and direction are held over the period.

use super::{boxed_clone, Disturbance, DisturbanceError, PlantLoad};
use crate::model::{CraneModel, DynamicsError};
use crate::random::GaussianNoise;
use alloc::vec::Vec;
use nalgebra::SVector;

/// A 1-cosine gust: the force rises from 0 to `peak` and back over `[start, start +
/// duration]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gust {
    /// Start, seconds.
    pub start: f64,
    /// Duration, seconds (0: no gust).
    pub duration: f64,
    /// Peak force, world frame (x, y, z; z up), N.
    pub peak: [f64; 3],
}

/// Coloured turbulence: a first-order Gauss-Markov process per world axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Turbulence {
    /// Stationary standard deviation per world axis, N.
    pub intensity: [f64; 3],
    /// Correlation time `T`, seconds (> 0).
    pub time_constant: f64,
    /// Seed of its random sequence.
    pub seed: u64,
}

/// `(1 / ts) * integral of the gust's force over [t, t + ts)`, per axis.
pub fn gust_mean(g: &Gust, t: f64, ts: f64) -> [f64; 3] {
    let d = g.duration;
    if !(d > 0.0 && ts > 0.0) {
        return [0.0; 3];
    }
    let a = t.max(g.start);
    let b = (t + ts).min(g.start + d);
    if b <= a {
        return [0.0; 3];
    }
    let w = 2.0 * core::f64::consts::PI / d;
    // integral of (1 - cos(w (s - start))) / 2 over [a, b].
    let shape = 0.5
        * ((b - a) - (crane_math::sin(w * (b - g.start)) - crane_math::sin(w * (a - g.start))) / w);
    g.peak.map(|p| p * shape / ts)
}

/// The generalized force `J_p(q)' F` of a world-frame force `force` on named point `point`
/// of model `M` at `q`; `jac` is a buffer with one entry per named point of the model.
pub fn point_generalized_force<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    q: &SVector<f64, NQ>,
    point: usize,
    force: &[f64; 3],
    jac: &mut [[[f64; NQ]; 3]],
) -> Result<SVector<f64, NQ>, DynamicsError>
where
    M: CraneModel<NQ, NX, NU>,
{
    M::point_jacobian(p, q, jac)?;
    let j = jac.get(point).ok_or(DynamicsError::OutputLength {
        expected: point + 1,
        got: jac.len(),
    })?;
    Ok(SVector::from_fn(|c, _| {
        (0..3).map(|a| j[a][c] * force[a]).sum::<f64>()
    }))
}

/// Wind on a named point: steady force, gusts and turbulence (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Wind<const NQ: usize> {
    point: usize,
    steady: [f64; 3],
    gusts: Vec<Gust>,
    turbulence: Option<Turbulence>,
    /// Jacobians of every named point (buffer, one entry per point).
    jac: Vec<[[f64; NQ]; 3]>,
    noise: GaussianNoise,
    /// The turbulence of the current period.
    w: [f64; 3],
    /// `exp(-ts / T)` for the period of the run.
    decay: f64,
}

impl<const NQ: usize> Wind<NQ> {
    /// Wind on the point named `point` of model `M`; checks every value (finite, durations
    /// `>= 0`, intensities `>= 0`, a time constant `> 0`).
    pub fn new<M, const NX: usize, const NU: usize>(
        point: &str,
        steady: [f64; 3],
        gusts: Vec<Gust>,
        turbulence: Option<Turbulence>,
    ) -> Result<Self, DisturbanceError>
    where
        M: CraneModel<NQ, NX, NU>,
    {
        let points = M::info().points;
        let index = points.iter().position(|p| *p == point).ok_or_else(|| {
            DisturbanceError::UnknownPoint {
                name: point.into(),
                known: points,
            }
        })?;
        let invalid = |what| Err(DisturbanceError::Invalid { what });
        if !steady.iter().all(|v| v.is_finite()) {
            return invalid("the steady wind force must be finite");
        }
        for g in &gusts {
            if !(g.start.is_finite() && g.peak.iter().all(|v| v.is_finite())) {
                return invalid("a gust's start and peak force must be finite");
            }
            if !(g.duration.is_finite() && g.duration >= 0.0) {
                return invalid("a gust's duration must be a finite number of seconds >= 0");
            }
        }
        if let Some(t) = &turbulence {
            if !t.intensity.iter().all(|v| v.is_finite() && *v >= 0.0) {
                return invalid("the turbulence intensity must be finite and >= 0");
            }
            if !(t.time_constant.is_finite() && t.time_constant > 0.0) {
                return invalid(
                    "the turbulence time constant must be a finite number of seconds > 0",
                );
            }
        }
        Ok(Wind {
            point: index,
            steady,
            gusts,
            noise: GaussianNoise::new(turbulence.map_or(0, |t| t.seed)),
            turbulence,
            jac: alloc::vec![[[0.0; NQ]; 3]; points.len()],
            w: [0.0; 3],
            decay: 0.0,
        })
    }

    /// The index of the point among the model's named points.
    pub fn point(&self) -> usize {
        self.point
    }

    /// The force over `[t, t + ts)` with the current turbulence, world frame, N.
    pub fn force(&self, t: f64, ts: f64) -> [f64; 3] {
        let mut f = self.steady;
        for g in &self.gusts {
            for (fa, m) in f.iter_mut().zip(gust_mean(g, t, ts)) {
                *fa += m;
            }
        }
        for (fa, w) in f.iter_mut().zip(self.w) {
            *fa += w;
        }
        f
    }

    /// Restarts the turbulence for a run sampled every `ts` seconds: `w_0 ~ N(0, sigma^2)`.
    pub fn restart(&mut self, ts: f64) {
        self.w = [0.0; 3];
        self.decay = 0.0;
        if let Some(t) = self.turbulence {
            self.noise = GaussianNoise::new(t.seed);
            self.decay = crane_math::exp(-ts / t.time_constant);
            for (w, sigma) in self.w.iter_mut().zip(t.intensity) {
                *w = sigma * self.noise.standard_normal();
            }
        }
    }

    /// Advances the turbulence by one period: `w <- a w + sigma sqrt(1 - a^2) n`.
    pub fn advance(&mut self) {
        if let Some(t) = self.turbulence {
            let a = self.decay;
            let gain = crane_math::sqrt(1.0 - a * a);
            for (w, sigma) in self.w.iter_mut().zip(t.intensity) {
                *w = a * *w + sigma * gain * self.noise.standard_normal();
            }
        }
    }
}

impl<M, const NQ: usize, const NX: usize, const NU: usize, const NY: usize>
    Disturbance<M, NQ, NX, NU, NY> for Wind<NQ>
where
    M: CraneModel<NQ, NX, NU>,
{
    fn reset(&mut self, ts: f64) {
        self.restart(ts);
    }

    fn plant(
        &mut self,
        t: f64,
        ts: f64,
        x: &SVector<f64, NX>,
        plant: &M::Params,
        load: &mut PlantLoad<NQ, NU>,
    ) -> Result<(), DynamicsError> {
        let q = SVector::<f64, NQ>::from_fn(|c, _| x[2 * c]);
        let f = self.force(t, ts);
        load.tau +=
            point_generalized_force::<M, NQ, NX, NU>(plant, &q, self.point, &f, &mut self.jac)?;
        self.advance();
        Ok(())
    }

    boxed_clone!();
}
