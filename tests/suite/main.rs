//! Every integration test in one binary: each module was its own test binary, and each of those
//! linked the application with every generated model again. The allocation test stays apart
//! (`tests/alloc.rs`): it installs a counting global allocator for its whole process.

mod basin;
mod battery;
mod bryson;
mod cli_input;
mod cli_outputs;
mod closed_loop;
mod controller;
mod determinism;
mod disturbances;
mod model_studies;
mod new_models;
mod nmpc;
mod non_finite;
mod parameters;
mod regenerate;
mod replay;
mod report;
mod shaping;
mod studies;
mod tower_generated;
