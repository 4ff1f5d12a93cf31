//! The runner's row types. One [`RunRow`] per (trial, smoother); one [`PathRow`] per vertex
//! of each stored path. Columns that are undefined for a failed run are null, never NaN.

crate::row_schema! {
    /// One planning run smoothed by one method (the smoothing study's unit of analysis).
    pub struct RunRow {
        /// Study name from the experiment file.
        pub study: String,
        /// Design block (e.g. `main`, `map6-followup`).
        pub block: String,
        /// Trial number in design order, from 0.
        pub trial: u64,
        /// Stable trial key the seed is derived from.
        pub trial_key: String,
        /// The trial's RNG seed.
        pub seed: u64,
        /// Planner name.
        pub algorithm: String,
        /// Smoother name.
        pub smoother: String,
        /// Environment name (e.g. `map-06`).
        pub environment: String,
        /// Environment number (map 1–12).
        pub environment_id: i64,
        /// Density level, 1 (low) – 3 (high).
        pub level: i64,
        /// Density level name.
        pub level_name: String,
        /// Repetition number, from 1.
        pub repetition: i64,
        /// How planning ended (`solved`, `iteration_limit`, ...).
        pub status: String,
        /// Whether a verified path was found.
        pub success: bool,
        /// Planning wall time, seconds (excludes smoothing).
        pub planning_time_s: f64,
        /// Smoothing wall time, seconds.
        pub smoothing_time_s: Option<f64>,
        /// Planning plus smoothing time, seconds.
        pub total_time_s: Option<f64>,
        /// Planner iterations.
        pub iterations: u64,
        /// Nodes in all trees.
        pub nodes: u64,
        /// Nodes in the start tree.
        pub nodes_start_tree: u64,
        /// Nodes in the goal tree (0 for single-tree planners).
        pub nodes_goal_tree: u64,
        /// CD calls made while planning (incl. start/goal and final path checks).
        pub cd_calls_planning: u64,
        /// CD calls made while smoothing.
        pub cd_calls_smoothing: Option<u64>,
        /// Smoothing passes (the last removes nothing).
        pub smoothing_passes: Option<u64>,
        /// Vertices of the raw path.
        pub vertices_raw: Option<u64>,
        /// Vertices after smoothing.
        pub vertices_smoothed: Option<u64>,
        /// Raw path length, Euclidean, degrees.
        pub raw_path_length_deg: Option<f64>,
        /// Raw path joint travel (city-block length), degrees.
        pub raw_path_length_cb_deg: Option<f64>,
        /// Raw path PIC.
        pub raw_pic: Option<f64>,
        /// Raw path JAIC.
        pub raw_jaic: Option<f64>,
        /// Smoothed path length, Euclidean, degrees.
        pub path_length_deg: Option<f64>,
        /// Smoothed path joint travel (city-block length), degrees.
        pub path_length_cb_deg: Option<f64>,
        /// Line-of-sight distance start→goal, Euclidean, degrees.
        pub los_deg: Option<f64>,
        /// Smoothed path PIC, in (0, 1].
        pub pic: Option<f64>,
        /// Smoothed path JAIC, in (0, 1].
        pub jaic: Option<f64>,
        /// Smoothed path ND_e = 1/PIC − 1.
        pub nd_e: Option<f64>,
        /// Smoothed path ND_cb = 1/JAIC − 1.
        pub nd_cb: Option<f64>,
        /// Whether the smoothed path is its line of sight.
        pub is_los: Option<bool>,
    }
}

/// One vertex of a stored path; joint values live in columns `q1..qn`, added by the writer.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PathRow {
    /// Trial number (joins [`RunRow::trial`]).
    pub trial: u64,
    /// `raw` or the smoother's name.
    pub path: String,
    /// Vertex index along the path, from 0.
    pub vertex: u64,
    /// Joint values, degrees.
    pub q_deg: Vec<f64>,
}

impl PathRow {
    /// Rows → DataFrame with columns trial, path, vertex, q1..qn.
    pub fn to_dataframe(rows: &[PathRow], dim: usize) -> polars::prelude::PolarsResult<polars::prelude::DataFrame> {
        use polars::prelude::*;
        let mut cols = vec![
            Column::new("trial".into(), rows.iter().map(|r| r.trial).collect::<Vec<_>>()),
            Column::new("path".into(), rows.iter().map(|r| r.path.as_str()).collect::<Vec<_>>()),
            Column::new("vertex".into(), rows.iter().map(|r| r.vertex).collect::<Vec<_>>()),
        ];
        for j in 0..dim {
            cols.push(Column::new(format!("q{}", j + 1).into(), rows.iter().map(|r| r.q_deg[j]).collect::<Vec<_>>()));
        }
        DataFrame::new(rows.len(), cols)
    }

    /// Flat records for CSV: trial, path, vertex, q1..qn.
    pub fn csv_records(rows: &[PathRow], dim: usize) -> Vec<Vec<String>> {
        let mut out = vec![["trial", "path", "vertex"].iter().map(|s| s.to_string()).chain((1..=dim).map(|j| format!("q{j}"))).collect()];
        for r in rows {
            let mut rec = vec![r.trial.to_string(), r.path.clone(), r.vertex.to_string()];
            rec.extend(r.q_deg.iter().map(|v| format!("{v}")));
            out.push(rec);
        }
        out
    }
}
