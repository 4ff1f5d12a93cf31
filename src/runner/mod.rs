//! The study seam: one path from an experiment file to result rows for every study kind.
//!
//! A kind implements [`Study`]: it names its `[world]` table and factors, resolves design
//! points into trials (loading its maps or scenes), and runs one trial. Everything else is
//! shared: parsing and validation ([`experiment`]), the factorial expansion with per-trial
//! seeds, the parallel [`sweep`] (rayon, progress, design order at any thread count), the
//! smoothing of each raw path with every smoother and the row core ([`record_trial`]), the
//! writer, the metadata and the summary. [`run_experiment`] dispatches on `world.kind`; the
//! planar smoothing study ([`planar`]) and the reach-to-grasp studies ([`reach`]) are its
//! two kinds.

pub mod checkpoint;
pub mod experiment;
pub mod kind;
pub mod map_generation;
pub mod planar;
pub mod progress;
pub mod reach;
pub mod scene;
pub mod slurm;
pub mod summary;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::base::{write_bytes_atomically, Error, InputError, Result};
use crate::collision::{CountingChecker, MotionValidator, ValidityChecker};
use crate::metrics::PathMetrics;
use crate::planner::{Path as CPath, PlanOutcome};
use crate::smoothing::{self, Smoother};
use crate::store::{self, Columns, CoreRow, Format, PathRow, Row};
pub use experiment::{DesignPoint, Experiment, Factor, FactorValues, Trial, WorldKind};
use progress::Progress;

/// A study kind: how its experiment files resolve into trials and how one trial runs.
pub trait Study: Sized + Sync {
    /// The kind's `[world]` table.
    type World: DeserializeOwned + Serialize + Sync;
    /// A trial's resolved factor levels.
    type Levels: Sync;
    /// The kind's own columns, after the shared core.
    type Columns: Columns;
    /// The `world.kind` this study reads.
    const KIND: WorldKind;
    /// The factors of its blocks, in nesting order (the first outermost).
    const FACTORS: &'static [Factor];

    /// Resolves a parsed experiment and its design points: loads maps or scenes (and grasp
    /// models), checks everything the file names, and builds the trials in design order.
    fn resolve(exp: Experiment<Self::World>, design: Vec<DesignPoint>, opts: &RunOptions) -> Result<Self>;
    /// The experiment.
    fn experiment(&self) -> &Experiment<Self::World>;
    /// Every trial, in design order.
    fn trials(&self) -> &[Trial<Self::Levels>];
    /// Runs one trial: plan once, then [`record_trial`].
    fn run_trial(&self, trial: &Trial<Self::Levels>) -> TrialOutput<Self::Columns>;
    /// Joints of the study's arm (the path files' `q1..qn`).
    fn dof(&self) -> usize;
    /// Kind-specific settings recorded in the metadata beside the shared ones.
    fn extra_settings(&self) -> serde_json::Map<String, serde_json::Value> {
        serde_json::Map::new()
    }
    /// The plain-text summary of a sweep's rows.
    fn summary(rows: &[Row<Self::Columns>]) -> String;
}

/// Options of a sweep.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Worker threads (None = rayon's default, one per core).
    pub threads: Option<usize>,
    /// Override of every block's repetitions.
    pub repetitions: Option<u32>,
    /// Suppress progress output.
    pub quiet: bool,
    /// The planners experiment files can name (the thesis's four by default; add one's own
    /// with [`crate::planner::Registry::register`]).
    pub planners: std::sync::Arc<crate::planner::Registry>,
    /// The study kinds experiment files can name (the runner's two by default;
    /// `crate::kinds::all()` adds the hardware stage's, as the CLI does).
    pub kinds: std::sync::Arc<kind::Kinds>,
}

impl RunOptions {
    /// Checks the values (flags): at least one thread and one repetition.
    pub fn validate(&self) -> Result<(), InputError> {
        if self.threads == Some(0) {
            return Err(InputError::flag("--threads", "must be at least 1"));
        }
        if self.repetitions == Some(0) {
            return Err(InputError::flag("--repetitions", "must be at least 1"));
        }
        Ok(())
    }
}

/// What one trial produced: a row per smoother and the paths.
#[derive(Debug, Clone)]
pub struct TrialOutput<K> {
    /// One row per smoother, in file order.
    pub rows: Vec<Row<K>>,
    /// Raw and smoothed path vertices.
    pub paths: Vec<PathRow>,
}

/// Rows and paths of a whole sweep, in design order.
#[derive(Debug, Clone)]
pub struct Sweep<K> {
    /// Every row.
    pub rows: Vec<Row<K>>,
    /// Every path vertex.
    pub paths: Vec<PathRow>,
    /// Wall time of the sweep, seconds.
    pub wall_time_s: f64,
}

