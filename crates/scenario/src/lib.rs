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
//! ```no_run
//! let scenario = softgrasp_scenario::Scenario::load("scenarios/paper.toml")?;
//! println!("IK residual {:e} m", scenario.grasp.residual);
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
