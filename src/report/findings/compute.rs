//! What a check computes from our results: its point estimate, the 95 % interval shown
//! beside it, and its sampling distribution ([`Spread`]), from which a timing check's share
//! in its band is taken.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::analysis::bootstrap::{bootstrap, percentile_interval};
use crate::analysis::frame::{fmt_num, Col, Frame};
use crate::base::stats::mean;
use crate::base::Layout;

use super::{Check, Kind};

/// The scale on which a model estimate is normal: the value is `exp` or `logistic` of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Scale {
    Identity,
    Log,
    Logit,
}

impl Scale {
    /// `x` of the value scale on this scale (the ends of a band beyond the transform's range
    /// map to ∓∞).
    fn of_value(self, x: f64) -> f64 {
        match self {
            Scale::Identity => x,
            Scale::Log if x <= 0.0 => f64::NEG_INFINITY,
            Scale::Log => x.ln(),
            Scale::Logit if x <= 0.0 => f64::NEG_INFINITY,
            Scale::Logit if x >= 1.0 => f64::INFINITY,
            Scale::Logit => (x / (1.0 - x)).ln(),
        }
    }
}

/// A statistic's sampling distribution.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Spread {
    /// The statistic in each bootstrap resample of the trials.
    Resamples(Vec<f64>),
    /// A model estimate's: normal with this mean and SD on `scale`.
    Normal { mean: f64, sd: f64, scale: Scale },
}

impl Spread {
    /// The share of the distribution in the union of closed intervals `parts` (value scale).
    pub(super) fn share_in(&self, parts: &[(f64, f64)]) -> f64 {
        match self {
            Spread::Resamples(v) => v.iter().filter(|x| parts.iter().any(|&(lo, hi)| **x >= lo && **x <= hi)).count() as f64 / v.len().max(1) as f64,
            Spread::Normal { mean, sd, scale } => {
                use statrs::distribution::{ContinuousCDF, Normal};
                let mut on: Vec<(f64, f64)> = parts.iter().map(|&(lo, hi)| (scale.of_value(lo), scale.of_value(hi))).filter(|(lo, hi)| lo <= hi).collect();
                on.sort_by(|a, b| a.0.total_cmp(&b.0));
                // Merge overlapping intervals so none is counted twice.
                let mut merged: Vec<(f64, f64)> = Vec::new();
                for (lo, hi) in on {
                    match merged.last_mut() {
                        Some(last) if lo <= last.1 => last.1 = last.1.max(hi),
                        _ => merged.push((lo, hi)),
                    }
                }
                let cdf = |x: f64| match Normal::new(*mean, *sd) {
                    Ok(n) => n.cdf(x),
                    // A zero SD: all of it at the mean.
                    Err(_) => (x >= *mean) as u8 as f64,
                };
                merged.iter().map(|&(lo, hi)| if *sd > 0.0 { cdf(hi) - cdf(lo) } else { (lo <= *mean && *mean <= hi) as u8 as f64 }).sum()
            }
        }
    }
}

/// The ratios a trend check compares: one per level of `by`, in order.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Trend {
    pub by: String,
    pub levels: Vec<String>,
    pub ratios: Vec<f64>,
}

/// One computed check: the statistic, the interval shown beside it, a term's p-value, the
/// sampling distribution, and a trend's level ratios.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Computed {
    pub value: f64,
    pub interval: Option<(f64, f64)>,
    pub p_value: Option<f64>,
    pub spread: Option<Spread>,
    pub trend: Option<Trend>,
    /// A model coefficient read from an earlier fit than the final one, as the final model
    /// dropped its term: that fit's stage (`step`, `full`).
    pub from_stage: Option<String>,
}

