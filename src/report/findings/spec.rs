//! The findings file (`experiments/thesis/findings.toml`): what each check computes and the
//! band it is judged against, read and validated; and the records a judged check and finding
//! become (their verdicts and the shares a timing check is judged by).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::base::{InputError, Result};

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
    /// Whether a ratio (as `ratio`) grows along the levels of `by`: 1 when the ratios of the
    /// level means increase from each level to the next. Its band is the increase itself (no
    /// rule fields); a timing one is judged by the share of bootstrap resamples of the trials
    /// in which the ratio increases.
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
    /// Model table id (`term`, `coef`, `emm_ratio`).
    pub table: Option<String>,
    /// Model stage: full, step, final or anova. `final` is the table's final model: its
    /// `final` fit when elimination dropped terms, else its only fit.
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
    /// Where the band comes from: the thesis's printed SE or interval and how the band
    /// follows from it (`Table 4: SD .253, N 220, SE .017; ± 1.96 SE`), or `ours: <why>`
    /// where the thesis prints none. Every judged check names one; the reports show it.
    pub band_source: Option<String>,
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

impl Check {
    /// Whether its band is ours (`band_source = "ours: …"`), not the thesis's interval.
    pub fn band_is_ours(&self) -> bool {
        self.band_source.as_deref().is_some_and(|s| s.starts_with("ours"))
    }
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
    /// A timing check whose sampling distribution lies partly in its band and partly out of
    /// it (between [`SHARE_RULE`]'s shares), or whose point estimate and share disagree; a
    /// finding whose verdict turns on such checks.
    Undecided,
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
            Verdict::Undecided => "undecided",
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
    /// interval, a timing check's share in its band).
    pub shown: String,
    /// The 95 % interval shown beside the value: a bootstrap over trials, or the model's.
    /// Never part of the verdict.
    pub interval: Option<(f64, f64)>,
    /// A timing check's shares of its sampling distribution in the band (and in the band or
    /// its `partly` range), which its verdict comes from.
    pub shares: Option<Shares>,
    /// Whether it reads wall-clock times.
    pub timing: bool,
    /// The rule in words.
    pub rule: String,
    /// Where the band comes from (`band_source`; empty for context checks).
    pub band_source: String,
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

/// A timing check's shares of its sampling distribution: in the band, and in the band or the
/// `partly` range (when the check has one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shares {
    /// In the band.
    pub band: f64,
    /// In the band or the `partly` range.
    pub partly: Option<f64>,
}

/// The shares that decide a timing check: at most the first, not in the band; at least the
/// second, in it; in between, undecided.
pub const SHARE_RULE: (f64, f64) = (0.2, 0.8);

/// The p-values a timing model term is judged by: below the first, strong evidence of an
/// effect; above the second, none (a hundredth of 0.05 and ten times it).
pub const TIMING_P_BAND: (f64, f64) = (0.0005, 0.5);

/// The rule fields a check may carry; a `ratio_trend` check takes none.
const RULE_FIELDS: [&str; 7] = ["tolerance", "rel_tolerance", "at_least", "at_most", "within", "log_tolerance", "partly"];

/// Reads and checks a findings file: every check has the fields its kind needs, a rule, and
/// a band source when it is judged. Bad input names the file and the field.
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
            let given = [
                c.tolerance.is_some(),
                c.rel_tolerance.is_some(),
                c.at_least.is_some(),
                c.at_most.is_some(),
                c.within.is_some(),
                c.log_tolerance.is_some(),
                c.partly.is_some(),
            ];
            if c.kind == Kind::RatioTrend {
                if let Some(k) = given.iter().position(|g| *g) {
                    return Err(InputError::new(path, at(RULE_FIELDS[k]), "a `RatioTrend` check's band is the increase itself; it takes no rule fields").into());
                }
            } else if c.judged {
                let rules = [given[0] || given[1], given[2], given[3], given[4], given[5]];
                need(rules.iter().filter(|r| **r).count() == 1, "tolerance")?;
                need(c.at_least.is_some() || c.at_most.is_some() || c.within.is_some() || c.thesis.is_some(), "thesis")?;
            }
            if c.judged {
                let source = c.band_source.as_deref().map(str::trim).unwrap_or("");
                let reason = source.strip_prefix("ours").map(|r| r.trim_start_matches(':').trim());
                if source.is_empty() || reason.is_some_and(str::is_empty) {
                    return Err(InputError::new(
                        path,
                        at("band_source"),
                        "a judged check names where its band comes from: the thesis's SE or interval it is computed from, or `ours: <why>`",
                    )
                    .into());
                }
            }
            need(c.log_tolerance.is_none() || c.thesis.is_some_and(|t| t > 0.0), "thesis")?;
        }
    }
    Ok(f)
}
