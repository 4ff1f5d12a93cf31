//! `reachgrasp findings` (`make findings`): the thesis's findings
//! (`experiments/thesis/findings.toml`) judged on our results. Each check computes one
//! number (a mean, a share, a ratio, an odds ratio, an all-rows test, a model term's
//! significance, a grasp model's count) and compares it with the thesis's by the rule
//! written beside it; a finding is reproduced when every check passes, partly when some pass
//! or fall in their `partly` range, not reproduced when none does, not run when its results
//! are missing.
//!
//! Checks that read wall-clock columns (planning, smoothing and total time, or a model of
//! one) are *timing* checks: their numbers change from run to run of the same commit and
//! seed, so a point estimate would give verdicts that flip. A timing check of a mean or a
//! ratio is judged by its 95 % bootstrap interval over trials (seeded, so the same rows give
//! the same interval): reproduced when the interval reaches the thesis's band, partly when
//! it reaches the `partly` range. A timing model term is judged by its p-value against
//! [`TIMING_P_BAND`], since such p-values move across 0.05 between runs of the same commit
//! (measured in four runs: the smoother term of Table 15 at 0.002–0.026, home-env's object
//! term at 0.003–0.025, Table 14's smoother term at 0.14–0.97): a claim of significance is
//! reproduced at p < 0.0005, partly up to 0.5, not reproduced above; a claim of no
//! significance is reproduced at p ≥ 0.05, partly down to 0.0005, not reproduced below. (The sweep runs trials in an interleaved order, `runner::execution_order`, so a
//! machine that is busier for a while slows every algorithm alike; in design order the same
//! p-values ranged over 0.004–0.97.)

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::analysis::frame::{fmt_num, Col, Frame};
use crate::base::stats::mean;
use crate::base::{InputError, Layout, Result};

/// The findings file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FindingsFile {
    /// The findings in thesis order.
    pub findings: Vec<Finding>,
}

/// One finding of the thesis.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Finding {
    /// `F1`, ...
    pub id: String,
    /// The claim in words.
    pub claim: String,
    /// Where the thesis makes it.
    pub source: String,
    /// What judges it.
    pub checks: Vec<Check>,
    /// Why it is not (fully) reproduced, with the evidence (the sensitivity table, a thesis
    /// inconsistency, a reconstruction choice); shown under the verdicts when the verdict is
    /// not `reproduced`.
    #[serde(default)]
    pub why: Option<String>,
}

/// What a check computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// Mean of a column over matching rows.
    Mean,
    /// Share of matching rows whose column equals a value.
    Share,
    /// Mean over the numerator rows / mean over the denominator rows.
    Ratio,
    /// Odds of the numerator rows' mean / odds of the denominator rows' mean.
    OddsRatio,
    /// 1 when every matching row's column equals the value.
    All,
    /// 1 when a model term is significant at 5 %.
    Term,
    /// A grasp model's count.
    Model,
    /// A fitted model's coefficient, or the sum of several (`terms`), optionally transformed
    /// (`exp`: a ratio; `logistic`: a probability), with its 95 % interval where it is one
    /// term.
    Coef,
    /// The ratio of two estimated marginal means of a model (numerator / denominator cells;
    /// several cells on a side are summed), with a delta-method interval.
    EmmRatio,
    /// Whether a ratio (as `ratio`) grows along the levels of `by`: the share of bootstrap
    /// resamples of the trials in which it increases from each level to the next.
    RatioTrend,
}

/// One check and its rule.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Check {
    /// What it measures, in words.
    pub label: String,
    /// What it computes.
    pub kind: Kind,
    /// The study whose results it reads (all kinds but `model`).
    pub study: Option<String>,
    /// The column.
    pub column: Option<String>,
    /// Row filter: column = value (or any of a list of values).
    #[serde(rename = "where", default)]
    pub filter: BTreeMap<String, toml::Value>,
    /// Ratio numerator rows.
    #[serde(default)]
    pub numerator: BTreeMap<String, toml::Value>,
    /// Ratio denominator rows.
    #[serde(default)]
    pub denominator: BTreeMap<String, toml::Value>,
    /// The value of `share` and `all`.
    pub equals: Option<toml::Value>,
    /// Model table id (`term`).
    pub table: Option<String>,
    /// Model stage (`term`): full, step, final or anova.
    pub stage: Option<String>,
    /// Term or ANOVA source (`term`).
    pub term: Option<String>,
    /// Grasp model object (`model`).
    pub object: Option<String>,
    /// Grasp model field (`model`): map_size, map_successes, regions, wgrs, components.
    pub field: Option<String>,
    /// The thesis's value.
    pub thesis: Option<f64>,
    /// Pass when |ours − thesis| ≤ this.
    pub tolerance: Option<f64>,
    /// Pass when |ours − thesis| ≤ this · |thesis|.
    pub rel_tolerance: Option<f64>,
    /// Pass when ours ≥ this.
    pub at_least: Option<f64>,
    /// Pass when ours ≤ this.
    pub at_most: Option<f64>,
    /// Pass when ours lies in [lo, hi] (an interval the thesis gives, e.g. its 95 % CI).
    pub within: Option<[f64; 2]>,
    /// Pass when |ln ours − ln thesis| ≤ this (the thesis's own standard error on a log
    /// scale: odds ratios).
    pub log_tolerance: Option<f64>,
    /// Otherwise partly when ours lies in [lo, hi].
    pub partly: Option<[f64; 2]>,
    /// `coef`: the model's terms whose coefficients are summed.
    #[serde(default)]
    pub terms: Vec<String>,
    /// `coef`: `exp` or `logistic` (default: the coefficient itself).
    pub transform: Option<String>,
    /// `ratio_trend`: the column whose levels the ratio should grow along.
    pub by: Option<String>,
    /// Shown beside the finding's other checks, not counted in its verdict (context, such as
    /// CD calls beside a planning time).
    #[serde(default = "yes")]
    pub judged: bool,
    /// Where the thesis says it (its text line or table), for the record.
    pub cites: Option<String>,
    /// Whether it reads wall-clock times (default: detected from the column, or from the
    /// model's response in the study's analysis spec).
    pub timing: Option<bool>,
    /// The reconstruction choice that was calibrated on this check's thesis number (the
    /// title of its docs/RECONSTRUCTION.md row): agreement then follows from the choice, so
    /// the check's verdict is `calibrated`, shown with what the band says, never `reproduced`.
    pub calibrated_by: Option<String>,
}

fn yes() -> bool {
    true
}

/// A check's or a finding's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// As the thesis says.
    Reproduced,
    /// The same direction, another size (or some checks only).
    Partly,
    /// Not as the thesis says.
    NotReproduced,
    /// No results to judge.
    NotRun,
    /// Shown for context, not judged (`judged = false`).
    Context,
    /// Its thesis number is one a reconstruction choice was calibrated to (`calibrated_by`):
    /// agreement by construction, so its own class, never counted as reproduced.
    Calibrated,
}

impl Verdict {
    /// The word in reports.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Partly => "partly",
            Verdict::NotReproduced => "not reproduced",
            Verdict::NotRun => "not run",
            Verdict::Context => "context",
            Verdict::Calibrated => "calibrated",
        }
    }
}

