//! Result rows. Every study's row is a [`Row`]: the [`CoreRow`] columns all studies share,
//! then its kind's own columns ([`PlanarColumns`], none; [`ReachColumns`]). One [`PathRow`]
//! per vertex of each stored path. Columns undefined for a failed run are null, never NaN.

use polars::prelude::{DataFrame, PolarsResult};

use super::schema::Columns;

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
        /// Raw path ND_e.
        pub raw_nd_e: Option<f64>,
        /// Raw path ND_cb.
        pub raw_nd_cb: Option<f64>,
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

crate::row_schema! {
    /// The planar smoothing study's own columns: none beyond the core (thesis Appendix I).
    pub struct PlanarColumns {}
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

/// A row of the planar smoothing study.
pub type RunRow = Row<PlanarColumns>;
/// A row of a reach-to-grasp study.
pub type ReachRow = Row<ReachColumns>;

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

    fn from_csv(headers: &csv::StringRecord, record: &csv::StringRecord) -> csv::Result<Self> {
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

    fn from_csv(headers: &csv::StringRecord, record: &csv::StringRecord) -> csv::Result<Self> {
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

crate::row_schema! {
    /// The reach-to-grasp columns of a row (IKBiRRT or GR-RRT runs of the apple-harvest and
    /// home-environment studies, thesis ch. 4 and Appendix II).
    pub struct ReachColumns {
        /// Scene name (`orchard`, `home-3`).
        pub scene: String,
        /// Target name in the scene (`location-4`, `mug`).
        pub target: String,
        /// Target number in the scene, from 1 (the apple's location id).
        pub location_id: i64,
        /// Grasp model (`apple`, `mug`, `pan`).
        pub object: String,
        /// Goal poses drawn.
        pub goal_samples: u64,
        /// IK solutions of those poses.
        pub ik_solutions: u64,
        /// Collision-free solutions added as goal roots.
        pub goal_roots: u64,
        /// Final grasp TCP in the object frame: x.
        pub tcp_x: Option<f64>,
        /// Final grasp TCP in the object frame: y.
        pub tcp_y: Option<f64>,
        /// Final grasp TCP in the object frame: z.
        pub tcp_z: Option<f64>,
        /// Final grasp TCP: roll (extrinsic x), radians.
        pub tcp_roll: Option<f64>,
        /// Final grasp TCP: pitch (extrinsic y), radians.
        pub tcp_pitch: Option<f64>,
        /// Final grasp TCP: yaw (extrinsic z), radians.
        pub tcp_yaw: Option<f64>,
        /// Grade of the final grasp from the evaluator (0 for a failed path).
        pub grade: f64,
        /// The evaluator's verdict (`graded`, `penetration`, ...; `no_path` without a path).
        pub grasp_verdict: String,
        /// Grade ≥ 0.7 on a found path.
        pub grasp_success: bool,
    }
}

crate::row_schema! {
    /// The hardware stage's columns, after the reach columns: the trial's execution settings
    /// and how executing its smoothed path through the simulated controller went. Columns
    /// undefined for a path that was not executed are null.
    pub struct HardwareColumns {
        /// `final`: planned to the grasp backed off by twice the finger length, then a
        /// straight approach; `none`: planned to the grasp itself.
        pub approach: String,
        /// The planner's clearance d_min (scene units).
        pub d_min: f64,
        /// How execution went: `completed`, `alarm`, `rejected`, `no_path`,
        /// `approach_blocked` (no collision-free straight approach) or `client_error`.
        pub execution: String,
        /// Whether the whole trajectory was accepted and the arm came to rest.
        pub executed: bool,
        /// The alarm number, when an alarm stopped the arm.
        pub alarm_code: Option<i64>,
        /// What touched what (`finger-left touched mug`).
        pub alarm: Option<String>,
        /// The alarm's class: `finger-object`, `arm-object`, `wire-obstacle`,
        /// `gripper-obstacle`, `arm-obstacle`, `wire-object` or `limit`.
        pub contact: Option<String>,
        /// A refused request: its result and subcode.
        pub reject_result: Option<i64>,
        /// The subcode of the refusal.
        pub reject_subcode: Option<i64>,
        /// Trajectory points streamed (point 0 included).
        pub trajectory_points: Option<u64>,
        /// BUSY replies, each answered by a resend.
        pub busy_replies: Option<u64>,
        /// The trajectory's planned duration, seconds.
        pub planned_duration_s: Option<f64>,
        /// Simulated time from the first increment until the arm rested or stopped, seconds.
        pub execution_time_s: Option<f64>,
        /// Largest |commanded − fed back| over joints during the motion, degrees.
        pub tracking_error_max_deg: Option<f64>,
        /// Largest |final fed-back − planned final| over joints, degrees.
        pub final_error_deg: Option<f64>,
        /// Grade of the grasp at the executed final pose.
        pub executed_grade: Option<f64>,
        /// Grasp success at the executed final pose (a completed execution graded ≥ 0.7).
        pub executed_grasp_success: bool,
    }
}

/// A row of the hardware stage.
pub type HardwareRow = Row<(ReachColumns, HardwareColumns)>;
