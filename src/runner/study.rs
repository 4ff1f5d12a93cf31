//! The study seam: a [`Study`] kind resolves its experiment files into trials and runs one
//! trial; [`RunOptions`] and [`OutputOptions`] are a run's options; [`load`] and [`resolve`]
//! build a study; [`StudyKind`] is a kind without its types and [`Kinds`] the registry the
//! commands dispatch through (its implementations in `kind.rs`).

use std::path::{Path, PathBuf};

use polars::prelude::DataFrame;

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::checkpoint;
use super::experiment::{self, DesignPoint, Experiment, Factor, Trial, WorldKind};
use super::output::TrialOutput;
use super::view::TrialView;
use crate::base::{InputError, Result};
use crate::store::schema::{markdown_table, ColumnDoc};
use crate::store::{Columns, CoreRow, Format, Row};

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
    /// The trial re-run with its planner's trees recorded and drawn for `reachgrasp view`
    /// ([`super::view`]), its rows beside it (to compare with the stored ones); `None` for a
    /// kind that draws nothing (the default).
    fn view(&self, _trial: &Trial<Self::Levels>) -> Option<(TrialView, Vec<Row<Self::Columns>>)> {
        None
    }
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
    pub kinds: std::sync::Arc<Kinds>,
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

/// Parses and resolves the experiment file at `path` as study kind `S`.
pub fn load<S: Study>(path: &Path, opts: &RunOptions) -> Result<S> {
    resolve(experiment::read_as(path, &S::KIND, S::FACTORS)?, opts)
}

/// Expands a parsed experiment's design and resolves it as study kind `S`.
pub fn resolve<S: Study>(exp: Experiment<S::World>, opts: &RunOptions) -> Result<S> {
    let design = exp.design(opts.repetitions);
    S::resolve(exp, design, opts)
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
    /// Wall time of writing the results files after the sweep (the parts are written during
    /// it, by a thread of their own), seconds.
    pub write_time_s: f64,
    /// The summary table.
    pub summary: String,
    /// What the new rows made stale and was removed: the tables, figures and viewer pages
    /// of the results this run replaced (`analyze` and `view` make them again).
    pub cleared: Vec<PathBuf>,
}

impl std::fmt::Display for RunReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "wrote {} rows to {} in {:.2} s ({} plans; results written in {:.2} s after the sweep)",
            self.rows,
            self.file.display(),
            self.wall_time_s,
            self.trials,
            self.write_time_s
        )?;
        if !self.cleared.is_empty() {
            let names: Vec<String> = self.cleared.iter().map(|p| p.display().to_string()).collect();
            writeln!(
                f,
                "removed what described the replaced rows: {} (`reachgrasp analyze {}` makes the tables and figures again)",
                names.join(", "),
                self.study
            )?;
        }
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
    /// `--force`: replace finished results of another design in the output folder (without
    /// it such a run is refused before it starts).
    pub replace: bool,
}

impl OutputOptions {
    /// Results in `out` (or the default folder) in `format`, resumable, unsharded.
    pub fn new(out: Option<PathBuf>, format: Format) -> Self {
        Self { out, format, resume: checkpoint::ResumeMode::Auto, shard: None, checkpoint_every: None, replace: false }
    }
}

/// What the commands need of a study kind, without knowing its types.
pub trait StudyKind: Send + Sync {
    /// Its `world.kind`.
    fn name(&self) -> String;
    /// Resolves the experiment `source` (the text of `path`), sweeps it and writes its
    /// results.
    fn run(&self, path: &Path, source: String, opts: &RunOptions, output: &OutputOptions) -> Result<RunReport>;
    /// Resolves and sweeps the experiment in memory: its rows as one frame (the regression
    /// check's reduced designs).
    fn frame(&self, path: &Path, source: String, opts: &RunOptions) -> Result<DataFrame>;
    /// The summary table of a runs file of this kind.
    fn summarize(&self, runs: &Path) -> Result<String>;
    /// Its own columns (after the core's), documented.
    fn columns(&self) -> Vec<ColumnDoc>;
    /// The trials with keys `keys` of the experiment `source` (of `path`, as the runs file
    /// `runs` recorded it) re-run and drawn ([`Study::view`]), each with the differences
    /// between its re-run and its row in `runs`. A kind without views refuses.
    fn view(&self, path: &Path, source: String, opts: &RunOptions, runs: &Path, keys: &[String]) -> Result<Vec<TrialView>> {
        let _ = (path, source, opts, keys);
        Err(InputError::new(runs, "reachgrasp.kind", format!("study kind `{}` draws no trials", self.name())).into())
    }
}

