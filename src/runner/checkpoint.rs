//! Sweeps that survive a crash, and shards of one sweep.
//!
//! While a sweep runs, completed trials are persisted in part files under `<out>/.parts/`:
//! each part is a Parquet file of paths then one of rows (each written to a temporary name,
//! synced and renamed; the rows file's presence marks the part complete), beside a manifest
//! that fingerprints what produced them (experiment text and resolved settings, version,
//! commit, shard). A `kill -9` loses at most the trials not yet flushed. A rerun into the same
//! folder reads the parts, says what it found, runs only the missing trials and writes the
//! same files an uninterrupted run writes (rows in design order). A part written by another
//! experiment, build or shard is refused unless the run restarts.
//!
//! A shard `i/n` runs the trials whose position within their (block, algorithm) group is
//! `i − 1` modulo `n`, so every shard gets a balanced share of every block and planner.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::output::TrialOutput;
use crate::base::seed::fnv1a;
use crate::base::{write_bytes_atomically, Error, InputError, Result};
use crate::store::{self, Columns, CoreRow, PathRow, ProgressRow, Row};

/// The folder of part files inside an output folder.
pub const PARTS_DIR: &str = ".parts";

/// The commit this binary was built from (`unknown` outside a git checkout).
pub const COMMIT: &str = env!("REACHGRASP_GIT_COMMIT");

