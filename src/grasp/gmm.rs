//! Full-covariance Gaussian mixture models by expectation–maximisation, with scikit-learn's
//! `GaussianMixture` semantics (reference/algorithms.md): k-means initialisation, covariance
//! regularisation `reg_covar` added to every diagonal, convergence when the mean
//! log-likelihood per sample changes by less than `tol`, max-shifted log-sum-exp in the
//! E-step, several seeded restarts keeping the best likelihood. The number of components is
//! chosen by BIC = −2 log L + p ln n, p = K·d(d+1)/2 + K·d + (K − 1) (thesis §2.7.2).
//!
//! Written here rather than taken from linfa-clustering: its GMM has no BIC or score, no
//! max-shifted log-sum-exp, and its `n_runs` does not re-initialise (reference/algorithms.md).

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// EM settings (scikit-learn's defaults, plus restarts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GmmSettings {
    /// Convergence threshold on the change of the mean log-likelihood per sample.
    pub tol: f64,
    /// Added to each covariance diagonal.
    pub reg_covar: f64,
    /// EM iterations per restart.
    pub max_iter: usize,
    /// Seeded restarts per K.
    pub n_init: usize,
}

impl Default for GmmSettings {
    fn default() -> Self {
        Self { tol: 1e-3, reg_covar: 1e-6, max_iter: 100, n_init: 3 }
    }
}

/// A fitted mixture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gmm {
    /// Component weights (sum 1).
    pub weights: Vec<f64>,
    /// Component means.
    pub means: Vec<Vec<f64>>,
    /// Component covariances, row-major d × d.
    pub covariances: Vec<Vec<f64>>,
    /// Dimension.
    pub dim: usize,
}

/// Why a mixture could not be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GmmError {
    /// More components than points.
    #[error("{k} components need at least {k} points, got {n}")]
    TooFewPoints {
        /// Components.
        k: usize,
        /// Points.
        n: usize,
    },
    /// A covariance lost positive definiteness even after regularisation.
    #[error("a covariance matrix is not positive definite")]
    Degenerate,
}

struct Comp {
    mean: DVector<f64>,
    /// The Cholesky factor L (built once per E-step, not once per point).
    l: DMatrix<f64>,
    log_norm: f64,
}

fn components(g: &Gmm) -> Result<Vec<Comp>, GmmError> {
    let d = g.dim;
    g.means
        .iter()
        .zip(&g.covariances)
        .map(|(m, c)| {
            let cov = DMatrix::from_row_slice(d, d, c);
            let chol = Cholesky::<f64, Dyn>::new(cov).ok_or(GmmError::Degenerate)?;
            let l = chol.l();
            let log_det: f64 = 2.0 * l.diagonal().iter().map(|v| v.ln()).sum::<f64>();
            Ok(Comp { mean: DVector::from_vec(m.clone()), l, log_norm: -0.5 * (d as f64 * (2.0 * std::f64::consts::PI).ln() + log_det) })
        })
        .collect()
}

/// log N(x; μ, Σ) + log w for every component into `out`, with `diff` as scratch (no
/// allocation per point; the arithmetic of x − μ, L⁻¹(x − μ) and its squared norm as before).
fn log_densities_into(comps: &[Comp], lw: &[f64], x: &DVector<f64>, diff: &mut DVector<f64>, out: &mut Vec<f64>) {
    out.clear();
    for (c, w) in comps.iter().zip(lw) {
        diff.copy_from(x);
        *diff -= &c.mean;
        // L has a positive diagonal (its Cholesky succeeded), so the solve cannot fail.
        let solved = solve_lower(&c.l, diff.as_mut_slice());
        let ld = if solved { c.log_norm - 0.5 * diff.norm_squared() } else { f64::NEG_INFINITY };
        out.push(ld + w);
    }
}

/// Solves L·z = b in place for lower-triangular `l` (column-major), with nalgebra's
/// `solve_lower_triangular_mut` arithmetic step for step (coefficient by division, then the
/// column's axpy `y = (−c·l)·1 + 1·y`), so the results are the same bit for bit, without its
/// per-call view and stride overhead. False on a zero diagonal.
fn solve_lower(l: &DMatrix<f64>, b: &mut [f64]) -> bool {
    let d = b.len();
    let m = l.as_slice();
    for i in 0..d {
        let diag = m[i + i * d];
        if diag == 0.0 {
            return false;
        }
        let coeff = b[i] / diag;
        b[i] = coeff;
        let col = &m[i * d..(i + 1) * d];
        for j in i + 1..d {
            b[j] += -coeff * col[j];
        }
    }
    true
}

