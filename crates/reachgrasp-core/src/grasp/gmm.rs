//! Full-covariance Gaussian mixture models by expectation–maximisation, with scikit-learn's
//! `GaussianMixture` semantics (sklearn/mixture/_gaussian_mixture.py and _base.py): k-means initialisation, covariance
//! regularisation `reg_covar` added to every diagonal, convergence when the mean
//! log-likelihood per sample changes by less than `tol`, max-shifted log-sum-exp in the
//! E-step, several seeded restarts keeping the best likelihood. The number of components is
//! chosen by BIC = −2 log L + p ln n, p = K·d(d+1)/2 + K·d + (K − 1) (thesis §2.7.2).
//!
//! Written here rather than taken from linfa-clustering: its GMM has no BIC or score, no
//! max-shifted log-sum-exp, and its `n_runs` does not re-initialise (read in linfa-clustering's
//! gaussian_mixture source).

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
    /// Added to each covariance's diagonal per dimension besides `reg_covar` (a lattice's
    /// cell variance; empty: none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub variance_floor: Vec<f64>,
    /// BIC selection stops once its minimum has held for this many further K, in the order
    /// the K are offered (None: every K is fitted). The curve past the stop is not needed to
    /// place the minimum, only to confirm it; a minimum at the last K fitted is still "no
    /// estimate" ([`select_by_bic_over`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bic_patience: Option<usize>,
}

impl Default for GmmSettings {
    fn default() -> Self {
        Self { tol: 1e-3, reg_covar: 1e-6, max_iter: 100, n_init: 3, variance_floor: Vec::new(), bic_patience: None }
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

/// The data twice, in the layouts the hot loops read: point-major (each point's coordinates
/// together) for k-means and the M-step, coordinate-major (one coordinate of every point
/// together) for the E-step, whose inner loops run across points and so vectorise. Every
/// point's arithmetic is the one the vector expressions `x − μ`, `L⁻¹(x − μ)`, `‖·‖²`,
/// `Σ r·x` would do, in the same order, so the fits are the same bit for bit whatever the
/// layout (the test `fits_match_the_vector_expressions_bit_for_bit` holds them to it).
struct Points {
    n: usize,
    d: usize,
    rows: Vec<f64>,
    cols: Vec<f64>,
}

impl Points {
    fn new(data: &[DVector<f64>]) -> Self {
        let (n, d) = (data.len(), x_dim(data));
        let rows: Vec<f64> = data.iter().flat_map(|x| x.iter().copied()).collect();
        let cols = (0..d).flat_map(|j| data.iter().map(move |x| x[j])).collect();
        Self { n, d, rows, cols }
    }

    fn row(&self, i: usize) -> &[f64] {
        &self.rows[i * self.d..(i + 1) * self.d]
    }

    fn col(&self, j: usize) -> &[f64] {
        &self.cols[j * self.n..(j + 1) * self.n]
    }
}

/// (x − c)·(x − c), summed in coordinate order from zero as `norm_squared` does.
fn dist2(x: &[f64], c: &[f64]) -> f64 {
    let mut s = 0.0;
    for (a, b) in x.iter().zip(c) {
        let v = a - b;
        s += v * v;
    }
    s
}

struct Comp {
    mean: Vec<f64>,
    /// The Cholesky factor L, column-major (built once per E-step, not once per point).
    l: Vec<f64>,
    log_norm: f64,
    /// No zero on L's diagonal (always so when the factorisation succeeded).
    solvable: bool,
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
            let solvable = l.diagonal().iter().all(|&v| v != 0.0);
            Ok(Comp { mean: m.clone(), l: l.as_slice().to_vec(), log_norm: -0.5 * (d as f64 * (2.0 * std::f64::consts::PI).ln() + log_det), solvable })
        })
        .collect()
}

/// Points per E-step block: its d × BLOCK scratch stays in L1.
const BLOCK: usize = 64;

