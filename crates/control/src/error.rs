//! The one error type of this crate.

use softgrasp_message::Num;
use thiserror::Error;

/// Invalid gains or inputs of a controller.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    /// A gain is out of its range.
    #[error("gain {name}{} = {} is out of range ({expected})", index.map(|i| format!("[{i}]")).unwrap_or_default(), Num(*.value))]
    InvalidGain {
        /// Its field in [`crate::PaperGains`].
        name: &'static str,
        /// Its index, for a per-joint or per-finger gain.
        index: Option<usize>,
        /// Its value.
        value: f64,
        /// The admissible range, in words.
        expected: &'static str,
    },
    /// The desired attitude `R_d` is not a rotation matrix.
    #[error("the desired attitude R_d is not a rotation matrix")]
    NotARotation,
    /// An input has the wrong size.
    #[error("{what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// The size required.
        expected: usize,
        /// The size given.
        found: usize,
    },
    /// An input is not finite.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
}