/// One judged check.
#[derive(Debug, Clone)]
pub struct Judged {
    /// The check's label.
    pub label: String,
    /// Our value (None: not run): the statistic, or for a `term` check its p-value.
    pub ours: Option<f64>,
    /// Our value as the reports print it, with what it is (`p = 0.003: significant`, an
    /// interval).
    pub shown: String,
    /// The 95 % bootstrap interval a timing check is judged by.
    pub interval: Option<(f64, f64)>,
    /// Whether it reads wall-clock times.
    pub timing: bool,
    /// The rule in words.
    pub rule: String,
    /// Its verdict.
    pub verdict: Verdict,
    /// Why it was not run, when it was not.
    pub note: Option<String>,
}

/// One judged finding.
#[derive(Debug, Clone)]
pub struct JudgedFinding {
    /// The finding.
    pub finding: Finding,
    /// Its checks.
    pub checks: Vec<Judged>,
    /// Its verdict.
    pub verdict: Verdict,
}

impl JudgedFinding {
    /// Whether any of its checks reads wall-clock times.
    pub fn timing(&self) -> bool {
        self.checks.iter().any(|c| c.timing)
    }

    /// Its id as reports print it: `F2 (timing)` for a finding with timing checks.
    pub fn display_id(&self) -> String {
        if self.timing() {
            format!("{} (timing)", self.finding.id)
        } else {
            self.finding.id.clone()
        }
    }
}

/// What a timing check's verdict rests on, for the note under the findings.
pub const TIMING_NOTE: &str = "(timing): the finding reads wall-clock times, which differ from run to run of the same commit and seed. Its means and ratios are judged by their 95 % bootstrap interval over trials (reproduced when the interval reaches the thesis's band, partly when it reaches the partly range), its model terms by the p-value: a claim of significance needs p < 0.0005 (partly up to 0.5), a claim of none holds at p >= 0.05 (partly down to 0.0005). Trials run in an interleaved order, so a machine busier for a while slows every algorithm alike.";

/// Resamples in a timing check's bootstrap.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// Reads and checks a findings file: every check has the fields its kind needs and a rule.
pub fn read_findings(path: &Path) -> Result<FindingsFile> {
    let text = std::fs::read_to_string(path).map_err(|e| InputError::new(path, "file", e.to_string()))?;
    let f: FindingsFile = crate::base::parse_toml(path, &text)?;
    for (i, fd) in f.findings.iter().enumerate() {
        for (j, c) in fd.checks.iter().enumerate() {
            let at = |field: &str| format!("findings[{i}].checks[{j}].{field}");
            let need = |ok: bool, field: &str| if ok { Ok(()) } else { Err(InputError::new(path, at(field), format!("a `{:?}` check needs it", c.kind))) };
            match c.kind {
                Kind::Model => {
                    need(c.object.is_some(), "object")?;
                    need(c.field.as_deref().is_some_and(|f| ["map_size", "map_successes", "regions", "wgrs", "components"].contains(&f)), "field")?;
                }
                Kind::Term => {
                    need(c.study.is_some(), "study")?;
                    need(c.table.is_some(), "table")?;
                    need(c.term.is_some(), "term")?;
                }
                Kind::Ratio | Kind::OddsRatio => {
                    need(c.study.is_some() && c.column.is_some(), "column")?;
                    need(!c.numerator.is_empty() && !c.denominator.is_empty(), "numerator")?;
                }
                Kind::Share | Kind::All => {
                    need(c.study.is_some() && c.column.is_some(), "column")?;
                    need(c.equals.is_some(), "equals")?;
                }
                Kind::Mean => need(c.study.is_some() && c.column.is_some(), "column")?,
                Kind::Coef => {
                    need(c.study.is_some() && c.table.is_some(), "table")?;
                    need(!c.terms.is_empty(), "terms")?;
                    need(c.transform.as_deref().is_none_or(|t| ["exp", "logistic"].contains(&t)), "transform")?;
                }
                Kind::EmmRatio => {
                    need(c.study.is_some() && c.table.is_some(), "table")?;
                    need(!c.numerator.is_empty() && !c.denominator.is_empty(), "numerator")?;
                }
                Kind::RatioTrend => {
                    need(c.study.is_some() && c.column.is_some(), "column")?;
                    need(!c.numerator.is_empty() && !c.denominator.is_empty(), "numerator")?;
                    need(c.by.is_some(), "by")?;
                }
            }
            let rules =
                [c.tolerance.is_some() || c.rel_tolerance.is_some(), c.at_least.is_some(), c.at_most.is_some(), c.within.is_some(), c.log_tolerance.is_some()];
            if c.judged {
                need(rules.iter().filter(|r| **r).count() == 1, "tolerance")?;
                need(c.at_least.is_some() || c.at_most.is_some() || c.within.is_some() || c.thesis.is_some(), "thesis")?;
            }
            need(c.log_tolerance.is_none() || c.thesis.is_some_and(|t| t > 0.0), "thesis")?;
        }
    }
    Ok(f)
}

/// A TOML value as the label a frame cell has (booleans as 1/0, numbers as `fmt_num`).
fn label_of(v: &toml::Value) -> Vec<String> {
    match v {
        toml::Value::String(s) => vec![s.clone()],
        toml::Value::Integer(i) => vec![i.to_string()],
        toml::Value::Float(x) => vec![fmt_num(*x)],
        toml::Value::Boolean(b) => vec![(*b as u8).to_string()],
        toml::Value::Array(a) => a.iter().flat_map(label_of).collect(),
        other => vec![other.to_string()],
    }
}

/// Rows of `f` matching `filter` (as [`rows`]).
fn rows_matching(f: &Frame, filter: &BTreeMap<String, toml::Value>) -> std::result::Result<Vec<usize>, String> {
    rows(f, filter)
}

/// The model record of `table` at `stage` in models.json.
fn model_record<'a>(models: &'a serde_json::Value, table: &str, stage: &str) -> std::result::Result<&'a serde_json::Value, String> {
    let m = models
        .as_array()
        .and_then(|ms| ms.iter().rev().find(|m| m["table"].as_str() == Some(table) && m["stage"].as_str() == Some(stage)))
        .ok_or_else(|| format!("no model {table} at stage {stage}"))?;
    if let Some(e) = m["error"].as_str() {
        return Err(format!("model {table} was not fitted: {e}"));
    }
    Ok(m)
}

/// Rows of `f` matching every `column = value` of `filter`; an unknown column is a note.
fn rows(f: &Frame, filter: &BTreeMap<String, toml::Value>) -> std::result::Result<Vec<usize>, String> {
    let mut keep: Vec<usize> = (0..f.len()).collect();
    for (name, v) in filter {
        let col = f.col(name).map_err(|_| format!("no column `{name}`"))?;
        let want = label_of(v);
        keep.retain(|&i| col.label(i).is_some_and(|l| want.contains(&l)));
    }
    Ok(keep)
}

fn values(f: &Frame, column: &str, idx: &[usize]) -> std::result::Result<Vec<f64>, String> {
    let v = f.num(column).map_err(|_| format!("no numeric column `{column}`"))?;
    let xs: Vec<f64> = idx.iter().filter_map(|&i| v[i]).collect();
    if xs.is_empty() {
        return Err("no matching rows".into());
    }
    Ok(xs)
}