/// One of `n` shards, from 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which, 1..=n.
    pub index: u32,
    /// How many.
    pub count: u32,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let (i, n) = s.split_once('/').ok_or_else(|| format!("`{s}`: expected i/n, e.g. 2/4"))?;
        let (index, count): (u32, u32) =
            (i.trim().parse().map_err(|_| format!("`{i}` is not a number"))?, n.trim().parse().map_err(|_| format!("`{n}` is not a number"))?);
        if count == 0 || index == 0 || index > count {
            return Err(format!("`{s}`: need 1 ≤ i ≤ n"));
        }
        Ok(Self { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Which trials of a design (by their keys, in design order) belong to `shard`.
pub fn shard_members(keys: &[&str], shard: Option<Shard>) -> Vec<bool> {
    let Some(s) = shard else { return vec![true; keys.len()] };
    let mut seen: BTreeMap<String, u32> = BTreeMap::new();
    keys.iter()
        .map(|k| {
            // `block=…;algorithm=…;…`: the group is the block and the first factor.
            let group: String = k.split(';').take(2).collect::<Vec<_>>().join(";");
            let n = seen.entry(group).or_insert(0);
            let mine = *n % s.count == s.index - 1;
            *n += 1;
            mine
        })
        .collect()
}

/// What produced a set of results; parts and shards must agree on it to be combined.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fingerprint {
    /// Study name.
    pub study: String,
    /// Study kind.
    pub kind: String,
    /// FNV-1a of the experiment text and the resolved settings, hex.
    pub experiment_hash: String,
    /// Crate version.
    pub version: String,
    /// Git commit of the build.
    pub commit: String,
    /// Trials in the whole design.
    pub design_trials: usize,
    /// The shard, if one.
    pub shard: Option<Shard>,
    /// Every setting, flattened to `dotted.key → value`: the experiment file's own keys
    /// (`planner.epsilon_deg`, `blocks[0].factors.map`) and the resolved settings under
    /// `resolved.`, so a refusal can name what changed (absent in older manifests).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub settings: BTreeMap<String, String>,
}

/// `v` flattened into `out` as `prefix.key → value`; tables recurse, arrays of tables are
/// indexed (`blocks[0]`), any other value is printed as it reads (TOML or JSON).
fn flatten_toml(prefix: &str, v: &toml::Value, out: &mut BTreeMap<String, String>) {
    let key = |k: &str| if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
    match v {
        toml::Value::Table(t) => t.iter().for_each(|(k, v)| flatten_toml(&key(k), v, out)),
        toml::Value::Array(a) if !a.is_empty() && a.iter().all(|x| x.is_table()) => {
            a.iter().enumerate().for_each(|(i, x)| flatten_toml(&format!("{prefix}[{i}]"), x, out));
        }
        other => {
            out.insert(prefix.to_string(), other.to_string());
        }
    }
}

fn flatten_json(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, String>) {
    match v {
        serde_json::Value::Object(m) => m.iter().for_each(|(k, v)| flatten_json(&format!("{prefix}.{k}"), v, out)),
        other => {
            out.insert(prefix.to_string(), other.to_string());
        }
    }
}

/// The settings of `a` and `b` that differ, as `key: A then, B now` (the experiment's own
/// keys first; resolved ones only when no key of the file changed).
fn changed_settings(a: &BTreeMap<String, String>, b: &BTreeMap<String, String>) -> Vec<String> {
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    let show = |v: Option<&String>| v.cloned().unwrap_or_else(|| "(unset)".into());
    let diff: Vec<&String> = keys.into_iter().filter(|k| a.get(*k) != b.get(*k)).collect();
    let (file, resolved): (Vec<&String>, Vec<&String>) = diff.into_iter().partition(|k| !k.starts_with("resolved."));
    let pick = if file.is_empty() { resolved } else { file };
    pick.into_iter().map(|k| format!("{k}: {} then, {} now", show(a.get(k)), show(b.get(k)))).collect()
}

impl Fingerprint {
    /// From a study's metadata (as [`super::metadata`] writes it).
    pub fn of(meta: &BTreeMap<String, String>, design_trials: usize, shard: Option<Shard>) -> Self {
        let get = |k: &str| meta.get(k).cloned().unwrap_or_default();
        let text = get("reachgrasp.experiment") + "\u{0}" + &get("reachgrasp.resolved_settings");
        let mut settings = BTreeMap::new();
        if let Ok(v) = get("reachgrasp.experiment").parse::<toml::Value>() {
            flatten_toml("", &v, &mut settings);
        }
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(&get("reachgrasp.resolved_settings")) {
            flatten_json("resolved", &v, &mut settings);
        }
        Self {
            study: get("reachgrasp.study"),
            kind: get("reachgrasp.kind"),
            experiment_hash: format!("{:016x}", fnv1a(text.as_bytes())),
            version: get("reachgrasp.version"),
            commit: get("reachgrasp.commit"),
            design_trials,
            shard,
            settings,
        }
    }

    /// The first field of the design (study, kind, settings, design size, shard) in which
    /// `self` and `other` differ, if any; the build that made them is not compared.
    pub fn design_difference(&self, other: &Self) -> Option<String> {
        let pairs = [("study", &self.study, &other.study), ("kind", &self.kind, &other.kind)];
        for (what, a, b) in pairs {
            if a != b {
                return Some(format!("{what}: `{a}` then, `{b}` now"));
            }
        }
        if self.experiment_hash != other.experiment_hash {
            // Named by key when both sides kept their settings; the same settings under
            // another text (a comment, the layout) are the same run.
            if self.settings.is_empty() || other.settings.is_empty() {
                return Some(format!("experiment (text or resolved settings): `{}` then, `{}` now", self.experiment_hash, other.experiment_hash));
            }
            let changed = changed_settings(&self.settings, &other.settings);
            if !changed.is_empty() {
                let more = if changed.len() > 6 { format!("; and {} more", changed.len() - 6) } else { String::new() };
                return Some(format!("{}{more}", changed[..changed.len().min(6)].join("; ")));
            }
        }
        if self.design_trials != other.design_trials {
            return Some(format!("design size: {} trials then, {} now", self.design_trials, other.design_trials));
        }
        if self.shard != other.shard {
            let s = |x: &Option<Shard>| x.map_or("none".to_string(), |v| v.to_string());
            return Some(format!("shard: {} then, {} now", s(&self.shard), s(&other.shard)));
        }
        None
    }

    /// The first field in which `self` and `other` differ, if any: the design's, then the
    /// build's (version, commit).
    pub fn difference(&self, other: &Self) -> Option<String> {
        self.design_difference(other).or_else(|| {
            [("version", &self.version, &other.version), ("commit", &self.commit, &other.commit)]
                .into_iter()
                .find(|(_, a, b)| a != b)
                .map(|(what, a, b)| format!("{what}: `{a}` then, `{b}` now"))
        })
    }
}

/// What to do with parts found in the output folder.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ResumeMode {
    /// Use matching parts (a plain rerun does, and says so).
    #[default]
    Auto,
    /// `--resume`: the same, and say so even when there is nothing to resume.
    Resume,
    /// `--restart`: discard them.
    Restart,
}

