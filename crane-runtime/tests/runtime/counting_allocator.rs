//! The binary's global allocator: crane-testkit's counting allocator, for the tests that a
//! control step allocates nothing.

pub use crane_testkit::counting_allocator::{allocations, Counting};

#[global_allocator]
static ALLOCATOR: Counting = Counting;
