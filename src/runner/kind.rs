//! The study-kind seam's implementations: [`KindOf`] makes any [`Study`] a [`StudyKind`] (the
//! trait and the [`Kinds`] registry live beside `Study`, in `study.rs`), and [`Kinds::runner`]
//! holds the runner's own two kinds; the harness's whole set is `crate::kinds::all`.

use std::collections::BTreeMap;
use std::marker::PhantomData;
use std::path::Path;

use polars::prelude::DataFrame;

use super::experiment::Experiment;
use super::study::{resolve, OutputOptions, RunOptions, RunReport, Study};
pub use super::study::{Kinds, StudyKind};
use super::{planar, reach, read_meta, read_rows, run_study, sweep};
use crate::base::{InputError, Result};
use crate::store::schema::{markdown_table, ColumnDoc, Columns};
use crate::store::{CoreRow, Row};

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

impl Kinds {
    /// The runner's own kinds: `planar-arm` and `reach-to-grasp`.
    pub fn runner() -> Self {
        Self::new(vec![KindOf::<planar::PlanarStudy>::boxed(), KindOf::<reach::ReachStudy>::boxed()])
    }

    /// The summary of a runs file, its kind from the file's metadata.
    pub fn summarize_file(&self, runs: &Path) -> Result<String> {
        let kind = kind_of(runs, &read_meta(runs)?)?;
        self.get(runs, "reachgrasp.kind", &kind)?.summarize(runs)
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

impl Default for Kinds {
    fn default() -> Self {
        Self::runner()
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
