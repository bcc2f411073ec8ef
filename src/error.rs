//! Typed library errors. The binary alone maps them to messages and exit codes.

use std::path::PathBuf;

/// Every failure the library reports. Messages name the file, line or key and the reason.
#[derive(Debug, thiserror::Error)]
pub enum HoopError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A mesh file line could not be parsed or is physically invalid.
    #[error("{path}:{line}: {reason}")]
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// 1-based line number (0 when the error concerns the whole file).
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A scenario file (TOML) is malformed or holds an invalid value.
    #[error("{path}: {reason}")]
    Scenario {
        /// The scenario file (or `<built-in>`).
        path: PathBuf,
        /// What is wrong, naming the key.
        reason: String,
    },
    /// A coil geometry is invalid (too few nodes, coincident nodes, crossing wire, non-finite).
    #[error("coil '{coil}': {reason}")]
    Geometry {
        /// Coil name.
        coil: String,
        /// What is wrong.
        reason: String,
    },
    /// The time stepping failed (step-size collapse, an event not located, a singular solve):
    /// the run stops as diverged.
    #[error("the time stepping failed: {reason}")]
    Solver {
        /// What failed, with the time.
        reason: String,
    },
    /// An invalid parameter passed through the library API.
    #[error("invalid parameter `{key}`: {reason}")]
    Parameter {
        /// Parameter name.
        key: String,
        /// What is wrong.
        reason: String,
    },
}

/// Library result type.
pub type Result<T> = std::result::Result<T, HoopError>;

impl HoopError {
    /// Shorthand for a [`HoopError::Parameter`].
    pub fn param(key: impl Into<String>, reason: impl Into<String>) -> Self {
        HoopError::Parameter {
            key: key.into(),
            reason: reason.into(),
        }
    }
    /// Shorthand for a [`HoopError::Solver`].
    pub fn solver(reason: impl Into<String>) -> Self {
        HoopError::Solver {
            reason: reason.into(),
        }
    }
    /// Shorthand for a [`HoopError::Geometry`].
    pub fn geometry(coil: impl Into<String>, reason: impl Into<String>) -> Self {
        HoopError::Geometry {
            coil: coil.into(),
            reason: reason.into(),
        }
    }
}
