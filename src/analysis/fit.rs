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
use crate::base::InputError;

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
    /// Quadrature points for a mixed model (1 = Laplace).
    pub n_agq: usize,
}

impl ModelRequest {
    /// Checks the values a command line gives: quadrature points in 1–50 and reference
    /// levels written `column=level`.
    pub fn with_references(mut self, references: &[String]) -> Result<Self, InputError> {
        if !(1..=50).contains(&self.n_agq) {
            return Err(InputError::flag("--agq", "must be between 1 and 50"));
        }
        for r in references {
            let (k, v) = r.split_once('=').ok_or_else(|| InputError::flag("--reference", format!("`{r}` must be column=level")))?;
            self.coding.reference.insert(k.trim().to_string(), v.trim().to_string());
        }
        Ok(self)
    }
}

/// The random effect of a mixed model.
#[derive(Debug, Clone, Serialize)]
pub struct RandomEffect {
    /// Grouping variable.
    pub group: String,
    /// Variance as lme4's `VarCorr` reports it.
    pub variance: f64,
    /// Variance on the linear-predictor scale.
    pub variance_linear_predictor: f64,
    /// Number of groups.
    pub n_groups: usize,
}

/// Wald χ² test of one term's coefficients jointly (as `car::Anova(type = 3)` for GLMs).
#[derive(Debug, Clone, Serialize)]
pub struct TermTest {
    /// Term, e.g. `algorithm:level`.
    pub term: String,
    /// Wald χ².
    pub chi_sq: f64,
    /// Degrees of freedom (coefficients in the term).
    pub df: usize,
    /// p-value.
    pub p_value: f64,
}

fn term_tests(design: &Design, coefs: &[Coef], cov: &nalgebra::DMatrix<f64>) -> Vec<TermTest> {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    design
        .terms
        .iter()
        .filter(|(name, _)| name != "(Intercept)")
        .map(|(name, cols)| {
            let q = cols.len();
            let b = nalgebra::DVector::from_iterator(q, cols.clone().map(|j| coefs[j].estimate));
            let v = nalgebra::DMatrix::from_fn(q, q, |a, c| cov[(cols.start + a, cols.start + c)]);
            let chi = super::glm::spd_inverse(&v).map_or(f64::NAN, |vi| (b.transpose() * vi * &b)[(0, 0)]);
            let p = if chi.is_finite() { ChiSquared::new(q as f64).expect("df > 0").sf(chi) } else { f64::NAN };
            TermTest { term: name.clone(), chi_sq: chi, df: q, p_value: p }
        })
        .collect()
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
    /// BIC (mixed models).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bic: Option<f64>,
    /// Random effects (mixed models).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub random_effects: Option<Vec<RandomEffect>>,
    /// `laplace` or `agq` (mixed models).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
    /// Quadrature points (mixed models).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub n_agq: Option<usize>,
    /// Wald χ² test of every term.
    pub term_tests: Vec<TermTest>,
    /// Type III ANOVA (gaussian family only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub anova_type3: Option<Vec<AnovaRow>>,
}

/// Loads `data` and builds the design for `req` (contrasts as given).
pub fn prepare(data: &Path, req: &ModelRequest, contrasts: Contrasts, field: &str) -> Result<(Formula, Design), InputError> {
    let frame = Frame::read(data, None)?;
    prepare_frame(&frame, req, contrasts, field)
}

