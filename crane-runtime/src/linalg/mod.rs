//! Fixed-size dense linear algebra for the controller (stub, being written).

mod lu;
mod schur;

pub use lu::{Lu, SingularMatrix};
pub use schur::{real_schur, schur_eigenvalues, standardize_2x2, SchurFailed};
