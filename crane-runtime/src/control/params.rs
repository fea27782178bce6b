//! Settings of the nonlinear H-infinity controller (paper Sections 4.2-4.3).

use super::interface::ControlError;
use crate::linalg::RiccatiParams;
use crate::model::CraneModel;
use nalgebra::SMatrix;

/// Parameters of [`super::NonlinearHinfController`].
///
/// The Riccati equation solved at each sampling instant is (paper eq. 99/107)
/// `A'P + PA + Q - P ((2/r) B B' - (1/rho^2) L L') P = 0`, and `K = (1/r) B'P`.
#[derive(Clone, Debug)]
pub struct ControllerParams<const NX: usize, const NU: usize> {
    /// State weight `Q` (symmetric positive semidefinite; diagonal or full).
    pub q: SMatrix<f64, NX, NX>,
    /// Input weight `r > 0` (scalar, as in the paper).
    pub r: f64,
    /// Attenuation level `rho > 0`; must exceed the `rho_min` of the operating points met.
    pub rho: f64,
    /// Disturbance input matrix `L` (paper: `I`), used with
    /// [`DisturbanceChannel::Fixed`].
    pub l: SMatrix<f64, NX, NX>,
    /// Where the disturbance the design attenuates enters: the fixed `l`, or a force on a
    /// named point (then `L` is rebuilt at each step, see [`super::point_force_channel`]).
    pub disturbance_channel: DisturbanceChannel,
    /// Sampling period `Ts`, seconds.
    pub ts: f64,
    /// Input limits `(lo, hi)` per input; `None` uses the model's declared limits, if any.
    pub limits: Option<[(f64, f64); NU]>,
    /// Add the reference-following feedforward `u_ref(x_d, x_d')` instead of the equilibrium
    /// input `u_eq(x_d)` (equal for constant setpoints; see [`super::reference_input`]). The
    /// closed-loop simulator then also makes the setpoint consistent
    /// (`simulate::consistent_reference`: the swing a moving reference sustains).
    pub feedforward: bool,
    /// Optional bound `|e_i| <= e_max_i` on the tracking error fed to the gain (`None`: the
    /// paper's law, `u = u_eq - K e` with the full error).
    ///
    /// Why: `A = d(f + g u*)/dx` is taken at `u* = u(t_{k-1})`, so the gain depends on the last
    /// input. Under a large error the input saturates, and the cross-gains that depend on its
    /// sign can flip it every period (a limit cycle at the Nyquist frequency). Bounding the
    /// error keeps that loop gain below one; within the bounds the law is unchanged.
    pub error_limits: Option<[f64; NX]>,
    /// Integral action on the coordinate each input drives, with integral time `T_i` in
    /// seconds (see [`super::IntegralState`]); `None`: none (the paper's law).
    pub integral_time: Option<f64>,
    /// Cancel the estimator's estimate `d` of a constant input disturbance: `u_ref - d` in
    /// place of `u_ref` (see [`super::Controller::set_input_disturbance`]), and linearize at
    /// the input the plant sees, `u(t_{k-1}) + d`.
    pub disturbance_feedforward: bool,
    /// The input at which each step linearizes (`A`, `B` of eqs. 94-95).
    pub linearize_at: LinearizationInput,
    /// Settings of the Riccati solver.
    pub riccati: RiccatiParams,
    /// What to do when the Riccati equation has no stabilizing solution at `rho`.
    pub rho_backoff: RhoBackoff,
}

/// Where the disturbance of the H-infinity design (`L` in `S = (2/r) B B' - (1/rho^2) L L'`,
/// eq. 99) enters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DisturbanceChannel {
    /// The constant [`ControllerParams::l`] (the paper's `L = I`: a disturbance on every
    /// state).
    #[default]
    Fixed,
    /// A world-frame force on named point `point` (its index in
    /// [`ModelInfo::points`](crate::model::ModelInfo::points)), e.g. wind on the payload: at
    /// each step `L = [0; M(q)^-1 J_p(q)']` at the estimate (its columns are the state
    /// derivatives a unit force along x, y, z causes), so that `rho` bounds the gain from the
    /// force in N to the weighted error.
    PointForce { point: usize },
}

/// The input `u*` of the linearization `A = d(f + g u*)/dx` at each step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LinearizationInput {
    /// The input the plant saw over the last period, `u(t_{k-1})` plus the estimated input
    /// disturbance (paper eqs. 94-95).
    #[default]
    LastInput,
    /// The setpoint's reference (equilibrium) input `u_ref(x_d)`, the input the plant sees at
    /// rest there. `A` then does not follow the last input: when that input saturates and
    /// changes sign from one period to the next (a long rope, a large move), the `g(x) u*` part
    /// of `A` flips with it, and so does the gain.
    Reference,
}

