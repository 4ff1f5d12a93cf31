//! What trials produce: one trial's rows, paths and progress samples ([`TrialOutput`]), and a
//! whole sweep's ([`Sweep`]). The study seam returns them, the checkpoint persists them.

use crate::store::{PathRow, ProgressRow, Row};

/// What one trial produced: a row per smoother and the paths.
#[derive(Debug, Clone)]
pub struct TrialOutput<K> {
    /// One row per smoother, in file order.
    pub rows: Vec<Row<K>>,
    /// Raw and smoothed path vertices.
    pub paths: Vec<PathRow>,
    /// An anytime planner's progress samples (empty for the others).
    pub progress: Vec<ProgressRow>,
}

/// Rows and paths of a whole sweep, in design order.
#[derive(Debug, Clone)]
pub struct Sweep<K> {
    /// Every row.
    pub rows: Vec<Row<K>>,
    /// Every path vertex.
    pub paths: Vec<PathRow>,
    /// Every progress sample (anytime planners only).
    pub progress: Vec<ProgressRow>,
    /// Wall time of the sweep, seconds.
    pub wall_time_s: f64,
}
