//! The generic sweep runner: expands an experiment's full-factorial blocks into trials,
//! derives each trial's seed from (master seed, trial key), runs trials in parallel with
//! rayon, and returns rows in design order — the same rows at any thread count.
//!
//! A trial is one planning run; each smoother in the file is applied to the same raw path
//! (a paired design), giving one row per (trial, smoother).

pub mod experiment;
pub mod progress;
pub mod reach;
pub mod seed;
pub mod summary;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_pcg::Pcg64;
use rayon::prelude::*;

use crate::collision::{CountingChecker, MotionValidator, PlanarArmChecker, ValidityChecker};
use crate::metrics::PathMetrics;
use crate::planner::{self, with_nn_for_dim, Algorithm, NearestNeighbors, PlanOutcome, PlannerSettings, Problem, WithNn};
use crate::smoothing::{self, Smoother, SmoothingSettings};
use crate::store::{self, Format, PathRow, RunRow};
pub use experiment::Experiment;
use progress::Progress;

/// One planning run of the design.
#[derive(Debug, Clone)]
pub struct Trial {
    /// Position in design order.
    pub index: u64,
    /// Block name.
    pub block: String,
    /// Planner.
    pub algorithm: Algorithm,
    /// Map number.
    pub map: i64,
    /// Repetition, from 1.
    pub repetition: u32,
    /// Stable key, e.g. `block=main;algorithm=rrt-connect;map=3;rep=1`.
    pub key: String,
    /// Seed derived from the master seed and the key.
    pub seed: u64,
}

/// Expands every block into trials: block × algorithm × map × repetition, in file order.
/// `repetitions` overrides every block's repetition count.
pub fn expand(exp: &Experiment, repetitions: Option<u32>) -> Vec<Trial> {
    let mut out = Vec::new();
    for b in &exp.blocks {
        for &algorithm in &b.algorithms {
            for &map in &b.maps {
                for rep in 1..=repetitions.unwrap_or(b.repetitions) {
                    let key = format!("block={};algorithm={};map={map};rep={rep}", b.name, algorithm.name());
                    let seed = seed::trial_seed(exp.file.study.master_seed, &key);
                    out.push(Trial { index: out.len() as u64, block: b.name.clone(), algorithm, map, repetition: rep, key, seed });
                }
            }
        }
    }
    out
}

/// Plans with the KD-tree matching the dimension (kiddo needs it at compile time).
pub fn plan<V: ValidityChecker + ?Sized>(
    algorithm: Algorithm,
    problem: &Problem,
    settings: &PlannerSettings,
    checker: &CountingChecker<V>,
    rng: &mut Pcg64,
) -> PlanOutcome {
    struct Solve<'a, 'c, V: ValidityChecker + ?Sized> {
        algorithm: Algorithm,
        problem: &'a Problem,
        settings: &'a PlannerSettings,
        checker: &'a CountingChecker<'c, V>,
        rng: &'a mut Pcg64,
    }
    impl<V: ValidityChecker + ?Sized> WithNn for Solve<'_, '_, V> {
        type Output = PlanOutcome;
        fn run<N: NearestNeighbors>(self) -> PlanOutcome {
            planner::solve::<N, V, _>(self.algorithm, self.problem, self.settings, self.checker, self.rng)
        }
    }
    with_nn_for_dim(problem.start.len(), Solve { algorithm, problem, settings, checker, rng })
}

/// Everything one trial produced: a row per smoother and the paths.
#[derive(Debug, Clone)]
pub struct TrialResult {
    /// One row per smoother, in file order.
    pub rows: Vec<RunRow>,
    /// Raw and smoothed path vertices.
    pub paths: Vec<PathRow>,
}