/// The 95 % percentile bootstrap interval of `stat` (a function of the samples' means) over
/// resamples of each sample (drawn independently, with replacement, each its own size),
/// seeded by `seed`.
pub fn bootstrap_interval(samples: &[&[f64]], seed: u64, stat: impl Fn(&[f64]) -> f64) -> (f64, f64) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut stats: Vec<f64> = Vec::with_capacity(BOOTSTRAP_RESAMPLES);
    let mut means = vec![0.0; samples.len()];
    for _ in 0..BOOTSTRAP_RESAMPLES {
        for (m, xs) in means.iter_mut().zip(samples) {
            let n = xs.len();
            *m = (0..n).map(|_| xs[rng.random_range(0..n)]).sum::<f64>() / n as f64;
        }
        let v = stat(&means);
        if v.is_finite() {
            stats.push(v);
        }
    }
    if stats.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    stats.sort_by(f64::total_cmp);
    let at = |q: f64| stats[((q * (stats.len() - 1) as f64).round() as usize).min(stats.len() - 1)];
    (at(0.025), at(0.975))
}

/// The share of bootstrap resamples (as [`bootstrap_interval`]) in which `holds` is true of
/// the samples' means.
pub fn bootstrap_share(samples: &[&[f64]], seed: u64, holds: impl Fn(&[f64]) -> bool) -> f64 {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut means = vec![0.0; samples.len()];
    let mut yes = 0usize;
    for _ in 0..BOOTSTRAP_RESAMPLES {
        for (m, xs) in means.iter_mut().zip(samples) {
            let n = xs.len();
            *m = (0..n).map(|_| xs[rng.random_range(0..n)]).sum::<f64>() / n as f64;
        }
        yes += holds(&means) as usize;
    }
    yes as f64 / BOOTSTRAP_RESAMPLES as f64
}

/// One computed check: the statistic, its bootstrap interval (timing checks), a term's
/// p-value.
#[derive(Debug, Clone, PartialEq)]
struct Computed {
    value: f64,
    interval: Option<(f64, f64)>,
    p_value: Option<f64>,
}

impl Computed {
    fn of(value: f64) -> Self {
        Self { value, interval: None, p_value: None }
    }
}

/// The check's value from the means of its row groups (a mean, a ratio, an odds ratio).
fn from_means(kind: Kind, m: &[f64]) -> f64 {
    match kind {
        Kind::Ratio => m[0] / m[1],
        Kind::OddsRatio => (m[0] / (1.0 - m[0])) / (m[1] / (1.0 - m[1])),
        _ => m[0],
    }
}

/// Results a judge reads, loaded once per study.
struct Sources<'a> {
    layout: &'a Layout,
    frames: BTreeMap<String, std::result::Result<Frame, String>>,
    models: BTreeMap<String, std::result::Result<serde_json::Value, String>>,
}

impl Sources<'_> {
    /// The response of model `table` in the study's analysis spec (`planning_time_s` of
    /// `planning_time_s ~ algorithm * object`), if the spec says.
    fn model_response(&self, study: &str, table: &str) -> Option<String> {
        let text = std::fs::read_to_string(self.layout.analysis_spec(study)).ok()?;
        let spec: toml::Value = toml::from_str(&text).ok()?;
        let m = spec.get("models")?.as_array()?.iter().find(|m| m.get("table").and_then(|t| t.as_str()) == Some(table))?;
        let formula = m.get("formula")?.as_str()?;
        Some(formula.split('~').next()?.trim().to_string())
    }

    /// Whether `c` reads wall-clock times: its `timing` flag, else its column or its
    /// model's response is one of the timing columns.
    fn is_timing(&self, c: &Check) -> bool {
        let timing = |col: &str| crate::store::compare::TIMING_COLUMNS.contains(&col);
        c.timing.unwrap_or_else(|| match c.kind {
            Kind::Term | Kind::Coef | Kind::EmmRatio => match (c.study.as_deref(), c.table.as_deref()) {
                (Some(st), Some(t)) => self.model_response(st, t).is_some_and(|r| timing(&r)),
                _ => false,
            },
            _ => c.column.as_deref().is_some_and(timing),
        })
    }

    fn frame(&mut self, study: &str) -> std::result::Result<&Frame, String> {
        let path = self.layout.study_runs(study);
        self.frames
            .entry(study.to_string())
            .or_insert_with(|| if path.exists() { Frame::read(&path, None).map_err(|e| e.to_string()) } else { Err(format!("{} missing", path.display())) })
            .as_ref()
            .map_err(Clone::clone)
    }

    fn models(&mut self, study: &str) -> std::result::Result<&serde_json::Value, String> {
        let path: PathBuf = self.layout.study_results(study).join("tables/models.json");
        self.models
            .entry(study.to_string())
            .or_insert_with(|| {
                std::fs::read_to_string(&path)
                    .map_err(|_| format!("{} missing", path.display()))
                    .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()))
            })
            .as_ref()
            .map_err(Clone::clone)
    }
}

/// The p-value of `term` in model `table` at `stage`: a test of the term (ANOVA source or
/// likelihood-ratio term test) or, failing that, the coefficient's.
fn term_p(models: &serde_json::Value, table: &str, stage: &str, term: &str) -> std::result::Result<f64, String> {
    let m = models
        .as_array()
        .and_then(|ms| ms.iter().rev().find(|m| m["table"].as_str() == Some(table) && m["stage"].as_str() == Some(stage)))
        .ok_or_else(|| format!("no model {table} at stage {stage}"))?;
    if let Some(e) = m["error"].as_str() {
        return Err(format!("model {table} was not fitted: {e}"));
    }
    let find = |list: &serde_json::Value, key: &str| {
        list.as_array().and_then(|a| a.iter().find(|r| r[key].as_str() == Some(term))).and_then(|r| r["p_value"].as_f64())
    };
    find(&m["anova"], "source")
        .or_else(|| find(&m["report"]["term_tests"], "term"))
        .or_else(|| find(&m["report"]["coefficients"], "term"))
        .ok_or_else(|| format!("no term `{term}` in model {table}"))
}

