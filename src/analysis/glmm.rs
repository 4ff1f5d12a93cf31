//! Generalised linear mixed models with one random intercept, by maximum likelihood with
//! the Laplace approximation (lme4 `glmer`, nAGQ = 1) or adaptive Gauss–Hermite quadrature
//! (nAGQ > 1; Liu & Pierce 1994), for binomial/logit and Gamma/log.
//!
//! Model: η_ij = x_ijᵀβ + σ u_i, u_i ~ N(0, 1). The objective is lme4's deviance
//! −2 log L(β, σ): for each group the conditional mode û_i of the penalised deviance
//! Σ_j d(y_ij, μ_ij) + u_i², then −2 Σ_j log f(y_ij | û_i) + û_i² + log(1 + σ² Σ_j w_ij)
//! with the PIRLS weights w = (dμ/dη)² / V(μ). For the Gamma family the log density uses the
//! dispersion deviance / n, as `Gamma()$aic` does inside lme4. Estimates minimise the
//! objective by BFGS; the covariance of (σ, β) is 2 H⁻¹ from a finite-difference Hessian, as
//! lme4's `vcov(..., use.hessian = TRUE)`.
//!
//! Written here rather than taken from the `glmm` crate: that crate is LGPL-3.0-or-later
//! (awkward for a statically linked MIT/Apache binary) and pulls in faer; one scalar random
//! intercept needs only a few hundred lines on nalgebra.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::Serialize;
use statrs::function::gamma::ln_gamma;

use super::design::Design;
use super::glm::{self, wald_rows, Coef, Family, FitError, Link};

/// A fitted random-intercept GLMM.
#[derive(Debug, Clone, Serialize)]
pub struct GlmmFit {
    /// Family.
    pub family: Family,
    /// Link.
    pub link: Link,
    /// Rows.
    pub n: usize,
    /// Fixed effects (Wald z).
    pub coefficients: Vec<Coef>,
    /// Random-intercept variance as lme4's `VarCorr` reports it: θ² for the binomial; for the
    /// Gamma family θ² × `sigma`², lme4's scaling of the spherical effects by the residual scale.
    pub variance: f64,
    /// Variance of the random intercept on the linear-predictor scale, θ².
    pub variance_linear_predictor: f64,
    /// Residual scale (Gamma: lme4's `sigma`, √((Pearson χ² + Σû²) / n)); 1 for the binomial.
    pub sigma: f64,
    /// Groups.
    pub n_groups: usize,
    /// Log-likelihood (−objective / 2).
    pub log_likelihood: f64,
    /// AIC.
    pub aic: f64,
    /// BIC.
    pub bic: f64,
    /// Quadrature points (1 = Laplace).
    pub n_agq: usize,
    /// Covariance of the fixed effects.
    #[serde(skip)]
    pub covariance: DMatrix<f64>,
}

struct Problem<'a> {
    d: &'a Design,
    family: Family,
    link: Link,
    groups: Vec<Vec<usize>>,
    nodes: Vec<(f64, f64)>,
}

