//! Result rows. Every study's row is a [`Row`]: the [`CoreRow`] columns all studies share,
//! then its kind's own columns, declared beside the kind (`runner::planar::PlanarColumns`,
//! none; `runner::reach::ReachColumns`; `hardware::study::HardwareColumns`). One [`PathRow`]
//! per vertex of each stored path. Columns undefined for a failed run are null, never NaN.

use polars::prelude::{DataFrame, PolarsResult};

use super::schema::{Columns, Raw, Smoothed};
use crate::metrics::PathMetrics;

crate::column_group! {
    /// One path's metrics as columns, declared once: a row holds the raw path's
    /// (`PathColumns<Raw>`) and the smoothed path's (`PathColumns<Smoothed>`), each field under
    /// its list's name. A new path metric is a field of [`PathMetrics`] and one line here.
    pub struct PathColumns from PathMetrics {
        /// Vertices of the {path} path.
        vertices: u64 => [vertices_raw, vertices_smoothed],
        /// {Path} path length, Euclidean, degrees.
        length_deg: f64 => [raw_path_length_deg, path_length_deg],
        /// {Path} path joint travel (city-block length), degrees.
        length_cb_deg: f64 => [raw_path_length_cb_deg, path_length_cb_deg],
        /// Line-of-sight distance start→goal, Euclidean, degrees (the same for both paths).
        los_deg: f64 => [_, los_deg],
        /// {Path} path PIC, in (0, 1].
        pic: f64 => [raw_pic, pic],
        /// {Path} path JAIC, in (0, 1].
        jaic: f64 => [raw_jaic, jaic],
        /// {Path} path ND_e = 1/PIC − 1.
        nd_e: f64 => [raw_nd_e, nd_e],
        /// {Path} path ND_cb = 1/JAIC − 1.
        nd_cb: f64 => [raw_nd_cb, nd_cb],
        /// Whether the {path} path is its line of sight.
        is_los: bool => [_, is_los],
    }
}

crate::row_schema! {
    /// The columns every study's rows share: identity, seed, status, times, counters, and the
    /// raw and smoothed path metrics. Columns undefined for a failed run are null.
    pub struct CoreRow {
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
        /// Planner name (`goal-biased-rrt`, `rrt-connect`; `gr-rrt`, `ikbirrt`, `ikbirrt-<wgr>`; a registered planner's).
        pub algorithm: String,
        /// Smoother name (`classical`, `triple`).
        pub smoother: String,
        /// Environment name (`map-06`; the scene, `orchard` or `home-3`).
        pub environment: String,
        /// Environment number (map 1–12; the scene's number in the block, from 1).
        pub environment_id: i64,
        /// Level: density 1 (low) – 3 (high) of a map; reachability 1–3 of a target (0 when
        /// the scene has none).
        pub level: i64,
        /// Level name (`low` … `high`; `simple` … `difficult`, `object` at home).
        pub level_name: String,
        /// Repetition number, from 1.
        pub repetition: i64,
        /// How planning ended (`solved`, `iteration_limit`, ...).
        pub status: String,
        /// Whether a verified path was found.
        pub success: bool,
        /// Planning wall time, seconds (excludes smoothing; includes goal sampling and IK).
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
        /// Nodes in the goal tree (0 for single-tree planners; every goal root's tree for IKBiRRT and GR-RRT).
        pub nodes_goal_tree: u64,
        /// CD calls made while planning (incl. start/goal and final path checks).
        pub cd_calls_planning: u64,
        /// CD calls made while smoothing.
        pub cd_calls_smoothing: Option<u64>,
        /// Smoothing passes (the last removes nothing).
        pub smoothing_passes: Option<u64>,
        /// Shifted-split alternatives triple smoothing evaluated (thesis Fig. 34 step 4.3; 0 for classical smoothing, and for triple smoothing whose reading and k never try one).
        pub shifted_splits_tried: Option<u64>,
        /// Shifted splits that replaced the best split so far (fewer vertices).
        pub shifted_splits_won: Option<u64>,
        /// The raw path's metrics.
        pub raw: PathColumns<Raw>,
        /// The smoothed path's metrics.
        pub smoothed: PathColumns<Smoothed>,
    }
}

