//! Fixed-size dense linear algebra for the controller (stub, being written).

mod hamiltonian;
mod lu;
mod lyapunov;
mod newton;
mod rho_min;
mod riccati;
mod schur;
mod sda;
mod symmetric;

pub use hamiltonian::closest_to_imaginary_axis;
pub use lu::{Lu, SingularMatrix};
pub use lyapunov::{solve_lyapunov_schur, solve_quasi_triangular_lyapunov, SingularLyapunov};
pub use newton::{care_residual, correction_step};
pub use riccati::{
    hinf_quadratic_term, solve_care, NoSolutionReason, RiccatiError, RiccatiInfo, RiccatiParams,
    RiccatiWorkspace,
};
pub use rho_min::{hinf_feasible, rho_min, RhoMinParams};
pub use schur::{real_schur, schur_eigenvalues, standardize_2x2, SchurFailed};
pub use sda::{sda, SdaFailure, SdaOutcome};
pub use symmetric::{is_positive_definite, symmetric_eigenvalues};