/// log N(x; μ, Σ) + log w of points `start..start + len` for every component, into `out`
/// (row p: point start + p's K values); `b` is d × BLOCK scratch. Per point and component:
/// x − μ, the forward solve L·z = x − μ with nalgebra's `solve_lower_triangular_mut`
/// arithmetic (coefficient by division, then `b_j += −coeff·l_j`), ‖z‖² summed from zero,
/// and log_norm − ½‖z‖² + log w, the loops running across the block's points.
fn log_densities_block(comps: &[Comp], lw: &[f64], pts: &Points, start: usize, out: &mut [f64], b: &mut [f64]) {
    let (d, k) = (pts.d, comps.len());
    let len = out.len() / k.max(1);
    let mut maha = [0.0f64; BLOCK];
    for (c, (comp, w)) in comps.iter().zip(lw).enumerate() {
        if !comp.solvable {
            (0..len).for_each(|p| out[p * k + c] = f64::NEG_INFINITY + w);
            continue;
        }
        for j in 0..d {
            let (x, m) = (&pts.col(j)[start..start + len], comp.mean[j]);
            for (bp, xp) in b[j * BLOCK..j * BLOCK + len].iter_mut().zip(x) {
                *bp = xp - m;
            }
        }
        for i in 0..d {
            let diag = comp.l[i + i * d];
            let (head, tail) = b.split_at_mut((i + 1) * BLOCK);
            let bi = &mut head[i * BLOCK..i * BLOCK + len];
            bi.iter_mut().for_each(|v| *v /= diag);
            for j in i + 1..d {
                let lji = comp.l[j + i * d];
                let off = (j - i - 1) * BLOCK;
                for (bj, coeff) in tail[off..off + len].iter_mut().zip(bi.iter()) {
                    *bj += -coeff * lji;
                }
            }
        }
        maha[..len].iter_mut().for_each(|v| *v = 0.0);
        for j in 0..d {
            for (s, v) in maha[..len].iter_mut().zip(&b[j * BLOCK..j * BLOCK + len]) {
                *s += v * v;
            }
        }
        for (p, s) in maha[..len].iter().enumerate() {
            out[p * k + c] = (comp.log_norm - 0.5 * s) + w;
        }
    }
}

/// Every point's K log densities plus log weights (row i of the n × K result), blocks of
/// points in parallel: the same numbers at any thread count.
fn all_log_densities(comps: &[Comp], lw: &[f64], pts: &Points) -> Vec<f64> {
    let k = comps.len();
    let mut all = vec![0.0; pts.n * k];
    if k == 0 {
        return all;
    }
    all.par_chunks_mut(BLOCK * k)
        .enumerate()
        .for_each_init(|| vec![0.0; pts.d * BLOCK], |b, (blk, out)| log_densities_block(comps, lw, pts, blk * BLOCK, out, b));
    all
}

