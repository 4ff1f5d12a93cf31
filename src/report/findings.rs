//! `reachgrasp findings` (`make findings`): the thesis's findings
//! (`experiments/thesis/findings.toml`) judged on our results. Each check computes one
//! number (a mean, a share, a ratio, an odds ratio, an all-rows test, a model term's
//! significance, a grasp model's count) and compares it with the thesis's by the rule
//! written beside it; a finding is reproduced when every check passes, partly when some pass
//! or fall in their `partly` range, not reproduced when none does, not run when its results
//! are missing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::analysis::frame::{fmt_num, Col, Frame};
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
    /// Otherwise partly when ours lies in [lo, hi].
    pub partly: Option<[f64; 2]>,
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
}

impl Verdict {
    /// The word in reports.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Partly => "partly",
            Verdict::NotReproduced => "not reproduced",
            Verdict::NotRun => "not run",
        }
    }
}

/// One judged check.
#[derive(Debug, Clone)]
pub struct Judged {
    /// The check's label.
    pub label: String,
    /// Our value (None: not run).
    pub ours: Option<f64>,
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
            }
            let rules = [c.tolerance.is_some() || c.rel_tolerance.is_some(), c.at_least.is_some(), c.at_most.is_some()];
            need(rules.iter().filter(|r| **r).count() == 1, "tolerance")?;
            need(c.at_least.is_some() || c.at_most.is_some() || c.thesis.is_some(), "thesis")?;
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

fn mean_of(f: &Frame, column: &str, idx: &[usize]) -> std::result::Result<f64, String> {
    let v = f.num(column).map_err(|_| format!("no numeric column `{column}`"))?;
    let xs: Vec<f64> = idx.iter().filter_map(|&i| v[i]).collect();
    if xs.is_empty() {
        return Err("no matching rows".into());
    }
    Ok(xs.iter().sum::<f64>() / xs.len() as f64)
}

/// Results a judge reads, loaded once per study.
struct Sources<'a> {
    layout: &'a Layout,
    frames: BTreeMap<String, std::result::Result<Frame, String>>,
    models: BTreeMap<String, std::result::Result<serde_json::Value, String>>,
}

impl Sources<'_> {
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

