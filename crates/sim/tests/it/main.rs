//! The integration tests of softgrasp-sim, one binary (a module per former test file):
//! one link instead of one per file.

mod common;

// Counts allocations per thread, for the allocation tests (softgrasp_testkit::allocations).
#[global_allocator]
static GLOBAL: softgrasp_testkit::CountingAllocator = softgrasp_testkit::CountingAllocator;

mod adaptive_and_alloc;
mod closed_loop;
mod linearize;
mod rosenbrock;
mod sensor;
mod trajectory;
