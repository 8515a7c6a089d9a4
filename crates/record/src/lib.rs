//! The record of a softgrasp run as its files describe it, without the simulation, for the
//! programs that write runs and those that read them:
//!
//! - the column table ([`COLUMNS`], with a controller's own groups in [`record_groups`]) and the
//!   groups a run directory lists ([`GroupInfo`] in [`COLUMNS_FILE`]);
//! - the numbers' text ([`format_number`]) and a CSV stream of number rows written beside the
//!   run ([`CsvStream`]);
//! - `summary.json`, typed ([`Summary`]);
//! - the run directory ([`RunDir`]): its file names in one place ([`TIMESERIES`], [`SUMMARY`],
//!   [`RESOLVED`], …), written as one set, never over a user's files, behind a [`RunLock`].
//!
//! ```
//! use softgrasp_record::{FORCE, Repeat, format_number};
//!
//! assert_eq!(FORCE.repeat, Repeat::PerFinger);
//! assert_eq!(FORCE.names(&[], 2), ["f_1", "f_2"]);
//! assert_eq!(FORCE.title(), "f [N]");
//! assert_eq!(format_number(1e-5), "1e-5");
//! ```

mod columns;
mod number;
mod run_dir;
mod stream;
mod summary;

pub use columns::{
    ANGULAR_VELOCITY, ATTITUDE, ATTITUDE_ERROR, COLUMNS, COLUMNS_FILE, COMPENSATION,
    CONSTRAINT_RESIDUAL, ColumnGroup, DESIRED_ATTITUDE, DISTURBANCE_FORCE, DISTURBANCE_POWER,
    DISTURBANCE_TORQUE, ENERGY, FORCE, FRICTION_NEEDED, GroupInfo, JOINT_DISSIPATION,
    JOINT_POSITION, JOINT_VELOCITY, MEASURED_ATTITUDE, MULTIPLIERS, NORMAL_DISSIPATION,
    OBJECT_POSITION, OBJECT_VELOCITY, OTHER_POWER, PENETRATION, POWER_RESIDUAL, Presence, Repeat,
    SENSOR_ERROR, SLIP_MARGIN, TIME, TWIST_DISSIPATION, markdown_table, record_groups,
};
pub use number::{format_number, push_number, write_number_row};
pub use run_dir::{
    INTERRUPTED_SUFFIX, MARKER, OutputError, OutputErrorKind, REPLAY, RESOLVED, RunDir, RunLock,
    SUMMARY, SWEEP_CSV, SWEEP_JSON, TIMESERIES, pretty_json,
};
pub use stream::{CsvStream, WriteError};
pub use summary::{ENERGY_TOLERANCE, FaultSummary, SettlingSummary, SlipSummary, Summary};

/// The README example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctest;
