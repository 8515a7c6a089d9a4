//! The one error type of this crate: setup errors, and the fault events that stop a run.

use softgrasp_contact::ContactError;
use softgrasp_control::ControlError;
use softgrasp_message::Num;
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

/// What went wrong at the time of a [`SimError::Fault`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Fault {
    /// A contact left the model's validity (`ContactLost`, `Overcompressed`, `OutsideFace`).
    #[error(transparent)]
    Contact(ContactError),
    /// The controller met an input it cannot act on (a non-finite measurement).
    #[error("controller: {0}")]
    Control(ControlError),
    /// A block of the KKT system is singular (not positive definite, or its pivot ratio
    /// `min L_ii² / max L_ii²` fell below the tolerance; 0 if the factorization broke down).
    #[error("singular {block} (pivot ratio {pivot_ratio:e})")]
    SingularKkt {
        /// The block that failed to factor.
        block: KktBlock,
        /// Its `min L_ii² / max L_ii²` (0 if the factorization broke down).
        pivot_ratio: f64,
    },
    /// The adaptive integrator needed a step below its minimum.
    #[error("step size {h:e} s fell below the minimum")]
    StepSizeUnderflow {
        /// The step size the error control asked for, s.
        h: f64,
    },
    /// A state component, a force or an acceleration is NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// What is not finite, e.g. `"state"` or `"accelerations"`.
        what: &'static str,
    },
    /// The run took as many steps as its limit ([`crate::Simulator::with_step_limit`]).
    #[error("the limit of {limit} integration steps was reached")]
    StepLimit {
        /// The step limit that was reached.
        limit: usize,
    },
    /// A contact needs more friction than its coefficient gives: the slip margin
    /// `μ f - |(λ_X, λ_Z)|` (N) went negative ([`crate::System::with_friction`]; raised by a
    /// runner that stops on it).
    #[error("finger {} would slip: friction margin {} N", .finger + 1, Num(*.margin))]
    WouldSlip {
        /// The slipping finger (index from 0).
        finger: usize,
        /// Its slip margin `μ f - |(λ_X, λ_Z)|`, N (negative).
        margin: f64,
    },
}

impl Fault {
    /// The event's name, e.g. `"ContactLost"`, for machine-readable reports.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Contact(e) => e.kind(),
            Self::Control(_) => "Control",
            Self::SingularKkt { .. } => "SingularKkt",
            Self::StepSizeUnderflow { .. } => "StepSizeUnderflow",
            Self::NonFinite { .. } => "NonFinite",
            Self::StepLimit { .. } => "StepLimit",
            Self::WouldSlip { .. } => "WouldSlip",
        }
    }

    /// The finger the event concerns (index from 0), `None` for events of the whole system.
    pub fn finger(&self) -> Option<usize> {
        match self {
            Self::Contact(e) => e.finger(),
            Self::WouldSlip { finger, .. } => Some(*finger),
            _ => None,
        }
    }
}

/// Everything that can go wrong when building a [`crate::System`] or [`crate::Simulator`], or
/// running one. Finger numbers in messages count from 1 (as the record's columns do); the
/// `finger` fields are indices from 0.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// A URDF link named as a fingertip frame does not exist.
    #[error("the robot has no link named {name:?} (fingertip frame of finger {})", .finger + 1)]
    NoSuchFrame {
        /// The finger whose fingertip frame it is (index from 0).
        finger: usize,
        /// The link name that was not found.
        name: String,
    },
    /// The robot has a joint that moves no mass ([`softgrasp_multibody::Model::massless`]):
    /// its mass matrix is singular, so its dynamics cannot be integrated.
    #[error(
        "joint '{joint}' moves no mass at q = 0: the mass matrix is singular, so the robot cannot be simulated"
    )]
    MasslessJoint {
        /// The joint's name.
        joint: String,
    },
    /// An input has the wrong size.
    #[error("{what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// The input, e.g. `"state q"` or `"fingers"`.
        what: &'static str,
        /// The size it must have.
        expected: usize,
        /// The size it has.
        found: usize,
    },
    /// A parameter is out of its range.
    #[error("parameter {name} = {} is out of range ({expected})", Num(*.value))]
    InvalidParameter {
        /// The parameter's name, e.g. `"gravity"`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The range it must lie in, in words, e.g. `"finite, >= 0"`.
        expected: &'static str,
    },
    /// The contact model rejected its input (sizes).
    #[error("contact model: {0}")]
    Contact(ContactError),
    /// The controller rejected its input (sizes).
    #[error("controller: {0}")]
    Control(ControlError),
    /// An iterative analysis did not converge: the equilibrium Newton iteration
    /// ([`crate::find_equilibrium`]), the eigenvalue solver, or a gain bisection.
    #[error("{what} did not converge after {iterations} iterations (residual {})", Num(*.residual))]
    NotConverged {
        /// The analysis, e.g. `"equilibrium Newton iteration"`.
        what: &'static str,
        /// The iterations done (0 for a solver that reports none).
        iterations: usize,
        /// The residual norm at the end (NaN for a solver that reports none).
        residual: f64,
    },
    /// A fault event at time `t`: the run stops there, and whatever was recorded before stays
    /// with the caller.
    #[error("t = {} s: {source}", time(.t))]
    Fault {
        /// The simulation time of the event, s.
        t: f64,
        /// What went wrong.
        source: Fault,
    },
}

/// A time for messages: to the picosecond, without the step grid's rounding noise
/// (`0.563`, not `0.5630000000000001`).
fn time(t: &f64) -> Num {
    Num((t * 1e12).round() / 1e12)
}

impl SimError {
    /// A fault event at `t`.
    pub(crate) fn fault(t: f64, source: Fault) -> Self {
        Self::Fault { t, source }
    }

    /// The fault event, `None` for setup errors.
    pub fn as_fault(&self) -> Option<(f64, &Fault)> {
        match self {
            Self::Fault { t, source } => Some((*t, source)),
            _ => None,
        }
    }

    /// The variant's name, e.g. `"ContactLost"` (a fault's own kind), for machine-readable
    /// reports.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::NoSuchFrame { .. } => "NoSuchFrame",
            Self::MasslessJoint { .. } => "MasslessJoint",
            Self::DimensionMismatch { .. } => "DimensionMismatch",
            Self::InvalidParameter { .. } => "InvalidParameter",
            Self::Contact(_) => "Contact",
            Self::Control(_) => "Control",
            Self::NotConverged { .. } => "NotConverged",
            Self::Fault { source, .. } => source.kind(),
        }
    }

    /// Turns a controller error at time `t` into a fault event where it is one.
    pub(crate) fn from_control(t: f64, e: ControlError) -> Self {
        match e {
            ControlError::NonFinite { .. } => Self::fault(t, Fault::Control(e)),
            other => Self::Control(other),
        }
    }
}
