//! Generalised linear models by iteratively reweighted least squares (IRLS), with R's
//! `glm` semantics: gaussian/identity, Gamma/log and binomial/logit; dispersion by Pearson
//! χ²/(n − p) (fixed at 1 for the binomial); Wald statistics (t with n − p df where the
//! dispersion is estimated, z otherwise); log-likelihood and AIC as `logLik.glm`.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

use super::design::Design;

/// Response distribution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    /// Normal errors.
    Gaussian,
    /// Gamma errors (positive, right-skewed responses such as planning times).
    Gamma,
    /// Bernoulli 0/1 responses.
    Binomial,
}

/// Link function.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Link {
    /// η = μ.
    Identity,
    /// η = log μ.
    Log,
    /// η = log(μ / (1 − μ)).
    Logit,
}

crate::from_str_by_serde!(Family, Link);

impl Family {
    /// The link the thesis uses for this family (gaussian: identity, gamma: log, binomial: logit).
    pub fn default_link(self) -> Link {
        match self {
            Family::Gaussian => Link::Identity,
            Family::Gamma => Link::Log,
            Family::Binomial => Link::Logit,
        }
    }

    /// Whether the dispersion is estimated (t statistics) rather than fixed at 1 (z).
    pub fn estimates_dispersion(self) -> bool {
        !matches!(self, Family::Binomial)
    }

    fn variance(self, mu: f64) -> f64 {
        match self {
            Family::Gaussian => 1.0,
            Family::Gamma => mu * mu,
            Family::Binomial => mu * (1.0 - mu),
        }
    }

    /// Unit deviance d(y, μ).
    pub fn unit_deviance(self, y: f64, mu: f64) -> f64 {
        let xlogx = |a: f64, b: f64| if a == 0.0 { 0.0 } else { a * (a / b).ln() };
        match self {
            Family::Gaussian => (y - mu).powi(2),
            Family::Gamma => 2.0 * (-(y / mu).ln() + (y - mu) / mu),
            Family::Binomial => 2.0 * (xlogx(y, mu) + xlogx(1.0 - y, 1.0 - mu)),
        }
    }

    /// Checks that every response lies in the family's support; returns the offending value.
    pub fn check_support(self, y: &DVector<f64>) -> Result<(), f64> {
        for &v in y.iter() {
            let ok = match self {
                Family::Gaussian => v.is_finite(),
                Family::Gamma => v.is_finite() && v > 0.0,
                Family::Binomial => v == 0.0 || v == 1.0,
            };
            if !ok {
                return Err(v);
            }
        }
        Ok(())
    }
}

impl Link {
    /// g(μ).
    pub fn link(self, mu: f64) -> f64 {
        match self {
            Link::Identity => mu,
            Link::Log => mu.ln(),
            Link::Logit => (mu / (1.0 - mu)).ln(),
        }
    }

    /// g⁻¹(η).
    pub fn inverse(self, eta: f64) -> f64 {
        match self {
            Link::Identity => eta,
            Link::Log => eta.exp(),
            Link::Logit => 1.0 / (1.0 + (-eta).exp()),
        }
    }

    /// dμ/dη.
    pub fn mu_eta(self, eta: f64) -> f64 {
        match self {
            Link::Identity => 1.0,
            Link::Log => eta.exp(),
            Link::Logit => {
                let e = (-eta.abs()).exp();
                e / (1.0 + e).powi(2)
            }
        }
    }

    /// Whether ratios exp(β) are meaningful (log and logit links).
    pub fn exponentiate(self) -> bool {
        !matches!(self, Link::Identity)
    }
}

/// One coefficient row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coef {
    /// Column name as R prints it.
    pub term: String,
    /// Estimate on the link scale.
    pub estimate: f64,
    /// Standard error.
    pub std_error: f64,
    /// Wald statistic (t or z).
    pub statistic: f64,
    /// Two-sided p-value.
    pub p_value: f64,
    /// Lower 95 % Wald bound (link scale).
    pub ci_low: f64,
    /// Upper 95 % Wald bound (link scale).
    pub ci_high: f64,
}

pub use crate::base::FitError;