/// Gauss–Hermite nodes and weights for the standard normal density (Golub–Welsch).
pub fn gauss_hermite_normal(k: usize) -> Vec<(f64, f64)> {
    if k == 1 {
        return vec![(0.0, 1.0)];
    }
    // Probabilists' Hermite recurrence: off-diagonal √i.
    let j = DMatrix::from_fn(k, k, |a, b| if a + 1 == b || b + 1 == a { ((a.max(b)) as f64).sqrt() } else { 0.0 });
    let e = SymmetricEigen::new(j);
    let mut out: Vec<(f64, f64)> = (0..k).map(|i| (e.eigenvalues[i], e.eigenvectors[(0, i)].powi(2))).collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

impl Problem<'_> {
    fn log_f(&self, y: f64, mu: f64, disp: f64) -> f64 {
        match self.family {
            Family::Binomial => {
                if y == 1.0 {
                    mu.ln()
                } else {
                    (1.0 - mu).ln()
                }
            }
            Family::Gamma => {
                let shape = 1.0 / disp;
                let scale = mu * disp;
                (shape - 1.0) * y.ln() - y / scale - ln_gamma(shape) - shape * scale.ln()
            }
            Family::Gaussian => unreachable!("gaussian mixed models are not offered"),
        }
    }

    fn mu(&self, eta: f64) -> f64 {
        let m = self.link.inverse(eta);
        if self.family == Family::Binomial {
            m.clamp(1e-15, 1.0 - 1e-15)
        } else {
            m
        }
    }

    /// PIRLS weight (dμ/dη)² / V(μ).
    fn weight(&self, eta: f64) -> f64 {
        let g = self.link.mu_eta(eta);
        let mu = self.mu(eta);
        let v = match self.family {
            Family::Binomial => mu * (1.0 - mu),
            _ => mu * mu,
        };
        g * g / v
    }

    /// Conditional mode of u for group `rows` given the fixed linear predictor `xb`.
    fn mode(&self, rows: &[usize], xb: &DVector<f64>, sigma: f64) -> f64 {
        let y = &self.d.y;
        let pen = |u: f64| rows.iter().map(|&i| self.family.unit_deviance(y[i], self.mu(xb[i] + sigma * u))).sum::<f64>() + u * u;
        let mut u = 0.0;
        for _ in 0..100 {
            // Fisher-scoring step on the penalised deviance (as PIRLS).
            let (mut grad, mut info) = (u, 1.0);
            for &i in rows {
                let eta = xb[i] + sigma * u;
                let mu = self.mu(eta);
                let g = self.link.mu_eta(eta);
                let v = match self.family {
                    Family::Binomial => mu * (1.0 - mu),
                    _ => mu * mu,
                };
                grad -= sigma * (y[i] - mu) * g / v;
                info += sigma * sigma * g * g / v;
            }
            let mut step = grad / info;
            let f0 = pen(u);
            let mut accepted = false;
            for _ in 0..30 {
                if pen(u - step) <= f0 + 1e-14 * f0.abs() {
                    accepted = true;
                    break;
                }
                step *= 0.5;
            }
            if !accepted {
                break;
            }
            u -= step;
            if step.abs() < 1e-12 {
                break;
            }
        }
        u
    }

    /// −2 log L at (β, σ).
    fn objective(&self, beta: &DVector<f64>, sigma: f64) -> f64 {
        let xb = &self.d.x * beta;
        let y = &self.d.y;
        let modes: Vec<f64> = self.groups.iter().map(|r| self.mode(r, &xb, sigma)).collect();
        let disp = match self.family {
            Family::Gamma => {
                let dev: f64 = self
                    .groups
                    .iter()
                    .zip(&modes)
                    .map(|(r, &u)| r.iter().map(|&i| self.family.unit_deviance(y[i], self.mu(xb[i] + sigma * u))).sum::<f64>())
                    .sum();
                dev / y.len() as f64
            }
            _ => 1.0,
        };
        let mut total = if self.family == Family::Gamma { 2.0 } else { 0.0 };
        for (rows, &u) in self.groups.iter().zip(&modes) {
            let wsum: f64 = rows.iter().map(|&i| self.weight(xb[i] + sigma * u)).sum();
            let s = 1.0 / (1.0 + sigma * sigma * wsum).sqrt();
            if self.nodes.len() == 1 {
                let ll: f64 = rows.iter().map(|&i| self.log_f(y[i], self.mu(xb[i] + sigma * u), disp)).sum();
                total += -2.0 * ll + u * u - 2.0 * s.ln();
            } else {
                // log Σ_k ω_k exp(g(û + s z_k)) φ(û + s z_k) / φ(z_k), by log-sum-exp.
                let terms: Vec<f64> = self
                    .nodes
                    .iter()
                    .map(|&(z, w)| {
                        let uu = u + s * z;
                        let g: f64 = rows.iter().map(|&i| self.log_f(y[i], self.mu(xb[i] + sigma * uu), disp)).sum();
                        w.ln() + g - 0.5 * uu * uu + 0.5 * z * z
                    })
                    .collect();
                let m = terms.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let lse = m + terms.iter().map(|t| (t - m).exp()).sum::<f64>().ln();
                total += -2.0 * (lse + s.ln());
            }
        }
        total
    }
}