/// Runs one trial: plan once, then smooth the raw path with each smoother.
pub fn run_trial(exp: &Experiment, trial: &Trial) -> TrialResult {
    let map = &exp.maps[&trial.map];
    let checker: &PlanarArmChecker = &exp.checkers[&trial.map];
    let problem = Problem { start: map.spec.q_init_deg.clone(), goal: map.spec.q_goal_deg.clone(), bounds: exp.file.world.arm.bounds() };
    let mut rng = Pcg64::seed_from_u64(trial.seed);
    let counting = CountingChecker::new(checker);
    let outcome = plan(trial.algorithm, &problem, &exp.file.planner, &counting, &mut rng);
    let level = map.spec.level;
    let raw = outcome.path.as_ref().map(PathMetrics::of);
    let mut paths = Vec::new();
    if let Some(p) = &outcome.path {
        push_path(&mut paths, trial.index, "raw", p);
    }
    let s = &outcome.stats;
    let rows = exp
        .smoothers
        .iter()
        .map(|&method| {
            let smoothed = outcome.path.as_ref().map(|p| {
                let sc = CountingChecker::new(checker);
                let mv = MotionValidator::new(&sc, exp.file.planner.resolution());
                smoothing::smooth(method, p, &exp.file.smoothing.settings, &mv)
            });
            if let Some(o) = &smoothed {
                push_path(&mut paths, trial.index, method.name(), &o.path);
            }
            let m = smoothed.as_ref().map(|o| PathMetrics::of(&o.path));
            RunRow {
                study: exp.file.study.name.clone(),
                block: trial.block.clone(),
                trial: trial.index,
                trial_key: trial.key.clone(),
                seed: trial.seed,
                algorithm: trial.algorithm.name().to_string(),
                smoother: method.name().to_string(),
                environment: format!("map-{:02}", trial.map),
                environment_id: trial.map,
                level: level.number(),
                level_name: level.name().to_string(),
                repetition: trial.repetition as i64,
                status: outcome.status.name().to_string(),
                success: outcome.path.is_some(),
                planning_time_s: s.planning_time_s,
                smoothing_time_s: smoothed.as_ref().map(|o| o.smoothing_time_s),
                total_time_s: smoothed.as_ref().map(|o| o.smoothing_time_s + s.planning_time_s),
                iterations: s.iterations,
                nodes: s.nodes_start_tree + s.nodes_goal_tree,
                nodes_start_tree: s.nodes_start_tree,
                nodes_goal_tree: s.nodes_goal_tree,
                cd_calls_planning: s.cd_calls,
                cd_calls_smoothing: smoothed.as_ref().map(|o| o.cd_calls),
                smoothing_passes: smoothed.as_ref().map(|o| o.passes as u64),
                vertices_raw: raw.map(|r| r.vertices),
                vertices_smoothed: m.map(|x| x.vertices),
                raw_path_length_deg: raw.map(|r| r.length_deg),
                raw_path_length_cb_deg: raw.map(|r| r.length_cb_deg),
                raw_pic: raw.map(|r| r.pic),
                raw_jaic: raw.map(|r| r.jaic),
                path_length_deg: m.map(|x| x.length_deg),
                path_length_cb_deg: m.map(|x| x.length_cb_deg),
                los_deg: m.map(|x| x.los_deg),
                pic: m.map(|x| x.pic),
                jaic: m.map(|x| x.jaic),
                nd_e: m.map(|x| x.nd_e),
                nd_cb: m.map(|x| x.nd_cb),
                is_los: m.map(|x| x.is_los),
            }
        })
        .collect();
    TrialResult { rows, paths }
}

fn push_path(out: &mut Vec<PathRow>, trial: u64, name: &str, p: &planner::Path) {
    for (i, v) in p.vertices().iter().enumerate() {
        out.push(PathRow { trial, path: name.to_string(), vertex: i as u64, q_deg: v.to_vec() });
    }
}

/// Options of a sweep.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Worker threads (None = rayon's default, one per core).
    pub threads: Option<usize>,
    /// Override of every block's repetitions.
    pub repetitions: Option<u32>,
    /// Suppress progress output.
    pub quiet: bool,
}

/// Rows and paths of a whole sweep, in design order.
#[derive(Debug, Clone)]
pub struct SweepResult {
    /// Every row.
    pub rows: Vec<RunRow>,
    /// Every path vertex.
    pub paths: Vec<PathRow>,
    /// Wall time of the sweep, seconds.
    pub wall_time_s: f64,
}

/// Runs every trial of `exp` in parallel.
pub fn run(exp: &Experiment, opts: &RunOptions) -> anyhow::Result<SweepResult> {
    let trials = expand(exp, opts.repetitions);
    let (rows, paths, wall_time_s) = sweep(&exp.file.study.name, &trials, opts, |t| {
        let r = run_trial(exp, t);
        (r.rows, r.paths)
    })?;
    Ok(SweepResult { rows, paths, wall_time_s })
}

