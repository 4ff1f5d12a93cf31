//! What the regression check reads and is asked: the configuration (`tests/baselines/regress.toml`,
//! [`Config`]: thresholds and each study's reduced design), the settings a check may change
//! ([`Override`]), the named perturbations of the self-test ([`Perturbations`]) and the
//! options of one `reachgrasp regress` run ([`CheckOptions`]).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::base::fs::read_input;
use crate::base::toml::parse_toml;
use crate::base::{InputError, Result};
use crate::runner::RunOptions;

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

/// The default perturbations file.
pub const PERTURBATIONS: &str = "tests/baselines/perturbations.toml";

/// `tests/baselines/perturbations.toml`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbations {
    /// The study rerun with many seeds for the false-alarm rate.
    pub false_alarm_study: String,
    /// How many seeds (the check's seed + 1, + 2, …).
    pub false_alarm_seeds: u64,
    /// The perturbations.
    pub perturbations: Vec<Perturbation>,
}

/// One deliberate change that the check must catch.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// Name (`--perturb <name>`).
    pub name: String,
    /// What it changes, in words.
    pub description: String,
    /// Studies it is applied to; a shift in any of them catches it.
    pub studies: Vec<String>,
    /// Experiment settings changed, by dotted key.
    pub set: toml::Table,
}

impl Perturbation {
    /// The settings as overrides.
    pub fn overrides(&self) -> Vec<Override> {
        self.set.iter().map(|(k, v)| Override { key: k.clone(), value: v.clone() }).collect()
    }
}

impl Perturbations {
    /// Reads the perturbations file at `path`, checking its studies against `cfg`.
    pub fn load(path: &Path, cfg: &Config) -> Result<Self, InputError> {
        let p: Perturbations = parse_toml(path, &read_input(path, "perturbations file")?)?;
        let known = |s: &str| cfg.studies.iter().any(|c| c.name == s);
        if !known(&p.false_alarm_study) {
            return Err(InputError::new(path, "false_alarm_study", format!("`{}` is not a study of the regression configuration", p.false_alarm_study)));
        }
        for (i, x) in p.perturbations.iter().enumerate() {
            if let Some(s) = x.studies.iter().find(|s| !known(s)) {
                return Err(InputError::new(path, format!("perturbations[{i}].studies"), format!("`{s}` is not a study of the regression configuration")));
            }
            if x.set.is_empty() || x.studies.is_empty() {
                return Err(InputError::new(path, format!("perturbations[{i}]"), "needs `studies` and at least one setting in `set`"));
            }
        }
        Ok(p)
    }

    /// The perturbation called `name`.
    pub fn get(&self, name: &str) -> Result<&Perturbation, InputError> {
        self.perturbations.iter().find(|p| p.name == name).ok_or_else(|| {
            let known: Vec<&str> = self.perturbations.iter().map(|p| p.name.as_str()).collect();
            InputError::flag("--perturb", format!("unknown perturbation `{name}` (known: {})", known.join(", ")))
        })
    }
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
        let all = Perturbations::load(file, &cfg)?;
        let p = all.get(name)?;
        self.overrides.extend(p.overrides());
        if self.only.is_empty() {
            self.only = p.studies.clone();
        }
        Ok(self)
    }
}