/// One planning run smoothed by one method: the shared core plus the study kind's columns.
/// Reads of core fields go through `Deref` (`row.success`); the kind's through `row.kind`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row<K> {
    /// Columns every study shares.
    pub core: CoreRow,
    /// The study kind's columns.
    pub kind: K,
}

impl<K> std::ops::Deref for Row<K> {
    type Target = CoreRow;
    fn deref(&self) -> &CoreRow {
        &self.core
    }
}

impl<K: Columns> Columns for Row<K> {
    fn names() -> Vec<&'static str> {
        let mut n = CoreRow::names();
        n.extend(K::names());
        n
    }
    fn docs() -> Vec<super::schema::ColumnDoc> {
        let mut d = CoreRow::docs();
        d.extend(K::docs());
        d
    }

    fn columns<'a>(rows: impl Iterator<Item = &'a Self> + Clone) -> Vec<polars::prelude::Column>
    where
        Self: 'a,
    {
        let mut c = CoreRow::columns(rows.clone().map(|r| &r.core));
        c.extend(K::columns(rows.map(|r| &r.kind)));
        c
    }

    fn from_frame(df: &DataFrame) -> PolarsResult<Vec<Self>> {
        let core = CoreRow::from_frame(df)?;
        let kind = K::from_frame(df)?;
        Ok(core.into_iter().zip(kind).map(|(core, kind)| Row { core, kind }).collect())
    }

    fn csv_fields(&self, out: &mut Vec<String>) {
        self.core.csv_fields(out);
        self.kind.csv_fields(out);
    }

    fn from_csv(headers: &csv::StringRecord, record: &csv::StringRecord) -> Result<Self, String> {
        Ok(Row { core: CoreRow::from_csv(headers, record)?, kind: K::from_csv(headers, record)? })
    }
}

/// Two groups side by side (a study kind whose columns extend another kind's).
impl<A: Columns, B: Columns> Columns for (A, B) {
    fn names() -> Vec<&'static str> {
        let mut n = A::names();
        n.extend(B::names());
        n
    }
    fn docs() -> Vec<super::schema::ColumnDoc> {
        let mut d = A::docs();
        d.extend(B::docs());
        d
    }

    fn columns<'a>(rows: impl Iterator<Item = &'a Self> + Clone) -> Vec<polars::prelude::Column>
    where
        Self: 'a,
    {
        let mut c = A::columns(rows.clone().map(|r| &r.0));
        c.extend(B::columns(rows.map(|r| &r.1)));
        c
    }

    fn from_frame(df: &DataFrame) -> PolarsResult<Vec<Self>> {
        Ok(A::from_frame(df)?.into_iter().zip(B::from_frame(df)?).collect())
    }

    fn csv_fields(&self, out: &mut Vec<String>) {
        self.0.csv_fields(out);
        self.1.csv_fields(out);
    }

    fn from_csv(headers: &csv::StringRecord, record: &csv::StringRecord) -> Result<Self, String> {
        Ok((A::from_csv(headers, record)?, B::from_csv(headers, record)?))
    }
}

impl<K: Columns> Row<K> {
    /// Rows → a DataFrame with one typed column per field (core first).
    pub fn to_dataframe(rows: &[Self]) -> PolarsResult<DataFrame> {
        DataFrame::new(rows.len(), <Self as Columns>::columns(rows.iter()))
    }

    /// A DataFrame with these columns → rows (the round trip of `to_dataframe`).
    pub fn from_dataframe(df: &DataFrame) -> PolarsResult<Vec<Self>> {
        <Self as Columns>::from_frame(df)
    }
}