fn unpack(p: &DVector<f64>) -> (DVector<f64>, f64) {
    (p.rows(1, p.len() - 1).into_owned(), p[0])
}

/// Numerical gradient by central differences.
fn gradient(f: &dyn Fn(&DVector<f64>) -> f64, p: &DVector<f64>) -> DVector<f64> {
    DVector::from_fn(p.len(), |i, _| {
        let h = 1e-5 * (1.0 + p[i].abs());
        let (mut a, mut b) = (p.clone(), p.clone());
        a[i] += h;
        b[i] -= h;
        (f(&a) - f(&b)) / (2.0 * h)
    })
}

/// Numerical Hessian by central differences of the function.
fn hessian(f: &dyn Fn(&DVector<f64>) -> f64, p: &DVector<f64>) -> DMatrix<f64> {
    let n = p.len();
    let h: Vec<f64> = (0..n).map(|i| 1e-4 * (1.0 + p[i].abs())).collect();
    let f0 = f(p);
    let mut m = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in i..n {
            let e = |si: f64, sj: f64| {
                let mut q = p.clone();
                q[i] += si * h[i];
                q[j] += sj * h[j];
                f(&q)
            };
            let v = if i == j {
                (e(1.0, 0.0) - 2.0 * f0 + e(-1.0, 0.0)) / (h[i] * h[i])
            } else {
                (e(1.0, 1.0) - e(1.0, -1.0) - e(-1.0, 1.0) + e(-1.0, -1.0)) / (4.0 * h[i] * h[j])
            };
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
    m
}

/// BFGS with backtracking line search; returns the minimiser.
fn bfgs(f: &dyn Fn(&DVector<f64>) -> f64, mut p: DVector<f64>) -> Result<DVector<f64>, FitError> {
    let n = p.len();
    let mut hinv = DMatrix::<f64>::identity(n, n) * 0.1;
    let mut fx = f(&p);
    let mut g = gradient(f, &p);
    for it in 0..500 {
        // Central differences of −2 log L carry rounding noise ∝ |f|: scale the tolerance.
        if g.amax() < 1e-7 * (1.0 + fx.abs() / 1e2) {
            return Ok(p);
        }
        let mut dir = -(&hinv * &g);
        if dir.dot(&g) >= 0.0 {
            hinv = DMatrix::identity(n, n) * 0.1;
            dir = -&g * 0.1;
        }
        let mut t = 1.0;
        let mut next = &p + &dir * t;
        let mut fn_ = f(&next);
        // Armijo backtracking until f(next) <= the bound; a NaN (incomparable) also halves.
        while !matches!(fn_.partial_cmp(&(fx + 1e-4 * t * dir.dot(&g))), Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)) {
            t *= 0.5;
            if t < 1e-12 {
                // No further progress: accept the current point when the gradient is small.
                return if g.amax() < 1e-4 * (1.0 + fx.abs() / 1e2) { Ok(p) } else { Err(FitError::NotConverged(it)) };
            }
            next = &p + &dir * t;
            fn_ = f(&next);
        }
        let g_new = gradient(f, &next);
        let s = &next - &p;
        let yv = &g_new - &g;
        let sy = s.dot(&yv);
        if sy > 1e-12 {
            let rho = 1.0 / sy;
            let i = DMatrix::<f64>::identity(n, n);
            let a = &i - &s * yv.transpose() * rho;
            hinv = &a * &hinv * a.transpose() + &s * s.transpose() * rho;
        }
        p = next;
        fx = fn_;
        g = g_new;
    }
    // The numerical gradient's noise floor (the inner mode searches) can keep it just above
    // the tolerance: accept a point whose gradient is small on the looser scale.
    if g.amax() < 1e-4 * (1.0 + fx.abs() / 1e2) {
        return Ok(p);
    }
    Err(FitError::NotConverged(500))
}

