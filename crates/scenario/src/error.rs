//! Scenario errors: one line naming the file, the field and the reason.

/// A scenario that cannot be read, or that is refused before anything runs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read or is not valid TOML for a scenario.
    #[error("{file}: {reason}")]
    Read {
        /// The scenario's (or sweep's) file path.
        file: String,
        /// Why it could not be read or parsed (an I/O error, or the TOML error).
        reason: String,
    },
    /// A field has an invalid value, or the scenario as a whole cannot start.
    #[error("{file}: {field}: {reason}")]
    Invalid {
        /// The scenario's (or sweep's) file path.
        file: String,
        /// The field's path in the file, e.g. `fingers[1].radius`.
        field: String,
        /// Why the value is refused.
        reason: String,
    },
}
