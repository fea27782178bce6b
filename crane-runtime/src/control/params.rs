//! Settings of the nonlinear H-infinity controller (paper Sections 4.2-4.3).

use crate::linalg::RiccatiParams;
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
    /// Disturbance input matrix `L` (paper: `I`).
    pub l: SMatrix<f64, NX, NX>,
    /// Sampling period `Ts`, seconds.
    pub ts: f64,
    /// Input limits `(lo, hi)` per input; `None` uses the model's declared limits, if any.
    pub limits: Option<[(f64, f64); NU]>,
    /// Add the reference-following feedforward `u_ref(x_d, x_d')` instead of the equilibrium
    /// input `u_eq(x_d)` (equal for constant setpoints; see [`super::reference_input`]).
    pub feedforward: bool,
    /// Settings of the Riccati solver.
    pub riccati: RiccatiParams,
}

impl<const NX: usize, const NU: usize> Default for ControllerParams<NX, NU> {
    /// `Q = I`, `r = 0.01`, `rho = 5`, `L = I`, `Ts = 0.01 s`, the model's limits, no
    /// feedforward beyond `u_eq` (the paper's law), the solver's defaults.
    fn default() -> Self {
        ControllerParams {
            q: SMatrix::identity(),
            r: 0.01,
            rho: 5.0,
            l: SMatrix::identity(),
            ts: 0.01,
            limits: None,
            feedforward: false,
            riccati: RiccatiParams::default(),
        }
    }
}