fn logsumexp(v: &[f64]) -> f64 {
    let m = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    m + v.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

/// Total log-likelihood: each point's log-sum-exp in parallel, summed in point order.
fn log_likelihood_of(g: &Gmm, pts: &Points) -> Result<f64, GmmError> {
    let comps = components(g)?;
    let lw: Vec<f64> = g.weights.iter().map(|w| w.ln()).collect();
    let all = all_log_densities(&comps, &lw, pts);
    let norms: Vec<f64> = all.par_chunks(comps.len().max(1)).map(logsumexp).collect();
    Ok(norms.iter().sum())
}

impl Gmm {
    /// Total log-likelihood of `data`.
    pub fn log_likelihood(&self, data: &[DVector<f64>]) -> Result<f64, GmmError> {
        log_likelihood_of(self, &Points::new(data))
    }

    /// Free parameters of a full-covariance mixture.
    pub fn n_parameters(&self) -> usize {
        let (k, d) = (self.weights.len(), self.dim);
        k * d * (d + 1) / 2 + k * d + k - 1
    }

    /// BIC on `data`.
    pub fn bic(&self, data: &[DVector<f64>]) -> Result<f64, GmmError> {
        self.bic_of(&Points::new(data))
    }

    fn bic_of(&self, pts: &Points) -> Result<f64, GmmError> {
        Ok(-2.0 * log_likelihood_of(self, pts)? + self.n_parameters() as f64 * (pts.n as f64).ln())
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
fn kmeans<R: Rng>(pts: &Points, k: usize, rng: &mut R) -> Vec<usize> {
    let (n, d) = (pts.n, pts.d);
    let mut centres: Vec<f64> = pts.row(rng.random_range(0..n)).to_vec();
    // Each point's squared distance to its nearest centre so far (the minimum is exact, so
    // updating it per new centre equals taking it over all centres).
    let mut d2: Vec<f64> = (0..n).map(|i| dist2(pts.row(i), &centres[..d])).collect();
    while centres.len() < k * d {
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
        centres.extend_from_slice(pts.row(pick));
        let c = &centres[centres.len() - d..];
        d2.par_iter_mut().enumerate().for_each(|(i, v)| *v = v.min(dist2(pts.row(i), c)));
    }
    let mut labels = vec![0usize; n];
    let mut sums = vec![0.0; k * d];
    let mut counts = vec![0usize; k];
    for _ in 0..100 {
        // The first nearest centre, as `min_by` picks it.
        let nearest: Vec<usize> = (0..n)
            .into_par_iter()
            .map(|i| {
                let x = pts.row(i);
                let mut best = (0, dist2(x, &centres[..d]));
                for c in 1..k {
                    let v = dist2(x, &centres[c * d..(c + 1) * d]);
                    if v.total_cmp(&best.1).is_lt() {
                        best = (c, v);
                    }
                }
                best.0
            })
            .collect();
        let changed = nearest != labels;
        labels = nearest;
        // Each centre the mean of its members, summed in point order from zero.
        sums.iter_mut().for_each(|v| *v = 0.0);
        counts.iter_mut().for_each(|v| *v = 0);
        for (i, &l) in labels.iter().enumerate() {
            counts[l] += 1;
            for (s, x) in sums[l * d..(l + 1) * d].iter_mut().zip(pts.row(i)) {
                *s += x;
            }
        }
        for c in 0..k {
            if counts[c] > 0 {
                for j in 0..d {
                    centres[c * d + j] = sums[c * d + j] / counts[c] as f64;
                }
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

/// Components fitted side by side in one M-step pass (lanes of one array, so the inner
/// loops vectorise across components while each component's sums keep point order).
const LANES: usize = 4;

/// One component's fit: (n_k, mean, row-major covariance).
type Fitted = (f64, Vec<f64>, Vec<f64>);

/// M-step from responsibilities `resp` (n × K, column-major: column c is component c's).
fn m_step(pts: &Points, resp: &[f64], k: usize, reg: f64, floor: &[f64]) -> Gmm {
    let (n, d) = (pts.n, pts.d);
    let pairs: Vec<(usize, usize)> = (0..d).flat_map(|b| (b..d).map(move |a| (a, b))).collect();
    let chunks: Vec<usize> = (0..k).step_by(LANES).collect();
    // Groups of LANES components in parallel, collected in order.
    let fitted: Vec<Vec<Fitted>> = chunks
        .into_par_iter()
        .map(|c0| {
            let lanes = LANES.min(k - c0);
            let r = |i: usize, l: usize| if l < lanes { resp[(c0 + l) * n + i] } else { 0.0 };
            // Unused lanes divide by one, not zero.
            let mut nk = [1.0f64; LANES];
            for (l, v) in nk.iter_mut().enumerate().take(lanes) {
                // `Σ r` from zero in point order, as nalgebra's column sum.
                *v = resp[(c0 + l) * n..(c0 + l + 1) * n].iter().fold(0.0, |a, b| a + b) + 10.0 * f64::EPSILON;
            }
            // mean_j = Σ x_j·r in point order, then / n_k.
            let mut mean = vec![[0.0f64; LANES]; d];
            for i in 0..n {
                let rl: [f64; LANES] = std::array::from_fn(|l| r(i, l));
                for (m, x) in mean.iter_mut().zip(pts.row(i)) {
                    for l in 0..LANES {
                        m[l] += x * rl[l];
                    }
                }
            }
            for m in mean.iter_mut() {
                for l in 0..LANES {
                    m[l] /= nk[l];
                }
            }
            // cov_ab = Σ (x_a − μ_a)(x_b − μ_b)·r over the lower triangle, in point order.
            let mut cov = vec![[0.0f64; LANES]; pairs.len()];
            let mut diff = vec![[0.0f64; LANES]; d];
            for i in 0..n {
                let rl: [f64; LANES] = std::array::from_fn(|l| r(i, l));
                for ((df, x), m) in diff.iter_mut().zip(pts.row(i)).zip(&mean) {
                    for l in 0..LANES {
                        df[l] = x - m[l];
                    }
                }
                for (acc, &(a, b)) in cov.iter_mut().zip(&pairs) {
                    for l in 0..LANES {
                        acc[l] += diff[a][l] * diff[b][l] * rl[l];
                    }
                }
            }
            (0..lanes)
                .map(|l| {
                    let mut full = vec![0.0; d * d];
                    for (acc, &(a, b)) in cov.iter().zip(&pairs) {
                        let v = if a != b {
                            acc[l] / nk[l]
                        } else if floor.is_empty() {
                            acc[l] / nk[l] + reg
                        } else {
                            acc[l] / nk[l] + reg + floor[a]
                        };
                        full[a * d + b] = v;
                        full[b * d + a] = v;
                    }
                    (nk[l], mean.iter().map(|m| m[l]).collect(), full)
                })
                .collect()
        })
        .collect();
    let mut g = Gmm { weights: Vec::with_capacity(k), means: Vec::with_capacity(k), covariances: Vec::with_capacity(k), dim: d };
    for (nk, mean, cov) in fitted.into_iter().flatten() {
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
    fit_points(&Points::new(data), k, settings, rng)
}

fn fit_points<R: Rng>(pts: &Points, k: usize, settings: &GmmSettings, rng: &mut R) -> Result<(Gmm, f64), GmmError> {
    let n = pts.n;
    if k == 0 || n < k {
        return Err(GmmError::TooFewPoints { k, n });
    }
    let mut best: Option<(Gmm, f64)> = None;
    let mut resp = vec![0.0; n * k];
    for _ in 0..settings.n_init.max(1) {
        let labels = kmeans(pts, k, rng);
        resp.iter_mut().for_each(|v| *v = 0.0);
        for (i, &l) in labels.iter().enumerate() {
            resp[l * n + i] = 1.0;
        }
        let mut g = m_step(pts, &resp, k, settings.reg_covar, &settings.variance_floor);
        let mut prev = f64::NEG_INFINITY;
        let mut ll = f64::NEG_INFINITY;
        for _ in 0..settings.max_iter {
            // E-step with log-sum-exp: the densities and each point's normaliser in parallel,
            // the total in point order.
            let comps = components(&g)?;
            let lw: Vec<f64> = g.weights.iter().map(|w| w.ln()).collect();
            let mut all = all_log_densities(&comps, &lw, pts);
            let norms: Vec<f64> = all
                .par_chunks_mut(k)
                .map(|lp| {
                    let norm = logsumexp(lp);
                    lp.iter_mut().for_each(|v| *v = (*v - norm).exp());
                    norm
                })
                .collect();
            for (i, row) in all.chunks(k).enumerate() {
                for (c, v) in row.iter().enumerate() {
                    resp[c * n + i] = *v;
                }
            }
            let total: f64 = norms.iter().fold(0.0, |a, b| a + b);
            ll = total;
            g = m_step(pts, &resp, k, settings.reg_covar, &settings.variance_floor);
            if (total / n as f64 - prev).abs() < settings.tol {
                break;
            }
            prev = total / n as f64;
        }
        let ll_final = log_likelihood_of(&g, pts).unwrap_or(ll);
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
/// with every (K, BIC) fitted. A sparse grid of K keeps large mixtures affordable; with
/// [`GmmSettings::bic_patience`] the fits stop once the minimum has held for that many further
/// K, and the curve returned ends there.
pub fn select_by_bic_over<R: Rng>(data: &[DVector<f64>], ks: &[usize], settings: &GmmSettings, rng: &mut R) -> Result<(Gmm, Vec<(usize, f64)>), GmmError> {
    let k_min = ks.iter().copied().min().unwrap_or(1);
    let mut scores = Vec::new();
    let mut best: Option<(Gmm, f64)> = None;
    let pts = Points::new(data);
    // K fitted since the current minimum.
    let mut since_best = 0;
    for &k in ks.iter().filter(|&&k| k >= 1 && k <= data.len()) {
        if settings.bic_patience.is_some_and(|p| since_best >= p) {
            break;
        }
        let (g, _) = fit_points(&pts, k, settings, rng)?;
        let b = g.bic_of(&pts)?;
        scores.push((k, b));
        if best.as_ref().is_none_or(|x| b < x.1) {
            best = Some((g, b));
            since_best = 0;
        } else {
            since_best += 1;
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
    fn the_search_stops_once_the_minimum_has_held_for_its_patience() {
        let data = two_blobs(3);
        let ks: Vec<usize> = (1..=12).collect();
        let all = select_by_bic_over(&data, &ks, &GmmSettings::default(), &mut Pcg64::seed_from_u64(4)).unwrap();
        let patient = GmmSettings { bic_patience: Some(3), ..GmmSettings::default() };
        let stopped = select_by_bic_over(&data, &ks, &patient, &mut Pcg64::seed_from_u64(4)).unwrap();
        // The same fits up to the stop (one stream, K in order), the same choice, and the
        // curve ends three K past its minimum.
        assert_eq!(stopped.0, all.0);
        assert_eq!(stopped.1[..], all.1[..stopped.1.len()]);
        assert_eq!(stopped.0.weights.len(), 2);
        assert_eq!(stopped.1.iter().map(|(k, _)| *k).collect::<Vec<_>>(), vec![1, 2, 3, 4, 5]);
        assert_eq!(all.1.len(), 12);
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

    /// EM written as plain nalgebra vector expressions, one point and one component at a
    /// time (the arithmetic the hot loops promise to keep): the oracle of
    /// `fits_match_the_vector_expressions_bit_for_bit`.
    mod reference {
        use super::super::{logsumexp, Gmm, GmmSettings};
        use nalgebra::{Cholesky, DMatrix, DVector};
        use rand::Rng;

        fn kmeans<R: Rng>(data: &[DVector<f64>], k: usize, rng: &mut R) -> Vec<usize> {
            let n = data.len();
            let mut centres = vec![data[rng.random_range(0..n)].clone()];
            while centres.len() < k {
                let d2: Vec<f64> = data.iter().map(|x| centres.iter().map(|c| (x - c).norm_squared()).fold(f64::INFINITY, f64::min)).collect();
                let mut u = rng.random::<f64>() * d2.iter().sum::<f64>();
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
                    let best = (0..k).min_by(|a, b| (x - &centres[*a]).norm_squared().total_cmp(&(x - &centres[*b]).norm_squared())).unwrap();
                    changed |= labels[i] != best;
                    labels[i] = best;
                }
                for (c, centre) in centres.iter_mut().enumerate() {
                    let members: Vec<&DVector<f64>> = data.iter().zip(&labels).filter(|(_, l)| **l == c).map(|(x, _)| x).collect();
                    if !members.is_empty() {
                        *centre = members.iter().fold(DVector::zeros(data[0].len()), |a, x| a + *x) / members.len() as f64;
                    }
                }
                if !changed {
                    break;
                }
            }
            labels
        }

        fn m_step(data: &[DVector<f64>], resp: &DMatrix<f64>, reg: f64) -> Gmm {
            let (n, d) = (data.len(), data[0].len());
            let mut g = Gmm { weights: vec![], means: vec![], covariances: vec![], dim: d };
            for c in 0..resp.ncols() {
                let nk: f64 = resp.column(c).sum() + 10.0 * f64::EPSILON;
                let mut mean = DVector::zeros(d);
                for (i, x) in data.iter().enumerate() {
                    mean += x * resp[(i, c)];
                }
                mean /= nk;
                let mut cov = DMatrix::zeros(d, d);
                for (i, x) in data.iter().enumerate() {
                    let diff = x - &mean;
                    cov += &diff * diff.transpose() * resp[(i, c)];
                }
                cov /= nk;
                for j in 0..d {
                    cov[(j, j)] += reg;
                }
                g.weights.push(nk / n as f64);
                g.means.push(mean.iter().copied().collect());
                g.covariances.push(cov.transpose().iter().copied().collect());
            }
            let s: f64 = g.weights.iter().sum();
            g.weights.iter_mut().for_each(|w| *w /= s);
            g
        }

        fn log_densities(g: &Gmm, x: &DVector<f64>) -> Vec<f64> {
            let d = g.dim;
            (0..g.weights.len())
                .map(|c| {
                    let l = Cholesky::new(DMatrix::from_row_slice(d, d, &g.covariances[c])).unwrap().l();
                    let log_det: f64 = 2.0 * l.diagonal().iter().map(|v| v.ln()).sum::<f64>();
                    let log_norm = -0.5 * (d as f64 * (2.0 * std::f64::consts::PI).ln() + log_det);
                    let z = l.solve_lower_triangular(&(x - DVector::from_vec(g.means[c].clone()))).unwrap();
                    (log_norm - 0.5 * z.norm_squared()) + g.weights[c].ln()
                })
                .collect()
        }

        pub fn log_likelihood(g: &Gmm, data: &[DVector<f64>]) -> f64 {
            data.iter().map(|x| logsumexp(&log_densities(g, x))).sum()
        }

        pub fn fit<R: Rng>(data: &[DVector<f64>], k: usize, s: &GmmSettings, rng: &mut R) -> (Gmm, f64) {
            let n = data.len();
            let mut best: Option<(Gmm, f64)> = None;
            for _ in 0..s.n_init {
                let labels = kmeans(data, k, rng);
                let mut resp = DMatrix::from_fn(n, k, |i, c| (labels[i] == c) as u8 as f64);
                let mut g = m_step(data, &resp, s.reg_covar);
                let mut prev = f64::NEG_INFINITY;
                for _ in 0..s.max_iter {
                    let mut total = 0.0;
                    for (i, x) in data.iter().enumerate() {
                        let lp = log_densities(&g, x);
                        let norm = logsumexp(&lp);
                        total += norm;
                        for c in 0..k {
                            resp[(i, c)] = (lp[c] - norm).exp();
                        }
                    }
                    g = m_step(data, &resp, s.reg_covar);
                    if (total / n as f64 - prev).abs() < s.tol {
                        break;
                    }
                    prev = total / n as f64;
                }
                let ll = log_likelihood(&g, data);
                if best.as_ref().is_none_or(|b| ll > b.1) {
                    best = Some((g, ll));
                }
            }
            best.unwrap()
        }
    }

    /// Six-dimensional data like a grasp region's (position and chart angles), from five
    /// blobs: the fit of the vectorised EM is the oracle's bit for bit, and so is the BIC.
    #[test]
    fn fits_match_the_vector_expressions_bit_for_bit() {
        let mut rng = Pcg64::seed_from_u64(11);
        let data: Vec<DVector<f64>> = (0..700)
            .map(|i| {
                let c = (i % 5) as f64;
                DVector::from_fn(6, |j, _| c * (j as f64 + 1.0) * 0.3 + rng.random::<f64>() * (0.5 + 0.1 * j as f64) + rng.random::<f64>() * 0.2)
            })
            .collect();
        let s = GmmSettings { n_init: 2, max_iter: 30, ..GmmSettings::default() };
        for k in [1, 3, 7] {
            let (ours, ll) = fit(&data, k, &s, &mut Pcg64::seed_from_u64(k as u64)).unwrap();
            let (theirs, ll_ref) = reference::fit(&data, k, &s, &mut Pcg64::seed_from_u64(k as u64));
            assert_eq!(ours, theirs, "K = {k}");
            assert_eq!(ll.to_bits(), ll_ref.to_bits(), "K = {k}");
            assert_eq!(ours.log_likelihood(&data).unwrap().to_bits(), reference::log_likelihood(&theirs, &data).to_bits());
        }
    }
}
