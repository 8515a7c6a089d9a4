//! Scenario errors: one line naming the file, the field and the reason, of a kind a program
//! can tell apart without reading the message ([`ScenarioError::kind`]).

/// A scenario (or sweep) that cannot be read, or that is refused before anything runs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file cannot be read: missing, not a regular file, too large or not UTF-8.
    #[error("{file}: {reason}")]
    Read {
        /// The scenario's (or sweep's) file path.
        file: String,
        /// Why it cannot be read.
        reason: String,
    },
    /// The text is not TOML of the file's schema: a syntax error, an unknown field, a value
    /// of the wrong type or an array of the wrong length (the TOML reader's message, with its
    /// line).
    #[error("{file}: {reason}")]
    Syntax {
        /// The scenario's (or sweep's) file path.
        file: String,
        /// The TOML reader's message.
        reason: String,
    },
    /// A field has a value the scenario refuses: out of its bounds, inconsistent with another
    /// field or with the robot (a link it does not have, a URDF that does not load).
    #[error("{file}: {field}: {reason}")]
    Invalid {
        /// The scenario's (or sweep's) file path.
        file: String,
        /// The field's path in the file, e.g. `fingers[1].radius`.
        field: String,
        /// Why the value is refused.
        reason: String,
    },
    /// Every field is valid, but the initial grasp is not: the fingertips cannot reach their
    /// contact points, the grasp is singular, or the closed loop cannot be solved there.
    #[error("{file}: {field}: {reason}")]
    Grasp {
        /// The scenario's file path.
        file: String,
        /// The fields to change (`fingers`, `initial.q_guess`, `initial state`).
        field: String,
        /// Why the grasp is refused.
        reason: String,
    },
}

/// What kind of [`ScenarioError`] it is, as a short name (`"read"`, `"syntax"`, `"invalid"`,
/// `"grasp"`): the Python package's exception classes follow it.
impl ScenarioError {
    /// The kind's name.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Read { .. } => "read",
            Self::Syntax { .. } => "syntax",
            Self::Invalid { .. } => "invalid",
            Self::Grasp { .. } => "grasp",
        }
    }

    /// The file's path.
    pub fn file(&self) -> &str {
        self.parts().0
    }

    /// The field's path in the file, for the kinds that have one.
    pub fn field(&self) -> Option<&str> {
        self.parts().1
    }

    /// Why it is refused, without the file and the field.
    pub fn reason(&self) -> &str {
        self.parts().2
    }

    /// `(file, field, reason)`.
    fn parts(&self) -> (&str, Option<&str>, &str) {
        match self {
            Self::Read { file, reason } | Self::Syntax { file, reason } => (file, None, reason),
            Self::Invalid { file, field, reason } | Self::Grasp { file, field, reason } => {
                (file, Some(field), reason)
            }
        }
    }
}
