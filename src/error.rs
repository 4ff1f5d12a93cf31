//! The harness's typed errors: every failure of the planning core
//! ([`reachgrasp_core::Error`], variant for variant) plus the harness's own: tables (polars),
//! CSV, figures and model fits. Callers match on variants, never on text; the CLI turns
//! [`Error::Input`] into one line on stderr and exit code 2, every other variant into exit
//! code 1.

use std::path::{Path, PathBuf};

use reachgrasp_core::base::InputError;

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
    /// Building, writing or reading a columnar table failed.
    #[error("parquet: {0}")]
    Parquet(#[from] polars::error::PolarsError),
    /// Writing or reading CSV failed.
    #[error("csv: {0}")]
    Csv(#[from] csv::Error),
    /// Serialising JSON failed.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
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
    /// A computation of the pipeline gave up (a grasp model with no successful pose, a map
    /// generator with no acceptable candidate): the input is well formed but yields nothing.
    #[error("{0}")]
    Failed(String),
}

/// `Result` with the harness's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl From<reachgrasp_core::Error> for Error {
    fn from(e: reachgrasp_core::Error) -> Self {
        use reachgrasp_core::Error as Core;
        match e {
            Core::Input(e) => Self::Input(e),
            Core::Io { path, source } => Self::Io { path, source },
            Core::Json(e) => Self::Json(e),
            Core::Failed(m) => Self::Failed(m),
        }
    }
}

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