impl Computed {
    pub(super) fn of(value: f64) -> Self {
        Self { value, interval: None, p_value: None, spread: None, trend: None, from_stage: None }
    }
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

/// The fit of `table` at `stage` in models.json (`final`: the table's last fit, its `final`
/// one when elimination dropped terms, else its only one).
pub(super) fn model_record<'a>(models: &'a serde_json::Value, table: &str, stage: &str) -> std::result::Result<&'a serde_json::Value, String> {
    let fits = || models.as_array().into_iter().flatten().rev().filter(|m| m["table"].as_str() == Some(table));
    let m = fits()
        .find(|m| m["stage"].as_str() == Some(stage))
        .or_else(|| if stage == "final" { fits().find(|m| m["stage"].as_str() != Some("anova")) } else { None })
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

/// The check's value from the means of its row groups (a mean, a ratio, an odds ratio).
fn from_means(kind: Kind, m: &[f64]) -> f64 {
    match kind {
        Kind::Ratio => m[0] / m[1],
        Kind::OddsRatio => (m[0] / (1.0 - m[0])) / (m[1] / (1.0 - m[1])),
        _ => m[0],
    }
}

/// Results a judge reads, loaded once per study.
pub(super) struct Sources<'a> {
    pub layout: &'a Layout,
    pub frames: BTreeMap<String, std::result::Result<Frame, String>>,
    pub models: BTreeMap<String, std::result::Result<serde_json::Value, String>>,
}