fn compute(c: &Check, src: &mut Sources) -> std::result::Result<f64, String> {
    let study = c.study.as_deref().unwrap_or("");
    let column = c.column.as_deref().unwrap_or("");
    match c.kind {
        Kind::Mean => {
            let f = src.frame(study)?;
            mean_of(f, column, &rows(f, &c.filter)?)
        }
        Kind::Ratio | Kind::OddsRatio => {
            let f = src.frame(study)?;
            let (a, b) = (mean_of(f, column, &rows(f, &c.numerator)?)?, mean_of(f, column, &rows(f, &c.denominator)?)?);
            Ok(if c.kind == Kind::Ratio { a / b } else { (a / (1.0 - a)) / (b / (1.0 - b)) })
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
            Ok(if c.kind == Kind::Share { hits as f64 / idx.len() as f64 } else { (hits == idx.len()) as u8 as f64 })
        }
        Kind::Term => {
            let p = term_p(src.models(study)?, c.table.as_deref().unwrap_or(""), c.stage.as_deref().unwrap_or("final"), c.term.as_deref().unwrap_or(""))?;
            Ok((p < 0.05) as u8 as f64)
        }
        Kind::Model => {
            let object = c.object.as_deref().unwrap_or("");
            let path = src.layout.grasp_model(object);
            let m: crate::grasp::model::GraspModel =
                std::fs::read_to_string(&path).ok().and_then(|t| serde_json::from_str(&t).ok()).ok_or_else(|| format!("{} missing", path.display()))?;
            Ok(match c.field.as_deref() {
                Some("map_size") => m.map_size as f64,
                Some("map_successes") => m.map_successes as f64,
                Some("regions") => m.regions.len() as f64,
                Some("wgrs") => m.wgrs.len() as f64,
                _ => m.regions.iter().map(|r| r.gmm.weights.len()).sum::<usize>() as f64,
            })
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
        _ => String::new(),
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
    let pass = match (c.tolerance, c.rel_tolerance, c.at_least, c.at_most, c.thesis) {
        (Some(tol), _, _, _, Some(t)) => (v - t).abs() <= tol + 1e-12,
        (_, Some(r), _, _, Some(t)) => (v - t).abs() <= r * t.abs() + 1e-12,
        (_, _, Some(lo), _, _) => v >= lo,
        (_, _, _, Some(hi), _) => v <= hi,
        _ => false,
    };
    if pass {
        Verdict::Reproduced
    } else if c.partly.is_some_and(|[lo, hi]| v >= lo && v <= hi) {
        Verdict::Partly
    } else {
        Verdict::NotReproduced
    }
}

/// A finding's verdict from its checks'.
pub fn combine(v: &[Verdict]) -> Verdict {
    let judged: Vec<Verdict> = v.iter().copied().filter(|v| *v != Verdict::NotRun).collect();
    if judged.is_empty() {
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
            let checks: Vec<Judged> = fd
                .checks
                .iter()
                .map(|c| match compute(c, &mut src) {
                    Ok(v) if v.is_finite() => Judged { label: c.label.clone(), ours: Some(v), rule: rule_text(c), verdict: judge_value(c, v), note: None },
                    Ok(v) => {
                        Judged { label: c.label.clone(), ours: None, rule: rule_text(c), verdict: Verdict::NotRun, note: Some(format!("not a number ({v})")) }
                    }
                    Err(why) => Judged { label: c.label.clone(), ours: None, rule: rule_text(c), verdict: Verdict::NotRun, note: Some(why) },
                })
                .collect();
            let verdict = combine(&checks.iter().map(|c| c.verdict).collect::<Vec<_>>());
            JudgedFinding { finding: fd.clone(), checks, verdict }
        })
        .collect()
}

/// The findings as Markdown: a summary table, then every check.
pub fn render(judged: &[JudgedFinding]) -> String {
    let mut s = String::from("| finding | claim (thesis) | verdict | checks passed |\n|---|---|---|---|\n");
    for j in judged {
        let passed = j.checks.iter().filter(|c| c.verdict == Verdict::Reproduced).count();
        s += &format!("| {} | {} ({}) | **{}** | {}/{} |\n", j.finding.id, j.finding.claim, j.finding.source, j.verdict.name(), passed, j.checks.len());
    }
    let count = |v: Verdict| judged.iter().filter(|j| j.verdict == v).count();
    s += &format!(
        "\n{} findings: {} reproduced, {} partly, {} not reproduced, {} not run.\n\n| finding | check | ours | rule | verdict |\n|---|---|---|---|---|\n",
        judged.len(),
        count(Verdict::Reproduced),
        count(Verdict::Partly),
        count(Verdict::NotReproduced),
        count(Verdict::NotRun)
    );
    for j in judged {
        for c in &j.checks {
            let ours = c.ours.map(fmt_value).unwrap_or_else(|| format!("— ({})", c.note.as_deref().unwrap_or("")));
            s += &format!("| {} | {} | {} | {} | {} |\n", j.finding.id, c.label, ours, c.rule, c.verdict.name());
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(toml_text: &str) -> Check {
        toml::from_str(toml_text).unwrap()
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
        assert_eq!(compute(&mean, &mut src), Ok(0.5));
        let ratio = check("label = 'x'\nkind = 'ratio'\nstudy = 's'\ncolumn = 'ok'\nnumerator = { algorithm = 'a' }\ndenominator = { algorithm = 'b', level = [1, 2] }\nthesis = 2.0\ntolerance = 0.0");
        assert_eq!(compute(&ratio, &mut src), Ok(2.0));
        let all = check("label = 'x'\nkind = 'all'\nstudy = 's'\ncolumn = 'ok'\nwhere = { level = 1 }\nequals = true\nthesis = 1.0\ntolerance = 0.0");
        assert_eq!(compute(&all, &mut src), Ok(1.0));
        let share = check("label = 'x'\nkind = 'share'\nstudy = 's'\ncolumn = 'algorithm'\nequals = 'a'\nat_least = 0.5");
        assert_eq!(compute(&share, &mut src), Ok(0.5));
        let missing = check("label = 'x'\nkind = 'mean'\nstudy = 'other'\ncolumn = 'ok'\nthesis = 1.0\ntolerance = 0.0");
        assert!(compute(&missing, &mut src).unwrap_err().contains("missing"));
        let bad = check("label = 'x'\nkind = 'mean'\nstudy = 's'\ncolumn = 'ok'\nwhere = { nope = 1 }\nthesis = 1.0\ntolerance = 0.0");
        assert_eq!(compute(&bad, &mut src), Err("no column `nope`".to_string()));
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