/// The part files of one output folder.
pub struct Checkpoint {
    dir: PathBuf,
    next: std::sync::atomic::AtomicU64,
}

/// What a checkpoint held when opened.
pub struct Found<K> {
    /// Completed trials' outputs by trial index.
    pub done: BTreeMap<u64, TrialOutput<K>>,
    /// A line for the user (what was found and what happens next), if anything was found.
    pub message: Option<String>,
}

fn manifest_path(dir: &Path) -> PathBuf {
    dir.join("manifest.json")
}

impl Checkpoint {
    /// The parts folder (`<out>/.parts`).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Opens (or creates) the parts of `out` for a run with fingerprint `fp`: reads every
    /// complete part, or refuses one from another experiment, build or shard (unless
    /// `mode` is Restart, which discards them).
    pub fn open<K: Columns>(out: &Path, fp: &Fingerprint, mode: ResumeMode, load_paths: bool) -> Result<(Self, Found<K>)> {
        let dir = out.join(PARTS_DIR);
        let manifest = manifest_path(&dir);
        if mode == ResumeMode::Restart && dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(|e| InputError::new(&dir, "output", format!("cannot remove old parts: {e}")))?;
        }
        let mut done = BTreeMap::new();
        let mut message = None;
        let mut parts = 0u64;
        if manifest.exists() {
            let text = std::fs::read_to_string(&manifest).map_err(|e| InputError::new(&manifest, "file", e.to_string()))?;
            let then: Fingerprint = serde_json::from_str(&text).map_err(|e| InputError::new(&manifest, "file", format!("not a parts manifest: {e}")))?;
            if let Some(d) = then.difference(fp) {
                return Err(InputError::new(
                    &manifest,
                    "fingerprint",
                    format!("the partial results in {} come from another run ({d}); use --restart to discard them, or another --out", dir.display()),
                )
                .into());
            }
            let mut names: Vec<PathBuf> = std::fs::read_dir(&dir)
                .map_err(|e| InputError::new(&dir, "output", e.to_string()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("part-") && n.ends_with(".runs.parquet")))
                .collect();
            names.sort();
            for runs in names {
                let paths = PathBuf::from(runs.to_string_lossy().replace(".runs.parquet", ".paths.parquet"));
                let bad = |e: String| -> Error { InputError::new(&runs, "file", format!("unreadable part ({e}); use --restart")).into() };
                let rows = Row::<K>::from_dataframe(&store::read_parquet(&runs).map_err(|e| bad(e.to_string()))?).map_err(|e| bad(e.to_string()))?;
                // (Not read when the results' paths are streamed from the parts.)
                let path_rows = if load_paths {
                    PathRow::from_dataframe(&store::read_parquet(&paths).map_err(|e| bad(e.to_string()))?).map_err(|e| bad(e.to_string()))?
                } else {
                    Vec::new()
                };
                // A part has a progress file only when an anytime planner recorded some.
                let progress = PathBuf::from(runs.to_string_lossy().replace(".runs.parquet", ".progress.parquet"));
                let progress_rows = if progress.exists() {
                    ProgressRow::from_dataframe(&store::read_parquet(&progress).map_err(|e| bad(e.to_string()))?).map_err(|e| bad(e.to_string()))?
                } else {
                    Vec::new()
                };
                // A trial found in an earlier part too (two runs into one folder) keeps that
                // part's rows, paths and progress, as the streamed paths do.
                let mut fresh = BTreeSet::new();
                for r in rows {
                    let t = r.core.trial;
                    if fresh.contains(&t) || !done.contains_key(&t) {
                        fresh.insert(t);
                        done.entry(t).or_insert_with(|| TrialOutput { rows: Vec::new(), paths: Vec::new(), progress: Vec::new() }).rows.push(r);
                    }
                }
                for p in path_rows {
                    if fresh.contains(&p.trial) {
                        done.get_mut(&p.trial).expect("a fresh trial has its entry").paths.push(p);
                    }
                }
                for p in progress_rows {
                    if fresh.contains(&p.trial) {
                        done.get_mut(&p.trial).expect("a fresh trial has its entry").progress.push(p);
                    }
                }
                parts += 1;
            }
            message = Some(format!("found {} completed trials in {parts} parts in {}", done.len(), dir.display()));
        } else if mode == ResumeMode::Resume {
            message = Some(format!("nothing to resume in {}: starting afresh", dir.display()));
        }
        std::fs::create_dir_all(&dir).map_err(|e| InputError::new(&dir, "output", format!("cannot write here: {e}")))?;
        write_bytes_atomically(&manifest, serde_json::to_string_pretty(fp)?.as_bytes())?;
        sync_dir(&dir);
        Ok((Self { dir, next: std::sync::atomic::AtomicU64::new(parts) }, Found { done, message }))
    }

    /// Persists the outputs of some completed trials as one part.
    pub fn write<K: Columns>(&self, outputs: &[TrialOutput<K>], dim: usize) -> Result<()> {
        if outputs.is_empty() {
            return Ok(());
        }
        let n = self.next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        // A part of another process with the same number (two runs into one folder) is
        // skipped over, never overwritten.
        let mut n = n;
        while self.dir.join(format!("part-{n:06}.runs.parquet")).exists() {
            n = self.next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        }
        // In trial order, so that the results' paths can be gathered from the parts in design
        // order a slice at a time ([`Self::stream_paths`]).
        let mut sorted: Vec<&TrialOutput<K>> = outputs.iter().collect();
        sorted.sort_by_key(|o| o.rows.first().map_or(u64::MAX, |r| r.core.trial));
        let rows: Vec<Row<K>> = sorted.iter().flat_map(|o| o.rows.iter().cloned()).collect();
        let paths: Vec<PathRow> = sorted.iter().flat_map(|o| o.paths.iter().cloned()).collect();
        let progress: Vec<ProgressRow> = sorted.iter().flat_map(|o| o.progress.iter().cloned()).collect();
        let none = BTreeMap::new();
        if !progress.is_empty() {
            store::write_parquet(&self.dir.join(format!("part-{n:06}.progress.parquet")), &mut ProgressRow::to_dataframe(&progress)?, &none)?;
        }
        store::write_parquet_grouped(&self.dir.join(format!("part-{n:06}.paths.parquet")), &mut PathRow::to_dataframe(&paths, dim)?, PATH_GROUP_ROWS)?;
        store::write_parquet(&self.dir.join(format!("part-{n:06}.runs.parquet")), &mut Row::to_dataframe(&rows)?, &none)?;
        sync_dir(&self.dir);
        Ok(())
    }

    /// Writes the paths of every trial in the parts to `out` (Parquet, with `meta`), in trial
    /// order and each trial's vertices in their order, as the in-memory results would have
    /// them: a batch of [`STREAM_TRIALS`] trials at a time, each part read only in the slice
    /// holding the batch's trials (parts are in trial order; a part of an older binary, not
    /// sorted, is read in a wider slice, as correctly). A trial found in two parts (two runs
    /// into one folder) keeps the first part's paths, as its rows do. Memory: the index (three
    /// numbers a trial) and one batch, whatever the number of trials. Only trials `keep`
    /// accepts (those with rows in the results) are written.
    pub fn stream_paths(&self, out: &Path, dim: usize, meta: &BTreeMap<String, String>, keep: &dyn Fn(u64) -> bool) -> Result<()> {
        self.stream_paths_batched(out, dim, meta, keep, STREAM_TRIALS)
    }

    /// [`Self::stream_paths`] in batches of `batch` trials.
    pub fn stream_paths_batched(&self, out: &Path, dim: usize, meta: &BTreeMap<String, String>, keep: &dyn Fn(u64) -> bool, batch: usize) -> Result<()> {
        use polars::prelude::{DataFrame, IdxCa, IdxSize};
        let files = part_files(&self.dir, ".paths.parquet")?;
        // trial → (part, first row, rows), the first part holding the trial.
        let mut index: BTreeMap<u64, (usize, usize, usize)> = BTreeMap::new();
        for (k, f) in files.iter().enumerate() {
            let t = store::read_parquet_slice(f, Some(&["trial"][..]), None)?;
            let t = <u64 as crate::store::schema::ColumnValue>::extract(t.column("trial")?).map_err(|e| InputError::new(f, "columns", e.to_string()))?;
            let mut i = 0;
            while i < t.len() {
                let mut j = i + 1;
                while j < t.len() && t[j] == t[i] {
                    j += 1;
                }
                if keep(t[i]) {
                    index.entry(t[i]).or_insert((k, i, j - i));
                }
                i = j;
            }
        }
        let empty = PathRow::to_dataframe(&[], dim)?;
        let trials: Vec<(u64, (usize, usize, usize))> = index.into_iter().collect();
        store::write_parquet_batches(out, &empty, meta, |sink| {
            for batch in trials.chunks(batch.max(1)) {
                // Per part, the rows the batch needs: one slice from the first to the last.
                let mut span: BTreeMap<usize, (usize, usize)> = BTreeMap::new();
                for (_, (k, start, len)) in batch {
                    let e = span.entry(*k).or_insert((*start, start + len));
                    e.0 = e.0.min(*start);
                    e.1 = e.1.max(start + len);
                }
                let mut stacked: Option<DataFrame> = None;
                // Per part: where its slice starts in the stacked frame, and its first row.
                let mut offset: BTreeMap<usize, (usize, usize)> = BTreeMap::new();
                for (k, (lo, hi)) in &span {
                    let piece = store::read_parquet_slice(&files[*k], None, Some((*lo, hi - lo)))?;
                    let at = stacked.as_ref().map_or(0, |d| d.height());
                    offset.insert(*k, (at, *lo));
                    match stacked.as_mut() {
                        None => stacked = Some(piece),
                        Some(d) => {
                            d.vstack_mut(&piece)?;
                        }
                    }
                }
                let Some(all) = stacked else { continue };
                let idx: Vec<IdxSize> = batch
                    .iter()
                    .flat_map(|(_, (k, start, len))| {
                        let (at, lo) = offset[k];
                        (*start..start + len).map(move |r| (at + r - lo) as IdxSize)
                    })
                    .collect();
                sink(all.take(&IdxCa::from_vec("idx".into(), idx))?)?;
            }
            Ok(())
        })
    }

    /// Removes the parts once the results are written.
    pub fn finish(self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Trials per batch of [`Checkpoint::stream_paths`].
pub const STREAM_TRIALS: usize = 4096;

/// Rows per row group of a part's paths file (a slice decodes the groups it touches).
const PATH_GROUP_ROWS: usize = 8192;

/// The part files of `dir` whose names end in `suffix`, in name (= writing) order.
fn part_files(dir: &Path, suffix: &str) -> Result<Vec<PathBuf>> {
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| InputError::new(dir, "output", e.to_string()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("part-") && n.ends_with(suffix)))
        .collect();
    names.sort();
    Ok(names)
}

