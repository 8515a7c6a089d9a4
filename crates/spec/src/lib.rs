//! The softgrasp scenario file's schema, typed: what a scenario says, before anything is
//! built from it. serde reads it from TOML (or the `parameters` of a run's
//! `scenario.resolved.json`), unknown fields refused, every number read exactly (an integer
//! where a float is due is refused if it has no exact double); softgrasp-scenario validates
//! it and builds the closed loop from it.
//!
//! ```
//! use softgrasp_spec::ShapeSpec;
//!
//! // A unit cube about the centre of mass, as its corners.
//! let corners = (0..8).map(|k| [k & 1, k >> 1 & 1, k >> 2 & 1].map(|b| b as f64 - 0.5));
//! let cube = ShapeSpec::Vertices { vertices: corners.collect() };
//! assert_eq!(cube.polyhedron().map(|p| p.faces().len()), Ok(6));
//! ```

pub mod exact;
mod file;
mod shape;

pub use file::{
    AttitudeSpec, ControlSpec, DisturbanceSpec, FingerSpec, GravityCompensationSpec, InertiaSpec,
    InitialSpec, IntegratorSpec, ObjectSpec, RobotSpec, ScenarioFile, SensorSpec, SettleSpec,
    ShapeSpec, SimulationSpec, SlipPolicy, TermsSpec, TrajectorySpec, WaypointSpec,
};

/// The README example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctest;