/// Gamma-iteration within a sampling instant, and tracking of `rho_min` along the trajectory.
///
/// When the Riccati equation (eq. 99) has no stabilizing solution at the level in force (the
/// operating point's `rho_min` exceeds it), the solve is repeated at `rho * factor^k`,
/// `k = 1..=max_raises`, and finally at the LQR limit `rho -> infinity`
/// (`S = (2/r) B B'`), which has a solution whenever `(A, B)` is stabilizable and `(A, Q)`
/// detectable. The first feasible level `hi` and the last infeasible one bracket `rho_min`;
/// `bisections` geometric bisections narrow the bracket, and the step applies the gain at
/// `max(rho, margin * hi)`, so the gain is both current and away from the blow-up of `P` at
/// `rho_min`. The attenuation guarantee is weaker at that instant than the configured `rho`.
///
/// The raised level is kept for the following steps (a solve per step, as at the nominal
/// level). Every `recheck` steps while it is raised, the margin is checked at
/// `level / margin` (raised again if `rho_min` grew past it) and a level lower by `relax`
/// is tried (taken if it keeps the margin), until the configured `rho` is back in force.
/// So `rho(t_k) = max(rho, ~margin * rho_min(x_k, u_{k-1}))` along the trajectory, changing
/// in steps of at most `relax` when it decreases.
///
/// `max_raises = 0` and `lqr_limit = false` keep the last valid gain instead (a stale gain).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RhoBackoff {
    /// Factor by which `rho` grows per attempt (> 1).
    pub factor: f64,
    /// Raised attempts before the LQR limit.
    pub max_raises: usize,
    /// Try the LQR limit after the raised attempts.
    pub lqr_limit: bool,
    /// Geometric bisections of the bracket `(last infeasible, first feasible]` after a raise.
    pub bisections: usize,
    /// Factor (>= 1) between the level applied after a raise and the estimated `rho_min`.
    pub margin: f64,
    /// Steps between checks of a raised level (0: a raised level is never lowered).
    pub recheck: usize,
    /// Factor (> 1) by which a raised level is lowered per check.
    pub relax: f64,
}

impl Default for RhoBackoff {
    /// Doubling up to 8 times (256 rho), then the LQR limit; 3 bisections (rho_min to 9 %), a
    /// margin of 2 over rho_min, a check every 10 steps lowering by 1.25.
    fn default() -> Self {
        RhoBackoff {
            factor: 2.0,
            max_raises: 8,
            lqr_limit: true,
            bisections: 3,
            margin: 2.0,
            recheck: 10,
            relax: 1.25,
        }
    }
}

/// `Ok` if `c` holds, else the invalid-setting error `what`.
fn ok(c: bool, what: &'static str) -> Result<(), ControlError> {
    if c {
        Ok(())
    } else {
        Err(ControlError::InvalidParams { what })
    }
}

impl RhoBackoff {
    /// Checks the settings: `factor > 1`, `margin >= 1`, `relax > 1`, all finite, at most 64
    /// raises and 16 bisections (each is a Riccati solve within one sampling instant).
    pub fn validate(&self) -> Result<(), ControlError> {
        ok(
            self.factor.is_finite() && self.factor > 1.0,
            "the rho back-off factor must be finite and > 1",
        )?;
        ok(
            self.margin.is_finite() && self.margin >= 1.0,
            "the rho back-off margin must be finite and >= 1",
        )?;
        ok(
            self.relax.is_finite() && self.relax > 1.0,
            "the rho back-off relax factor must be finite and > 1",
        )?;
        ok(
            self.max_raises <= 64,
            "the rho back-off may raise rho at most 64 times",
        )?;
        ok(
            self.bisections <= 16,
            "the rho back-off may bisect at most 16 times",
        )
    }
}

impl<const NX: usize, const NU: usize> Default for ControllerParams<NX, NU> {
    /// `Q = I`, `r = 0.01`, `rho = 5`, `L = I`, `Ts = 0.01 s`, the model's limits, no
    /// feedforward beyond `u_eq` and no error bound (the paper's law), the solver's defaults.
    fn default() -> Self {
        ControllerParams {
            q: SMatrix::identity(),
            r: 0.01,
            rho: 5.0,
            l: SMatrix::identity(),
            disturbance_channel: DisturbanceChannel::Fixed,
            ts: 0.01,
            limits: None,
            feedforward: false,
            error_limits: None,
            integral_time: None,
            disturbance_feedforward: false,
            linearize_at: LinearizationInput::LastInput,
            riccati: RiccatiParams::default(),
            rho_backoff: RhoBackoff::default(),
        }
    }
}

