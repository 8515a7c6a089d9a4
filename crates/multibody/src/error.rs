//! Errors of model loading (one line naming the file, the element and the reason) and of
//! argument sizes.

/// A URDF that cannot be read or that this model cannot represent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read or is not well-formed URDF.
    #[error("{file}: {reason}")]
    Read {
        /// The file's path, or the name given to a URDF loaded from text.
        file: String,
        /// What went wrong, e.g. the parser's message.
        reason: String,
    },
    /// The URDF is well-formed, but one of its elements is invalid or unsupported.
    #[error("{file}: {element}: {reason}")]
    Invalid {
        /// The file's path, or the name given to a URDF loaded from text.
        file: String,
        /// The offending element, e.g. `joint 'j1' <limit>`.
        element: String,
        /// Why the element is refused.
        reason: String,
    },
}

/// An argument of an algorithm whose length does not fit the model (as Pinocchio's
/// `CHECK_ARGUMENT_SIZE`, checked in release builds too).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{argument}: length {found}, the model needs {expected}")]
pub struct SizeError {
    /// The argument's name, e.g. `"q"`, or `"data"` for a `Data` made for another model.
    pub argument: &'static str,
    /// The length the argument must have.
    pub expected: usize,
    /// The length it has.
    pub found: usize,
}

/// Why forward dynamics ([`crate::aba`]) cannot be computed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ForwardError {
    /// An argument's length does not fit the model.
    #[error(transparent)]
    Size(#[from] SizeError),
    /// The model has a joint that moves no mass ([`crate::Model::massless`]): `H` is singular
    /// everywhere along it, so `H⁻¹` does not exist.
    #[error(
        "joint '{joint}' moves no mass at q = 0: the mass matrix is singular, so forward dynamics is undefined"
    )]
    MasslessJoint {
        /// The joint's name.
        joint: String,
    },
}

/// `Ok` when `found == expected`, else the [`SizeError`] naming `argument`.
#[inline]
pub(crate) fn check_size(
    argument: &'static str,
    expected: usize,
    found: usize,
) -> Result<(), SizeError> {
    if found == expected { Ok(()) } else { Err(SizeError { argument, expected, found }) }
}
