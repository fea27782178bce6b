//! What a successful [`solve_care`](super::solve_care) reports.

/// What the solver did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RiccatiInfo {
    /// SDA doubling steps plus Newton / chord correction steps of the accepted path.
    pub iterations: usize,
    /// Relative residual `||A'P + PA + Q - PSP|| / (||A'P|| + ||PA|| + ||Q|| + ||PSP||)`.
    pub residual: f64,
    /// Largest real part of the eigenvalues of `A - SP` (negative for an accepted solution);
    /// a certified upper bound on it when `abscissa_is_bound`.
    pub spectral_abscissa: f64,
    /// True if `spectral_abscissa` is the Lyapunov bound `-c/2` of a warm solve (certificate
    /// `X > 0`, `-(Ac'X + X Ac) > cX`, see [`solve_care`](super::solve_care)) instead of the
    /// Schur-form value. The bound is conservative (it can be many times closer to 0 than the
    /// true abscissa) and is never used to decide anything but acceptance, which it proves.
    pub abscissa_is_bound: bool,
    /// True if the warm path (from the workspace's previous solution) produced the result.
    pub warm_started: bool,
}
