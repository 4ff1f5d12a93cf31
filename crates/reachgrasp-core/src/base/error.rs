//! The planning core's typed errors (the harness adds its table, CSV, plot and fit failures). [`InputError`] is bad input (a file, a flag or a value) and
//! names the file and the field at fault; [`Error`] is everything a library call can fail
//! with, one variant per kind of failure, so callers match on variants, never on text.
//!
//! The CLI turns [`Error::Input`] into one line on stderr and exit code 2, every other
//! variant into exit code 1; the library never panics on user input.

use std::path::{Path, PathBuf};

/// A problem with user input (a file, a flag or a value), located by file and field.
#[derive(Debug, thiserror::Error)]
#[error("{}: {field}: {message}", file.display())]
pub struct InputError {
    /// The file (or `<command line>`) the bad value came from.
    pub file: PathBuf,
    /// The field, key or flag that is wrong (e.g. `planner.epsilon_deg`).
    pub field: String,
    /// What is wrong and, where possible, what to change.
    pub message: String,
}

impl InputError {
    /// Builds an error for `field` of `file`.
    pub fn new(file: impl AsRef<Path>, field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { file: file.as_ref().to_path_buf(), field: field.into(), message: message.into() }
    }

    /// An error about a command-line flag rather than a file.
    pub fn flag(flag: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new("<command line>", flag, message)
    }
}

/// Everything a library call can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: the file (or flag) and field to change. Exit code 2 in the CLI.
    #[error(transparent)]
    Input(#[from] InputError),
    /// Reading or writing a file failed for a reason outside the input (disk, permissions).
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Serialising JSON failed.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
    /// A computation of the pipeline gave up (a grasp model with no successful pose, a map
    /// generator with no acceptable candidate): the input is well formed but yields nothing.
    #[error("{0}")]
    Failed(String),
}

/// `Result` with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Self::Io { path: path.as_ref().to_path_buf(), source }
    }

    /// The exit code the CLI ends with: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Input(_) => 2,
            _ => 1,
        }
    }
}

/// Adds the path to an I/O result: `std::fs::read(p).at(p)?`.
pub trait IoContext<T> {
    /// Turns an I/O error into [`Error::Io`] naming `path`.
    fn at(self, path: impl AsRef<Path>) -> Result<T>;
}

impl<T> IoContext<T> for std::io::Result<T> {
    fn at(self, path: impl AsRef<Path>) -> Result<T> {
        self.map_err(|e| Error::io(path, e))
    }
}
