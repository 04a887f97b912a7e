//! Why a scene could not be loaded.

/// A scene that could not be read or is invalid.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid TOML or has unknown or mistyped fields.
    #[error("scene file {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message (names the line, column and field).
        message: String,
    },
    /// The file names a preset that does not exist.
    #[error("scene field `preset`: unknown preset {name:?} (known: {known})")]
    UnknownPreset {
        /// The name given.
        name: String,
        /// The names that exist.
        known: String,
    },
    /// A field has a value the simulator cannot use.
    #[error("scene field `{field}`: {reason}")]
    Invalid {
        /// Dotted path of the field, as in the file (e.g. `contact.bed_bed.normal_stiffness_n_per_m`).
        field: String,
        /// What is wrong, with the value given.
        reason: String,
    },
}

/// Shorthand for an [`SceneError::Invalid`].
pub(crate) fn invalid(field: &str, reason: impl Into<String>) -> SceneError {
    SceneError::Invalid { field: field.to_string(), reason: reason.into() }
}
