//! The regression check on metric distributions (`reachgrasp regress`): a reduced design of
//! each study, derived from its own experiment file, is rerun with a master seed other than
//! the baseline's, and every metric is compared per cell with the committed baseline sample
//! — two-sample Kolmogorov–Smirnov for continuous metrics, Fisher's exact test for rates —
//! with Holm's adjustment over each study's family and an effect-size floor, so that a
//! changed algorithm or setting fails while a new random stream does not.
//!
//! What is compared lives in a data file (`tests/baselines/regress.toml`, [`Config`]); the
//! baselines are small Parquet files of per-trial metric values beside it, with their
//! provenance (version, commit, master seed, date) in the footer and in a JSON file.
//! [`selftest`] measures both error rates: false alarms over many seeds, and the named
//! perturbations of `tests/baselines/perturbations.toml`.

pub mod compare;
pub mod selftest;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::analysis::Frame;
use crate::base::fs::read_input;
use crate::base::provenance::{experiment_seed, utc_date};
use crate::base::toml::parse_toml;
use crate::base::{write_bytes_atomically, Error, InputError, Result};
use crate::runner::{self, RunOptions};
pub use compare::{compare, Comparison, StudyReport, Verdict};

/// The default configuration file.
pub const CONFIG: &str = "tests/baselines/regress.toml";

/// `tests/baselines/regress.toml`: the thresholds and, per study, its reduced design and what
/// is compared.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Family-wise false-alarm rate per study (Holm over all of its comparisons).
    pub alpha: f64,
    /// A continuous metric counts as shifted only with a KS distance D of at least this.
    pub min_effect_ks: f64,
    /// A rate counts as shifted only when it moved by at least this (absolute).
    pub min_effect_rate: f64,
    /// Fewer values than this on either side: the comparison is reported, not tested.
    pub min_samples: usize,
    /// The check's master seed (the baselines keep their experiments' own).
    pub check_seed: u64,
    /// The studies, checked in this order.
    pub studies: Vec<StudyConfig>,
    /// The file it was read from (errors about its studies name it; the baselines lie beside it).
    #[serde(skip)]
    pub path: PathBuf,
}

/// One study of the check.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    /// The study name (its baseline is `<name>.parquet`).
    pub name: String,
    /// Its experiment file, relative to the tree's root.
    pub experiment: String,
    /// Repetitions of every block (none: the file's own, the study at full size).
    #[serde(default)]
    pub repetitions: Option<u32>,
    /// Groupings of the rows into cells: each a list of columns; every cell of every grouping
    /// is compared.
    pub cells: Vec<Vec<String>>,
    /// Continuous metrics (KS).
    pub continuous: Vec<String>,
    /// Rates: 0/1 columns (Fisher).
    pub rates: Vec<String>,
}

impl Config {
    /// Reads and checks the configuration at `path`.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let mut c: Config = parse_toml(path, &read_input(path, "regression configuration")?)?;
        c.path = path.to_path_buf();
        let bad = |field: &str, msg: &str| InputError::new(path, field, msg);
        if !(c.alpha > 0.0 && c.alpha < 1.0) {
            return Err(bad("alpha", "must lie in (0, 1)"));
        }
        if !(0.0..=1.0).contains(&c.min_effect_ks) {
            return Err(bad("min_effect_ks", "must lie in [0, 1]"));
        }
        if !(0.0..=1.0).contains(&c.min_effect_rate) {
            return Err(bad("min_effect_rate", "must lie in [0, 1]"));
        }
        if c.min_samples < 2 {
            return Err(bad("min_samples", "must be at least 2"));
        }
        if c.studies.is_empty() {
            return Err(bad("studies", "needs at least one [[studies]] table"));
        }
        for (i, s) in c.studies.iter().enumerate() {
            let f = |k: &str| format!("studies[{i}].{k}");
            if s.cells.is_empty() || s.cells.iter().any(|g| g.is_empty()) {
                return Err(InputError::new(path, f("cells"), "needs at least one grouping, each of at least one column"));
            }
            if s.continuous.is_empty() && s.rates.is_empty() {
                return Err(InputError::new(path, f("continuous"), "a study needs at least one metric"));
            }
            if s.repetitions == Some(0) {
                return Err(InputError::new(path, f("repetitions"), "must be at least 1"));
            }
        }
        Ok(c)
    }

    /// The folder of the baselines: the configuration's own.
    pub fn baseline_dir(&self) -> PathBuf {
        self.path.parent().unwrap_or(Path::new(".")).to_path_buf()
    }

    /// The studies named in `only` (all when empty); an unknown name is a flag error.
    pub fn select(&self, only: &[String]) -> Result<Vec<&StudyConfig>, InputError> {
        if let Some(n) = only.iter().find(|n| !self.studies.iter().any(|s| &s.name == *n)) {
            let known: Vec<&str> = self.studies.iter().map(|s| s.name.as_str()).collect();
            return Err(InputError::flag("--study", format!("unknown study `{n}` (known: {})", known.join(", "))));
        }
        Ok(self.studies.iter().filter(|s| only.is_empty() || only.contains(&s.name)).collect())
    }
}

impl StudyConfig {
    /// Every column a baseline keeps: the cells' columns, then the metrics.
    pub fn columns(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for c in self.cells.iter().flatten().chain(&self.continuous).chain(&self.rates) {
            if !out.contains(c) {
                out.push(c.clone());
            }
        }
        out
    }
}

/// A setting of an experiment file, by its dotted path (`planner.goal_bias`), and its value.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Dotted key.
    pub key: String,
    /// Value.
    pub value: toml::Value,
}

impl std::str::FromStr for Override {
    type Err = String;