/// Fits the random-intercept GLMM of `d` (which must carry groups) with `n_agq` points.
pub fn fit(d: &Design, family: Family, link: Link, n_agq: usize) -> Result<GlmmFit, FitError> {
    let (idx, labels) = d.groups.as_ref().ok_or(FitError::NoGroups)?;
    if family == Family::Gaussian {
        return Err(FitError::NoGroups);
    }
    let mut groups = vec![Vec::new(); labels.len()];
    for (i, &g) in idx.iter().enumerate() {
        groups[g].push(i);
    }
    let start = glm::fit(d, family, link)?;
    let prob = Problem { d, family, link, groups, nodes: gauss_hermite_normal(n_agq.max(1)) };
    let p = d.x.ncols();
    let mut init = DVector::zeros(p + 1);
    init[0] = 0.5f64.ln();
    for j in 0..p {
        init[j + 1] = start.coefficients[j].estimate;
    }
    // σ = exp(τ) keeps σ > 0, so a variance estimated at the boundary (σ → 0, what lme4 calls
    // a singular fit) is approached smoothly instead of oscillating around a kink at 0.
    let obj_tau = |q: &DVector<f64>| {
        let (b, t) = unpack(q);
        prob.objective(&b, t.exp())
    };
    let mut opt = bfgs(&obj_tau, init)?;
    opt[0] = opt[0].exp();
    let obj = |q: &DVector<f64>| {
        let (b, s) = unpack(q);
        prob.objective(&b, s.abs())
    };
    let singular = opt[0] < 1e-4;
    let cov = if singular {
        // At the boundary: σ = 0 and the fixed effects' curvature with σ held there.
        opt[0] = 0.0;
        let fb = |b: &DVector<f64>| prob.objective(b, 0.0);
        let b0 = opt.rows(1, p).into_owned();
        glm::spd_inverse(&hessian(&fb, &b0)).ok_or_else(|| FitError::RankDeficient("the mixed-model Hessian is singular".into()))? * 2.0
    } else {
        let h = hessian(&obj, &opt);
        let cov_all = glm::spd_inverse(&h).ok_or_else(|| FitError::RankDeficient("the mixed-model Hessian is singular".into()))? * 2.0;
        cov_all.view((1, 1), (p, p)).into_owned()
    };
    let (beta, sigma) = unpack(&opt);
    let dev = prob.objective(&beta, sigma);
    let scale = match family {
        Family::Gamma => {
            let xb = &d.x * &beta;
            let (mut pwrss, y) = (0.0, &d.y);
            for rows in &prob.groups {
                let u = prob.mode(rows, &xb, sigma);
                pwrss += u * u
                    + rows
                        .iter()
                        .map(|&i| {
                            let mu = prob.mu(xb[i] + sigma * u);
                            ((y[i] - mu) / mu).powi(2)
                        })
                        .sum::<f64>();
            }
            (pwrss / y.len() as f64).sqrt()
        }
        _ => 1.0,
    };
    let n = d.y.len();
    let k = (p + 1 + family.estimates_dispersion() as usize) as f64;
    Ok(GlmmFit {
        family,
        link,
        n,
        coefficients: wald_rows(&d.names, &beta, &cov, None),
        covariance: cov.clone(),
        variance: sigma * sigma * scale * scale,
        variance_linear_predictor: sigma * sigma,
        sigma: scale,
        n_groups: labels.len(),
        log_likelihood: -dev / 2.0,
        aic: dev + 2.0 * k,
        bic: dev + k * (n as f64).ln(),
        n_agq: n_agq.max(1),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_hermite_integrates_normal_moments() {
        let r = gauss_hermite_normal(10);
        let m = |k: i32| r.iter().map(|(z, w)| w * z.powi(k)).sum::<f64>();
        assert!((m(0) - 1.0).abs() < 1e-12);
        assert!(m(1).abs() < 1e-12);
        assert!((m(2) - 1.0).abs() < 1e-12);
        assert!((m(4) - 3.0).abs() < 1e-10);
        assert!((m(8) - 105.0).abs() < 1e-7);
    }
}