fn logsumexp(v: &[f64]) -> f64 {
    let m = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    m + v.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

impl Gmm {
    /// Total log-likelihood of `data`.
    pub fn log_likelihood(&self, data: &[DVector<f64>]) -> Result<f64, GmmError> {
        let comps = components(self)?;
        let lw: Vec<f64> = self.weights.iter().map(|w| w.ln()).collect();
        let (mut diff, mut lp) = (DVector::zeros(self.dim), Vec::with_capacity(comps.len()));
        Ok(data
            .iter()
            .map(|x| {
                log_densities_into(&comps, &lw, x, &mut diff, &mut lp);
                logsumexp(&lp)
            })
            .sum())
    }

    /// Free parameters of a full-covariance mixture.
    pub fn n_parameters(&self) -> usize {
        let (k, d) = (self.weights.len(), self.dim);
        k * d * (d + 1) / 2 + k * d + k - 1
    }

    /// BIC on `data`.
    pub fn bic(&self, data: &[DVector<f64>]) -> Result<f64, GmmError> {
        Ok(-2.0 * self.log_likelihood(data)? + self.n_parameters() as f64 * (data.len() as f64).ln())
    }

    /// One draw from the mixture.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> DVector<f64> {
        self.sample_scaled(1.0, rng)
    }

    /// A draw with each component's spread scaled by `spread` (covariances by its square):
    /// below 1 the draws keep nearer the components' means.
    pub fn sample_scaled<R: Rng + ?Sized>(&self, spread: f64, rng: &mut R) -> DVector<f64> {
        let u: f64 = rng.random();
        let mut acc = 0.0;
        let mut k = self.weights.len() - 1;
        for (i, w) in self.weights.iter().enumerate() {
            acc += w;
            if u < acc {
                k = i;
                break;
            }
        }
        let d = self.dim;
        let cov = DMatrix::from_row_slice(d, d, &self.covariances[k]);
        let l = Cholesky::new(cov).map(|c| c.l()).unwrap_or_else(|| DMatrix::identity(d, d) * 1e-6);
        let z = DVector::from_fn(d, |_, _| StandardNormal.sample(rng));
        DVector::from_vec(self.means[k].clone()) + l * z * spread
    }

    /// A draw from the mixture truncated to the box [lo, hi] (rejection sampling). After
    /// `max_tries` rejections it returns a uniform draw in the box, so it never leaves it.
    pub fn sample_truncated<R: Rng + ?Sized>(&self, lo: &[f64], hi: &[f64], max_tries: usize, rng: &mut R) -> DVector<f64> {
        self.sample_truncated_scaled(lo, hi, 1.0, max_tries, rng)
    }

    /// [`Gmm::sample_truncated`] with the components' spread scaled ([`Gmm::sample_scaled`]).
    pub fn sample_truncated_scaled<R: Rng + ?Sized>(&self, lo: &[f64], hi: &[f64], spread: f64, max_tries: usize, rng: &mut R) -> DVector<f64> {
        for _ in 0..max_tries {
            let x = self.sample_scaled(spread, rng);
            if x.iter().zip(lo.iter().zip(hi)).all(|(v, (l, h))| v >= l && v <= h) {
                return x;
            }
        }
        DVector::from_fn(self.dim, |i, _| lo[i] + (hi[i] - lo[i]) * rng.random::<f64>())
    }
}

/// k-means++ seeding followed by Lloyd iterations: hard assignments to start EM from.
fn kmeans<R: Rng>(data: &[DVector<f64>], k: usize, rng: &mut R) -> Vec<usize> {
    let n = data.len();
    let mut centres = vec![data[rng.random_range(0..n)].clone()];
    while centres.len() < k {
        let d2: Vec<f64> = data.iter().map(|x| centres.iter().map(|c| (x - c).norm_squared()).fold(f64::INFINITY, f64::min)).collect();
        let total: f64 = d2.iter().sum();
        let mut u = rng.random::<f64>() * total;
        let mut pick = n - 1;
        for (i, v) in d2.iter().enumerate() {
            if u < *v {
                pick = i;
                break;
            }
            u -= v;
        }
        centres.push(data[pick].clone());
    }
    let mut labels = vec![0usize; n];
    for _ in 0..100 {
        let mut changed = false;
        for (i, x) in data.iter().enumerate() {
            let best = (0..k).min_by(|a, b| (x - &centres[*a]).norm_squared().total_cmp(&(x - &centres[*b]).norm_squared())).expect("k > 0");
            if labels[i] != best {
                labels[i] = best;
                changed = true;
            }
        }
        for (c, centre) in centres.iter_mut().enumerate() {
            let members: Vec<&DVector<f64>> = data.iter().zip(&labels).filter(|(_, l)| **l == c).map(|(x, _)| x).collect();
            if !members.is_empty() {
                *centre = members.iter().fold(DVector::zeros(x_dim(data)), |a, x| a + *x) / members.len() as f64;
            }
        }
        if !changed {
            break;
        }
    }
    labels
}