fn compute(c: &Check, src: &mut Sources, timing: bool) -> std::result::Result<Computed, String> {
    let study = c.study.as_deref().unwrap_or("");
    let column = c.column.as_deref().unwrap_or("");
    let seed = crate::base::seed::fnv1a(c.label.as_bytes());
    match c.kind {
        Kind::Mean | Kind::Ratio | Kind::OddsRatio => {
            let f = src.frame(study)?;
            // With `equals`, the values are 1 where the column has that value, else 0 (a share).
            let vals = |idx: &[usize]| -> std::result::Result<Vec<f64>, String> {
                match &c.equals {
                    Some(eq) => {
                        let col: &Col = f.col(column).map_err(|_| format!("no column `{column}`"))?;
                        let want = label_of(eq);
                        if idx.is_empty() {
                            return Err("no matching rows".into());
                        }
                        Ok(idx.iter().map(|&i| col.label(i).is_some_and(|l| want.contains(&l)) as u8 as f64).collect())
                    }
                    None => values(f, column, idx),
                }
            };
            let groups: Vec<Vec<f64>> =
                if c.kind == Kind::Mean { vec![vals(&rows(f, &c.filter)?)?] } else { vec![vals(&rows(f, &c.numerator)?)?, vals(&rows(f, &c.denominator)?)?] };
            let value = from_means(c.kind, &groups.iter().map(|g| mean(g)).collect::<Vec<_>>());
            let interval = timing.then(|| {
                let refs: Vec<&[f64]> = groups.iter().map(Vec::as_slice).collect();
                bootstrap_interval(&refs, seed, |m| from_means(c.kind, m))
            });
            Ok(Computed { value, interval, p_value: None })
        }
        Kind::Share | Kind::All => {
            let f = src.frame(study)?;
            let idx = rows(f, &c.filter)?;
            if idx.is_empty() {
                return Err("no matching rows".into());
            }
            let col: &Col = f.col(column).map_err(|_| format!("no column `{column}`"))?;
            let want = label_of(c.equals.as_ref().ok_or("no value")?);
            let hits = idx.iter().filter(|&&i| col.label(i).is_some_and(|l| want.contains(&l))).count();
            Ok(Computed::of(if c.kind == Kind::Share { hits as f64 / idx.len() as f64 } else { (hits == idx.len()) as u8 as f64 }))
        }
        Kind::Term => {
            let p = term_p(src.models(study)?, c.table.as_deref().unwrap_or(""), c.stage.as_deref().unwrap_or("final"), c.term.as_deref().unwrap_or(""))?;
            Ok(Computed { value: (p < 0.05) as u8 as f64, interval: None, p_value: Some(p) })
        }
        Kind::Coef => {
            let m = model_record(src.models(study)?, c.table.as_deref().unwrap_or(""), c.stage.as_deref().unwrap_or("final"))?;
            let coefs = m["report"]["coefficients"].as_array().ok_or("the model has no coefficients")?;
            let find = |t: &str| {
                coefs.iter().find(|x| x["term"].as_str() == Some(t)).ok_or_else(|| format!("no term `{t}` in model {}", c.table.as_deref().unwrap_or("")))
            };
            let mut sum = 0.0;
            for t in &c.terms {
                sum += find(t)?["estimate"].as_f64().ok_or("no estimate")?;
            }
            let interval = if c.terms.len() == 1 {
                let x = find(&c.terms[0])?;
                x["ci_low"].as_f64().zip(x["ci_high"].as_f64())
            } else {
                None
            };
            let f = |v: f64| match c.transform.as_deref() {
                Some("exp") => v.exp(),
                Some("logistic") => 1.0 / (1.0 + (-v).exp()),
                _ => v,
            };
            Ok(Computed { value: f(sum), interval: interval.map(|(a, b)| (f(a), f(b))), p_value: None })
        }
        Kind::EmmRatio => {
            let m = model_record(src.models(study)?, c.table.as_deref().unwrap_or(""), c.stage.as_deref().unwrap_or("anova"))?;
            let emm = m["emm"].as_array().ok_or("the model has no marginal means")?;
            let side = |want: &BTreeMap<String, toml::Value>| -> std::result::Result<(f64, f64), String> {
                let cells: Vec<&serde_json::Value> = emm
                    .iter()
                    .filter(|e| {
                        let cell: BTreeMap<String, String> = e["cell"]
                            .as_array()
                            .into_iter()
                            .flatten()
                            .filter_map(|kv| Some((kv[0].as_str()?.to_string(), kv[1].as_str()?.to_string())))
                            .collect();
                        want.iter().all(|(k, v)| cell.get(k).is_some_and(|x| label_of(v).contains(x)))
                    })
                    .collect();
                if cells.is_empty() {
                    return Err("no matching marginal means".into());
                }
                let mean: f64 = cells.iter().filter_map(|e| e["mean"].as_f64()).sum();
                let var: f64 = cells.iter().filter_map(|e| e["std_error"].as_f64()).map(|s| s * s).sum();
                Ok((mean, var.sqrt()))
            };
            let ((a, sa), (b, sb)) = (side(&c.numerator)?, side(&c.denominator)?);
            let r = a / b;
            // Delta method, the two sides taken as independent.
            let se = r * ((sa / a).powi(2) + (sb / b).powi(2)).sqrt();
            Ok(Computed { value: r, interval: Some((r - 1.96 * se, r + 1.96 * se)), p_value: None })
        }
        Kind::RatioTrend => {
            let f = src.frame(study)?;
            let by = c.by.as_deref().unwrap_or("");
            let col = f.col(by).map_err(|_| format!("no column `{by}`"))?;
            let mut levels: Vec<String> = (0..f.len()).filter_map(|i| col.label(i)).collect::<std::collections::BTreeSet<_>>().into_iter().collect();
            levels.sort_by(|a, b| match (a.parse::<f64>(), b.parse::<f64>()) {
                (Ok(x), Ok(y)) => x.total_cmp(&y),
                _ => a.cmp(b),
            });
            let mut groups: Vec<Vec<f64>> = Vec::new();
            for l in &levels {
                for side in [&c.numerator, &c.denominator] {
                    let mut w = side.clone();
                    w.insert(by.to_string(), toml::Value::String(l.clone()));
                    groups.push(values(f, column, &rows_matching(f, &w)?)?);
                }
            }
            let increasing = |m: &[f64]| {
                let r: Vec<f64> = m.chunks(2).map(|p| p[0] / p[1]).collect();
                r.windows(2).all(|w| w[1] > w[0])
            };
            let refs: Vec<&[f64]> = groups.iter().map(Vec::as_slice).collect();
            let share = bootstrap_share(&refs, seed, increasing);
            Ok(Computed::of(share))
        }
        Kind::Model => {
            let object = c.object.as_deref().unwrap_or("");
            let path = src.layout.grasp_model(object);
            let m: crate::grasp::model::GraspModel =
                std::fs::read_to_string(&path).ok().and_then(|t| serde_json::from_str(&t).ok()).ok_or_else(|| format!("{} missing", path.display()))?;
            Ok(Computed::of(match c.field.as_deref() {
                Some("map_size") => m.map_size as f64,
                Some("map_successes") => m.map_successes as f64,
                Some("regions") => m.regions.len() as f64,
                Some("wgrs") => m.wgrs.len() as f64,
                _ => {
                    // A mixture whose BIC minimum lies at the largest K offered has no estimate.
                    if let Some(r) = m.regions.iter().find(|r| r.components_estimate().is_none()) {
                        return Err(format!("no estimate: BIC still falling at the largest K offered ({} components kept)", r.gmm.weights.len()));
                    }
                    m.regions.iter().map(|r| r.gmm.weights.len()).sum::<usize>() as f64
                }
            }))
        }
    }
}