/// Makes the renames in `dir` durable (best effort: not every file system syncs folders).
fn sync_dir(dir: &Path) {
    if let Ok(f) = std::fs::File::open(dir) {
        let _ = f.sync_all();
    }
}

/// Checks that `trials` (indices seen, with duplicates) cover `0..expected` exactly once;
/// the error names missing and duplicated trials.
pub fn check_coverage(seen: &[u64], expected: usize, keys: &dyn Fn(u64) -> String) -> std::result::Result<(), String> {
    let mut count: BTreeMap<u64, usize> = BTreeMap::new();
    for t in seen {
        *count.entry(*t).or_default() += 1;
    }
    let dup: Vec<String> = count.iter().filter(|(_, c)| **c > 1).map(|(t, _)| keys(*t)).collect();
    let present: BTreeSet<u64> = count.keys().copied().collect();
    let missing: Vec<String> = (0..expected as u64).filter(|t| !present.contains(t)).map(keys).collect();
    let extra: Vec<String> = present.iter().filter(|t| **t >= expected as u64).map(|t| format!("trial {t}")).collect();
    let list = |v: &[String]| {
        let mut s = v.iter().take(5).cloned().collect::<Vec<_>>().join(", ");
        if v.len() > 5 {
            s += &format!(" and {} more", v.len() - 5);
        }
        s
    };
    let mut problems = Vec::new();
    if !missing.is_empty() {
        problems.push(format!("{} missing ({})", missing.len(), list(&missing)));
    }
    if !dup.is_empty() {
        problems.push(format!("{} duplicated ({})", dup.len(), list(&dup)));
    }
    if !extra.is_empty() {
        problems.push(format!("{} outside the design ({})", extra.len(), list(&extra)));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(problems.join("; "))
    }
}