/// The parallel part every study shares: runs `trial` on each item on a pool of
/// `opts.threads` with a progress report, and concatenates the rows and paths in item order
/// (so the output does not depend on the thread count). Returns them with the wall time.
pub fn sweep<T: Sync, R: Send>(label: &str, items: &[T], opts: &RunOptions, trial: impl Fn(&T) -> (Vec<R>, Vec<PathRow>) + Sync) -> anyhow::Result<(Vec<R>, Vec<PathRow>, f64)> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = opts.threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build()?;
    let progress = Progress::new(label, items.len() as u64, opts.quiet);
    let started = std::time::Instant::now();
    let results: Vec<(Vec<R>, Vec<PathRow>)> = pool.install(|| {
        items
            .par_iter()
            .map(|t| {
                let r = trial(t);
                progress.inc();
                r
            })
            .collect()
    });
    progress.finish();
    let (mut rows, mut paths) = (Vec::new(), Vec::new());
    for (r, p) in results {
        rows.extend(r);
        paths.extend(p);
    }
    Ok((rows, paths, started.elapsed().as_secs_f64()))
}

/// Metadata stored with the results: experiment text, crate version, resolved settings.
pub fn metadata(exp: &Experiment, opts: &RunOptions) -> BTreeMap<String, String> {
    #[derive(serde::Serialize)]
    struct Resolved<'a> {
        planner: &'a PlannerSettings,
        resolution_deg: f64,
        smoothing: &'a SmoothingSettings,
        smoothers: Vec<&'static str>,
        repetitions_override: Option<u32>,
    }
    let resolved = Resolved {
        planner: &exp.file.planner,
        resolution_deg: exp.file.planner.resolution(),
        smoothing: &exp.file.smoothing.settings,
        smoothers: exp.smoothers.iter().map(|s: &Smoother| s.name()).collect(),
        repetitions_override: opts.repetitions,
    };
    study_metadata(&exp.file.study.name, &exp.path, &exp.source, serde_json::to_string(&resolved).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}")))
}

/// The key-value metadata every study's result files carry.
pub fn study_metadata(study: &str, path: &Path, source: &str, resolved_settings: String) -> BTreeMap<String, String> {
    BTreeMap::from([
        ("reachgrasp.version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
        ("reachgrasp.study".to_string(), study.to_string()),
        ("reachgrasp.experiment_file".to_string(), path.display().to_string()),
        ("reachgrasp.experiment".to_string(), source.to_string()),
        ("reachgrasp.resolved_settings".to_string(), resolved_settings),
    ])
}

/// Writes `runs.<ext>` and `paths.<ext>` into `dir`; returns the runs file's path.
pub fn write_results(dir: &Path, format: Format, sweep: &SweepResult, meta: &BTreeMap<String, String>, dim: usize) -> anyhow::Result<PathBuf> {
    write_rows(dir, format, &sweep.rows, || RunRow::to_dataframe(&sweep.rows), &sweep.paths, meta, dim)
}

/// Writes any row type (Parquet through `to_dataframe`, CSV through serde) and the paths,
/// with the metadata in the Parquet footer or a `runs.meta.json` beside the CSV.
pub fn write_rows<T: serde::Serialize>(
    dir: &Path,
    format: Format,
    rows: &[T],
    to_dataframe: impl FnOnce() -> polars::prelude::PolarsResult<polars::prelude::DataFrame>,
    path_rows: &[PathRow],
    meta: &BTreeMap<String, String>,
    dim: usize,
) -> anyhow::Result<PathBuf> {
    let runs = dir.join(format!("runs.{}", format.extension()));
    let paths = dir.join(format!("paths.{}", format.extension()));
    match format {
        Format::Parquet => {
            store::write_parquet(&runs, &mut to_dataframe()?, meta)?;
            store::write_parquet(&paths, &mut PathRow::to_dataframe(path_rows, dim)?, meta)?;
        }
        Format::Csv => {
            store::write_csv(&runs, rows)?;
            let recs = PathRow::csv_records(path_rows, dim);
            store::write_atomically(&paths, |w| {
                let mut c = csv::Writer::from_writer(w);
                for r in &recs {
                    c.write_record(r)?;
                }
                c.flush()?;
                Ok(())
            })?;
            let json = serde_json::to_string_pretty(meta)?;
            store::write_atomically(&dir.join("runs.meta.json"), |w| Ok(std::io::Write::write_all(w, json.as_bytes())?))?;
        }
    }
    Ok(runs)
}
