//! Test support shared by the softgrasp crates' tests (a dev-dependency only, never
//! published):
//!
//! - [`Rng`]: a small deterministic generator (xorshift64*), so every test case is
//!   reproducible from its seed;
//! - [`CountingAllocator`] and [`allocations`]: a global allocator that counts heap
//!   allocations per thread, for tests that assert a hot path allocates nothing;
//! - [`random_urdf`], [`random_urdf_with_mimics`]: random kinematic trees with every
//!   supported joint type, optionally with `<mimic>` joints;
//! - [`project_admissible`], [`five_point_derivative`]: admissible velocities (`A v = 0`) and
//!   the five-point difference of the power-balance tests;
//! - [`output_within`], [`scratch_dir`], [`sorted_names`]: a child process with a time cap,
//!   a fresh directory, a directory's names, for the command-line tests.

mod alloc;
mod numeric;
mod process;
mod rng;
mod urdf;

pub use alloc::{CountingAllocator, allocations};
pub use numeric::{five_point_derivative, project_admissible};
pub use process::{output_within, scratch_dir, sorted_names};
pub use rng::Rng;
pub use urdf::{random_urdf, random_urdf_with_mimics};
