//! The committed baselines: each study's reduced design run ([`run_design`]), written as a small
//! Parquet file of per-trial metric values with its [`Provenance`] in the footer and beside it,
//! and read back.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::config::{patched_experiment, Config, Override, StudyConfig};
use crate::analysis::Frame;
use crate::base::fs::read_input;
use crate::base::provenance::{experiment_seed, utc_date};
use crate::base::{write_bytes_atomically, InputError, Result};
use crate::runner::{self, RunOptions};

/// Runs the reduced design of `study` with master seed `seed` and `overrides`, in memory,
/// and returns the baseline's columns of its rows.
pub fn run_design(root: &Path, cfg: &Config, study: &StudyConfig, seed: u64, overrides: &[Override], opts: &RunOptions) -> Result<Frame> {
    let path = root.join(&study.experiment);
    let mut all = vec![Override { key: "study.master_seed".into(), value: toml::Value::Integer(seed as i64) }];
    all.extend(overrides.iter().cloned());
    let text = patched_experiment(&path, &all)?;
    let opts = RunOptions { repetitions: study.repetitions, ..opts.clone() };
    let df = opts.kinds.frame(&path, text, &opts)?;
    let cols = study.columns();
    for c in &cols {
        if !df.get_column_names().iter().any(|n| n.as_str() == c) {
            return Err(InputError::new(&cfg.path, format!("studies.{}", study.name), format!("the study's rows have no column `{c}`")).into());
        }
    }
    Ok(Frame::from_dataframe(&df.select(cols.iter().map(String::as_str))?, &path, None)?)
}

/// A study's baseline: `tests/baselines/<name>.parquet`.
pub fn baseline_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.parquet"))
}

/// Where a baseline came from.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Provenance {
    /// Study.
    pub study: String,
    /// Crate version.
    pub version: String,
    /// Git commit of the build (`-dirty` when the tree had changes).
    pub commit: String,
    /// Master seed of the baseline's sweep (the experiment's own).
    pub master_seed: u64,
    /// Repetitions of every block (none: the file's own).
    pub repetitions: Option<u32>,
    /// Rows.
    pub rows: usize,
    /// UTC date it was made (YYYY-MM-DD).
    pub date: String,
    /// FNV-1a hash of the experiment file's text.
    pub experiment_hash: String,
}

/// Rewrites the baselines of the studies in `only` (all when empty); returns their provenance.
pub fn update_baselines(root: &Path, config: &Path, only: &[String], opts: &RunOptions) -> Result<Vec<Provenance>> {
    let cfg = Config::load(config)?;
    cfg.select(only)?.into_iter().map(|s| update_baseline(root, &cfg, s, opts)).collect()
}

/// Runs `study`'s reduced design with its experiment's master seed and writes its baseline
/// (Parquet with the provenance in the footer, and `<name>.provenance.json`) beside `cfg`.
pub fn update_baseline(root: &Path, cfg: &Config, study: &StudyConfig, opts: &RunOptions) -> Result<Provenance> {
    let dir = cfg.baseline_dir();
    let path = root.join(&study.experiment);
    let source = read_input(&path, "experiment file")?;
    let seed = experiment_seed(&path, &source)?;
    let frame = run_design(root, cfg, study, seed, &[], opts)?;
    let prov = Provenance {
        study: study.name.clone(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        commit: runner::checkpoint::COMMIT.to_string(),
        master_seed: seed,
        repetitions: study.repetitions,
        rows: frame.len(),
        date: utc_date(std::time::SystemTime::now()),
        experiment_hash: format!("{:016x}", crate::base::seed::fnv1a(source.as_bytes())),
    };
    let meta = BTreeMap::from([("reachgrasp.regress.provenance".to_string(), serde_json::to_string(&prov)?)]);
    let mut df = frame_to_dataframe(&frame, &study.columns())?;
    crate::store::write_parquet(&baseline_path(&dir, &study.name), &mut df, &meta)?;
    write_bytes_atomically(&dir.join(format!("{}.provenance.json", study.name)), (serde_json::to_string_pretty(&prov)? + "\n").as_bytes())?;
    Ok(prov)
}

/// Reads a baseline and its provenance.
pub fn read_baseline(dir: &Path, study: &StudyConfig) -> Result<(Frame, Provenance)> {
    let p = baseline_path(dir, &study.name);
    if !p.exists() {
        return Err(InputError::new(&p, "file", "no baseline: make one with `reachgrasp regress --update-baseline`").into());
    }
    let meta = crate::store::read_parquet_metadata(&p).map_err(|e| InputError::new(&p, "file", format!("not a readable Parquet file: {e}")))?;
    let prov: Provenance = meta
        .get("reachgrasp.regress.provenance")
        .and_then(|t| serde_json::from_str(t).ok())
        .ok_or_else(|| InputError::new(&p, "reachgrasp.regress.provenance", "missing or unreadable"))?;
    let frame = Frame::read(&p, None)?;
    if let Some(c) = study.columns().into_iter().find(|c| frame.col(c).is_err()) {
        return Err(InputError::new(
            &p,
            c,
            "the configuration compares this column but the baseline lacks it: rewrite it with `reachgrasp regress --update-baseline`",
        )
        .into());
    }
    Ok((frame, prov))
}

/// A frame's columns back to polars (numbers as f64, labels as strings), in `names` order.
fn frame_to_dataframe(f: &Frame, names: &[String]) -> Result<polars::prelude::DataFrame> {
    use polars::prelude::{Column, DataFrame};
    let cols: Vec<Column> = names
        .iter()
        .map(|n| {
            Ok(match f.col(n)? {
                crate::analysis::Col::Num(v) => Column::new(n.as_str().into(), v.clone()),
                crate::analysis::Col::Str(v) => Column::new(n.as_str().into(), v.clone()),
            })
        })
        .collect::<Result<_, InputError>>()?;
    Ok(DataFrame::new(f.len(), cols)?)
}