/// Merges shard folders (each `runs.parquet` and `paths.parquet` of one `--shard i/n` run of
/// one experiment) into `out`, the files an unsharded run writes: every shard must come from
/// the same experiment, settings, version and commit, and every trial of the design must be
/// present exactly once (missing or duplicated trials are an error naming them).
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<String> {
    use polars::prelude::DataFrame;
    let mut metas = Vec::new();
    let mut frames: Vec<(DataFrame, DataFrame)> = Vec::new();
    let mut progress: Vec<DataFrame> = Vec::new();
    let mut trials: Vec<u64> = Vec::new();
    let mut keys: BTreeMap<u64, String> = BTreeMap::new();
    for d in dirs {
        let rf = d.join("runs.parquet");
        let pf = d.join("paths.parquet");
        for f in [&rf, &pf] {
            if !f.exists() {
                return Err(InputError::new(f, "file", "does not exist (merge reads the Parquet files of `reachgrasp run --shard`)").into());
            }
        }
        let meta = store::read_parquet_metadata(&rf).map_err(|e| InputError::new(&rf, "file", format!("not a readable Parquet file: {e}")))?;
        let r = store::read_parquet(&rf).map_err(|e| InputError::new(&rf, "file", e.to_string()))?;
        let p = store::read_parquet(&pf).map_err(|e| InputError::new(&pf, "file", e.to_string()))?;
        let core = CoreRow::from_frame(&r).map_err(|e| InputError::new(&rf, "columns", e.to_string()))?;
        let mut seen = std::collections::BTreeSet::new();
        for c in &core {
            if seen.insert(c.trial) {
                trials.push(c.trial);
                keys.insert(c.trial, c.trial_key.clone());
            }
        }
        frames.push((r, p));
        let gf = d.join("progress.parquet");
        if gf.exists() {
            progress.push(store::read_parquet(&gf).map_err(|e| InputError::new(&gf, "file", e.to_string()))?);
        }
        metas.push((rf, meta));
    }
    let Some((first_file, first)) = metas.first().cloned() else { return Err(InputError::flag("merge", "needs at least one folder").into()) };
    let design: usize = first
        .get("reachgrasp.design_trials")
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| InputError::new(&first_file, "metadata", "has no reachgrasp.design_trials (written before shards existed)"))?;
    let fp0 = Fingerprint::of(&first, design, None);
    for (f, m) in &metas[1..] {
        if let Some(d) = fp0.difference(&Fingerprint::of(m, design, None)) {
            return Err(InputError::new(f, "metadata", format!("comes from another run than {} ({d})", first_file.display())).into());
        }
    }
    let design_keys: Vec<&str> = first.get("reachgrasp.design_keys").map(|k| k.lines().collect()).unwrap_or_default();
    let name = |t: u64| keys.get(&t).cloned().or_else(|| design_keys.get(t as usize).map(|k| k.to_string())).unwrap_or_else(|| format!("trial {t}"));
    check_coverage(&trials, design, &name).map_err(|e| InputError::new(out, "merge", format!("the shards do not cover the design once: {e}")))?;
    let runs = interleave(&frames.iter().map(|f| &f.0).collect::<Vec<_>>(), &first_file)?;
    let paths = interleave(&frames.iter().map(|f| &f.1).collect::<Vec<_>>(), &first_file)?;
    // Ours only: the footer also holds the writer's own keys (the Arrow schema of the runs).
    let mut meta: BTreeMap<String, String> = first.iter().filter(|(k, _)| k.starts_with("reachgrasp.")).map(|(k, v)| (k.clone(), v.clone())).collect();
    meta.remove("reachgrasp.shard");
    meta.remove("reachgrasp.design_keys");
    crate::base::fs::check_writable(out)?;
    let height = runs.height();
    if !progress.is_empty() {
        let mut all = interleave(&progress.iter().collect::<Vec<_>>(), &first_file)?;
        store::write_parquet(&out.join("progress.parquet"), &mut all, &meta)?;
    }
    store::write_parquet(&out.join("paths.parquet"), &mut { paths }, &meta)?;
    store::write_parquet(&out.join("runs.parquet"), &mut { runs }, &meta)?;
    Ok(format!("merged {} shards: {} trials, {height} rows into {}\n", dirs.len(), trials.len(), out.display()))
}

