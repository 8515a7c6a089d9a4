//! Errors of model loading: one line naming the file, the element and the reason.

/// A URDF that cannot be read or that this model cannot represent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read or is not well-formed URDF.
    #[error("{file}: {reason}")]
    Read { file: String, reason: String },
    /// The URDF is well-formed, but one of its elements is invalid or unsupported.
    #[error("{file}: {element}: {reason}")]
    Invalid { file: String, element: String, reason: String },
}
