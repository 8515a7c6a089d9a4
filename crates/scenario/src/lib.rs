//! Scenario files for softgrasp: a TOML file in, a validated closed-loop [`sim::System`] and
//! its initial grasp out, and the run itself with its record.
//!
//! - [`ScenarioFile`]: the file's schema (serde, unknown fields refused).
//! - [`Scenario::load`]: validation with one-line errors naming the file, the field and the
//!   reason; the initial grasp by damped least squares ([`solve_grasp`]), refused unless every
//!   fingertip centre is within [`IK_TOLERANCE`] of its target and the grasp is regular.
//! - [`run`]: the optional settling phase, then attitude control, recorded into a
//!   [`Record`] (the columns of `docs/outputs.md`).
//!
//! ```
//! use softgrasp_scenario::{IK_TOLERANCE, Scenario, run, settle};
//!
//! // The paper's scenario (doctests run in crates/scenario).
//! let scenario = Scenario::load("../../scenarios/paper.toml")?;
//! assert!(scenario.grasp.residual < IK_TOLERANCE);
//! let start = settle(&scenario)?;
//! let outcome = run(&scenario, &start.state, 0.02, |_t| {});
//! assert_eq!(outcome.record.len(), 3); // t = 0, 0.01, 0.02 at 100 rows per second
//! assert!(outcome.fault.is_none());
//! # Ok::<(), softgrasp_scenario::ScenarioError>(())
//! ```

mod build;
mod error;
mod file;
mod ik;
mod record;
mod run;

pub use build::{IK_TOLERANCE, Integration, SINGULAR_GRASP_RATIO, Scenario};
pub use error::ScenarioError;
pub use file::*;
pub use ik::{GraspSolution, solve_grasp};
pub use record::Record;
pub use run::{RunOutcome, Settled, run, settle};
