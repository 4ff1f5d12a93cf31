//! The harness's typed errors: the planning core's ([`CoreError`], wrapped whole, so its
//! variants are written once) plus the harness's own: tables (polars), CSV, figures and
//! model fits. Callers match on variants, never on text; the CLI turns bad input
//! ([`Error::is_input`]) into one line on stderr and exit code 2, every other failure into
//! exit code 1.

use std::path::Path;

use reachgrasp_core::base::InputError;
pub use reachgrasp_core::Error as CoreError;

/// Why a statistical fit produced no estimates.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Some fitted probabilities are numerically 0 or 1: the data are (quasi-)separated.
    #[error("perfect separation: fitted probabilities numerically 0 or 1; the estimates do not exist")]
    Separation,
    /// IRLS did not converge.
    #[error("IRLS did not converge in {0} iterations")]
    NotConverged(usize),
    /// XᵀWX is singular.
    #[error("the design matrix is rank deficient (collinear or empty columns: {0})")]
    RankDeficient(String),
    /// A mixed model was asked for without a `(1 | group)` term, or for the gaussian family.
    #[error("a mixed model needs a `(1 | group)` term and the binomial or gamma family")]
    NoGroups,
    /// Too few rows for the parameters.
    #[error("{n} rows cannot estimate {p} coefficients")]
    TooFewRows {
        /// Rows.
        n: usize,
        /// Coefficients.
        p: usize,
    },
}

/// Everything a harness call can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A failure of the planning core, which the harness shares: bad input (exit code 2 in
    /// the CLI), I/O on a path, JSON, or a failure with only a message.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// Building, writing or reading a columnar table failed.
    #[error("parquet: {0}")]
    Parquet(#[from] polars::error::PolarsError),
    /// Writing or reading CSV failed.
    #[error("csv: {0}")]
    Csv(#[from] csv::Error),
    /// Drawing a figure failed (what the plotting backend said).
    #[error("drawing failed: {0}")]
    Plot(String),
    /// A model could not be fitted (separation, non-convergence, rank deficiency).
    #[error("{model}: {source}")]
    Fit {
        /// The model (its name or formula).
        model: String,
        /// Why.
        #[source]
        source: FitError,
    },
}

/// `Result` with the harness's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl From<InputError> for Error {
    fn from(e: InputError) -> Self {
        Self::Core(e.into())
    }
}

impl From<serde_json::Error> for Error {
    fn from(e: serde_json::Error) -> Self {
        Self::Core(e.into())
    }
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Self::Core(CoreError::io(path, source))
    }

    /// A failure with only a message, where no variant says more.
    pub fn failed(message: impl Into<String>) -> Self {
        Self::Core(CoreError::Failed(message.into()))
    }

    /// Whether it is bad input.
    pub fn is_input(&self) -> bool {
        matches!(self, Self::Core(CoreError::Input(_)))
    }

    /// The bad input it is, or itself when it is another failure.
    pub fn into_input(self) -> std::result::Result<InputError, Self> {
        match self {
            Self::Core(CoreError::Input(e)) => Ok(e),
            other => Err(other),
        }
    }

    /// The exit code the CLI ends with: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Core(e) => e.exit_code(),
            _ => 1,
        }
    }
}