impl<const NX: usize, const NU: usize> ControllerParams<NX, NU> {
    /// The disturbance matrix `L` of the design at state `x` of model `M`: [`Self::l`] for
    /// [`DisturbanceChannel::Fixed`], else [`super::point_force_channel`] (`x` is where it
    /// is formed: the estimate in the loop, an operating point for `rho_min`).
    pub fn channel_at<M, const NQ: usize>(
        &self,
        p: &M::Params,
        x: &nalgebra::SVector<f64, NX>,
    ) -> Result<SMatrix<f64, NX, NX>, crate::model::DynamicsError>
    where
        M: CraneModel<NQ, NX, NU>,
    {
        match self.disturbance_channel {
            DisturbanceChannel::Fixed => Ok(self.l),
            DisturbanceChannel::PointForce { point } => {
                super::point_force_channel::<M, NQ, NX, NU>(p, x, point)
            }
        }
    }

    /// Checks the settings and returns the input limits in force for model `M` (these
    /// settings' own, else the model's declared ones).
    pub fn validate<M, const NQ: usize>(&self) -> Result<[Option<(f64, f64)>; NU], ControlError>
    where
        M: CraneModel<NQ, NX, NU>,
    {
        ok(
            self.r.is_finite() && self.r > 0.0,
            "r must be finite and > 0",
        )?;
        // rho = +inf is the LQR limit (no disturbance term).
        ok(self.rho > 0.0, "rho must be > 0 (inf for the LQR limit)")?;
        ok(
            self.ts.is_finite() && self.ts > 0.0,
            "Ts must be finite and > 0",
        )?;
        ok(self.q.iter().all(|v| v.is_finite()), "Q must be finite")?;
        ok(
            (self.q - self.q.transpose()).amax() <= 1e-12 * self.q.amax().max(1.0),
            "Q must be symmetric",
        )?;
        ok(self.l.iter().all(|v| v.is_finite()), "L must be finite")?;
        if let DisturbanceChannel::PointForce { point } = self.disturbance_channel {
            let points = M::info().points.len();
            ok(
                point < points,
                "the disturbance channel names a point the model does not have",
            )?;
            ok(
                points <= super::channel::MAX_POINTS,
                "the disturbance channel supports models with at most 16 named points",
            )?;
            ok(
                NX >= 3,
                "a point-force disturbance channel needs at least 3 states",
            )?;
        }
        if let Some(el) = &self.error_limits {
            ok(el.iter().all(|v| *v > 0.0), "error limits must be > 0")?;
        }
        let mut limits = [None; NU];
        match self.limits {
            Some(l) => {
                for (i, (lo, hi)) in l.iter().enumerate() {
                    ok(
                        !lo.is_nan() && !hi.is_nan() && lo <= hi,
                        "limits must satisfy lo <= hi",
                    )?;
                    limits[i] = Some((*lo, *hi));
                }
            }
            None => {
                for (i, info) in M::info().inputs.iter().take(NU).enumerate() {
                    limits[i] = info.limits;
                }
            }
        }
        ok(
            self.riccati.validate().is_ok(),
            "the Riccati solver settings are invalid",
        )?;
        self.rho_backoff.validate()?;
        Ok(limits)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn back_off_settings_are_checked() {
        assert_eq!(RhoBackoff::default().validate(), Ok(()));
        let d = RhoBackoff::default();
        let bad = [
            RhoBackoff { factor: 1.0, ..d },
            RhoBackoff {
                factor: f64::NAN,
                ..d
            },
            RhoBackoff { margin: 0.5, ..d },
            RhoBackoff { relax: 1.0, ..d },
            RhoBackoff {
                relax: f64::INFINITY,
                ..d
            },
            RhoBackoff {
                max_raises: 65,
                ..d
            },
            RhoBackoff {
                bisections: 17,
                ..d
            },
        ];
        for b in bad {
            assert!(
                matches!(b.validate(), Err(ControlError::InvalidParams { .. })),
                "{b:?}"
            );
        }
        // A margin of exactly 1 (apply the bisected rho itself) is allowed.
        assert_eq!(RhoBackoff { margin: 1.0, ..d }.validate(), Ok(()));
    }
}
