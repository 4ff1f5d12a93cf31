//! Tests for a shifted distribution between two independent samples, as the regression check
//! uses them: the two-sample Kolmogorov–Smirnov test (exact), Fisher's exact test of two
//! rates, Holm's step-down adjustment, and the Clopper–Pearson interval of a rate.
//!
//! statrs has the distributions (hypergeometric, beta) but not these tests, so they are
//! written here and checked against scipy 1.17 (`tests/fixtures/stats/shift.json`, made by
//! `tests/fixtures/stats/make_shift_fixtures.py`).

use serde::Serialize;
use statrs::distribution::{Beta, ContinuousCDF, Discrete, Hypergeometric};

/// A two-sample Kolmogorov–Smirnov test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KsTest {
    /// D = sup |F₁ − F₂| over the pooled values (ties handled as steps).
    pub d: f64,
    /// P(D ≥ d) under H₀, exact (conservative with ties, as scipy's `method="exact"`).
    pub p_value: f64,
}

/// Two-sided two-sample KS test of `a` against `b`; `None` if either is empty. The p-value
/// is exact for any sizes: the share of the C(n+m, n) monotone lattice paths from (0, 0) to
/// (n, m) that leave the band |i/n − j/m| < d (Hodges 1957), summed with normalised weights
/// so nothing overflows; O(n·m) time, O(m) memory.
pub fn ks_two_sample(a: &[f64], b: &[f64]) -> Option<KsTest> {
    let (n, m) = (a.len(), b.len());
    if n == 0 || m == 0 {
        return None;
    }
    let mut x = a.to_vec();
    let mut y = b.to_vec();
    x.sort_by(f64::total_cmp);
    y.sort_by(f64::total_cmp);
    // D over the pooled values: both CDFs right-continuous, stepped past every tie at once.
    let (mut i, mut j, mut h_max) = (0usize, 0usize, 0i128);
    let (n_i, m_i) = (n as i128, m as i128);
    while i < n || j < m {
        let v = match (x.get(i), y.get(j)) {
            (Some(&p), Some(&q)) => p.min(q),
            (Some(&p), None) => p,
            (None, Some(&q)) => q,
            (None, None) => break,
        };
        while i < n && x[i] <= v {
            i += 1;
        }
        while j < m && y[j] <= v {
            j += 1;
        }
        // |i/n − j/m| · n·m, an integer.
        h_max = h_max.max((i as i128 * m_i - j as i128 * n_i).abs());
    }
    let d = h_max as f64 / (n * m) as f64;
    if h_max == 0 {
        return Some(KsTest { d, p_value: 1.0 });
    }
    // w[j] after row i: the probability that a uniformly random path reaches (i, j) without
    // leaving the band (|i·m − j·n| < h_max).
    let inside = |i: usize, j: usize| (i as i128 * m_i - j as i128 * n_i).abs() < h_max;
    let mut w = vec![0.0f64; m + 1];
    w[0] = 1.0;
    for j in 1..=m {
        w[j] = if inside(0, j) { w[j - 1] } else { 0.0 };
    }
    for i in 1..=n {
        w[0] = if inside(i, 0) { w[0] } else { 0.0 };
        for j in 1..=m {
            w[j] = if inside(i, j) { (w[j] * i as f64 + w[j - 1] * j as f64) / (i + j) as f64 } else { 0.0 };
        }
    }
    Some(KsTest { d, p_value: (1.0 - w[m]).clamp(0.0, 1.0) })
}

/// Fisher's exact test of the 2×2 table [[a, b], [c, d]] (successes and failures of two
/// samples), two-sided: the probability, under the hypergeometric law of the table's first
/// cell given its margins, of every table no more likely than the observed one (with R's
/// relative tolerance 1e-7 for ties in likelihood).
pub fn fisher_exact(a: u64, b: u64, c: u64, d: u64) -> f64 {
    let (row1, col1, total) = (a + b, a + c, a + b + c + d);
    let Ok(h) = Hypergeometric::new(total, col1, row1) else {
        return 1.0;
    };
    let (lo, hi) = (row1.saturating_sub(total - col1), row1.min(col1));
    let observed = h.ln_pmf(a);
    let limit = observed + 1e-7f64.ln_1p();
    (lo..=hi).map(|x| h.ln_pmf(x)).filter(|&l| l <= limit).map(f64::exp).sum::<f64>().min(1.0)
}

/// Holm's step-down adjustment: adjusted p-values in the input's order (the family-wise
/// error rate is controlled when each is compared with α).
pub fn holm(p: &[f64]) -> Vec<f64> {
    let n = p.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| p[i].total_cmp(&p[j]));
    let mut out = vec![0.0; n];
    let mut running = 0.0f64;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((n - rank) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// The Clopper–Pearson (exact) interval of a rate of `k` in `n` at confidence `level`.
pub fn clopper_pearson(k: u64, n: u64, level: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let tail = (1.0 - level) / 2.0;
    let lo = if k == 0 { 0.0 } else { Beta::new(k as f64, (n - k + 1) as f64).map_or(0.0, |b| b.inverse_cdf(tail)) };
    let hi = if k == n { 1.0 } else { Beta::new((k + 1) as f64, (n - k) as f64).map_or(1.0, |b| b.inverse_cdf(1.0 - tail)) };
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ks_of_separated_samples_is_the_path_count() {
        // All of a below all of b: D = 1, and only the one path along the edge leaves the band
        // the other way too, so p = 2 / C(n+m, n).
        let t = ks_two_sample(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0, 7.0]).unwrap();
        assert_eq!(t.d, 1.0);
        assert!((t.p_value - 2.0 / 35.0).abs() < 1e-15, "{t:?}");
        let same = ks_two_sample(&[1.0, 2.0, 2.0], &[2.0, 1.0, 2.0]).unwrap();
        assert_eq!((same.d, same.p_value), (0.0, 1.0));
        assert!(ks_two_sample(&[], &[1.0]).is_none());
    }

    #[test]
    fn holm_steps_down_and_stays_monotone() {
        let adj = holm(&[0.01, 0.04, 0.03, 0.5]);
        for (a, e) in adj.iter().zip([0.04, 0.09, 0.09, 0.5]) {
            assert!((a - e).abs() < 1e-15, "{adj:?}");
        }
        assert_eq!(holm(&[0.6, 0.4]), vec![0.8, 0.8]);
    }

    #[test]
    fn fisher_of_a_symmetric_table_is_one() {
        assert!((fisher_exact(5, 5, 5, 5) - 1.0).abs() < 1e-12);
    }
}