/// The rows of frames each in design order, with disjoint trials, in design order (by their
/// `trial`, the rows of one trial in their order).
fn interleave(frames: &[&polars::prelude::DataFrame], file: &Path) -> Result<polars::prelude::DataFrame> {
    let bad = |e: polars::prelude::PolarsError| -> Error { InputError::new(file, "columns", e.to_string()).into() };
    let mut order: Vec<(u64, usize, usize)> = Vec::new();
    for (k, df) in frames.iter().enumerate() {
        let t = df.column("trial").map_err(bad)?;
        let t = <u64 as crate::store::schema::ColumnValue>::extract(t).map_err(bad)?;
        order.extend(t.into_iter().enumerate().map(|(i, v)| (v, k, i)));
    }
    // Stable: rows of one trial keep their order.
    order.sort_by_key(|o| o.0);
    // One gather from the stacked frames (shards alternate trial by trial, so stacking the
    // runs of consecutive rows one by one left a frame of thousands of chunks, slow to build
    // and to write).
    let Some((first, rest)) = frames.split_first() else { return Ok(polars::prelude::DataFrame::default()) };
    let mut all = (*first).clone();
    let mut offsets = vec![0usize];
    for df in rest {
        offsets.push(all.height());
        all.vstack_mut(df).map_err(bad)?;
    }
    let idx: Vec<polars::prelude::IdxSize> = order.iter().map(|&(_, k, i)| (offsets[k] + i) as polars::prelude::IdxSize).collect();
    let mut out = all.take(&polars::prelude::IdxCa::from_vec("idx".into(), idx)).map_err(bad)?;
    out.rechunk_mut();
    Ok(out)
}