fn x_dim(data: &[DVector<f64>]) -> usize {
    data.first().map_or(0, |x| x.len())
}

/// M-step from responsibilities `resp` (n × k).
fn m_step(data: &[DVector<f64>], resp: &DMatrix<f64>, reg: f64) -> Gmm {
    let (n, k, d) = (data.len(), resp.ncols(), x_dim(data));
    let mut g = Gmm { weights: Vec::with_capacity(k), means: Vec::with_capacity(k), covariances: Vec::with_capacity(k), dim: d };
    // Components are independent: fitted in parallel, collected in order.
    let fitted: Vec<(f64, Vec<f64>, Vec<f64>)> = (0..k)
        .into_par_iter()
        .map(|c| {
            let nk: f64 = resp.column(c).sum() + 10.0 * f64::EPSILON;
            // In place, element by element, in the order of `Σ r·x` and `Σ r·(x − μ)(x − μ)ᵀ` as
            // vector expressions would evaluate them (so the fits are the same bit for bit).
            let mut mean = DVector::zeros(d);
            for (i, x) in data.iter().enumerate() {
                let r = resp[(i, c)];
                for j in 0..d {
                    mean[j] += x[j] * r;
                }
            }
            mean /= nk;
            let mut cov = DMatrix::zeros(d, d);
            let mut diff = DVector::zeros(d);
            for (i, x) in data.iter().enumerate() {
                let r = resp[(i, c)];
                diff.copy_from(x);
                diff -= &mean;
                // The lower triangle only: (x_a·x_b)·r is (x_b·x_a)·r bit for bit.
                for b in 0..d {
                    for a in b..d {
                        cov[(a, b)] += diff[a] * diff[b] * r;
                    }
                }
            }
            for b in 0..d {
                for a in b + 1..d {
                    cov[(b, a)] = cov[(a, b)];
                }
            }
            cov /= nk;
            for j in 0..d {
                cov[(j, j)] += reg;
            }
            (nk, mean.iter().copied().collect(), cov.transpose().iter().copied().collect())
        })
        .collect();
    for (nk, mean, cov) in fitted {
        g.weights.push(nk / n as f64);
        g.means.push(mean);
        g.covariances.push(cov);
    }
    let s: f64 = g.weights.iter().sum();
    g.weights.iter_mut().for_each(|w| *w /= s);
    g
}

/// Fits a K-component mixture with `settings.n_init` seeded restarts; returns the best fit and
/// its total log-likelihood.
pub fn fit<R: Rng>(data: &[DVector<f64>], k: usize, settings: &GmmSettings, rng: &mut R) -> Result<(Gmm, f64), GmmError> {
    let n = data.len();
    if k == 0 || n < k {
        return Err(GmmError::TooFewPoints { k, n });
    }
    let mut best: Option<(Gmm, f64)> = None;
    for _ in 0..settings.n_init.max(1) {
        let labels = kmeans(data, k, rng);
        let mut resp = DMatrix::from_fn(n, k, |i, c| (labels[i] == c) as u8 as f64);
        let mut g = m_step(data, &resp, settings.reg_covar);
        let mut prev = f64::NEG_INFINITY;
        let mut ll = f64::NEG_INFINITY;
        for _ in 0..settings.max_iter {
            // E-step with log-sum-exp.
            let comps = components(&g)?;
            let lw: Vec<f64> = g.weights.iter().map(|w| w.ln()).collect();
            let mut total = 0.0;
            // Every point's log densities in parallel (row i of `all`), then the sums in
            // point order: the same numbers at any thread count.
            let mut all = vec![0.0; n * k];
            all.par_chunks_mut(k).zip(data.par_iter()).for_each_init(
                || (DVector::zeros(g.dim), Vec::with_capacity(k)),
                |(diff, lp), (row, x)| {
                    log_densities_into(&comps, &lw, x, diff, lp);
                    row.copy_from_slice(lp);
                },
            );
            for (i, lp) in all.chunks(k).enumerate() {
                let norm = logsumexp(lp);
                total += norm;
                for c in 0..k {
                    resp[(i, c)] = (lp[c] - norm).exp();
                }
            }
            ll = total;
            g = m_step(data, &resp, settings.reg_covar);
            if (total / n as f64 - prev).abs() < settings.tol {
                break;
            }
            prev = total / n as f64;
        }
        let ll_final = g.log_likelihood(data).unwrap_or(ll);
        if best.as_ref().is_none_or(|b| ll_final > b.1) {
            best = Some((g, ll_final));
        }
    }
    best.ok_or(GmmError::Degenerate)
}

