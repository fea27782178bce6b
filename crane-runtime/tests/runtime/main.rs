//! The control library's integration tests, one module per part, in one test binary: each
//! binary links the library and instantiates its generic stack for the hand-written models
//! again, so one binary builds once what six built six times.

mod counting_allocator;
mod disturbance;
mod energy;
mod filter;
mod nmpc;
mod riccati;
mod shaping;
