//! The study-kind seam's implementations: [`KindOf`] makes any [`Study`] a [`StudyKind`] (the
//! trait and the [`Kinds`] registry live beside `Study`, in `study.rs`), [`runner`] holds the
//! runner's own two kinds (the harness's whole set is `crate::kinds::all`), and
//! [`view_file`] and [`summarize_file`] read a runs file by its recorded kind.

use std::collections::BTreeMap;
use std::marker::PhantomData;
use std::path::Path;

use polars::prelude::DataFrame;

use super::experiment::Experiment;
use super::study::{resolve, OutputOptions, RunOptions, RunReport, Study};
pub use super::study::{Kinds, StudyKind};
use super::view::{rerun_differences, TrialView};
use super::{planar, reach, read_meta, read_rows, run_study, sweep};
use crate::base::{InputError, Result};
use crate::store::schema::{ColumnDoc, Columns};
use crate::store::Row;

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
    fn view(&self, path: &Path, source: String, opts: &RunOptions, runs: &Path, keys: &[String]) -> Result<Vec<TrialView>> {
        let study: S = resolve(Experiment::parse(path, source, S::FACTORS)?, opts)?;
        let stored = read_rows::<S::Columns>(runs)?;
        let mut out = Vec::with_capacity(keys.len());
        for key in keys {
            let trial = study.trials().iter().find(|t| &t.key == key).ok_or_else(|| {
                InputError::flag("--trial", format!("no trial `{key}` in the design of {} (the runs file's trial_key column lists them)", path.display()))
            })?;
            let (mut view, rows) =
                study.view(trial).ok_or_else(|| InputError::new(runs, "reachgrasp.kind", format!("study kind `{}` draws no trials", S::KIND.name())))?;
            for r in &rows {
                if let Some(s) = stored.iter().find(|s| s.core.trial_key == r.core.trial_key && s.core.smoother == r.core.smoother) {
                    view.rerun_differs.extend(rerun_differences(&s.core, &r.core).into_iter().map(|d| format!("{}: {d}", r.core.smoother)));
                }
            }
            out.push(view);
        }
        Ok(out)
    }
}

/// The runner's own kinds: `planar-arm` and `reach-to-grasp` (free functions here, not methods
/// of [`Kinds`], whose whole `impl` lives in `study.rs`: the registry sits below the kinds).
pub fn runner() -> Kinds {
    Kinds::new(vec![KindOf::<planar::PlanarStudy>::boxed(), KindOf::<reach::ReachStudy>::boxed()])
}

/// The trials `keys` of the runs file `runs` re-run and drawn by its kind among `kinds` (the experiment
/// as the file recorded it: its text, and its repetitions override; the scenes and maps
/// it names are read from where the file was run, or else from `layout`'s experiments,
/// also when the experiment file itself is gone).
pub fn view_file(kinds: &Kinds, layout: Option<&crate::base::Layout>, runs: &Path, keys: &[String], opts: &RunOptions) -> Result<Vec<TrialView>> {
    not_a_side_file(runs)?;
    let meta = read_meta(runs)?;
    let kind = kind_of(runs, &meta)?;
    let source = meta
        .get("reachgrasp.experiment")
        .cloned()
        .ok_or_else(|| InputError::new(runs, "reachgrasp.experiment", "the file's metadata holds no experiment text"))?;
    let recorded = std::path::PathBuf::from(meta.get("reachgrasp.experiment_file").cloned().unwrap_or_default());
    let path = if recorded.is_file() {
        recorded
    } else {
        let missing = || {
            InputError::new(
                runs,
                "reachgrasp.experiment_file",
                format!("`{}` is not there (run from the tree the results were made in, or name it with --root)", recorded.display()),
            )
        };
        // The text is stored; only the folder its scenes and maps are named from is
        // needed: the tree's experiments folder, whether or not the file is still there.
        let name = recorded.file_name().ok_or_else(missing)?;
        layout.map(|l| l.experiments().join(name)).ok_or_else(missing)?
    };
    let repetitions = meta
        .get("reachgrasp.resolved_settings")
        .and_then(|t| serde_json::from_str::<serde_json::Value>(t).ok())
        .and_then(|v| v.get("repetitions_override")?.as_u64())
        .map(|r| r as u32);
    let opts = RunOptions { repetitions, ..opts.clone() };
    kinds.get(runs, "reachgrasp.kind", &kind)?.view(&path, source, &opts, runs, keys)
}

/// The summary of a runs file by its kind among `kinds`, the kind from the file's metadata.
pub fn summarize_file(kinds: &Kinds, runs: &Path) -> Result<String> {
    not_a_side_file(runs)?;
    let kind = kind_of(runs, &read_meta(runs)?)?;
    kinds.get(runs, "reachgrasp.kind", &kind)?.summarize(runs)
}

/// The runner's own kinds ([`runner`]): what a default [`RunOptions`] can run.
impl Default for Kinds {
    fn default() -> Self {
        runner()
    }
}

/// The paths and progress files a run writes beside its runs file carry the same metadata
/// but other columns: a command that reads a runs file says which file it wants instead of
/// failing on a missing column.
fn not_a_side_file(file: &Path) -> Result<(), InputError> {
    let stem = file.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
    let what = match stem {
        "paths" => "the paths (one row per path vertex)",
        "progress" => "an anytime planner's progress (one row per improvement)",
        _ => return Ok(()),
    };
    let ext = file.extension().and_then(|e| e.to_str()).unwrap_or("parquet");
    let runs = file.with_file_name(format!("runs.{ext}"));
    Err(InputError::new(file, "file", format!("holds {what}, not the runs: give the runs file beside it, {}", runs.display())))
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
