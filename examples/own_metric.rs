//! A path metric of one's own, added to the thesis's smoothing study without touching the
//! harness: the longest segment of the raw and of the smoothed path (the largest single
//! straight joint-space motion the arm makes), as the columns `raw_longest_segment_deg` and
//! `longest_segment_deg`. They are declared once with `column_group!`, as the harness
//! declares its own raw and smoothed path metrics, appear in the Parquet rows beside every
//! thesis column, and in the column docs generated from the declaration.
//!
//! The metric rides on a study kind that wraps the built-in planar kind and replaces it in
//! the registry: same trials, same plans, same rows, two more columns.
//!
//! ```sh
//! cargo run --release --example own_metric    # writes results/own-metric/runs.parquet
//! ```
//!
//! docs/EXTENDING.md walks through it; `tests/it/extending.rs` runs it in `make test`.

use std::path::Path;
use std::sync::Arc;

use reachgrasp::runner::kind::{KindOf, Kinds};
use reachgrasp::runner::planar::{PlanarColumns, PlanarLevels, PlanarStudy, PlanarWorld};
use reachgrasp::runner::{DesignPoint, Experiment, Factor, OutputOptions, RunOptions, RunReport, Study, Trial, TrialOutput, WorldKind};
use reachgrasp::store::{Format, Raw, Row, Smoothed};

/// The toy metric of one path.
#[derive(Debug, Clone, PartialEq)]
pub struct Segments {
    /// The longest segment, Euclidean, degrees (0 for a path of one vertex).
    pub longest_segment_deg: f64,
}

impl Segments {
    /// The metric of a path given by its vertices, in order (`None` without a vertex).
    pub fn of<'a>(vertices: impl Iterator<Item = &'a [f64]>) -> Option<Self> {
        let mut prev: Option<&[f64]> = None;
        let mut longest: Option<f64> = None;
        for v in vertices {
            let step = prev.map_or(0.0, |p| p.iter().zip(v).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt());
            longest = Some(longest.map_or(step, |l: f64| l.max(step)));
            prev = Some(v);
        }
        longest.map(|longest_segment_deg| Segments { longest_segment_deg })
    }
}

reachgrasp::column_group! {
    /// The toy metric for the raw and the smoothed path: one declaration, two columns.
    pub struct SegmentColumns from Segments {
        /// Longest segment of the {path} path, Euclidean, degrees.
        longest_segment_deg: f64 => [raw_longest_segment_deg, longest_segment_deg],
    }
}

reachgrasp::row_schema! {
    /// The columns this example adds to the planar study's rows.
    pub struct SegmentMetric {
        /// The raw path's.
        pub raw: SegmentColumns<Raw>,
        /// The smoothed path's.
        pub smoothed: SegmentColumns<Smoothed>,
    }
}

/// The built-in planar study with the toy metric in its rows.
pub struct WithSegments(PlanarStudy);

impl Study for WithSegments {
    type World = PlanarWorld;
    type Levels = PlanarLevels;
    type Columns = (PlanarColumns, SegmentMetric);
    const KIND: WorldKind = PlanarStudy::KIND;
    const FACTORS: &'static [Factor] = PlanarStudy::FACTORS;

    fn resolve(exp: Experiment<PlanarWorld>, design: Vec<DesignPoint>, opts: &RunOptions) -> reachgrasp::Result<Self> {
        PlanarStudy::resolve(exp, design, opts).map(WithSegments)
    }
    fn experiment(&self) -> &Experiment<PlanarWorld> {
        self.0.experiment()
    }
    fn trials(&self) -> &[Trial<PlanarLevels>] {
        self.0.trials()
    }
    /// The planar trial, then the metric of each of its stored paths (`raw`, and the path
    /// named after each row's smoother).
    fn run_trial(&self, trial: &Trial<PlanarLevels>) -> TrialOutput<Self::Columns> {
        let out = self.0.run_trial(trial);
        let metric = |name: &str| Segments::of(out.paths.iter().filter(|p| p.path == name).map(|p| p.q_deg.as_slice()));
        let raw = metric("raw");
        let rows = out
            .rows
            .iter()
            .map(|r| {
                let smoothed = metric(&r.core.smoother);
                let added = SegmentMetric { raw: SegmentColumns::of(raw.as_ref()), smoothed: SegmentColumns::of(smoothed.as_ref()) };
                Row { core: r.core.clone(), kind: (r.kind.clone(), added) }
            })
            .collect();
        TrialOutput { rows, paths: out.paths, progress: out.progress }
    }
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn extra_settings(&self) -> serde_json::Map<String, serde_json::Value> {
        self.0.extra_settings()
    }
    /// The planar summary, then the metric's mean by smoother.
    fn summary(rows: &[Row<Self::Columns>]) -> String {
        let mut s = reachgrasp::runner::summary::render(rows);
        let mut by: std::collections::BTreeMap<&str, Vec<f64>> = Default::default();
        for r in rows {
            by.entry(r.core.smoother.as_str()).or_default().extend(r.kind.1.smoothed.longest_segment_deg);
        }
        for (smoother, v) in by {
            s.push_str(&format!("longest segment after {smoother}: mean {:.1} deg over {} paths\n", reachgrasp::base::stats::mean(&v), v.len()));
        }
        s
    }
}

/// The runner's kinds with the planar kind replaced by the one with the metric.
pub fn kinds() -> Kinds {
    let mut k = reachgrasp::runner::kind::runner();
    k.register(KindOf::<WithSegments>::boxed());
    k
}

/// Runs the smoothing study (`root/experiments/smoothing-study.toml`) with `reps`
/// repetitions per block into `out`: `out/runs.parquet`.
pub fn run(root: &Path, out: &Path, reps: u32, quiet: bool) -> reachgrasp::Result<RunReport> {
    let kinds = Arc::new(kinds());
    let opts = RunOptions { quiet, repetitions: Some(reps), kinds: kinds.clone(), ..Default::default() };
    kinds.run_experiment(&root.join("experiments/smoothing-study.toml"), &opts, &OutputOptions::new(Some(out.to_path_buf()), Format::Parquet))
}

#[allow(dead_code)]
fn main() -> reachgrasp::Result<()> {
    let report = run(Path::new("."), Path::new("results/own-metric"), 2, false)?;
    println!("{} rows in {}\n{}", report.rows, report.file.display(), report.summary);
    Ok(())
}
