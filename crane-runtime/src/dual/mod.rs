//! Forward-mode dual numbers for run-time Jacobians of generic (hand-written) code.
//!
//! The derivative of every elementary function comes from [`rules`], the same table the code
//! generator differentiates with.

pub mod rules;