/// As [`prepare`], on a frame already in memory.
pub fn prepare_frame(frame: &Frame, req: &ModelRequest, contrasts: Contrasts, field: &str) -> Result<(Formula, Design), InputError> {
    let data = frame.source.as_path();
    let formula = Formula::parse(&req.formula, Path::new("<command line>"), field)?;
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
pub fn fit_glm(data: &Path, req: &ModelRequest) -> crate::base::Result<FitReport> {
    fit_frame(&Frame::read(data, None)?, req)
}

/// Fits `req` on a frame in memory.
pub fn fit_frame(frame: &Frame, req: &ModelRequest) -> crate::base::Result<FitReport> {
    let (formula, design) = prepare_frame(frame, req, req.contrasts, "formula")?;
    let link = req.link.unwrap_or(req.family.default_link());
    if let Some(group) = &formula.random_intercept {
        if req.family == Family::Gaussian {
            return Err(InputError::new("<command line>", "family", "mixed models are offered for the binomial and gamma families").into());
        }
        let failed = |source| crate::base::Error::Fit { model: formula.to_r(), source };
        let m = super::glmm::fit(&design, req.family, link, req.n_agq).map_err(failed)?;
        let tests = term_tests(&design, &m.coefficients, &m.covariance);
        return Ok(FitReport {
            term_tests: tests,
            formula: formula.to_r(),
            family: m.family,
            link: m.link,
            n: m.n,
            coefficients: m.coefficients,
            dispersion: m.sigma * m.sigma,
            deviance: -2.0 * m.log_likelihood,
            log_likelihood: m.log_likelihood,
            aic: m.aic,
            bic: Some(m.bic),
            random_effects: Some(vec![RandomEffect {
                group: group.clone(),
                variance: m.variance,
                variance_linear_predictor: m.variance_linear_predictor,
                n_groups: m.n_groups,
            }]),
            method: Some(if m.n_agq == 1 { "laplace".into() } else { "agq".into() }),
            n_agq: Some(m.n_agq),
            anova_type3: None,
        });
    }
    let failed = |source| crate::base::Error::Fit { model: formula.to_r(), source };
    let fit = glm::fit(&design, req.family, link).map_err(failed)?;
    let anova_type3 = if req.family == Family::Gaussian && link == Link::Identity {
        let (_, sum_design) = prepare_frame(frame, req, Contrasts::Sum, "formula")?;
        let lmfit = lm::ols(&sum_design).map_err(failed)?;
        Some(lm::anova_type3(&sum_design, &lmfit))
    } else {
        None
    };
    Ok(FitReport {
        term_tests: term_tests(&design, &fit.coefficients, &fit.covariance),
        formula: formula.to_r(),
        family: fit.family,
        link: fit.link,
        n: fit.n,
        coefficients: fit.coefficients,
        dispersion: fit.dispersion,
        deviance: fit.deviance,
        log_likelihood: fit.log_likelihood,
        aic: fit.aic,
        bic: None,
        random_effects: None,
        method: None,
        n_agq: None,
        anova_type3,
    })
}

/// Fits `req` (a binomial model) by Firth's penalised likelihood ([`super::firth`]) on its
/// fixed effects: what a separated logistic model has in place of estimates (the random
/// intercept of a mixed model is dropped: logistf has none). Term tests are penalised
/// likelihood-ratio tests; `method` is `firth`.
pub fn fit_firth(frame: &Frame, req: &ModelRequest) -> crate::base::Result<FitReport> {
    let (formula, design) = prepare_frame(frame, req, req.contrasts, "formula")?;
    if req.family != Family::Binomial {
        return Err(InputError::new("<command line>", "family", "Firth's penalised likelihood is for the binomial family").into());
    }
    let fixed = Formula { random_intercept: None, ..formula.clone() };
    let failed = |source| crate::base::Error::Fit { model: fixed.to_r(), source };
    let f = super::firth::fit(&design.x, &design.y, &design.names).map_err(failed)?;
    let mut term_tests = Vec::new();
    for (name, cols) in design.terms.iter().filter(|(n, _)| n != "(Intercept)") {
        let cols: Vec<usize> = cols.clone().collect();
        let (chi, p) = super::firth::lr_test(&design.x, &design.y, f.penalised_log_likelihood, &cols).map_err(failed)?;
        term_tests.push(TermTest { term: name.clone(), chi_sq: chi, df: cols.len(), p_value: p });
    }
    let k = f.coefficients.len() as f64;
    Ok(FitReport {
        term_tests,
        formula: fixed.to_r(),
        family: Family::Binomial,
        link: Link::Logit,
        n: design.y.len(),
        coefficients: f.coefficients,
        dispersion: 1.0,
        deviance: -2.0 * f.log_likelihood,
        log_likelihood: f.log_likelihood,
        aic: -2.0 * f.log_likelihood + 2.0 * k,
        bic: None,
        random_effects: None,
        method: Some("firth".into()),
        n_agq: None,
        anova_type3: None,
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
    let _ = writeln!(
        s,
        "{:<36} {:>12} {:>11} {:>9} {:>10}  {:>21}",
        "term",
        "estimate",
        "std.error",
        "stat",
        "p",
        if ratio { "95% CI of exp(coef)" } else { "95% CI" }
    );
    for c in &r.coefficients {
        let (lo, hi) = if ratio { (c.ci_low.exp(), c.ci_high.exp()) } else { (c.ci_low, c.ci_high) };
        let _ = writeln!(
            s,
            "{:<36} {:>12.6} {:>11.6} {:>9.3} {:>10.3e}{:<3} [{:>9.4}, {:>9.4}]",
            c.term,
            c.estimate,
            c.std_error,
            c.statistic,
            c.p_value,
            stars(c.p_value),
            lo,
            hi
        );
    }
    if let Some(re) = &r.random_effects {
        for e in re {
            let _ = writeln!(
                s,
                "random intercept ({}): variance {:.6} ({} groups); {} with {} point(s)",
                e.group,
                e.variance,
                e.n_groups,
                r.method.as_deref().unwrap_or(""),
                r.n_agq.unwrap_or(1)
            );
        }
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

/// One fitted model as recorded in `models.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ModelRecord {
    /// Thesis table.
    pub table: String,
    /// Title.
    pub title: String,
    /// `full` or `final` (after elimination), or `anova`.
    pub stage: String,
    /// The fit.
    pub report: Option<FitReport>,
    /// Type III rows of an ANOVA.
    pub anova: Option<Vec<super::lm::AnovaRow>>,
    /// Marginal means.
    pub emm: Option<Vec<super::lm::Emm>>,
    /// Why no estimates exist (separation, non-convergence).
    pub error: Option<String>,
    /// The likelihood-ratio test of the random intercept, when the spec asked for one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub random_test: Option<RandomInterceptTest>,
}

/// A likelihood-ratio test of a random intercept against the same model without it.
#[derive(Debug, Clone, Serialize)]
pub struct RandomInterceptTest {
    /// Grouping variable.
    pub group: String,
    /// Log-likelihood with the intercept (Laplace / quadrature).
    pub log_likelihood_mixed: f64,
    /// Log-likelihood of the GLM without it.
    pub log_likelihood_glm: f64,
    /// LR = 2 (ℓ_mixed − ℓ_glm); gains below 1e-6 (optimiser noise at variance 0) count as 0.
    pub lr: f64,
    /// Boundary-corrected p-value: ½ P(χ²₁ > LR) (the variance is tested at 0, the edge of
    /// its range; Self & Liang 1987), 1 when LR = 0.
    pub p_value: f64,
}

/// Tests `req`'s random intercept: fits the mixed model and the GLM without the `(1 | g)`
/// term on the same rows and compares their likelihoods.
pub fn random_intercept_test(frame: &Frame, req: &ModelRequest) -> crate::base::Result<RandomInterceptTest> {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    let formula = Formula::parse(&req.formula, &frame.source, "formula")?;
    let Some(group) = formula.random_intercept.clone() else {
        return Err(InputError::new(&frame.source, "formula", format!("`{}` has no (1 | group) term to test", req.formula)).into());
    };
    let mixed = fit_frame(frame, req)?;
    let glm = fit_frame(frame, &ModelRequest { formula: Formula { random_intercept: None, ..formula }.to_r(), ..req.clone() })?;
    // A gain below 1e-6 is the optimiser's noise at the boundary (variance 0): no gain.
    let gain = 2.0 * (mixed.log_likelihood - glm.log_likelihood);
    let lr = if gain > 1e-6 { gain } else { 0.0 };
    let p_value = if lr > 0.0 { ChiSquared::new(1.0).map_or(f64::NAN, |c| 0.5 * c.sf(lr)) } else { 1.0 };
    Ok(RandomInterceptTest { group, log_likelihood_mixed: mixed.log_likelihood, log_likelihood_glm: glm.log_likelihood, lr, p_value })
}
