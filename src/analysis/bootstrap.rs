//! The seeded percentile bootstrap the findings judge with: resamples of each sample drawn
//! independently with replacement, a statistic of their means per resample, its 95 %
//! percentile interval, and the share of resamples in which a claim holds. Same rows and seed,
//! same resamples.

/// Resamples in a check's bootstrap.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// The statistic of every bootstrap resample of each sample (drawn independently, with
/// replacement, each its own size), `stat` being a function of the samples' means; seeded by
/// `seed`, so the same rows give the same resamples. Non-finite statistics are kept (they
/// lie in no finite band).
pub fn bootstrap(samples: &[&[f64]], seed: u64, stat: impl Fn(&[f64]) -> f64) -> Vec<f64> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut means = vec![0.0; samples.len()];
    (0..BOOTSTRAP_RESAMPLES)
        .map(|_| {
            for (m, xs) in means.iter_mut().zip(samples) {
                let n = xs.len();
                *m = (0..n).map(|_| xs[rng.random_range(0..n)]).sum::<f64>() / n as f64;
            }
            stat(&means)
        })
        .collect()
}

/// The 95 % percentile interval of resampled statistics (their finite ones; NaN when none is).
pub fn percentile_interval(stats: &[f64]) -> (f64, f64) {
    let mut s: Vec<f64> = stats.iter().copied().filter(|v| v.is_finite()).collect();
    if s.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    s.sort_by(f64::total_cmp);
    let at = |q: f64| s[((q * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)];
    (at(0.025), at(0.975))
}

/// The 95 % percentile bootstrap interval of `stat` (as [`bootstrap`]).
pub fn bootstrap_interval(samples: &[&[f64]], seed: u64, stat: impl Fn(&[f64]) -> f64) -> (f64, f64) {
    percentile_interval(&bootstrap(samples, seed, stat))
}

/// The share of bootstrap resamples (as [`bootstrap`]) in which `holds` is true of the
/// samples' means.
pub fn bootstrap_share(samples: &[&[f64]], seed: u64, holds: impl Fn(&[f64]) -> bool) -> f64 {
    let s = bootstrap(samples, seed, |m| holds(m) as u8 as f64);
    s.iter().sum::<f64>() / s.len() as f64
}