/// Parses and resolves the experiment file at `path` as study kind `S`.
pub fn load<S: Study>(path: &Path, opts: &RunOptions) -> Result<S> {
    resolve(experiment::read_as(path, &S::KIND, S::FACTORS)?, opts)
}

/// Expands a parsed experiment's design and resolves it as study kind `S`.
pub fn resolve<S: Study>(exp: Experiment<S::World>, opts: &RunOptions) -> Result<S> {
    let design = exp.design(opts.repetitions);
    S::resolve(exp, design, opts)
}

/// The identity columns a study kind fills in for a trial.
#[derive(Debug, Clone)]
pub struct Identity {
    /// Planner name.
    pub algorithm: String,
    /// Environment name (`map-06`, `home-3`).
    pub environment: String,
    /// Environment number.
    pub environment_id: i64,
    /// Level number.
    pub level: i64,
    /// Level name.
    pub level_name: String,
}

/// The shared tail of every trial: stores the raw path, smooths it with each of the
/// experiment's smoothers (a fresh CD counter each), and returns one row per smoother with
/// the core columns filled and the kind's columns `kind` beside them.
pub fn record_trial<W, L, V: ValidityChecker + ?Sized, K: Clone>(
    exp: &Experiment<W>,
    trial: &Trial<L>,
    id: &Identity,
    outcome: &PlanOutcome,
    checker: &V,
    kind: K,
) -> TrialOutput<K> {
    let raw = outcome.path.as_ref().map(PathMetrics::of);
    let mut paths = Vec::new();
    if let Some(p) = &outcome.path {
        push_path(&mut paths, trial.index, "raw", p);
    }
    let s = &outcome.stats;
    // A trial of an independent design has its own smoother; a paired one smooths its raw
    // path with every method.
    let methods: &[Smoother] = match &trial.smoother {
        Some(s) => std::slice::from_ref(s),
        None => &exp.smoothers,
    };
    let rows = methods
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
            let core = CoreRow {
                study: exp.file.study.name.clone(),
                block: trial.block.clone(),
                trial: trial.index,
                trial_key: trial.key.clone(),
                seed: trial.seed,
                algorithm: id.algorithm.clone(),
                smoother: method.name().to_string(),
                environment: id.environment.clone(),
                environment_id: id.environment_id,
                level: id.level,
                level_name: id.level_name.clone(),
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
                raw_nd_e: raw.map(|r| r.nd_e),
                raw_nd_cb: raw.map(|r| r.nd_cb),
                path_length_deg: m.map(|x| x.length_deg),
                path_length_cb_deg: m.map(|x| x.length_cb_deg),
                los_deg: m.map(|x| x.los_deg),
                pic: m.map(|x| x.pic),
                jaic: m.map(|x| x.jaic),
                nd_e: m.map(|x| x.nd_e),
                nd_cb: m.map(|x| x.nd_cb),
                is_los: m.map(|x| x.is_los),
            };
            Row { core, kind: kind.clone() }
        })
        .collect();
    TrialOutput { rows, paths }
}

fn push_path(out: &mut Vec<PathRow>, trial: u64, name: &str, p: &CPath) {
    for (i, v) in p.vertices().iter().enumerate() {
        out.push(PathRow { trial, path: name.to_string(), vertex: i as u64, q_deg: v.to_vec() });
    }
}

/// Runs every trial of `study` on a pool of `opts.threads` with a progress report, and
/// concatenates rows and paths in design order (so the output does not depend on the
/// thread count).
pub fn sweep<S: Study>(study: &S, opts: &RunOptions) -> Result<Sweep<S::Columns>> {
    let all: Vec<&Trial<S::Levels>> = study.trials().iter().collect();
    let started = std::time::Instant::now();
    let out = run_trials(study, opts, &all, 0, &|_| Ok(()))?;
    Ok(assemble(out, started))
}