/// One vertex of a stored path; joint values live in columns `q1..qn`, added by the writer.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PathRow {
    /// Trial number (joins [`CoreRow::trial`]).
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

    /// A frame written by [`Self::to_dataframe`] → rows (every `q<j>` column, in order).
    pub fn from_dataframe(df: &polars::prelude::DataFrame) -> polars::prelude::PolarsResult<Vec<PathRow>> {
        use super::schema::ColumnValue;
        let trial = u64::extract(df.column("trial")?)?;
        let path = String::extract(df.column("path")?)?;
        let vertex = u64::extract(df.column("vertex")?)?;
        let mut qs = Vec::new();
        for j in 1.. {
            match df.column(&format!("q{j}")) {
                Ok(c) => qs.push(f64::extract(c)?),
                Err(_) => break,
            }
        }
        Ok((0..df.height()).map(|i| PathRow { trial: trial[i], path: path[i].clone(), vertex: vertex[i], q_deg: qs.iter().map(|c| c[i]).collect() }).collect())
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

/// One progress sample of an anytime planner's run (`progress.parquet`), as OMPL's benchmark
/// records a planner's progress properties: taken whenever the best cost improves.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ProgressRow {
    /// Trial number (joins [`CoreRow::trial`]).
    pub trial: u64,
    /// Sample index within the run, from 0.
    pub sample: u64,
    /// Seconds since planning began.
    pub time_s: f64,
    /// Iterations done.
    pub iterations: u64,
    /// Best cost: length + λ·(1 − grade).
    pub best_cost: f64,
    /// Grade of the best path's grasp (none for a goal configuration).
    pub best_grade: Option<f64>,
    /// Length of the best path, degrees.
    pub best_length_deg: f64,
}

impl ProgressRow {
    /// The columns, in file order.
    pub const NAMES: [&'static str; 7] = ["trial", "sample", "time_s", "iterations", "best_cost", "best_grade", "best_length_deg"];

    /// Rows → DataFrame.
    pub fn to_dataframe(rows: &[ProgressRow]) -> polars::prelude::PolarsResult<polars::prelude::DataFrame> {
        use polars::prelude::*;
        let cols = vec![
            Column::new("trial".into(), rows.iter().map(|r| r.trial).collect::<Vec<_>>()),
            Column::new("sample".into(), rows.iter().map(|r| r.sample).collect::<Vec<_>>()),
            Column::new("time_s".into(), rows.iter().map(|r| r.time_s).collect::<Vec<_>>()),
            Column::new("iterations".into(), rows.iter().map(|r| r.iterations).collect::<Vec<_>>()),
            Column::new("best_cost".into(), rows.iter().map(|r| r.best_cost).collect::<Vec<_>>()),
            Column::new("best_grade".into(), rows.iter().map(|r| r.best_grade).collect::<Vec<_>>()),
            Column::new("best_length_deg".into(), rows.iter().map(|r| r.best_length_deg).collect::<Vec<_>>()),
        ];
        DataFrame::new(rows.len(), cols)
    }

    /// A frame written by [`Self::to_dataframe`] → rows.
    pub fn from_dataframe(df: &polars::prelude::DataFrame) -> polars::prelude::PolarsResult<Vec<ProgressRow>> {
        use super::schema::ColumnValue;
        let trial = u64::extract(df.column("trial")?)?;
        let sample = u64::extract(df.column("sample")?)?;
        let time = f64::extract(df.column("time_s")?)?;
        let iters = u64::extract(df.column("iterations")?)?;
        let cost = f64::extract(df.column("best_cost")?)?;
        let grade = <Option<f64>>::extract(df.column("best_grade")?)?;
        let length = f64::extract(df.column("best_length_deg")?)?;
        Ok((0..df.height())
            .map(|i| ProgressRow {
                trial: trial[i],
                sample: sample[i],
                time_s: time[i],
                iterations: iters[i],
                best_cost: cost[i],
                best_grade: grade[i],
                best_length_deg: length[i],
            })
            .collect())
    }

    /// Flat records for CSV, header first.
    pub fn csv_records(rows: &[ProgressRow]) -> Vec<Vec<String>> {
        let mut out = vec![Self::NAMES.iter().map(|s| s.to_string()).collect()];
        for r in rows {
            out.push(vec![
                r.trial.to_string(),
                r.sample.to_string(),
                format!("{}", r.time_s),
                r.iterations.to_string(),
                format!("{}", r.best_cost),
                r.best_grade.map_or_else(String::new, |g| format!("{g}")),
                format!("{}", r.best_length_deg),
            ]);
        }
        out
    }
}