/// A fitted GLM.
#[derive(Debug, Clone, Serialize)]
pub struct GlmFit {
    /// Family.
    pub family: Family,
    /// Link.
    pub link: Link,
    /// Rows used.
    pub n: usize,
    /// Coefficients.
    pub coefficients: Vec<Coef>,
    /// Dispersion φ (1 for the binomial).
    pub dispersion: f64,
    /// Residual deviance.
    pub deviance: f64,
    /// Residual degrees of freedom, n − p.
    pub df_residual: usize,
    /// Log-likelihood (R's `logLik.glm`).
    pub log_likelihood: f64,
    /// AIC.
    pub aic: f64,
    /// IRLS iterations.
    pub iterations: usize,
    /// Covariance of the estimates, φ (XᵀWX)⁻¹.
    #[serde(skip)]
    pub covariance: DMatrix<f64>,
    /// Fitted means.
    #[serde(skip)]
    pub fitted: DVector<f64>,
}

/// Inverse of a symmetric positive-definite matrix, or `None` when singular.
pub fn spd_inverse(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let scale = m.diagonal().iter().fold(0.0f64, |a, b| a.max(b.abs())).max(1e-300);
    let chol = nalgebra::Cholesky::new(m.clone())?;
    let l = chol.l();
    if l.diagonal().iter().any(|d| d * d < 1e-12 * scale) {
        return None;
    }
    Some(chol.inverse())
}

/// Names of columns that are constant zero or exact copies: a hint for rank deficiency.
fn suspect_columns(d: &Design) -> String {
    let mut out = Vec::new();
    for j in 0..d.x.ncols() {
        if d.x.column(j).iter().all(|v| *v == 0.0) {
            out.push(d.names[j].clone());
        }
    }
    if out.is_empty() {
        "a column is a linear combination of others".into()
    } else {
        out.join(", ")
    }
}

/// Wald rows from estimates and their covariance.
pub fn wald_rows(names: &[String], beta: &DVector<f64>, cov: &DMatrix<f64>, df: Option<f64>) -> Vec<Coef> {
    let q = match df {
        Some(d) => StudentsT::new(0.0, 1.0, d).expect("df > 0").inverse_cdf(0.975),
        None => Normal::standard().inverse_cdf(0.975),
    };
    names
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let se = cov[(j, j)].max(0.0).sqrt();
            let stat = beta[j] / se;
            // statrs panics on NaN: a zero SE gives an infinite (or undefined) statistic.
            let p = if stat.is_nan() {
                1.0
            } else if stat.is_infinite() {
                0.0
            } else {
                match df {
                    Some(d) => 2.0 * StudentsT::new(0.0, 1.0, d).expect("df > 0").cdf(-stat.abs()),
                    None => 2.0 * Normal::standard().cdf(-stat.abs()),
                }
            };
            Coef { term: name.clone(), estimate: beta[j], std_error: se, statistic: stat, p_value: p, ci_low: beta[j] - q * se, ci_high: beta[j] + q * se }
        })
        .collect()
}

