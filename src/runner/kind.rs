//! The study-kind seam: a [`StudyKind`] is what `world.kind` names (its experiment files
//! resolve into a [`Study`], its rows are written, read back and summarised), and [`Kinds`]
//! is the registry the commands dispatch through. No stage dispatches for the others: the
//! runner's own two kinds are [`Kinds::runner`], the whole set (with the hardware stage's)
//! is assembled at the top of the stage table (`crate::kinds::all`), and a kind of one's own
//! is one [`Kinds::register`] call.

use std::collections::BTreeMap;
use std::marker::PhantomData;
use std::path::Path;

use polars::prelude::DataFrame;

use super::experiment::{self, Experiment};
use super::{planar, reach, read_meta, read_rows, resolve, run_study, sweep, OutputOptions, RunOptions, RunReport, Study};
use crate::base::{InputError, Result};
use crate::store::schema::{markdown_table, ColumnDoc, Columns};
use crate::store::{CoreRow, Row};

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
}

/// The [`StudyKind`] of a [`Study`] type.
pub struct KindOf<S>(PhantomData<fn() -> S>);

impl<S: Study + 'static> KindOf<S> {
    /// The kind, boxed for a registry.
    pub fn boxed() -> Box<dyn StudyKind> {
        Box::new(Self(PhantomData))
    }
}

impl<S: Study + 'static> StudyKind for KindOf<S> {
    fn name(&self) -> String {
        S::KIND.name().to_string()
    }
    fn run(&self, path: &Path, source: String, opts: &RunOptions, output: &OutputOptions) -> Result<RunReport> {
        let study: S = resolve(Experiment::parse(path, source, S::FACTORS)?, opts)?;
        run_study(&study, opts, output)
    }
    fn frame(&self, path: &Path, source: String, opts: &RunOptions) -> Result<DataFrame> {
        let study: S = resolve(Experiment::parse(path, source, S::FACTORS)?, opts)?;
        let sweep = sweep(&study, opts)?;
        Ok(Row::to_dataframe(&sweep.rows)?)
    }
    fn summarize(&self, runs: &Path) -> Result<String> {
        Ok(S::summary(&read_rows::<S::Columns>(runs)?))
    }
    fn columns(&self) -> Vec<ColumnDoc> {
        <S::Columns as Columns>::docs()
    }
}

/// The study kinds experiment files can name.
pub struct Kinds {
    entries: Vec<Box<dyn StudyKind>>,
}

impl Kinds {
    /// Kinds from a list.
    pub fn new(entries: Vec<Box<dyn StudyKind>>) -> Self {
        Self { entries }
    }

    /// The runner's own kinds: `planar-arm` and `reach-to-grasp`.
    pub fn runner() -> Self {
        Self::new(vec![KindOf::<planar::PlanarStudy>::boxed(), KindOf::<reach::ReachStudy>::boxed()])
    }

    /// Adds `kind` (it answers before a kind of the same name already there).
    pub fn register(&mut self, kind: Box<dyn StudyKind>) {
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

    /// The summary of a runs file, its kind from the file's metadata.
    pub fn summarize_file(&self, runs: &Path) -> Result<String> {
        let kind = kind_of(runs, &read_meta(runs)?)?;
        self.get(runs, "reachgrasp.kind", &kind)?.summarize(runs)
    }
}

impl Kinds {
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

impl Default for Kinds {
    fn default() -> Self {
        Self::runner()
    }
}

impl std::fmt::Debug for Kinds {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.entries.iter().map(|k| k.name())).finish()
    }
}

/// The study kind recorded in a runs file's metadata (files written before `reachgrasp.kind`
/// existed carry it only inside the experiment text); a file with neither is bad input.
pub fn kind_of(file: &Path, meta: &BTreeMap<String, String>) -> Result<String, InputError> {
    let in_text = || {
        meta.get("reachgrasp.experiment")
            .and_then(|t| toml::from_str::<toml::Value>(t).ok())
            .and_then(|v| v.get("world")?.get("kind")?.as_str().map(str::to_string))
    };
    meta.get("reachgrasp.kind")
        .cloned()
        .or_else(in_text)
        .ok_or_else(|| InputError::new(file, "reachgrasp.kind", "the file's metadata names no study kind (not a runs file of reachgrasp?)"))
}
