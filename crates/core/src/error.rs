//! The one error type of the refshare library.
//!
//! Every variant names *what* failed (a file path, a field, a setting) and *why*, so that a
//! message printed by the CLI is enough for a user to fix the input.

use std::path::{Path, PathBuf};

/// The refshare library's error.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A file was read but its content is malformed, inconsistent or unsupported.
    #[error("{}: {problem}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
    /// An input value (a setting, a field, a vector) is invalid.
    #[error("{what}: {problem}")]
    Invalid {
        /// The setting or field, as the user knows it (e.g. `--m-w`, `light 3 direction`).
        what: String,
        /// What is wrong with it.
        problem: String,
    },
    /// A numerical problem: degenerate data, singular system, too few samples.
    #[error("{what}: {problem}")]
    Numerical {
        /// The computation (e.g. `spatial fit`).
        what: String,
        /// What went wrong and, where possible, what to change.
        problem: String,
    },
}

/// `Result` with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Io { path: path.as_ref().to_path_buf(), source }
    }
    /// A malformed file.
    pub fn format(path: impl AsRef<Path>, problem: impl Into<String>) -> Self {
        Error::Format { path: path.as_ref().to_path_buf(), problem: problem.into() }
    }
    /// An invalid input value.
    pub fn invalid(what: impl Into<String>, problem: impl Into<String>) -> Self {
        Error::Invalid { what: what.into(), problem: problem.into() }
    }
    /// A numerical failure.
    pub fn numerical(what: impl Into<String>, problem: impl Into<String>) -> Self {
        Error::Numerical { what: what.into(), problem: problem.into() }
    }
}