/// Fits K = k_min..=k_max and keeps the K with the lowest BIC; returns it with every (K, BIC).
pub fn select_by_bic<R: Rng>(
    data: &[DVector<f64>],
    k_min: usize,
    k_max: usize,
    settings: &GmmSettings,
    rng: &mut R,
) -> Result<(Gmm, Vec<(usize, f64)>), GmmError> {
    let ks: Vec<usize> = (k_min.max(1)..=k_max).collect();
    select_by_bic_over(data, &ks, settings, rng)
}

/// Fits every K of `ks` (those ≤ the number of points) and keeps the lowest BIC; returns it
/// with every (K, BIC). A sparse grid of K keeps large mixtures affordable.
pub fn select_by_bic_over<R: Rng>(data: &[DVector<f64>], ks: &[usize], settings: &GmmSettings, rng: &mut R) -> Result<(Gmm, Vec<(usize, f64)>), GmmError> {
    let k_min = ks.iter().copied().min().unwrap_or(1);
    let mut scores = Vec::new();
    let mut best: Option<(Gmm, f64)> = None;
    for &k in ks.iter().filter(|&&k| k >= 1 && k <= data.len()) {
        let (g, _) = fit(data, k, settings, rng)?;
        let b = g.bic(data)?;
        scores.push((k, b));
        if best.as_ref().is_none_or(|x| b < x.1) {
            best = Some((g, b));
        }
    }
    best.map(|(g, _)| (g, scores)).ok_or(GmmError::TooFewPoints { k: k_min, n: data.len() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64;

    /// 1,200 points from 0.3·N((0, 0), diag(1, 0.25)) + 0.7·N((6, 3), [[1, 0.6], [0.6, 1]]).
    fn two_blobs(seed: u64) -> Vec<DVector<f64>> {
        let truth = Gmm {
            weights: vec![0.3, 0.7],
            means: vec![vec![0.0, 0.0], vec![6.0, 3.0]],
            covariances: vec![vec![1.0, 0.0, 0.0, 0.25], vec![1.0, 0.6, 0.6, 1.0]],
            dim: 2,
        };
        let mut rng = Pcg64::seed_from_u64(seed);
        (0..1200).map(|_| truth.sample(&mut rng)).collect()
    }

    #[test]
    fn em_recovers_a_known_two_component_mixture() {
        let data = two_blobs(1);
        let (g, _) = fit(&data, 2, &GmmSettings::default(), &mut Pcg64::seed_from_u64(2)).unwrap();
        let big = if g.weights[0] > g.weights[1] { 0 } else { 1 };
        let small = 1 - big;
        assert!((g.weights[big] - 0.7).abs() < 0.04, "{:?}", g.weights);
        assert!((g.means[big][0] - 6.0).abs() < 0.15 && (g.means[big][1] - 3.0).abs() < 0.15, "{:?}", g.means);
        assert!(g.means[small][0].abs() < 0.15 && g.means[small][1].abs() < 0.15);
        let c = &g.covariances[big];
        assert!((c[1] - 0.6).abs() < 0.12 && (c[0] - 1.0).abs() < 0.15, "{c:?}");
        assert!((g.covariances[small][3] - 0.25).abs() < 0.06);
    }

    #[test]
    fn bic_picks_two_components() {
        let data = two_blobs(3);
        let (g, scores) = select_by_bic(&data, 1, 5, &GmmSettings::default(), &mut Pcg64::seed_from_u64(4)).unwrap();
        assert_eq!(g.weights.len(), 2, "BIC scores {scores:?}");
        assert_eq!(scores.len(), 5);
        assert_eq!(g.n_parameters(), 2 * 3 + 2 * 2 + 1);
    }

    #[test]
    fn truncated_sampling_never_leaves_its_box_and_is_seeded() {
        let data = two_blobs(5);
        let (g, _) = fit(&data, 2, &GmmSettings::default(), &mut Pcg64::seed_from_u64(6)).unwrap();
        let (lo, hi) = ([4.0, 2.0], [5.0, 2.5]);
        let mut rng = Pcg64::seed_from_u64(7);
        let xs: Vec<DVector<f64>> = (0..2000).map(|_| g.sample_truncated(&lo, &hi, 50, &mut rng)).collect();
        assert!(xs.iter().all(|x| x[0] >= 4.0 && x[0] <= 5.0 && x[1] >= 2.0 && x[1] <= 2.5));
        let again: Vec<DVector<f64>> = {
            let mut rng = Pcg64::seed_from_u64(7);
            (0..2000).map(|_| g.sample_truncated(&lo, &hi, 50, &mut rng)).collect()
        };
        assert_eq!(xs, again);
        // Same seed, same fit.
        let (g2, _) = fit(&data, 2, &GmmSettings::default(), &mut Pcg64::seed_from_u64(6)).unwrap();
        assert_eq!(g, g2);
    }
}