/// Runs `trials` in parallel; `done` trials were finished before (the progress counts
/// them); `on_done` sees each output as it completes (checkpointing). Outputs come back in
/// the order of `trials`.
fn run_trials<S: Study>(
    study: &S,
    opts: &RunOptions,
    trials: &[&Trial<S::Levels>],
    done: usize,
    on_done: &(dyn Fn(&TrialOutput<S::Columns>) -> Result<()> + Sync),
) -> Result<Vec<TrialOutput<S::Columns>>> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = opts.threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build().map_err(|e| Error::Failed(format!("cannot start {} worker threads: {e}", opts.threads.unwrap_or(0))))?;
    let progress = Progress::new(&study.experiment().file.study.name, (done + trials.len()) as u64, opts.quiet);
    progress.advance(done as u64);
    let failed: std::sync::Mutex<Option<Error>> = std::sync::Mutex::new(None);
    let order = execution_order(trials.len(), &study.experiment().file.study.name);
    let mut results: Vec<(usize, TrialOutput<S::Columns>)> = pool.install(|| {
        order
            .par_iter()
            .map(|&i| {
                let r = study.run_trial(trials[i]);
                if let Err(e) = on_done(&r) {
                    failed.lock().unwrap_or_else(|p| p.into_inner()).get_or_insert(e);
                }
                progress.inc();
                (i, r)
            })
            .collect()
    });
    progress.finish();
    results.sort_unstable_by_key(|(i, _)| *i);
    match failed.into_inner().unwrap_or_else(|p| p.into_inner()) {
        Some(e) => Err(e),
        None => Ok(results.into_iter().map(|(_, r)| r).collect()),
    }
}

/// The order trials are run in: a fixed pseudo-random permutation of the design (seeded by
/// the study's name, so every run of a study uses the same one). Rows do not depend on it;
/// wall-clock columns do: run in design order, all of one algorithm's trials would share one
/// stretch of the run, and a machine that is busier for part of it (a shared 2-core machine
/// often is) would shift that algorithm's times against another's. Interleaved, every level
/// of every factor sees the same mix of the machine's moods.
pub fn execution_order(n: usize, study: &str) -> Vec<usize> {
    use rand::seq::SliceRandom;
    use rand::SeedableRng;
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut rand_pcg::Pcg64::seed_from_u64(crate::base::seed::fnv1a(study.as_bytes())));
    order
}

fn assemble<K>(outputs: Vec<TrialOutput<K>>, started: std::time::Instant) -> Sweep<K> {
    let (mut rows, mut paths) = (Vec::new(), Vec::new());
    for r in outputs {
        rows.extend(r.rows);
        paths.extend(r.paths);
    }
    Sweep { rows, paths, wall_time_s: started.elapsed().as_secs_f64() }
}

/// A crash-safe sweep into `dir`: the trials of `shard` not already in its parts, each
/// persisted as it completes (in parts of `every` trials, or every two seconds), then every
/// output of the shard in design order.
fn sweep_durable<S: Study>(
    study: &S,
    opts: &RunOptions,
    output: &OutputOptions,
    dir: &Path,
    meta: &BTreeMap<String, String>,
) -> Result<(Sweep<S::Columns>, checkpoint::Checkpoint)> {
    let trials = study.trials();
    let fp = checkpoint::Fingerprint::of(meta, trials.len(), output.shard);
    let (ckpt, found) = checkpoint::Checkpoint::open::<S::Columns>(dir, &fp, output.resume)?;
    let keys: Vec<&str> = trials.iter().map(|t| t.key.as_str()).collect();
    let members = checkpoint::shard_members(&keys, output.shard);
    let mine: Vec<&Trial<S::Levels>> = trials.iter().zip(&members).filter(|(_, m)| **m).map(|(t, _)| t).collect();
    let mut done = found.done;
    done.retain(|k, _| mine.iter().any(|t| t.index == *k));
    let todo: Vec<&Trial<S::Levels>> = mine.iter().copied().filter(|t| !done.contains_key(&t.index)).collect();
    if let Some(m) = &found.message {
        eprintln!("{}: {m}; running the remaining {} of {}", study.experiment().file.study.name, todo.len(), mine.len());
    }
    // Parts are written by a thread of their own: never on a worker of the sweep's pool
    // (polars' writer schedules work on rayon, and a blocked pool would wait on itself).
    let every = output.checkpoint_every.unwrap_or(usize::MAX);
    let dim = study.dof();
    let (tx, rx) = std::sync::mpsc::channel::<TrialOutput<S::Columns>>();
    let started = std::time::Instant::now();
    let ckpt_ref = &ckpt;
    let (new, written) = std::thread::scope(|scope| {
        let writer = scope.spawn(move || -> Result<()> {
            let mut buf = Vec::new();
            let mut last = std::time::Instant::now();
            loop {
                match rx.recv_timeout(std::time::Duration::from_millis(200)) {
                    Ok(o) => buf.push(o),
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
                }
                if !buf.is_empty() && (buf.len() >= every || last.elapsed() >= std::time::Duration::from_secs(2)) {
                    ckpt_ref.write(&buf, dim)?;
                    buf.clear();
                    last = std::time::Instant::now();
                }
            }
            // The last trials' part, so that a failure writing the results loses nothing.
            ckpt_ref.write(&buf, dim)
        });
        let send = std::sync::Mutex::new(tx);
        let new = run_trials(study, opts, &todo, done.len(), &|r| {
            // A writer that stopped (a failed write) reports its error below.
            let _ = send.lock().unwrap_or_else(|p| p.into_inner()).send(r.clone());
            Ok(())
        });
        drop(send);
        (new, writer.join().unwrap_or_else(|_| Err(Error::Failed("the part writer panicked".into()))))
    });
    written?;
    let new = new?;
    for (t, o) in todo.iter().zip(new) {
        done.insert(t.index, o);
    }
    // Parts are removed by the caller once the results are written.
    Ok((assemble(done.into_values().collect(), started), ckpt))
}