/// The rule of `c` in words.
pub fn rule_text(c: &Check) -> String {
    let t = c.thesis.map(fmt_value).unwrap_or_default();
    let mut s = match (c.tolerance, c.rel_tolerance, c.at_least, c.at_most) {
        (Some(tol), _, _, _) => format!("thesis {t} ± {}", fmt_value(tol)),
        (_, Some(r), _, _) => format!("thesis {t} ± {:.0} %", r * 100.0),
        (_, _, Some(lo), _) => format!("≥ {}", fmt_value(lo)),
        (_, _, _, Some(hi)) => format!("≤ {}", fmt_value(hi)),
        _ => match (c.within, c.log_tolerance) {
            (Some([lo, hi]), _) if c.thesis.is_some() => format!("thesis {t}, within [{}, {}]", fmt_value(lo), fmt_value(hi)),
            (Some([lo, hi]), _) => format!("within [{}, {}]", fmt_value(lo), fmt_value(hi)),
            (_, Some(l)) => format!("thesis {t}, ln ± {}", fmt_value(l)),
            _ if !c.judged => "context (not judged)".to_string(),
            _ => String::new(),
        },
    };
    if let Some([lo, hi]) = c.partly {
        s += &format!("; partly in [{}, {}]", fmt_value(lo), if hi >= 1e9 { "∞".into() } else { fmt_value(hi) });
    }
    s
}

fn fmt_value(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e9 {
        format!("{}", x as i64)
    } else if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.3}")
    }
}

/// The verdict of value `v` under `c`'s rule.
pub fn judge_value(c: &Check, v: f64) -> Verdict {
    let ((lo, hi), _) = bands(c);
    let pass = v >= lo && v <= hi;
    if pass {
        Verdict::Reproduced
    } else if c.partly.is_some_and(|[lo, hi]| v >= lo && v <= hi) {
        Verdict::Partly
    } else {
        Verdict::NotReproduced
    }
}

/// The band of values that pass `c`'s rule, and its `partly` range.
fn bands(c: &Check) -> ((f64, f64), Option<(f64, f64)>) {
    let pass = match (c.tolerance, c.rel_tolerance, c.at_least, c.at_most, c.thesis) {
        (Some(tol), _, _, _, Some(t)) => (t - tol - 1e-12, t + tol + 1e-12),
        (_, Some(r), _, _, Some(t)) => (t - r * t.abs() - 1e-12, t + r * t.abs() + 1e-12),
        (_, _, Some(lo), _, _) => (lo, f64::INFINITY),
        (_, _, _, Some(hi), _) => (f64::NEG_INFINITY, hi),
        _ => match (c.within, c.log_tolerance, c.thesis) {
            (Some([lo, hi]), _, _) => (lo - 1e-12, hi + 1e-12),
            (_, Some(l), Some(t)) => (t * (-l).exp(), t * l.exp()),
            _ => (f64::NAN, f64::NAN),
        },
    };
    (pass, c.partly.map(|[lo, hi]| (lo, hi)))
}

/// The verdict of a timing check with interval `[lo, hi]`: reproduced when the interval
/// reaches the pass band, partly when it reaches the partly range.
pub fn judge_interval(c: &Check, lo: f64, hi: f64) -> Verdict {
    let meets = |(a, b): (f64, f64)| lo <= b && hi >= a;
    let (pass, partly) = bands(c);
    if meets(pass) {
        Verdict::Reproduced
    } else if partly.is_some_and(meets) {
        Verdict::Partly
    } else {
        Verdict::NotReproduced
    }
}

/// The p-values a timing model term is judged by: below the first, strong evidence of an
/// effect; above the second, none (a hundredth of 0.05 and ten times it).
pub const TIMING_P_BAND: (f64, f64) = (0.0005, 0.5);

/// The verdict of a timing term check with p-value `p`. A claim of significance is
/// reproduced on strong evidence (p < 0.0005), partly up to p = 0.5, not reproduced above; a
/// claim of no significance is reproduced without evidence of an effect at 5 %, partly down
/// to p = 0.0005, not reproduced on strong evidence. A run of the same commit can then move
/// such a p-value by a factor of ten without changing the verdict, unless it crosses a line
/// that far from the usual 0.05.
pub fn judge_timing_term(c: &Check, p: f64) -> Verdict {
    let (strong, none) = TIMING_P_BAND;
    match c.thesis {
        Some(t) if t >= 0.5 => {
            if p < strong {
                Verdict::Reproduced
            } else if p <= none {
                Verdict::Partly
            } else {
                Verdict::NotReproduced
            }
        }
        Some(_) => {
            if p < strong {
                Verdict::NotReproduced
            } else if p < 0.05 {
                Verdict::Partly
            } else {
                Verdict::Reproduced
            }
        }
        None => judge_value(c, (p < 0.05) as u8 as f64),
    }
}

/// How a judged value reads: `p = 0.003: significant`, `7.30 [5.12, 9.81]`, `0.855`.
fn shown(c: &Computed) -> String {
    match (c.p_value, c.interval) {
        (Some(p), _) => format!("p = {}: {}", fmt_p(p), if p < 0.05 { "significant" } else { "not significant" }),
        (None, Some((lo, hi))) => format!("{} [{}, {}]", fmt_value(c.value), fmt_value(lo), fmt_value(hi)),
        _ => fmt_value(c.value),
    }
}

