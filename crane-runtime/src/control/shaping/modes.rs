//! The oscillatory modes of a crane at a setpoint, from its linearization there.
//!
//! A complex pair `lambda = -sigma +- i omega_d` of the linearization gives the mode
//! `omega = |lambda|`, `zeta = sigma / |lambda|` (`s^2 + 2 zeta omega s + omega^2` has exactly
//! these roots). Two linearizations are offered ([`ModeSource`]):
//!
//! - [`ModeSource::Free`]: the eigenvalues of `A = d(f + g u_eq)/dx` at `(x_d, u_eq(x_d))`, the
//!   crane with its drives free (no input). The payload then swings against the trolley's
//!   inertia: for a cart-pendulum (cart mass `M`, payload `m`, rope `L`)
//!   `omega = sqrt(g/L (1 + m/M))`, and the two swing angles of a tower crane have different
//!   frequencies (the slew inertia differs from the trolley mass).
//! - [`ModeSource::DrivenHeld`]: the unactuated coordinates with the driven ones held at the
//!   setpoint, the textbook input-shaping assumption that the drive follows its command
//!   exactly. From the second-order form `M q'' + D q' + K q = S u` at rest, where
//!   `K = -M A_qq` and `D = -M A_qq'` are read off the acceleration rows of `A`, the modes are
//!   the roots of `det(M_uu s^2 + D_uu s + K_uu) = 0` on the unactuated block `u`: for a
//!   cart-pendulum `omega = sqrt(g/L)`.
//!
//! - [`ModeSource::ClosedLoop`]: the eigenvalues of `A - B K` with the LQR gain `K` of the
//!   setpoint, the modes the tracking loop actually has. Its step response to a setpoint
//!   change rings at these modes, not at the free or held pendulum's.
//!
//! Real eigenvalues (the drives' friction and integrator modes) and pairs damped above
//! `max_damping` are not modes to shape.

use super::shaper::{Mode, MAX_MODES};
use crate::control::equilibrium::equilibrium_input;
use crate::control::ControlError;
use crate::linalg::{real_schur, schur_eigenvalues};
use crate::model::{CraneModel, Linearization};
use nalgebra::{SMatrix, SVector};

/// Which linearization the shaped frequencies come from (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ModeSource {
    /// The eigenvalues of `A` at the setpoint: the crane with its drives free.
    #[default]
    Free,
    /// The unactuated coordinates with the driven coordinates held at the setpoint.
    DrivenHeld,
    /// The eigenvalues of `A - B K`, `K` the LQR gain at the setpoint.
    ClosedLoop,
}

impl ModeSource {
    /// The name in study files: `free`, `held` or `closed_loop`.
    pub fn name(self) -> &'static str {
        match self {
            ModeSource::Free => "free",
            ModeSource::DrivenHeld => "held",
            ModeSource::ClosedLoop => "closed_loop",
        }
    }

    /// The source named `name` ([`ModeSource::name`]), `None` for an unknown name.
    pub fn from_name(name: &str) -> Option<Self> {
        [
            ModeSource::Free,
            ModeSource::DrivenHeld,
            ModeSource::ClosedLoop,
        ]
        .into_iter()
        .find(|s| s.name() == name)
    }
}

/// Why the modes could not be found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModesError {
    /// The QR iteration of the real Schur form did not converge, or `A` is not finite.
    Eigenvalues,
    /// The unactuated block of the inertia is singular.
    SingularInertia,
    /// More than [`MAX_MODES`] oscillatory modes below the damping bound.
    TooManyModes,
}

impl ModesError {
    /// The error as a static sentence.
    pub fn message(&self) -> &'static str {
        match self {
            ModesError::Eigenvalues => {
                "the eigenvalues of the linearization at the setpoint did not converge"
            }
            ModesError::SingularInertia => "the inertia of the unactuated coordinates is singular",
            ModesError::TooManyModes => {
                "more than 4 oscillatory modes to shape (lower the damping bound)"
            }
        }
    }
}

impl From<ModesError> for ControlError {
    fn from(e: ModesError) -> Self {
        ControlError::InvalidParams { what: e.message() }
    }
}

/// Up to [`MAX_MODES`] modes, by ascending frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Modes {
    modes: [Mode; MAX_MODES],
    len: usize,
}

impl Default for Modes {
    fn default() -> Self {
        Modes {
            modes: [Mode {
                omega: 1.0,
                zeta: 0.0,
            }; MAX_MODES],
            len: 0,
        }
    }
}

impl Modes {
    /// The modes.
    pub fn as_slice(&self) -> &[Mode] {
        &self.modes[..self.len]
    }

    fn push(&mut self, m: Mode) -> Result<(), ModesError> {
        if self.len == MAX_MODES {
            return Err(ModesError::TooManyModes);
        }
        let mut i = self.len;
        while i > 0 && self.modes[i - 1].omega > m.omega {
            self.modes[i] = self.modes[i - 1];
            i -= 1;
        }
        self.modes[i] = m;
        self.len += 1;
        Ok(())
    }
}

/// The oscillatory modes of the leading `n x n` block of `h` (column-major, overwritten by its
/// real Schur form), damped at most `max_damping`.
fn modes_of(h: &mut [f64], n: usize, max_damping: f64) -> Result<Modes, ModesError> {
    real_schur(h, None, n).map_err(|_| ModesError::Eigenvalues)?;
    let mut modes = Modes::default();
    let mut result = Ok(());
    schur_eigenvalues(h, n, |re, im| {
        let omega = crane_math::sqrt(re * re + im * im);
        // One of each pair; a pair split by rounding from a double real root is not a mode.
        if im > 1e-9 * omega && result.is_ok() {
            let zeta = -re / omega;
            if (0.0..=max_damping).contains(&zeta) && zeta < 1.0 {
                result = modes.push(Mode { omega, zeta });
            }
        }
    });
    result.map(|()| modes)
}