/// The study kinds experiment files can name.
pub struct Kinds {
    pub(super) entries: Vec<Box<dyn StudyKind>>,
}

impl Kinds {
    /// Kinds from a list.
    pub fn new(entries: Vec<Box<dyn StudyKind>>) -> Self {
        Self { entries }
    }

    /// Adds `kind`, in place of a kind of the same name already there (a kind of one's own
    /// may replace a built-in one, e.g. to add columns to its rows).
    pub fn register(&mut self, kind: Box<dyn StudyKind>) {
        self.entries.retain(|k| k.name() != kind.name());
        self.entries.insert(0, kind);
    }

    /// Their names, comma separated.
    pub fn known(&self) -> String {
        self.entries.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ")
    }

    /// The kind named `name`; an unknown one is bad input at `field` of `file`, naming the
    /// known kinds.
    pub fn get(&self, file: &Path, field: &str, name: &str) -> Result<&dyn StudyKind, InputError> {
        self.entries
            .iter()
            .find(|k| k.name() == name)
            .map(|k| k.as_ref())
            .ok_or_else(|| InputError::new(file, field, format!("unknown study kind `{name}` (known: {})", self.known())))
    }

    /// Runs the experiment file at `path` end to end, whatever its kind: check the options
    /// (parts of at least one trial, then [`RunOptions::validate`]), resolve, sweep, write the
    /// rows and paths with metadata, and summarise.
    pub fn run_experiment(&self, path: &Path, opts: &RunOptions, output: &OutputOptions) -> Result<RunReport> {
        // `--checkpoint-every 0` would never persist a part.
        if output.checkpoint_every == Some(0) {
            return Err(InputError::flag("--checkpoint-every", "must be at least 1").into());
        }
        opts.validate()?;
        // The file is read once: its kind picks the study, its text is parsed as that kind.
        let (source, kind) = experiment::read_kind(path)?;
        self.get(path, "world.kind", kind.name())?.run(path, source, opts, output)
    }

    /// Sweeps the experiment text `source` (of `path`) in memory, whatever its kind.
    pub fn frame(&self, path: &Path, source: String, opts: &RunOptions) -> Result<DataFrame> {
        let kind = experiment::kind_of_text(path, &source)?;
        self.get(path, "world.kind", kind.name())?.frame(path, source, opts)
    }

    /// The columns of every kind's runs files, as docs/RESULTS.md lists them: the core's,
    /// then each kind's own, generated from the row declarations (`reachgrasp schema
    /// --markdown`).
    pub fn schema_markdown(&self) -> String {
        let mut out = String::from("### Core columns (every study)\n\n");
        out.push_str(&markdown_table(&CoreRow::docs()));
        let mut kinds: Vec<&dyn StudyKind> = self.entries.iter().map(|k| k.as_ref()).collect();
        kinds.sort_by_key(|k| k.name());
        for k in kinds {
            out.push_str(&format!("\n### `world.kind = \"{}\"`\n\n", k.name()));
            let cols = k.columns();
            if cols.is_empty() {
                out.push_str("No columns beyond the core.\n");
            } else {
                out.push_str(&markdown_table(&cols));
            }
        }
        out
    }
}

impl std::fmt::Debug for Kinds {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.entries.iter().map(|k| k.name())).finish()
    }
}
