//! Scenario errors: one line naming the file, the field and the reason.

/// A scenario that cannot be read, or that is refused before anything runs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read or is not valid TOML for a scenario.
    #[error("{file}: {reason}")]
    Read { file: String, reason: String },
    /// A field has an invalid value, or the scenario as a whole cannot start.
    #[error("{file}: {field}: {reason}")]
    Invalid { file: String, field: String, reason: String },
}
