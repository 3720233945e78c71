//! Typed errors of the library. The binary maps them to exit codes:
//! bad input → 2, a run that fails (unstable, controller died, …) → 1.

use std::path::PathBuf;

/// Every error sandswim reports to a user.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Something the user supplied (URDF, scene, bed file, option) is invalid.
    /// The message names the file, the element or field, and what would be valid.
    #[error("{0}")]
    Input(String),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The simulation became unstable or otherwise cannot continue.
    /// The message names the cause, the step and the likely fix.
    #[error("{0}")]
    Run(String),
    /// The run was interrupted by the user (Ctrl-C).
    #[error("interrupted")]
    Interrupted,
}

impl Error {
    /// Convenience constructor for input errors.
    pub fn input(msg: impl Into<String>) -> Self {
        Error::Input(msg.into())
    }
    /// Convenience constructor for run errors.
    pub fn run(msg: impl Into<String>) -> Self {
        Error::Run(msg.into())
    }
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
    /// Process exit status for this error: 2 for bad input (including a path that cannot be
    /// read or written: the user named it), 1 for a run that failed.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) | Error::Io { .. } => 2,
            _ => 1,
        }
    }
}

/// Result alias used throughout the crate.
pub type Result<T> = std::result::Result<T, Error>;
