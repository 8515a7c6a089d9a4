//! The one error type of this crate: setup errors and fault events of a run.

use contact::ContactError;
use control::ControlError;
use thiserror::Error;

/// Which linear system of the constrained dynamics failed to factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KktBlock {
    /// The generalized mass matrix `M = blockdiag(H, m I₃, R Ī Rᵀ)`.
    MassMatrix,
    /// The constraint Schur complement `A M⁻¹ Aᵀ` (2N × 2N).
    SchurComplement,
}

impl std::fmt::Display for KktBlock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::MassMatrix => write!(f, "mass matrix M"),
            Self::SchurComplement => write!(f, "Schur complement A M^-1 A^T"),
        }
    }
}

/// Everything that can go wrong when building a [`crate::System`] or running it.
///
/// The fault events of a run (`ContactLost`, `Overcompressed`, `OutsideFace`, `SingularKkt`,
/// `NonFinite`) carry the time `t` of the evaluation that detected them; the run stops there and
/// whatever was recorded before stays with the caller.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// A URDF link named as a fingertip frame does not exist.
    #[error("the robot has no link named {name:?} (fingertip frame of finger {})", .finger + 1)]
    NoSuchFrame {
        /// Index of the finger (from 0; messages count from 1, as the record's columns do).
        finger: usize,
        /// The link name given.
        name: String,
    },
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
    /// A parameter is out of its range.
    #[error("parameter {name} = {value} is out of range ({expected})")]
    InvalidParameter {
        /// Its name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The admissible range, in words.
        expected: &'static str,
    },
    /// The contact model rejected its input (setup or dimensions).
    #[error("contact model: {0}")]
    Contact(#[from] ContactError),
    /// The controller rejected its gains or inputs (setup or dimensions).
    #[error("controller: {0}")]
    Control(#[from] ControlError),
    /// Fault: `Δr_i ≥ r_i`, fingertip `finger` no longer touches its face.
    #[error("t = {} s: finger {} lost contact (delta_r = {delta_r} >= radius {radius})", time(.t), .finger + 1)]
    ContactLost {
        /// Time of the event.
        t: f64,
        /// Index of the finger (from 0; messages count from 1, as the record's columns do).
        finger: usize,
        /// Its `Δr_i`.
        delta_r: f64,
        /// Its radius `r_i`.
        radius: f64,
    },
    /// Fault: `Δr_i ≤ 0`, the fingertip centre reached the face plane.
    #[error("t = {} s: finger {} is compressed through (delta_r = {delta_r} <= 0)", time(.t), .finger + 1)]
    Overcompressed {
        /// Time of the event.
        t: f64,
        /// Index of the finger (from 0; messages count from 1, as the record's columns do).
        finger: usize,
        /// Its `Δr_i`.
        delta_r: f64,
    },
    /// Fault: the contact point of `finger` left the polygon of its face (or came closer to an
    /// edge than the configured margin).
    #[error("t = {} s: finger {} left face {face} (edge margin {margin} m)", time(.t), .finger + 1)]
    OutsideFace {
        /// Time of the event.
        t: f64,
        /// Index of the finger (from 0; messages count from 1, as the record's columns do).
        finger: usize,
        /// The face it presses.
        face: usize,
        /// Distance inside the polygon's edges (negative outside).
        margin: f64,
    },
    /// Fault: a block of the KKT system is singular (not positive definite, or its pivot ratio
    /// `min L_ii² / max L_ii²` fell below the tolerance).
    #[error("t = {} s: singular {block} (pivot ratio {pivot_ratio:e})", time(.t))]
    SingularKkt {
        /// Time of the event.
        t: f64,
        /// Which block.
        block: KktBlock,
        /// `min L_ii² / max L_ii²`, 0 if the factorization broke down.
        pivot_ratio: f64,
    },
    /// Fault: the adaptive integrator needed a step below its minimum.
    #[error("t = {} s: step size {h:e} s fell below the minimum", time(.t))]
    StepSizeUnderflow {
        /// Time of the event.
        t: f64,
        /// The step it wanted.
        h: f64,
    },
    /// Fault: a state component, a force or an acceleration is NaN or infinite.
    #[error("t = {} s: {what} is not finite", time(.t))]
    NonFinite {
        /// Time of the event.
        t: f64,
        /// What is not finite.
        what: &'static str,
    },
}

/// A time for messages: to the picosecond, without the step grid's rounding noise
/// (`0.563`, not `0.5630000000000001`).
fn time(t: &f64) -> f64 {
    (t * 1e12).round() / 1e12
}

impl SimError {
    /// The time of a fault event, `None` for setup errors.
    pub fn time(&self) -> Option<f64> {
        match self {
            Self::ContactLost { t, .. }
            | Self::Overcompressed { t, .. }
            | Self::OutsideFace { t, .. }
            | Self::SingularKkt { t, .. }
            | Self::StepSizeUnderflow { t, .. }
            | Self::NonFinite { t, .. } => Some(*t),
            _ => None,
        }
    }

    /// The variant's name, e.g. `"ContactLost"`, for machine-readable reports.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::NoSuchFrame { .. } => "NoSuchFrame",
            Self::DimensionMismatch { .. } => "DimensionMismatch",
            Self::InvalidParameter { .. } => "InvalidParameter",
            Self::Contact(_) => "Contact",
            Self::Control(_) => "Control",
            Self::ContactLost { .. } => "ContactLost",
            Self::Overcompressed { .. } => "Overcompressed",
            Self::OutsideFace { .. } => "OutsideFace",
            Self::SingularKkt { .. } => "SingularKkt",
            Self::NonFinite { .. } => "NonFinite",
            Self::StepSizeUnderflow { .. } => "StepSizeUnderflow",
        }
    }

    /// The finger a fault event concerns (index from 0), `None` for events of the whole system.
    pub fn finger(&self) -> Option<usize> {
        match self {
            Self::ContactLost { finger, .. }
            | Self::Overcompressed { finger, .. }
            | Self::OutsideFace { finger, .. } => Some(*finger),
            _ => None,
        }
    }

    /// Turns a contact error found while evaluating a state at time `t` into a fault event.
    pub(crate) fn from_contact(t: f64, e: ContactError) -> Self {
        match e {
            ContactError::ContactLost { finger, delta_r, radius } => {
                Self::ContactLost { t, finger, delta_r, radius }
            }
            ContactError::Overcompressed { finger, delta_r } => {
                Self::Overcompressed { t, finger, delta_r }
            }
            ContactError::OutsideFace { finger, face, margin } => {
                Self::OutsideFace { t, finger, face, margin }
            }
            ContactError::NonFinite { what } => Self::NonFinite { t, what },
            other => Self::Contact(other),
        }
    }

    /// Turns a controller error at time `t` into a fault event where it is one.
    pub(crate) fn from_control(t: f64, e: ControlError) -> Self {
        match e {
            ControlError::NonFinite { what } => Self::NonFinite { t, what },
            other => Self::Control(other),
        }
    }
}