/// Metadata stored with the results: version, study, the experiment's path and text, and
/// the resolved settings (shared ones, then the kind's).
pub fn metadata<S: Study>(study: &S, opts: &RunOptions) -> BTreeMap<String, String> {
    let exp = study.experiment();
    let mut resolved = serde_json::Map::new();
    let mut put = |k: &str, v: serde_json::Result<serde_json::Value>| {
        resolved.insert(k.to_string(), v.unwrap_or_else(|e| serde_json::json!({ "error": e.to_string() })));
    };
    put("planner", serde_json::to_value(&exp.file.planner));
    put("resolution_deg", serde_json::to_value(exp.file.planner.resolution()));
    put("smoothing", serde_json::to_value(&exp.file.smoothing.settings));
    put("smoothers", serde_json::to_value(exp.smoothers.iter().map(|s| s.name()).collect::<Vec<_>>()));
    put("pairing", serde_json::to_value(exp.file.smoothing.pairing));
    put("repetitions_override", serde_json::to_value(opts.repetitions));
    resolved.extend(study.extra_settings());
    BTreeMap::from([
        ("reachgrasp.version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
        ("reachgrasp.commit".to_string(), checkpoint::COMMIT.to_string()),
        ("reachgrasp.design_trials".to_string(), study.trials().len().to_string()),
        ("reachgrasp.study".to_string(), exp.file.study.name.clone()),
        ("reachgrasp.kind".to_string(), S::KIND.name().to_string()),
        ("reachgrasp.experiment_file".to_string(), exp.path.display().to_string()),
        ("reachgrasp.experiment".to_string(), exp.source.clone()),
        ("reachgrasp.resolved_settings".to_string(), serde_json::Value::Object(resolved).to_string()),
    ])
}

/// Writes `runs.<ext>` and `paths.<ext>` into `dir` (Parquet with the metadata in the
/// footer, or CSV with a `runs.meta.json` beside it); returns the runs file's path.
pub fn write_results<K: Columns>(dir: &Path, format: Format, sweep: &Sweep<K>, meta: &BTreeMap<String, String>, dim: usize) -> Result<PathBuf> {
    let runs = dir.join(format!("runs.{}", format.extension()));
    let paths = dir.join(format!("paths.{}", format.extension()));
    match format {
        Format::Parquet => {
            store::write_parquet(&runs, &mut Row::to_dataframe(&sweep.rows)?, meta)?;
            store::write_parquet(&paths, &mut PathRow::to_dataframe(&sweep.paths, dim)?, meta)?;
        }
        Format::Csv => {
            let mut recs = vec![Row::<K>::names().into_iter().map(str::to_string).collect::<Vec<_>>()];
            recs.extend(sweep.rows.iter().map(|r| {
                let mut f = Vec::new();
                r.csv_fields(&mut f);
                f
            }));
            store::write_records(&runs, &recs)?;
            store::write_records(&paths, &PathRow::csv_records(&sweep.paths, dim))?;
            let json = serde_json::to_string_pretty(meta)?;
            write_bytes_atomically(&dir.join("runs.meta.json"), json.as_bytes())?;
        }
    }
    Ok(runs)
}

/// What `reachgrasp run` did.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Study name.
    pub study: String,
    /// Rows written.
    pub rows: usize,
    /// Trials planned.
    pub trials: usize,
    /// The runs file.
    pub file: PathBuf,
    /// Wall time of the sweep, seconds.
    pub wall_time_s: f64,
    /// The summary table.
    pub summary: String,
}

impl std::fmt::Display for RunReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "wrote {} rows to {} in {:.2} s ({} plans)", self.rows, self.file.display(), self.wall_time_s, self.trials)?;
        write!(f, "{}", self.summary)
    }
}