impl<'a> Sources<'a> {
    pub(super) fn new(layout: &'a Layout) -> Self {
        Self { layout, frames: BTreeMap::new(), models: BTreeMap::new() }
    }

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
    pub(super) fn is_timing(&self, c: &Check) -> bool {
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
pub(super) fn term_p(models: &serde_json::Value, table: &str, stage: &str, term: &str) -> std::result::Result<f64, String> {
    let m = model_record(models, table, stage)?;
    let find = |list: &serde_json::Value, key: &str| {
        list.as_array().and_then(|a| a.iter().find(|r| r[key].as_str() == Some(term))).and_then(|r| r["p_value"].as_f64())
    };
    find(&m["anova"], "source")
        .or_else(|| find(&m["report"]["term_tests"], "term"))
        .or_else(|| find(&m["report"]["coefficients"], "term"))
        .ok_or_else(|| format!("no term `{term}` in model {table}"))
}

/// Computes `c` on the results of `src`. Every row statistic (a mean, share, ratio, odds
/// ratio) is bootstrapped, timing or not: the interval is shown beside it, and a timing
/// check's verdict reads the resamples.
pub(super) fn compute(c: &Check, src: &mut Sources) -> std::result::Result<Computed, String> {
    let study = c.study.as_deref().unwrap_or("");
    let column = c.column.as_deref().unwrap_or("");
    let seed = crate::base::seed::fnv1a(c.label.as_bytes());
    match c.kind {
        Kind::Mean | Kind::Ratio | Kind::OddsRatio | Kind::Share => {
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
            let groups: Vec<Vec<f64>> = if matches!(c.kind, Kind::Mean | Kind::Share) {
                vec![vals(&rows(f, &c.filter)?)?]
            } else {
                vec![vals(&rows(f, &c.numerator)?)?, vals(&rows(f, &c.denominator)?)?]
            };
            let value = from_means(c.kind, &groups.iter().map(|g| mean(g)).collect::<Vec<_>>());
            let refs: Vec<&[f64]> = groups.iter().map(Vec::as_slice).collect();
            let resamples = bootstrap(&refs, seed, |m| from_means(c.kind, m));
            Ok(Computed { interval: Some(percentile_interval(&resamples)), spread: Some(Spread::Resamples(resamples)), ..Computed::of(value) })
        }
        Kind::All => {
            let f = src.frame(study)?;
            let idx = rows(f, &c.filter)?;
            if idx.is_empty() {
                return Err("no matching rows".into());
            }
            let col: &Col = f.col(column).map_err(|_| format!("no column `{column}`"))?;
            let want = label_of(c.equals.as_ref().ok_or("no value")?);
            let hits = idx.iter().filter(|&&i| col.label(i).is_some_and(|l| want.contains(&l))).count();
            Ok(Computed::of((hits == idx.len()) as u8 as f64))
        }
        Kind::Term => {
            let p = term_p(src.models(study)?, c.table.as_deref().unwrap_or(""), c.stage.as_deref().unwrap_or("final"), c.term.as_deref().unwrap_or(""))?;
            Ok(Computed { p_value: Some(p), ..Computed::of((p < 0.05) as u8 as f64) })
        }
        Kind::Coef => {
            let (table, stage) = (c.table.as_deref().unwrap_or(""), c.stage.as_deref().unwrap_or("final"));
            let models = src.models(study)?;
            let mut m = model_record(models, table, stage)?;
            let holds = |m: &serde_json::Value| {
                let terms: Vec<&str> = m["report"]["coefficients"].as_array().into_iter().flatten().filter_map(|x| x["term"].as_str()).collect();
                c.terms.iter().all(|t| terms.contains(&t.as_str()))
            };
            // Backward elimination dropped the terms: their estimate is the one of the last
            // fit that still held them (the step before the drop), so the check still reads
            // the effect the thesis's table reports; the value says which fit it came from.
            let mut from_stage = None;
            if stage == "final" && !holds(m) {
                let earlier = models.as_array().into_iter().flatten().rev().filter(|x| x["table"].as_str() == Some(table) && x["error"].is_null());
                if let Some(x) = earlier.filter(|x| x["stage"].as_str() != Some("anova")).find(|x| holds(x)) {
                    from_stage = Some(x["stage"].as_str().unwrap_or("earlier").to_string());
                    m = x;
                }
            }
            let coefs = m["report"]["coefficients"].as_array().ok_or("the model has no coefficients")?;
            let find = |t: &str| {
                coefs.iter().find(|x| x["term"].as_str() == Some(t)).ok_or_else(|| format!("no term `{t}` in model {}", c.table.as_deref().unwrap_or("")))
            };
            let mut sum = 0.0;
            for t in &c.terms {
                sum += find(t)?["estimate"].as_f64().ok_or("no estimate")?;
            }
            // One term: its interval and SE. A sum's needs the terms' covariance, which
            // models.json does not hold.
            let (interval, se) = if c.terms.len() == 1 {
                let x = find(&c.terms[0])?;
                (x["ci_low"].as_f64().zip(x["ci_high"].as_f64()), x["std_error"].as_f64())
            } else {
                (None, None)
            };
            let (f, scale): (fn(f64) -> f64, Scale) = match c.transform.as_deref() {
                Some("exp") => (f64::exp, Scale::Log),
                Some("logistic") => (|v: f64| 1.0 / (1.0 + (-v).exp()), Scale::Logit),
                _ => (|v| v, Scale::Identity),
            };
            Ok(Computed {
                interval: interval.map(|(a, b)| (f(a), f(b))),
                spread: se.filter(|s| s.is_finite()).map(|sd| Spread::Normal { mean: sum, sd, scale }),
                from_stage,
                ..Computed::of(f(sum))
            })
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
            Ok(Computed {
                interval: Some((r - 1.96 * se, r + 1.96 * se)),
                spread: Some(Spread::Normal { mean: r, sd: se, scale: Scale::Identity }),
                ..Computed::of(r)
            })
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
                    groups.push(values(f, column, &rows(f, &w)?)?);
                }
            }
            let ratios = |m: &[f64]| -> Vec<f64> { m.chunks(2).map(|p| p[0] / p[1]).collect() };
            let increasing = |m: &[f64]| ratios(m).windows(2).all(|w| w[1] > w[0]) as u8 as f64;
            let means: Vec<f64> = groups.iter().map(|g| mean(g)).collect();
            let refs: Vec<&[f64]> = groups.iter().map(Vec::as_slice).collect();
            Ok(Computed {
                spread: Some(Spread::Resamples(bootstrap(&refs, seed, increasing))),
                trend: Some(Trend { by: by.to_string(), ratios: ratios(&means), levels }),
                ..Computed::of(increasing(&means))
            })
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
