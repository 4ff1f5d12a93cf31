//! Linear models: ANOVA/ANCOVA with Type III sums of squares (as `car::Anova(..., type = 3)`
//! on a fit with sum-to-zero contrasts, and as SPSS's "Tests of Between-Subjects Effects"),
//! and estimated marginal means with 95 % CIs (as `emmeans`).

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};

use super::design::{factor_code, Contrasts, Design};
use super::glm::{spd_inverse, FitError};

/// One row of a Type III ANOVA table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnovaRow {
    /// `(Intercept)`, a term, `Corrected Model`, `Error`, `Total`, `Corrected Total`.
    pub source: String,
    /// Sum of squares.
    pub sum_sq: f64,
    /// Degrees of freedom.
    pub df: usize,
    /// Mean square.
    pub mean_sq: f64,
    /// F statistic (absent for Error and totals).
    pub f: Option<f64>,
    /// p-value of F.
    pub p_value: Option<f64>,
}

/// An OLS fit with what the ANOVA and marginal means need.
#[derive(Debug, Clone)]
pub struct LmFit {
    /// Estimates.
    pub beta: DVector<f64>,
    /// (XᵀX)⁻¹.
    pub xtx_inv: DMatrix<f64>,
    /// Residual sum of squares.
    pub rss: f64,
    /// Residual df.
    pub df_residual: usize,
}

impl LmFit {
    /// Residual mean square.
    pub fn mse(&self) -> f64 {
        self.rss / self.df_residual as f64
    }
}

/// Ordinary least squares.
pub fn ols(d: &Design) -> Result<LmFit, FitError> {
    let (n, p) = (d.x.nrows(), d.x.ncols());
    if n <= p {
        return Err(FitError::TooFewRows { n, p });
    }
    let xtx_inv = spd_inverse(&(d.x.transpose() * &d.x)).ok_or_else(|| FitError::RankDeficient("a column is a linear combination of others".into()))?;
    let beta = &xtx_inv * (d.x.transpose() * &d.y);
    let r = &d.y - &d.x * &beta;
    Ok(LmFit { beta, xtx_inv, rss: r.dot(&r), df_residual: n - p })
}

/// Type III ANOVA of a design built with sum-to-zero contrasts.
pub fn anova_type3(d: &Design, fit: &LmFit) -> Vec<AnovaRow> {
    let mse = fit.mse();
    let dfe = fit.df_residual as f64;
    let f_row = |source: &str, ss: f64, df: usize| {
        let f = (ss / df as f64) / mse;
        let p = if f.is_finite() {
            // No residual degrees of freedom (a saturated design): no p-value.
            FisherSnedecor::new(df as f64, dfe).map_or(f64::NAN, |d| d.sf(f))
        } else if f.is_nan() {
            1.0
        } else {
            0.0
        };
        AnovaRow { source: source.to_string(), sum_sq: ss, df, mean_sq: ss / df as f64, f: Some(f), p_value: Some(p) }
    };
    let n = d.y.len();
    let ybar = d.y.mean();
    let total: f64 = d.y.iter().map(|v| v * v).sum();
    let corrected_total: f64 = d.y.iter().map(|v| (v - ybar).powi(2)).sum();
    let p = d.x.ncols();
    let mut rows = vec![f_row("Corrected Model", corrected_total - fit.rss, p - 1)];
    for (name, cols) in &d.terms {
        let q = cols.len();
        let b = DVector::from_iterator(q, cols.clone().map(|j| fit.beta[j]));
        let v = DMatrix::from_fn(q, q, |a, c| fit.xtx_inv[(cols.start + a, cols.start + c)]);
        let ss = match spd_inverse(&v) {
            Some(vi) => (b.transpose() * vi * &b)[(0, 0)],
            None => f64::NAN,
        };
        rows.push(f_row(name, ss, q));
    }
    rows.push(AnovaRow { source: "Error".into(), sum_sq: fit.rss, df: fit.df_residual, mean_sq: mse, f: None, p_value: None });
    rows.push(AnovaRow { source: "Total".into(), sum_sq: total, df: n, mean_sq: f64::NAN, f: None, p_value: None });
    rows.push(AnovaRow { source: "Corrected Total".into(), sum_sq: corrected_total, df: n - 1, mean_sq: f64::NAN, f: None, p_value: None });
    rows
}

/// An estimated marginal mean.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Emm {
    /// The grid cell: (factor, level) pairs.
    pub cell: Vec<(String, String)>,
    /// Mean.
    pub mean: f64,
    /// Standard error.
    pub std_error: f64,
    /// Lower 95 % bound (t with residual df).
    pub ci_low: f64,
    /// Upper 95 % bound.
    pub ci_high: f64,
}

/// Marginal means over the grid of `factors`, other factors averaged with equal weights and
/// covariates at their means (emmeans' defaults). Errs with the first name that is not a
/// factor of the model.
pub fn marginal_means(d: &Design, fit: &LmFit, factors: &[String], contrasts: Contrasts) -> Result<Vec<Emm>, String> {
    if let Some(f) = factors.iter().find(|f| !d.levels.contains_key(*f)) {
        return Err(f.clone());
    }
    let grid: Vec<Vec<(String, usize)>> = factors.iter().fold(vec![vec![]], |acc, f| {
        let k = d.levels.get(f).map_or(0, |l| l.len());
        acc.into_iter().flat_map(|c| (0..k).map(move |j| c.iter().cloned().chain(std::iter::once((f.clone(), j))).collect::<Vec<_>>())).collect()
    });
    // A saturated design has no residual degrees of freedom: its intervals are undefined.
    let q = StudentsT::new(0.0, 1.0, fit.df_residual as f64).map_or(f64::NAN, |t| t.inverse_cdf(0.975));
    let code = |f: &str, level: Option<usize>| factor_code(d.levels[f].len(), level, contrasts);
    Ok(grid
        .into_iter()
        .map(|cell| {
            let mut x0 = vec![0.0; d.x.ncols()];
            for (name, cols) in &d.terms {
                if name == "(Intercept)" {
                    x0[cols.start] = 1.0;
                    continue;
                }
                let mut acc = vec![1.0];
                for v in name.split(':') {
                    let vals = if d.levels.contains_key(v) { code(v, cell.iter().find(|(f, _)| f == v).map(|(_, j)| *j)) } else { vec![d.covariate_means[v]] };
                    acc = vals.iter().flat_map(|b| acc.iter().map(move |a| a * b)).collect();
                }
                for (k, v) in acc.into_iter().enumerate() {
                    x0[cols.start + k] = v;
                }
            }
            let x0 = DVector::from_vec(x0);
            let mean = x0.dot(&fit.beta);
            let se = ((x0.transpose() * &fit.xtx_inv * &x0)[(0, 0)] * fit.mse()).sqrt();
            Emm {
                cell: cell.iter().map(|(f, j)| (f.clone(), d.levels[f][*j].clone())).collect(),
                mean,
                std_error: se,
                ci_low: mean - q * se,
                ci_high: mean + q * se,
            }
        })
        .collect())
}