/// Where results go, in what format, and how they survive a crash.
#[derive(Debug, Clone)]
pub struct OutputOptions {
    /// Output folder (default: `results/<study>/`, or `results/<study>/shard-<i>-of-<n>/`).
    pub out: Option<PathBuf>,
    /// File format.
    pub format: Format,
    /// What to do with partial results found in the folder.
    pub resume: checkpoint::ResumeMode,
    /// Run only this shard of the design.
    pub shard: Option<checkpoint::Shard>,
    /// Persist completed trials in parts of this many (default: every two seconds).
    pub checkpoint_every: Option<usize>,
}

impl OutputOptions {
    /// Results in `out` (or the default folder) in `format`, resumable, unsharded.
    pub fn new(out: Option<PathBuf>, format: Format) -> Self {
        Self { out, format, resume: checkpoint::ResumeMode::Auto, shard: None, checkpoint_every: None }
    }
}

/// Runs the experiment file at `path` end to end through the study kinds of `opts`
/// ([`kind::Kinds::run_experiment`]).
pub fn run_experiment(path: &Path, opts: &RunOptions, output: &OutputOptions) -> Result<RunReport> {
    opts.kinds.run_experiment(path, opts, output)
}

/// Sweeps a resolved study and writes its results.
pub fn run_study<S: Study>(study: &S, opts: &RunOptions, output: &OutputOptions) -> Result<RunReport> {
    let exp = study.experiment();
    if !opts.quiet {
        let per =
            if exp.smoother_is_factor() { "one smoother each".to_string() } else { format!("{} each", crate::base::plural(exp.smoothers.len(), "smoother")) };
        eprintln!("{}: {}, {per}", exp.file.study.name, crate::base::plural(study.trials().len(), "trial"));
    }
    let dir = output.out.clone().unwrap_or_else(|| {
        let d = exp.layout.study_results(&exp.file.study.name);
        match output.shard {
            Some(s) => d.join(format!("shard-{}-of-{}", s.index, s.count)),
            None => d,
        }
    });
    // An unusable output folder is bad input: say so before the sweep, not after it.
    crate::base::fs::check_writable(&dir)?;
    let mut meta = metadata(study, opts);
    if let Some(s) = output.shard {
        meta.insert("reachgrasp.shard".into(), s.to_string());
        // So that a merge can name the trials a missing shard would have held.
        meta.insert("reachgrasp.design_keys".into(), study.trials().iter().map(|t| t.key.as_str()).collect::<Vec<_>>().join("\n"));
    }
    let (sweep, ckpt) = sweep_durable(study, opts, output, &dir, &meta)?;
    let file = write_results(&dir, output.format, &sweep, &meta, study.dof())?;
    ckpt.finish();
    Ok(RunReport {
        study: exp.file.study.name.clone(),
        rows: sweep.rows.len(),
        trials: study.trials().len(),
        file,
        wall_time_s: sweep.wall_time_s,
        summary: S::summary(&sweep.rows),
    })
}

/// Reads a runs file (Parquet or CSV) back into rows of kind `K`.
pub fn read_rows<K: Columns>(path: &Path) -> Result<Vec<Row<K>>> {
    if !path.exists() {
        return Err(InputError::new(path, "file", "does not exist").into());
    }
    if path.extension().is_some_and(|e| e == "csv") {
        let mut r = csv::Reader::from_path(path).map_err(|e| InputError::new(path, "file", e.to_string()))?;
        let headers = r.headers().map_err(|e| InputError::new(path, "file", e.to_string()))?.clone();
        return r.records().map(|rec| Ok(Row::<K>::from_csv(&headers, &rec?).map_err(|e| InputError::new(path, "columns", e.to_string()))?)).collect();
    }
    let df = store::read_parquet(path).map_err(|e| InputError::new(path, "file", format!("not a readable Parquet file: {e}")))?;
    Row::<K>::from_dataframe(&df).map_err(|e| InputError::new(path, "columns", e.to_string()).into())
}

/// The metadata of a runs file: the Parquet footer, or the `runs.meta.json` beside a CSV file
/// (empty when there is none).
pub fn read_meta(path: &Path) -> Result<BTreeMap<String, String>> {
    if !path.exists() {
        return Err(InputError::new(path, "file", "does not exist").into());
    }
    Ok(if path.extension().is_some_and(|e| e == "parquet") {
        store::read_parquet_metadata(path).map_err(|e| InputError::new(path, "file", format!("not a readable Parquet file: {e}")))?
    } else {
        let m = path.with_file_name("runs.meta.json");
        std::fs::read_to_string(&m).ok().and_then(|t| serde_json::from_str(&t).ok()).unwrap_or_default()
    })
}

pub use checkpoint::merge;