/// The oscillatory modes of `a` damped at most `max_damping` (unstable pairs, `zeta < 0`,
/// are left out: no shaper cancels a growing oscillation).
pub fn oscillatory_modes<const N: usize>(
    a: &SMatrix<f64, N, N>,
    max_damping: f64,
) -> Result<Modes, ModesError> {
    let mut h = *a;
    modes_of(h.as_mut_slice(), N, max_damping)
}

/// The linearization of model `M` at the setpoint `x_d` brought to rest (its rates zeroed),
/// with its equilibrium input.
pub fn rest_linearization<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x_d: &SVector<f64, NX>,
) -> Result<(SVector<f64, NX>, Linearization<NX, NU>), ControlError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let mut rest = *x_d;
    for c in 0..NQ {
        rest[2 * c + 1] = 0.0;
    }
    let u_eq = equilibrium_input::<M, NQ, NX, NU>(p, &rest)?;
    Ok((rest, M::linearize(p, &rest, &u_eq)?))
}

/// The modes of `A - B K`.
pub fn closed_loop_modes<const NX: usize, const NU: usize>(
    lin: &Linearization<NX, NU>,
    k: &SMatrix<f64, NU, NX>,
    max_damping: f64,
) -> Result<Modes, ModesError> {
    oscillatory_modes(&(lin.a - lin.b * k), max_damping)
}

/// The open-loop modes of model `M` at the setpoint `x_d` (at rest, with its equilibrium
/// input): [`ModeSource::Free`] or [`ModeSource::DrivenHeld`] (for
/// [`ModeSource::ClosedLoop`], which needs a gain, [`closed_loop_modes`]), damped at most
/// `max_damping`.
pub fn setpoint_modes<M, const NQ: usize, const NX: usize, const NU: usize>(
    p: &M::Params,
    x_d: &SVector<f64, NX>,
    source: ModeSource,
    max_damping: f64,
) -> Result<Modes, ControlError>
where
    M: CraneModel<NQ, NX, NU>,
{
    let (rest, lin) = rest_linearization::<M, NQ, NX, NU>(p, x_d)?;
    match source {
        ModeSource::Free => Ok(oscillatory_modes(&lin.a, max_damping)?),
        ModeSource::ClosedLoop => Err(ControlError::InvalidParams {
            what: "the closed-loop modes need the gain (closed_loop_modes)",
        }),
        ModeSource::DrivenHeld => {
            let mut q = SVector::<f64, NQ>::zeros();
            for c in 0..NQ {
                q[c] = rest[2 * c];
            }
            let mass = M::mass_matrix(p, &q)?;
            let inputs = M::info().inputs;
            let mut free = [0usize; NQ];
            let mut nu = 0;
            for c in 0..NQ {
                if !inputs.iter().any(|i| i.drives == c) {
                    free[nu] = c;
                    nu += 1;
                }
            }
            Ok(held_modes(&lin.a, &mass, &free[..nu], max_damping)?)
        }
    }
}

/// The modes of the coordinates `free` with all others held: roots of
/// `det(M_ff s^2 + D_ff s + K_ff)`, `K = -M A_qq`, `D = -M A_qq'` (see the module docs).
pub fn held_modes<const NQ: usize, const NX: usize>(
    a: &SMatrix<f64, NX, NX>,
    mass: &SMatrix<f64, NQ, NQ>,
    free: &[usize],
    max_damping: f64,
) -> Result<Modes, ModesError> {
    let mut a_qq = SMatrix::<f64, NQ, NQ>::zeros();
    let mut a_vv = SMatrix::<f64, NQ, NQ>::zeros();
    for i in 0..NQ {
        for j in 0..NQ {
            a_qq[(i, j)] = a[(2 * i + 1, 2 * j)];
            a_vv[(i, j)] = a[(2 * i + 1, 2 * j + 1)];
        }
    }
    let stiffness = -(mass * a_qq);
    let damping = -(mass * a_vv);
    let nf = free.len();
    // M_ff padded with the identity to NQ x NQ, so its inverse is a static one.
    let mut m_ff = SMatrix::<f64, NQ, NQ>::identity();
    for (r, &i) in free.iter().enumerate() {
        for (c, &j) in free.iter().enumerate() {
            m_ff[(r, c)] = mass[(i, j)];
        }
    }
    let m_inv = m_ff.try_inverse().ok_or(ModesError::SingularInertia)?;
    // The 2 nf x 2 nf state matrix [[0, I], [-M_ff^-1 K_ff, -M_ff^-1 D_ff]], column-major in
    // the leading entries of an NX x NX buffer.
    let n = 2 * nf;
    let mut h = SMatrix::<f64, NX, NX>::zeros();
    let buf = h.as_mut_slice();
    for r in 0..nf {
        buf[r + (nf + r) * n] = 1.0;
        for c in 0..nf {
            let (mut k, mut d) = (0.0, 0.0);
            for (l, &fl) in free.iter().enumerate() {
                k += m_inv[(r, l)] * stiffness[(fl, free[c])];
                d += m_inv[(r, l)] * damping[(fl, free[c])];
            }
            buf[(nf + r) + c * n] = -k;
            buf[(nf + r) + (nf + c) * n] = -d;
        }
    }
    modes_of(buf, n, max_damping)
}
