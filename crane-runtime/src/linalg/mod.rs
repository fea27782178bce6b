//! Fixed-size dense linear algebra for the controller: the H-infinity Riccati solver
//! ([`solve_care`], paper eqs. 99/107), the `rho_min` search ([`rho_min`]) and the kernels
//! behind them. Everything works on `SMatrix<f64, N, N>` (or on stack arrays) and never
//! allocates; `N` is a const generic with no extra bounds (nalgebra's own LU/Schur on a generic
//! `Const<N>` would need `ToTypenum` bounds in every caller, so the kernels are written here).
//!
//! # Method, and why
//!
//! `A'P + PA + Q - PSP = 0` with `S = (2/r) BB' - rho^-2 LL'` indefinite.
//!
//! - **Cold: SDA** ([`sda`]), the structure-preserving doubling algorithm of Chu, Fan & Lin
//!   (2005). It converges quadratically like the Hamiltonian sign function but every step is a
//!   handful of `N x N` products and one `N x N` LU (the sign function needs a `2N x 2N`
//!   inverse per step, ~8x the flops, and `2N` sizes that stable Rust cannot name); unlike
//!   Newton-Kleinman it needs no stabilizing initial guess, which an indefinite `S` makes hard
//!   to find. The Cayley shift is chosen as `|det Ham|^(1/2N)` (geometric mean of the
//!   Hamiltonian eigenvalue moduli) or, after a first solve, by minimizing the contraction
//!   `max |(l + g)/(l - g)|` over the previous closed-loop eigenvalues. 6-8 steps on the crane.
//! - **Refinement and warm start: Newton / chord** ([`correction_step`]): Kleinman's Newton
//!   step is a Lyapunov solve by Bartels-Stewart ([`solve_lyapunov_schur`]) on the real Schur
//!   form ([`real_schur`]) of `A - SP`. Between consecutive linearizations the Schur form of
//!   the previous closed loop is reused (chord method: no decomposition per step, linear
//!   convergence at a rate ~ the relative change of the data: 1e-3 -> 4 steps). If the
//!   contraction is poor, Newton steps with a refreshed basis follow; if that fails, cold.
//!   Chosen over a Schur-per-step Newton because the `N x N` Schur form (~2.8 us) costs four
//!   chord steps.
//! - **Acceptance**: the real Schur form of the final `A - SP` gives the spectral abscissa
//!   (< 0 certifies that the Hamiltonian, with eigenvalues `+-eig(A - SP)`, is off the
//!   imaginary axis) and is stored for the next warm start; a Cholesky test requires `P > 0`.
//!   Failures are diagnosed into [`NoSolutionReason`] (imaginary-axis Hamiltonian eigenvalue
//!   via [`closest_to_imaginary_axis`], indefinite `P` below `rho_min`, unbounded `P`).

// `!(x > tol)` is deliberate throughout: it also rejects NaN. Index loops are the clearest way
// to write these small dense kernels.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

mod hamiltonian;
mod lu;
mod lyapunov;
mod lyapunov_operator;
mod newton;
mod rho_min;
mod riccati;
mod schur;
mod sda;
mod symmetric;

pub use hamiltonian::closest_to_imaginary_axis;
pub use lu::{Lu, SingularMatrix};
pub use lyapunov::{solve_lyapunov_schur, solve_quasi_triangular_lyapunov, SingularLyapunov};
pub use lyapunov_operator::LyapunovInverse;
pub use newton::{care_residual, correction_step};
pub use rho_min::{hinf_feasible, rho_min, RhoMinParams};
pub use riccati::{
    hinf_quadratic_term, solve_care, NoSolutionReason, RiccatiError, RiccatiInfo, RiccatiParams,
    RiccatiWorkspace,
};
pub use schur::{real_schur, schur_eigenvalues, standardize_2x2, SchurFailed};
pub use sda::{sda, SdaFailure, SdaOutcome};
pub use symmetric::{is_positive_definite, symmetric_eigenvalues};