    /// `key=value`, the value in TOML (a bare word is a string).
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let (k, v) = s.split_once('=').ok_or_else(|| format!("`{s}`: expected key=value"))?;
        let (key, v) = (k.trim(), v.trim());
        if key.is_empty() || key.split('.').any(|p| p.is_empty()) {
            return Err(format!("`{s}`: the key must be a dotted path such as planner.goal_bias"));
        }
        let value =
            toml::from_str::<toml::Table>(&format!("v = {v}")).ok().and_then(|mut t| t.remove("v")).unwrap_or_else(|| toml::Value::String(v.to_string()));
        Ok(Self { key: key.to_string(), value })
    }
}

impl std::fmt::Display for Override {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}={}", self.key, self.value)
    }
}

/// The text of experiment file `path` with `overrides` applied (tables are created as
/// needed); an override of an unknown setting is caught when the result is parsed.
pub fn patched_experiment(path: &Path, overrides: &[Override]) -> Result<String, InputError> {
    let source = read_input(path, "experiment file")?;
    if overrides.is_empty() {
        return Ok(source);
    }
    let mut doc: toml::Table = parse_toml(path, &source)?;
    for o in overrides {
        let parts: Vec<&str> = o.key.split('.').collect();
        let mut t = &mut doc;
        for p in &parts[..parts.len() - 1] {
            let entry = t.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            t = entry.as_table_mut().ok_or_else(|| InputError::new(path, &o.key, format!("`{p}` is not a table")))?;
        }
        t.insert(parts[parts.len() - 1].to_string(), o.value.clone());
    }
    toml::to_string(&doc).map_err(|e| InputError::new(path, "file", e.to_string()))
}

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

/// What `reachgrasp regress` was asked to do.
#[derive(Debug, Clone)]
pub struct CheckOptions {
    /// The tree's root (experiment paths in the configuration are relative to it).
    pub root: PathBuf,
    /// The configuration file.
    pub config: PathBuf,
    /// Studies to check (all when empty).
    pub only: Vec<String>,
    /// Master seed of the check (default: the configuration's).
    pub seed: Option<u64>,
    /// Settings changed in every checked study's experiment.
    pub overrides: Vec<Override>,
    /// Where the reports go.
    pub out: PathBuf,
    /// Sweep options (threads, quiet).
    pub run: RunOptions,
}

impl CheckOptions {
    /// These options with the perturbation `name` of the perturbations file at `file` applied
    /// (`--perturb`): its settings join the overrides, and it is checked in the studies it
    /// lists (its settings may not exist in the others' experiments) unless `only` names some.
    /// The file is read against the configuration; an unknown name is a `--perturb` error.
    pub fn perturbed(mut self, file: &Path, name: &str) -> Result<Self> {
        let cfg = Config::load(&self.config)?;
        let all = selftest::Perturbations::load(file, &cfg)?;
        let p = all.get(name)?;
        self.overrides.extend(p.overrides());
        if self.only.is_empty() {
            self.only = p.studies.clone();
        }
        Ok(self)
    }
}

/// Checks the selected studies against their baselines and writes each report
/// (`<out>/<study>.md`, `.json`); returns the reports in configuration order.
pub fn check(o: &CheckOptions) -> Result<Vec<StudyReport>> {
    let cfg = Config::load(&o.config)?;
    let dir = cfg.baseline_dir();
    let seed = o.seed.unwrap_or(cfg.check_seed);
    crate::base::fs::check_writable(&o.out)?;
    let mut out = Vec::new();
    for s in cfg.select(&o.only)? {
        let (base, prov) = read_baseline(&dir, s)?;
        if seed == prov.master_seed {
            return Err(InputError::flag("--seed", format!("{seed} is the baseline's master seed: the check must draw other random streams")).into());
        }
        if !o.run.quiet {
            eprintln!("regress: {} (baseline {} rows, commit {}, seed {}; check seed {seed})", s.name, prov.rows, prov.commit, prov.master_seed);
        }
        let now = run_design(&o.root, &cfg, s, seed, &o.overrides, &o.run)?;
        let report = compare(&cfg, s, &base, &now, &prov, seed, &o.overrides);
        write_report(&o.out, &report)?;
        out.push(report);
    }
    Ok(out)
}

/// Writes `<out>/<study>.md` and `<out>/<study>.json`.
pub fn write_report(out: &Path, r: &StudyReport) -> Result<()> {
    write_bytes_atomically(&out.join(format!("{}.md", r.study)), r.markdown().as_bytes())?;
    Ok(write_bytes_atomically(&out.join(format!("{}.json", r.study)), (serde_json::to_string_pretty(r)? + "\n").as_bytes())?)
}

/// The failure of a check that found shifts: one line naming every shifted metric and cell.
pub fn failure(reports: &[StudyReport]) -> Option<Error> {
    let shifted: Vec<String> = reports
        .iter()
        .filter(|r| !r.passed())
        .map(|r| format!("{}: {}", r.study, r.shifted().map(|c| format!("{} [{}]", c.metric, c.cell)).collect::<Vec<_>>().join(", ")))
        .collect();
    (!shifted.is_empty()).then(|| Error::Failed(format!("regress: distributions shifted: {}", shifted.join("; "))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_parse_toml_values() {
        let o: Override = "planner.goal_bias=0.3".parse().unwrap();
        assert_eq!((o.key.as_str(), o.value.as_float()), ("planner.goal_bias", Some(0.3)));
        let o: Override = "smoothing.triple_memory_matrix = false".parse().unwrap();
        assert_eq!(o.value.as_bool(), Some(false));
        let o: Override = "world.profile=blended".parse().unwrap();
        assert_eq!(o.value.as_str(), Some("blended"));
        assert!("planner..x=1".parse::<Override>().is_err());
        assert!("nokey".parse::<Override>().is_err());
    }
}