fn fmt_p(p: f64) -> String {
    if p < 0.001 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

/// A finding's verdict from its checks': calibrated checks are left out, as context is; a
/// finding whose judged checks are all calibrated is itself `calibrated`.
pub fn combine(v: &[Verdict]) -> Verdict {
    let judged: Vec<Verdict> = v.iter().copied().filter(|v| !matches!(v, Verdict::NotRun | Verdict::Context | Verdict::Calibrated)).collect();
    if judged.is_empty() && v.contains(&Verdict::Calibrated) {
        Verdict::Calibrated
    } else if judged.is_empty() {
        Verdict::NotRun
    } else if judged.iter().all(|v| *v == Verdict::Reproduced) {
        Verdict::Reproduced
    } else if judged.iter().all(|v| *v == Verdict::NotReproduced) {
        Verdict::NotReproduced
    } else {
        Verdict::Partly
    }
}

/// Judges every finding of `file` on the results under `layout`.
pub fn judge(layout: &Layout, file: &FindingsFile) -> Vec<JudgedFinding> {
    let mut src = Sources { layout, frames: BTreeMap::new(), models: BTreeMap::new() };
    file.findings
        .iter()
        .map(|fd| {
            let checks: Vec<Judged> = fd.checks.iter().map(|c| judge_check(c, &mut src)).collect();
            let verdict = combine(&checks.iter().map(|c| c.verdict).collect::<Vec<_>>());
            JudgedFinding { finding: fd.clone(), checks, verdict }
        })
        .collect()
}

fn judge_check(c: &Check, src: &mut Sources) -> Judged {
    let timing = src.is_timing(c);
    let base =
        Judged { label: c.label.clone(), ours: None, shown: String::new(), interval: None, timing, rule: rule_text(c), verdict: Verdict::NotRun, note: None };
    let not_run = |note: String| Judged { shown: format!("— ({note})"), note: Some(note), ..base.clone() };
    match compute(c, src, timing) {
        Ok(v) if v.value.is_finite() => {
            let verdict = match (c.judged, timing, v.p_value, v.interval) {
                (false, ..) => Verdict::Context,
                (_, true, Some(p), _) => judge_timing_term(c, p),
                (_, true, None, Some((lo, hi))) if lo.is_finite() && hi.is_finite() => judge_interval(c, lo, hi),
                _ => judge_value(c, v.value),
            };
            match (&c.calibrated_by, verdict) {
                (Some(choice), Verdict::Reproduced | Verdict::Partly | Verdict::NotReproduced) => Judged {
                    ours: Some(v.p_value.unwrap_or(v.value)),
                    shown: format!("{} (band: {})", shown(&v), verdict.name()),
                    interval: v.interval,
                    verdict: Verdict::Calibrated,
                    note: Some(format!("calibrated: the reconstruction's \"{choice}\" was chosen on this number")),
                    ..base.clone()
                },
                _ => Judged { ours: Some(v.p_value.unwrap_or(v.value)), shown: shown(&v), interval: v.interval, verdict, ..base.clone() },
            }
        }
        Ok(v) => not_run(format!("not a number ({})", v.value)),
        Err(why) => not_run(why),
    }
}

/// `reachgrasp findings`: judges the findings file at `file` (default:
/// `experiments/thesis/findings.toml` of the tree) on the results under `layout`, writes the
/// Markdown to `out` (default: `results/report/findings.md`) atomically and returns it.
pub fn write_judged(layout: &Layout, file: Option<&Path>, out: Option<&Path>) -> Result<String> {
    let file = file.map_or_else(|| layout.experiments().join("thesis/findings.toml"), Path::to_path_buf);
    let text = render(&judge(layout, &read_findings(&file)?));
    let out = out.map_or_else(|| layout.results().join("report/findings.md"), Path::to_path_buf);
    crate::base::write_bytes_atomically(&out, text.as_bytes())?;
    Ok(text)
}

/// The explanation of every finding judged other than reproduced that has one: (id, why).
pub fn whys(judged: &[JudgedFinding]) -> Vec<(String, String)> {
    judged
        .iter()
        .filter(|j| !matches!(j.verdict, Verdict::Reproduced))
        .filter_map(|j| j.finding.why.as_ref().map(|w| (j.finding.id.clone(), w.clone())))
        .collect()
}

/// The findings as Markdown: a summary table, then every check (cells escaped by the one
/// table renderer, so `IKBiRRT|Bounded` stays one cell).
pub fn render(judged: &[JudgedFinding]) -> String {
    use crate::analysis::tables::Table;
    let table = |header: &[&str], rows: Vec<Vec<String>>| {
        Table { name: String::new(), title: String::new(), header: header.iter().map(|h| h.to_string()).collect(), rows, notes: Vec::new() }.markdown_table()
    };
    let summary: Vec<Vec<String>> = judged
        .iter()
        .map(|j| {
            let passed = j.checks.iter().filter(|c| c.verdict == Verdict::Reproduced).count();
            vec![
                j.display_id(),
                format!("{} ({})", j.finding.claim, j.finding.source),
                format!("**{}**", j.verdict.name()),
                format!("{passed}/{}", j.checks.iter().filter(|c| !matches!(c.verdict, Verdict::Context | Verdict::Calibrated)).count()),
            ]
        })
        .collect();
    let mut s = table(&["finding", "claim (thesis)", "verdict", "checks passed"], summary);
    let count = |v: Verdict| judged.iter().filter(|j| j.verdict == v).count();
    s += &format!(
        "\n{} findings: {} reproduced, {} calibrated, {} partly, {} not reproduced, {} not run.\n",
        judged.len(),
        count(Verdict::Reproduced),
        count(Verdict::Calibrated),
        count(Verdict::Partly),
        count(Verdict::NotReproduced),
        count(Verdict::NotRun)
    );
    if judged.iter().any(JudgedFinding::timing) {
        s += &format!("\n{TIMING_NOTE}\n");
    }
    let whys = whys(judged);
    if !whys.is_empty() {
        s += "\nWhy a finding is not (fully) reproduced:\n\n";
        for (id, why) in &whys {
            s += &format!("- **{id}** ({}): {why}\n", judged.iter().find(|j| &j.finding.id == id).map_or("", |j| j.verdict.name()));
        }
    }
    let every: Vec<Vec<String>> = judged
        .iter()
        .flat_map(|j| {
            j.checks.iter().map(move |c| {
                let label = if c.timing { format!("{} (timing)", c.label) } else { c.label.clone() };
                vec![j.finding.id.clone(), label, c.shown.clone(), c.rule.clone(), c.verdict.name().to_string()]
            })
        })
        .collect();
    s += "\n";
    s += &table(&["finding", "check", "ours", "rule", "verdict"], every);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(toml_text: &str) -> Check {
        toml::from_str(toml_text).unwrap()
    }

    #[test]
    fn calibrated_checks_are_their_own_class_and_stay_out_of_the_finding_verdict() {
        use Verdict::*;
        assert_eq!(combine(&[Calibrated, Reproduced]), Reproduced);
        assert_eq!(combine(&[Calibrated, NotReproduced, Reproduced]), Partly);
        assert_eq!(combine(&[Calibrated, Calibrated]), Calibrated);
        assert_eq!(combine(&[Calibrated, Context, NotRun]), Calibrated);
        assert_eq!(combine(&[NotRun, Context]), NotRun);
        assert_eq!(Calibrated.name(), "calibrated");
        let c = check("label = 'x'\nkind = 'mean'\nstudy = 's'\ncolumn = 'c'\nthesis = 0.93\ntolerance = 0.05\ncalibrated_by = 'Iteration limit'");
        assert_eq!(c.calibrated_by.as_deref(), Some("Iteration limit"));
    }

    #[test]
    fn rules_give_reproduced_partly_or_not() {
        let c = check("label = 'x'\nkind = 'mean'\nstudy = 's'\ncolumn = 'c'\nthesis = 0.855\ntolerance = 0.05\npartly = [0.5, 1.0]");
        assert_eq!(judge_value(&c, 0.83), Verdict::Reproduced);
        assert_eq!(judge_value(&c, 0.6), Verdict::Partly);
        assert_eq!(judge_value(&c, 0.287), Verdict::NotReproduced);
        let r = check("label = 'x'\nkind = 'ratio'\nstudy = 's'\ncolumn = 'c'\nthesis = 10.0\nrel_tolerance = 0.5");
        assert_eq!((judge_value(&r, 14.9), judge_value(&r, 15.1)), (Verdict::Reproduced, Verdict::NotReproduced));
        let a = check("label = 'x'\nkind = 'share'\nstudy = 's'\ncolumn = 'c'\nequals = 'w'\nat_most = 0.0");
        assert_eq!((judge_value(&a, 0.0), judge_value(&a, 0.01)), (Verdict::Reproduced, Verdict::NotReproduced));
        assert_eq!(rule_text(&c), "thesis 0.855 ± 0.050; partly in [0.500, 1]");
    }

    #[test]
    fn findings_combine_their_checks() {
        use Verdict::*;
        assert_eq!(combine(&[Reproduced, Reproduced]), Reproduced);
        assert_eq!(combine(&[Reproduced, NotReproduced]), Partly);
        assert_eq!(combine(&[Partly, Partly]), Partly);
        assert_eq!(combine(&[NotReproduced, NotRun]), NotReproduced);
        assert_eq!(combine(&[NotRun, NotRun]), NotRun);
    }

    #[test]
    fn checks_compute_on_rows() {
        // A tree with no results: only the frame given here exists.
        let dir = std::env::temp_dir().join("reachgrasp-findings-no-such-tree");
        let mut f = Frame::new(&dir.join("results/s/runs.parquet"));
        f.insert("algorithm", Col::Str(["a", "a", "b", "b"].iter().map(|s| Some(s.to_string())).collect()));
        f.insert("ok", Col::Num(vec![Some(1.0), Some(1.0), Some(1.0), Some(0.0)]));
        f.insert("level", Col::Num(vec![Some(1.0), Some(2.0), Some(1.0), Some(2.0)]));
        let layout = Layout::new(&dir);
        let mut src = Sources { layout: &layout, frames: BTreeMap::from([("s".to_string(), Ok(f))]), models: BTreeMap::new() };
        let mean = check("label = 'x'\nkind = 'mean'\nstudy = 's'\ncolumn = 'ok'\nwhere = { algorithm = 'b' }\nthesis = 0.5\ntolerance = 0.0");
        assert_eq!(compute(&mean, &mut src, false).map(|c| c.value), Ok(0.5));
        let ratio = check("label = 'x'\nkind = 'ratio'\nstudy = 's'\ncolumn = 'ok'\nnumerator = { algorithm = 'a' }\ndenominator = { algorithm = 'b', level = [1, 2] }\nthesis = 2.0\ntolerance = 0.0");
        assert_eq!(compute(&ratio, &mut src, false).map(|c| c.value), Ok(2.0));
        let all = check("label = 'x'\nkind = 'all'\nstudy = 's'\ncolumn = 'ok'\nwhere = { level = 1 }\nequals = true\nthesis = 1.0\ntolerance = 0.0");
        assert_eq!(compute(&all, &mut src, false).map(|c| c.value), Ok(1.0));
        let share = check("label = 'x'\nkind = 'share'\nstudy = 's'\ncolumn = 'algorithm'\nequals = 'a'\nat_least = 0.5");
        assert_eq!(compute(&share, &mut src, false).map(|c| c.value), Ok(0.5));
        let missing = check("label = 'x'\nkind = 'mean'\nstudy = 'other'\ncolumn = 'ok'\nthesis = 1.0\ntolerance = 0.0");
        assert!(compute(&missing, &mut src, false).unwrap_err().contains("missing"));
        let bad = check("label = 'x'\nkind = 'mean'\nstudy = 's'\ncolumn = 'ok'\nwhere = { nope = 1 }\nthesis = 1.0\ntolerance = 0.0");
        assert_eq!(compute(&bad, &mut src, false), Err("no column `nope`".to_string()));
    }

    /// Planning times of two algorithms whose ratio of means is about 4: `noise` scales a
    /// few trials (a preempted plan) as another run of the same commit would.
    fn timing_frame(dir: &Path, noise: f64) -> Frame {
        let mut f = Frame::new(&dir.join("results/s/runs.parquet"));
        let mut alg = Vec::new();
        let mut t = Vec::new();
        for i in 0..100 {
            let wobble = if i % 17 == 0 { noise } else { 1.0 };
            alg.push(Some("slow".to_string()));
            t.push(Some(4e-4 * (1.0 + 0.5 * ((i * 7 % 11) as f64 / 11.0)) * wobble));
            alg.push(Some("fast".to_string()));
            t.push(Some(1e-4 * (1.0 + 0.5 * ((i * 5 % 13) as f64 / 13.0))));
        }
        f.insert("algorithm", Col::Str(alg));
        f.insert("planning_time_s", Col::Num(t));
        f
    }

    #[test]
    fn timing_checks_are_judged_by_their_bootstrap_interval_so_run_to_run_noise_keeps_the_verdict() {
        let dir = std::env::temp_dir().join("reachgrasp-findings-timing");
        let layout = Layout::new(&dir);
        let c = check("label = 't'\nkind = 'ratio'\nstudy = 's'\ncolumn = 'planning_time_s'\nnumerator = { algorithm = 'slow' }\ndenominator = { algorithm = 'fast' }\nthesis = 6.2\nrel_tolerance = 0.3\npartly = [1.0, 1e9]");
        let judged = |noise: f64| {
            let mut src = Sources { layout: &layout, frames: BTreeMap::from([("s".to_string(), Ok(timing_frame(&dir, noise)))]), models: BTreeMap::new() };
            assert!(src.is_timing(&c), "a planning-time column is timing");
            (compute(&c, &mut src, false).unwrap().value, judge_check(&c, &mut src))
        };
        // Two runs: the same few trials preempted, 2× slower in the first, 8× in the second.
        // The point estimates fall on either side of the band's lower edge (4.34), the
        // intervals both reach it.
        let (quiet, a) = judged(2.0);
        let (noisy, b) = judged(8.0);
        assert!(quiet < 4.34 && noisy > 4.34, "{quiet} {noisy}");
        let c0 = check("label = 't'\nkind = 'ratio'\nstudy = 's'\ncolumn = 'planning_time_s'\nnumerator = { algorithm = 'slow' }\ndenominator = { algorithm = 'fast' }\nthesis = 6.2\nrel_tolerance = 0.3\npartly = [1.0, 1e9]");
        assert_eq!((judge_value(&c0, quiet), judge_value(&c0, noisy)), (Verdict::Partly, Verdict::Reproduced), "point estimates flip");
        assert_eq!((a.verdict, b.verdict), (Verdict::Reproduced, Verdict::Reproduced), "{} / {}", a.shown, b.shown);
        let (lo, hi) = a.interval.unwrap();
        assert!(lo < quiet && quiet < hi && hi >= 4.34, "{lo} {quiet} {hi}");
        assert!(a.shown.contains('[') && a.timing);
        // The same rows, judged again: the same interval to the bit.
        assert_eq!(judged(2.0).1.interval, a.interval);
        // A timing term: borderline p-values are partly, clear ones decide.
        let term = check("label = 'x'\nkind = 'term'\nstudy = 's'\ntable = '2'\nterm = 'algorithm'\nthesis = 0.0\ntolerance = 0.0");
        assert_eq!(judge_timing_term(&term, 0.9), Verdict::Reproduced);
        assert_eq!(judge_timing_term(&term, 0.07), Verdict::Reproduced);
        assert_eq!(judge_timing_term(&term, 0.04), Verdict::Partly);
        assert_eq!(judge_timing_term(&term, 1e-4), Verdict::NotReproduced);
        let sig = check("label = 'x'\nkind = 'term'\nstudy = 's'\ntable = '2'\nterm = 'algorithm'\nthesis = 1.0\ntolerance = 0.0");
        assert_eq!(judge_timing_term(&sig, 1e-5), Verdict::Reproduced);
        assert_eq!(judge_timing_term(&sig, 0.002), Verdict::Partly);
        assert_eq!(judge_timing_term(&sig, 0.3), Verdict::Partly);
        assert_eq!(judge_timing_term(&sig, 0.7), Verdict::NotReproduced);
        assert_eq!(shown(&Computed { value: 1.0, interval: None, p_value: Some(0.003) }), "p = 0.003: significant");
    }

    #[test]
    fn model_coefficients_marginal_means_trends_and_interval_rules() {
        let dir = std::env::temp_dir().join("reachgrasp-findings-kinds");
        let layout = Layout::new(&dir);
        let models = serde_json::json!([
            {"table": "1", "stage": "final", "error": null, "report": {"coefficients": [
                {"term": "(Intercept)", "estimate": -5.0, "ci_low": -6.0, "ci_high": -4.0},
                {"term": "g", "estimate": 7.0, "ci_low": 6.0, "ci_high": 8.0}]}},
            {"table": "9", "stage": "anova", "error": null, "emm": [
                {"cell": [["smoother", "classical"], ["level", "1"]], "mean": 1.04, "std_error": 0.0},
                {"cell": [["smoother", "triple"], ["level", "1"]], "mean": 1.0, "std_error": 0.0}]}
        ]);
        let mut f = Frame::new(&dir.join("results/s/runs.parquet"));
        let (mut alg, mut lvl, mut t) = (Vec::new(), Vec::new(), Vec::new());
        for l in 1..=3 {
            for i in 0..40 {
                for (a, base) in [("slow", 2.0 * l as f64), ("fast", 1.0)] {
                    alg.push(Some(a.to_string()));
                    lvl.push(Some(l as f64));
                    t.push(Some(base * (1.0 + 0.1 * ((i * 7 % 5) as f64))));
                }
            }
        }
        f.insert("algorithm", Col::Str(alg));
        f.insert("level", Col::Num(lvl));
        f.insert("t", Col::Num(t));
        let mut src = Sources { layout: &layout, frames: BTreeMap::from([("s".to_string(), Ok(f))]), models: BTreeMap::from([("s".to_string(), Ok(models))]) };
        // logistic(b0 + b1) and exp(b1) with its interval.
        let p = check(
            "label = 'p'\nkind = 'coef'\nstudy = 's'\ntable = '1'\nterms = ['(Intercept)', 'g']\ntransform = 'logistic'\nthesis = 0.88\ntolerance = 0.01",
        );
        let v = compute(&p, &mut src, false).unwrap();
        assert!((v.value - 1.0 / (1.0 + (-2.0f64).exp())).abs() < 1e-12 && v.interval.is_none());
        let e = check("label = 'e'\nkind = 'coef'\nstudy = 's'\ntable = '1'\nterms = ['g']\ntransform = 'exp'\nthesis = 1000.0\nwithin = [500.0, 2000.0]");
        let v = compute(&e, &mut src, false).unwrap();
        assert!((v.value - 7f64.exp()).abs() < 1e-9 && (v.interval.unwrap().0 - 6f64.exp()).abs() < 1e-9);
        assert_eq!(judge_value(&e, v.value), Verdict::Reproduced, "exp(7) = 1097 within [500, 2000]");
        assert_eq!(judge_value(&e, 2500.0), Verdict::NotReproduced);
        // The ratio of two marginal means.
        let m = check("label = 'm'\nkind = 'emm_ratio'\nstudy = 's'\ntable = '9'\nnumerator = { smoother = 'classical', level = 1 }\ndenominator = { smoother = 'triple', level = 1 }\nthesis = 1.04\ntolerance = 0.03");
        assert!((compute(&m, &mut src, false).unwrap().value - 1.04).abs() < 1e-12);
        // A ratio growing along the levels (2, 4, 6 here): in every resample.
        let r = check("label = 'r'\nkind = 'ratio_trend'\nstudy = 's'\ncolumn = 't'\nby = 'level'\nnumerator = { algorithm = 'slow' }\ndenominator = { algorithm = 'fast' }\nat_least = 0.95");
        assert_eq!(compute(&r, &mut src, false).unwrap().value, 1.0);
        // A log-scale tolerance: 93.6 · e^±0.392.
        let o = check("label = 'o'\nkind = 'mean'\nstudy = 's'\ncolumn = 't'\nthesis = 93.6\nlog_tolerance = 0.392");
        assert_eq!(
            (judge_value(&o, 130.0), judge_value(&o, 150.0), judge_value(&o, 64.0), judge_value(&o, 60.0)),
            (Verdict::Reproduced, Verdict::NotReproduced, Verdict::Reproduced, Verdict::NotReproduced)
        );
        // Context checks are shown, not counted.
        let c = check("label = 'c'\nkind = 'mean'\nstudy = 's'\ncolumn = 't'\njudged = false");
        assert_eq!(judge_check(&c, &mut src).verdict, Verdict::Context);
        assert_eq!(combine(&[Verdict::Reproduced, Verdict::Context]), Verdict::Reproduced);
    }

    #[test]
    fn findings_tables_escape_bars_in_cells() {
        let c = check("label = 'IKBiRRT|Bounded / GR-RRT'\nkind = 'mean'\nstudy = 's'\ncolumn = 'c'\nthesis = 1.0\ntolerance = 0.1");
        let f = Finding { id: "F14".into(), claim: "IKBiRRT|Bounded no different".into(), source: "Table 18".into(), checks: vec![c.clone()], why: None };
        let j = JudgedFinding {
            finding: f,
            checks: vec![Judged {
                label: c.label.clone(),
                ours: Some(1.0),
                shown: "1".into(),
                interval: None,
                timing: false,
                rule: rule_text(&c),
                verdict: Verdict::Reproduced,
                note: None,
            }],
            verdict: Verdict::Reproduced,
        };
        let mut partly = j.clone();
        let md = render(&[j]);
        assert!(md.contains("IKBiRRT\\|Bounded no different"), "{md}");
        for line in md.lines().filter(|l| l.starts_with('|')) {
            let cells = line.replace("\\|", "").matches('|').count();
            assert!(cells == 5 || cells == 6, "{line}");
        }
        // A reason is shown only where the verdict is not `reproduced`.
        partly.finding.why = Some("the sensitivity table: k".into());
        assert!(!render(std::slice::from_ref(&partly)).contains("Why a finding"));
        partly.verdict = Verdict::Partly;
        assert!(render(&[partly]).contains("- **F14** (partly): the sensitivity table: k"));
    }

    #[test]
    fn model_terms_come_from_anova_tests_or_coefficients() {
        let m: serde_json::Value = serde_json::json!([
            {"table": "11", "stage": "anova", "error": null, "anova": [{"source": "level", "p_value": 0.001}], "report": null},
            {"table": "2", "stage": "full", "error": null, "anova": null, "report": {"term_tests": [{"term": "algorithm", "p_value": 0.2}], "coefficients": [{"term": "objectpan", "p_value": 0.03}]}},
            {"table": "1", "stage": "full", "error": "perfect separation", "anova": null, "report": null}
        ]);
        assert_eq!(term_p(&m, "11", "anova", "level"), Ok(0.001));
        assert_eq!(term_p(&m, "2", "full", "algorithm"), Ok(0.2));
        assert_eq!(term_p(&m, "2", "full", "objectpan"), Ok(0.03));
        assert!(term_p(&m, "1", "full", "algorithm").unwrap_err().contains("not fitted"));
        assert!(term_p(&m, "9", "full", "x").unwrap_err().contains("no model"));
    }
}
