//! One model on one table, for `reachgrasp fit` and the study specs: reads the columns the
//! formula needs, applies filters, validates the response against the family, builds the
//! design and fits — every input problem an [`InputError`] naming the column or term.

use std::path::Path;

use serde::Serialize;

use super::design::{Coding, Contrasts, Design};
use super::formula::Formula;
use super::frame::Frame;
use super::glm::{self, Coef, Family, Link};
use super::lm::{self, AnovaRow};
use crate::error::InputError;

/// What to fit.
#[derive(Debug, Clone)]
pub struct ModelRequest {
    /// Formula text (R notation).
    pub formula: String,
    /// Family.
    pub family: Family,
    /// Link (default: the family's thesis link).
    pub link: Option<Link>,
    /// Row filters (`column op value`).
    pub filters: Vec<String>,
    /// Factor coding.
    pub coding: Coding,
    /// Contrasts for the coefficient table.
    pub contrasts: Contrasts,
}

/// The JSON printed by `reachgrasp fit --json`.
#[derive(Debug, Clone, Serialize)]
pub struct FitReport {
    /// Formula as fitted.
    pub formula: String,
    /// Family.
    pub family: Family,
    /// Link.
    pub link: Link,
    /// Rows used.
    pub n: usize,
    /// Coefficients.
    pub coefficients: Vec<Coef>,
    /// Dispersion.
    pub dispersion: f64,
    /// Residual deviance.
    pub deviance: f64,
    /// Log-likelihood.
    pub log_likelihood: f64,
    /// AIC.
    pub aic: f64,
    /// Type III ANOVA (gaussian family only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub anova_type3: Option<Vec<AnovaRow>>,
}

/// Loads `data` and builds the design for `req` (contrasts as given).
pub fn prepare(data: &Path, req: &ModelRequest, contrasts: Contrasts, field: &str) -> Result<(Formula, Design), InputError> {
    let formula = Formula::parse(&req.formula, Path::new("<command line>"), field)?;
    let frame = Frame::read(data, None)?;
    for v in formula.variables() {
        if frame.col(&v).is_err() {
            let what = if v == formula.response { "response column" } else { "term" };
            return Err(InputError::new(data, &v, format!("unknown {what} `{v}`: no such column")));
        }
    }
    let frame = frame.apply_filters(&req.filters, data, "filter")?;
    let frame = frame.complete_cases(&formula.variables())?;
    if frame.is_empty() {
        return Err(InputError::new(data, "rows", "no rows left after filters and missing values"));
    }
    let design = Design::build(&formula, &frame, &req.coding, contrasts, field)?;
    if let Err(v) = req.family.check_support(&design.y) {
        let need = match req.family {
            Family::Gamma => "positive values",
            Family::Binomial => "0/1 (or true/false) values",
            Family::Gaussian => "finite values",
        };
        return Err(InputError::new(data, &formula.response, format!("the {:?} family needs {need}; found {v}", req.family).to_lowercase()));
    }
    Ok((formula, design))
}

/// Fits `req` on `data`.
pub fn fit_glm(data: &Path, req: &ModelRequest) -> Result<FitReport, anyhow::Error> {
    let (formula, design) = prepare(data, req, req.contrasts, "formula")?;
    if formula.random_intercept.is_some() {
        return Err(InputError::new("<command line>", "formula", "random-intercept (mixed) models are not supported yet; drop the `(1 | group)` term").into());
    }
    let link = req.link.unwrap_or(req.family.default_link());
    let fit = glm::fit(&design, req.family, link).map_err(|e| InputError::new(data, &formula.response, e.to_string()))?;
    let anova_type3 = if req.family == Family::Gaussian && link == Link::Identity {
        let (_, sum_design) = prepare(data, req, Contrasts::Sum, "formula")?;
        let lmfit = lm::ols(&sum_design).map_err(|e| InputError::new(data, &formula.response, e.to_string()))?;
        Some(lm::anova_type3(&sum_design, &lmfit))
    } else {
        None
    };
    Ok(FitReport {
        formula: formula.to_r(),
        family: fit.family,
        link: fit.link,
        n: fit.n,
        coefficients: fit.coefficients,
        dispersion: fit.dispersion,
        deviance: fit.deviance,
        log_likelihood: fit.log_likelihood,
        aic: fit.aic,
        anova_type3,
    })
}

/// Significance stars as the thesis prints them.
pub fn stars(p: f64) -> &'static str {
    if p < 0.001 {
        "***"
    } else if p < 0.01 {
        "**"
    } else if p < 0.05 {
        "*"
    } else {
        ""
    }
}

/// A plain-text rendering of a report (R's `summary` layout, ratios for log/logit links).
pub fn render(r: &FitReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "{}   family {:?}, link {:?}, n = {}", r.formula, r.family, r.link, r.n);
    let ratio = r.link != Link::Identity;
    let _ = writeln!(s, "{:<36} {:>12} {:>11} {:>9} {:>10}  {:>21}", "term", "estimate", "std.error", "stat", "p", if ratio { "95% CI of exp(coef)" } else { "95% CI" });
    for c in &r.coefficients {
        let (lo, hi) = if ratio { (c.ci_low.exp(), c.ci_high.exp()) } else { (c.ci_low, c.ci_high) };
        let _ = writeln!(s, "{:<36} {:>12.6} {:>11.6} {:>9.3} {:>10.3e}{:<3} [{:>9.4}, {:>9.4}]", c.term, c.estimate, c.std_error, c.statistic, c.p_value, stars(c.p_value), lo, hi);
    }
    let _ = writeln!(s, "dispersion {:.6}, deviance {:.6}, logLik {:.4}, AIC {:.4}", r.dispersion, r.deviance, r.log_likelihood, r.aic);
    if let Some(a) = &r.anova_type3 {
        let _ = writeln!(s, "\nType III ANOVA (sum-to-zero contrasts)");
        let _ = writeln!(s, "{:<28} {:>14} {:>6} {:>14} {:>10} {:>10}", "source", "sum sq", "df", "mean sq", "F", "p");
        for row in a {
            let f = row.f.map_or(String::new(), |f| format!("{f:.3}"));
            let p = row.p_value.map_or(String::new(), |p| format!("{p:.3e}"));
            let ms = if row.mean_sq.is_finite() { format!("{:.6}", row.mean_sq) } else { String::new() };
            let _ = writeln!(s, "{:<28} {:>14.6} {:>6} {:>14} {:>10} {:>10}", row.source, row.sum_sq, row.df, ms, f, p);
        }
    }
    s
}
