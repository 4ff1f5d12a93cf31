//! Typed errors for bad input: every one names the file and the field at fault.
//!
//! The CLI turns an [`InputError`] into one line on stderr and exit code 2; the library
//! never panics on user input.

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
