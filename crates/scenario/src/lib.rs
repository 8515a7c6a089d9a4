//! Scenario files for softgrasp: a TOML file in, a validated closed-loop system, the paper's
//! controller and the initial grasp out, and the run itself with its record.
//!
//! - [`Scenario::load`]: the file's schema (softgrasp-spec's `ScenarioFile`) read and validated
//!   with one-line errors naming the file, the field and the reason; the initial grasp by
//!   damped least squares ([`solve_grasp`]), refused unless every fingertip centre is within
//!   [`IK_TOLERANCE`] of its target and the grasp is regular.
//! - [`run`]: the optional settling phase, then attitude control, recorded into a [`Record`]
//!   (softgrasp-record's column table with the controller's own columns, as in
//!   `docs/outputs.md`), in memory or streamed to CSV; [`summarize`] and [`resolved`] describe
//!   the run, [`write_run_files`] writes them into its run directory (softgrasp-record's
//!   `RunDir`).
//! - [`Sweep`]: many runs of one scenario with parameters varied (`docs/sweeps.md`).
//!
//! ```
//! use softgrasp_scenario::{IK_TOLERANCE, Record, Scenario, run};
//! use std::ops::ControlFlow;
//!
//! // The paper's scenario (doctests run in crates/scenario).
//! let scenario = Scenario::load("../../scenarios/paper.toml")?;
//! assert!(scenario.grasp.residual < IK_TOLERANCE);
//! let record = Record::new(&scenario.system, &scenario.controller);
//! let outcome = run(&scenario, 0.02, record, &|| false, |_t| ControlFlow::Continue(()));
//! assert_eq!(outcome.record.len(), 3); // t = 0, 0.01, 0.02 at 100 rows per second
//! assert!(outcome.fault.is_none());
//! # Ok::<(), softgrasp_scenario::ScenarioError>(())
//! ```

mod build;
mod error;
mod fields;
mod ik;
mod limits;
mod output;
mod record;
mod run;
mod summary;
mod sweep;

pub use build::{
    IK_TOLERANCE, MAX_INPUT_BYTES, MAX_STEPS, SADDLE_WARNING_RAD, SINGULAR_GRASP_RATIO, Scenario,
};
pub use error::ScenarioError;
pub use fields::{
    FIELDS, Field, Least, MAX_GRAVITY, MAX_LATENCY, MAX_SENSOR_RATE, column_label, field_label,
    fields_markdown_table,
};
pub use ik::{GraspSolution, solve_grasp};
pub use output::{RunFilesError, write_run_files, write_timeseries};
pub use record::{Record, RowStats, SlipEvent};
pub use run::{Phase, RunOutcome, Settled, Stop, run, run_settled, run_settled_with, settle};
pub use summary::{resolved, summarize};
pub use sweep::{
    ClassifySpec, JobsError, MAX_JOBS, MAX_RUNS, Outcome, ParameterMode, ParameterSpec, SampleSpec,
    Sweep, SweepError, SweepFile, SweepRow, csv_fields, jobs, shard,
};