/// Fits a GLM by IRLS. The response must already lie in the family's support.
pub fn fit(d: &Design, family: Family, link: Link) -> Result<GlmFit, FitError> {
    let (n, p) = (d.x.nrows(), d.x.ncols());
    if n <= p && family.estimates_dispersion() || n < p {
        return Err(FitError::TooFewRows { n, p });
    }
    let y = &d.y;
    let mut mu = DVector::from_iterator(
        n,
        y.iter().map(|&v| match family {
            Family::Binomial => (v + 0.5) / 2.0,
            _ => v,
        }),
    );
    let mut eta = mu.map(|m| link.link(m));
    let mut dev_old = f64::INFINITY;
    let mut beta = DVector::zeros(p);
    let mut xtwx_inv = DMatrix::zeros(p, p);
    let mut converged = false;
    let mut iterations = 0;
    let mut last = (f64::INFINITY, f64::INFINITY);
    for it in 1..=MAX_ITERATIONS {
        iterations = it;
        let g = eta.map(|e| link.mu_eta(e));
        let z = DVector::from_fn(n, |i, _| eta[i] + (y[i] - mu[i]) / g[i]);
        let w = DVector::from_fn(n, |i, _| g[i] * g[i] / family.variance(mu[i]));
        let xw = DMatrix::from_fn(n, p, |i, j| d.x[(i, j)] * w[i]);
        let xtwx = d.x.transpose() * &xw;
        xtwx_inv = match spd_inverse(&xtwx) {
            Some(m) => m,
            // X had full rank at the first iteration, so a later singular XᵀWX on a binomial
            // fit means weights μ(1 − μ) collapsing: estimates diverging to ±∞.
            None if family == Family::Binomial && it > 1 => return Err(FitError::Separation),
            None => return Err(FitError::RankDeficient(suspect_columns(d))),
        };
        let beta_old = beta.clone();
        beta = &xtwx_inv * (xw.transpose() * &z);
        eta = &d.x * &beta;
        mu = eta.map(|e| link.inverse(e));
        if family == Family::Binomial {
            mu.apply(|m| *m = m.clamp(f64::EPSILON * 10.0, 1.0 - f64::EPSILON * 10.0));
        }
        let dev: f64 = (0..n).map(|i| family.unit_deviance(y[i], mu[i])).sum();
        // R's criterion, tightened, plus a step criterion: Fisher scoring for non-canonical
        // links (gamma/log) converges linearly, so a tiny deviance change can hide a
        // coefficient still moving in its 7th digit.
        let step = (0..p).map(|j| (beta[j] - beta_old[j]).abs() / (1.0 + beta[j].abs())).fold(0.0, f64::max);
        if (dev - dev_old).abs() / (dev.abs() + 0.1) < 1e-12 && step < 1e-12 {
            converged = true;
            break;
        }
        last = ((dev - dev_old).abs() / (dev.abs() + 0.1), step);
        dev_old = dev;
    }
    // An ill-conditioned XᵀWX (a reference cell with a handful of events) can leave the
    // coefficients jittering at the rounding floor: the deviance has stopped and the steps
    // are far below any reported digit.
    if !converged && last.0 < 1e-12 && last.1 < 1e-8 {
        converged = true;
    }
    if !converged {
        if family == Family::Binomial && separated(&mu) {
            return Err(FitError::Separation);
        }
        return Err(FitError::NotConverged(iterations));
    }
    if family == Family::Binomial && separated(&mu) {
        return Err(FitError::Separation);
    }
    // Final weights at the converged μ.
    let g = eta.map(|e| link.mu_eta(e));
    let w = DVector::from_fn(n, |i, _| g[i] * g[i] / family.variance(mu[i]));
    let xtwx = d.x.transpose() * DMatrix::from_fn(n, p, |i, j| d.x[(i, j)] * w[i]);
    xtwx_inv = spd_inverse(&xtwx).unwrap_or(xtwx_inv);
    let deviance: f64 = (0..n).map(|i| family.unit_deviance(y[i], mu[i])).sum();
    let df_residual = n - p;
    let dispersion = match family {
        Family::Binomial => 1.0,
        _ => (0..n).map(|i| (y[i] - mu[i]).powi(2) / family.variance(mu[i])).sum::<f64>() / df_residual as f64,
    };
    let log_likelihood = log_likelihood(family, y, &mu, deviance);
    let k = p + family.estimates_dispersion() as usize;
    let cov = &xtwx_inv * dispersion;
    let df = family.estimates_dispersion().then_some(df_residual as f64);
    Ok(GlmFit {
        family,
        link,
        n,
        coefficients: wald_rows(&d.names, &beta, &cov, df),
        dispersion,
        deviance,
        df_residual,
        log_likelihood,
        aic: -2.0 * log_likelihood + 2.0 * k as f64,
        iterations,
        covariance: cov,
        fitted: mu,
    })
}

/// Whether some fitted probability is numerically 0 or 1 (R warns at the same point).
fn separated(mu: &DVector<f64>) -> bool {
    mu.iter().any(|&m| m <= 1e-10 || m >= 1.0 - 1e-10)
}

/// IRLS iteration cap.
const MAX_ITERATIONS: usize = 200;

/// R's log-likelihood: gaussian with σ² = RSS/n; gamma with shape n/deviance; Bernoulli.
fn log_likelihood(family: Family, y: &DVector<f64>, mu: &DVector<f64>, deviance: f64) -> f64 {
    let n = y.len() as f64;
    match family {
        Family::Gaussian => -0.5 * n * ((2.0 * std::f64::consts::PI * deviance / n).ln() + 1.0),
        Family::Gamma => {
            let disp = deviance / n;
            let shape = 1.0 / disp;
            y.iter()
                .zip(mu.iter())
                .map(|(&yi, &mi)| {
                    let scale = mi * disp;
                    (shape - 1.0) * yi.ln() - yi / scale - statrs::function::gamma::ln_gamma(shape) - shape * scale.ln()
                })
                .sum()
        }
        Family::Binomial => y.iter().zip(mu.iter()).map(|(&yi, &mi)| if yi == 1.0 { mi.ln() } else { (1.0 - mi).ln() }).sum(),
    }
}
