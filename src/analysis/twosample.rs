//! Two-sample tests of thesis Table 10: Levene's test for equal variances, Student's and
//! Welch's t-tests, and the pooled two-proportion z-test.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor, Normal, StudentsT};

/// Centre of Levene's deviations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LeveneCenter {
    /// Original Levene / SPSS.
    Mean,
    /// Brown–Forsythe (R `car::leveneTest` default).
    Median,
}

/// Levene's F test over groups.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Levene {
    /// F statistic.
    pub f: f64,
    /// Numerator df (groups − 1).
    pub df1: usize,
    /// Denominator df (N − groups).
    pub df2: usize,
    /// p-value.
    pub p_value: f64,
}

fn var(v: &[f64]) -> f64 {
    let m = mean(v);
    v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() as f64 - 1.0)
}

use crate::base::stats::mean;
pub use crate::base::stats::median;

/// Levene's test: one-way ANOVA on |y − centre(group)|; `None` without at least two groups
/// and more values than groups (no degrees of freedom).
pub fn levene(groups: &[&[f64]], center: LeveneCenter) -> Option<Levene> {
    let n_all: usize = groups.iter().map(|g| g.len()).sum();
    if groups.len() < 2 || n_all <= groups.len() || groups.iter().any(|g| g.is_empty()) {
        return None;
    }
    let z: Vec<Vec<f64>> = groups
        .iter()
        .map(|g| {
            let c = match center {
                LeveneCenter::Mean => mean(g),
                LeveneCenter::Median => median(g),
            };
            g.iter().map(|x| (x - c).abs()).collect()
        })
        .collect();
    let k = z.len();
    let n: usize = z.iter().map(|g| g.len()).sum();
    let grand = z.iter().flatten().sum::<f64>() / n as f64;
    let between: f64 = z.iter().map(|g| g.len() as f64 * (mean(g) - grand).powi(2)).sum();
    let within: f64 = z
        .iter()
        .map(|g| {
            let m = mean(g);
            g.iter().map(|x| (x - m).powi(2)).sum::<f64>()
        })
        .sum();
    let (df1, df2) = (k - 1, n - k);
    // No spread within groups: F is 0 when the groups agree too, else unbounded.
    let f = if within > 0.0 {
        (between / df1 as f64) / (within / df2 as f64)
    } else if between > 0.0 {
        f64::INFINITY
    } else {
        0.0
    };
    let p = if f.is_finite() { FisherSnedecor::new(df1 as f64, df2 as f64).expect("df > 0").sf(f) } else { 0.0 };
    Some(Levene { f, df1, df2, p_value: p })
}

/// A two-sample t-test (group 1 minus group 2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TTest {
    /// t statistic.
    pub t: f64,
    /// Degrees of freedom.
    pub df: f64,
    /// Two-sided p-value.
    pub p_value: f64,
    /// Mean difference.
    pub mean_difference: f64,
    /// Standard error of the difference.
    pub std_error: f64,
    /// Lower 95 % bound of the difference.
    pub ci_low: f64,
    /// Upper 95 % bound.
    pub ci_high: f64,
}

/// Student's (`equal_var`) or Welch's t-test; `None` when the difference has no variance
/// (both groups constant) or a group has fewer than two values.
pub fn t_test(a: &[f64], b: &[f64], equal_var: bool) -> Option<TTest> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (n1, n2) = (a.len() as f64, b.len() as f64);
    let (v1, v2) = (var(a), var(b));
    let diff = mean(a) - mean(b);
    let (se, df) = if equal_var {
        let sp = ((n1 - 1.0) * v1 + (n2 - 1.0) * v2) / (n1 + n2 - 2.0);
        ((sp * (1.0 / n1 + 1.0 / n2)).sqrt(), n1 + n2 - 2.0)
    } else {
        let (s1, s2) = (v1 / n1, v2 / n2);
        ((s1 + s2).sqrt(), (s1 + s2).powi(2) / (s1 * s1 / (n1 - 1.0) + s2 * s2 / (n2 - 1.0)))
    };
    if !(se > 0.0 && se.is_finite() && df.is_finite() && df > 0.0) {
        return None;
    }
    let t = diff / se;
    let dist = StudentsT::new(0.0, 1.0, df).expect("df > 0");
    let q = dist.inverse_cdf(0.975);
    Some(TTest { t, df, p_value: 2.0 * dist.cdf(-t.abs()), mean_difference: diff, std_error: se, ci_low: diff - q * se, ci_high: diff + q * se })
}

/// Pooled two-proportion z-test of successes x out of n.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PropTest {
    /// z statistic.
    pub z: f64,
    /// Two-sided p-value.
    pub p_value: f64,
    /// p̂1 − p̂2.
    pub difference: f64,
}

/// The pooled two-proportion z-test (statsmodels `proportions_ztest`).
pub fn two_proportion_z(x1: u64, n1: u64, x2: u64, n2: u64) -> PropTest {
    let (p1, p2) = (x1 as f64 / n1 as f64, x2 as f64 / n2 as f64);
    let p = (x1 + x2) as f64 / (n1 + n2) as f64;
    let se = (p * (1.0 - p) * (1.0 / n1 as f64 + 1.0 / n2 as f64)).sqrt();
    let z = if se > 0.0 { (p1 - p2) / se } else { 0.0 };
    PropTest { z, p_value: 2.0 * Normal::standard().cdf(-z.abs()), difference: p1 - p2 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportion_test_by_hand() {
        // 93/100 vs 100/100: p̄ = 0.965, se = sqrt(.965·.035·.02) = 0.025990...
        let t = two_proportion_z(93, 100, 100, 100);
        let se = (0.965f64 * 0.035 * 0.02).sqrt();
        assert!((t.z - (-0.07 / se)).abs() < 1e-12);
        assert!(t.p_value < 0.01);
    }
}
