//! One study's comparison: every metric in every cell of every grouping, baseline against
//! the rerun, as one Holm family.

use std::collections::BTreeMap;

use serde::Serialize;

use super::{Config, Override, Provenance, StudyConfig};
use crate::analysis::shift::{fisher_exact, holm, ks_two_sample};
use crate::analysis::twosample::median;
use crate::analysis::{Col, Frame};

/// The verdict of one comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// No significant shift, or one below the effect floor.
    Same,
    /// Significant after Holm and at least the effect floor.
    Shifted,
    /// A cell present on one side only (the design changed).
    Missing,
    /// Too few values on a side to test (reported, outside the family).
    TooFew,
}

impl Verdict {
    fn word(self) -> &'static str {
        match self {
            Self::Same => "same",
            Self::Shifted => "SHIFTED",
            Self::Missing => "MISSING CELL",
            Self::TooFew => "too few",
        }
    }
}

/// Which test a metric gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Test {
    /// A continuous metric: two-sample Kolmogorov–Smirnov.
    Continuous,
    /// A 0/1 column: Fisher's exact test of the rates.
    Rate,
}

/// One metric in one cell.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// Metric (column).
    pub metric: String,
    /// The test.
    pub test: Test,
    /// The cell: `column=value` joined by `, `.
    pub cell: String,
    /// Values in the baseline and now.
    pub n_baseline: usize,
    /// Values now.
    pub n_now: usize,
    /// Baseline median (continuous) or rate.
    pub baseline: Option<f64>,
    /// Median or rate now.
    pub now: Option<f64>,
    /// KS D, or the rate's change (now − baseline).
    pub statistic: Option<f64>,
    /// Unadjusted p-value.
    pub p_value: Option<f64>,
    /// Holm-adjusted p-value over the study's family.
    pub p_adjusted: Option<f64>,
    /// Verdict.
    pub verdict: Verdict,
}

/// A study's comparisons and the check's provenance.
#[derive(Debug, Clone, Serialize)]
pub struct StudyReport {
    /// Study.
    pub study: String,
    /// The baseline's provenance.
    pub baseline: Provenance,
    /// Master seed of the rerun.
    pub check_seed: u64,
    /// Settings changed for the rerun.
    pub overrides: Vec<String>,
    /// Family-wise α.
    pub alpha: f64,
    /// Effect floors (KS D, rate).
    pub min_effect: (f64, f64),
    /// Rows now.
    pub rows_now: usize,
    /// Tests in the Holm family.
    pub family: usize,
    /// Every comparison, grouping by grouping, cell by cell, metric by metric.
    pub comparisons: Vec<Comparison>,
}

/// Rows by cell of `grouping` (cells named by their labels).
fn cells(f: &Frame, grouping: &[String]) -> BTreeMap<String, Vec<usize>> {
    let cols: Vec<Option<&Col>> = grouping.iter().map(|g| f.col(g).ok()).collect();
    let mut out: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for i in 0..f.len() {
        let key: Vec<String> = grouping.iter().zip(&cols).map(|(g, c)| format!("{g}={}", c.and_then(|c| c.label(i)).unwrap_or_else(|| "NA".into()))).collect();
        out.entry(key.join(", ")).or_default().push(i);
    }
    out
}

fn values(f: &Frame, metric: &str, rows: &[usize]) -> Vec<f64> {
    match f.num(metric) {
        Ok(v) => rows.iter().filter_map(|&i| v[i]).filter(|x| x.is_finite()).collect(),
        Err(_) => Vec::new(),
    }
}

/// Compares `now` with `base` for `study` under `cfg`'s thresholds.
pub fn compare(cfg: &Config, study: &StudyConfig, base: &Frame, now: &Frame, prov: &Provenance, seed: u64, overrides: &[Override]) -> StudyReport {
    let mut out = Vec::new();
    for grouping in &study.cells {
        let (cb, cn) = (cells(base, grouping), cells(now, grouping));
        let keys: std::collections::BTreeSet<&String> = cb.keys().chain(cn.keys()).collect();
        for key in keys {
            let (rb, rn) = (cb.get(key).map_or(&[][..], Vec::as_slice), cn.get(key).map_or(&[][..], Vec::as_slice));
            let metrics = study.continuous.iter().map(|m| (m, true)).chain(study.rates.iter().map(|m| (m, false)));
            for (metric, continuous) in metrics {
                let (a, b) = (values(base, metric, rb), values(now, metric, rn));
                let summary = |v: &[f64]| (!v.is_empty()).then(|| if continuous { median(v) } else { v.iter().sum::<f64>() / v.len() as f64 });
                let mut c = Comparison {
                    metric: metric.clone(),
                    test: if continuous { Test::Continuous } else { Test::Rate },
                    cell: key.clone(),
                    n_baseline: a.len(),
                    n_now: b.len(),
                    baseline: summary(&a),
                    now: summary(&b),
                    statistic: None,
                    p_value: None,
                    p_adjusted: None,
                    verdict: Verdict::TooFew,
                };
                if rb.is_empty() != rn.is_empty() {
                    c.verdict = Verdict::Missing;
                } else if a.len() >= cfg.min_samples && b.len() >= cfg.min_samples {
                    if continuous {
                        if let Some(t) = ks_two_sample(&a, &b) {
                            (c.statistic, c.p_value) = (Some(t.d), Some(t.p_value));
                        }
                    } else {
                        let (ka, kb) = (a.iter().filter(|&&x| x != 0.0).count() as u64, b.iter().filter(|&&x| x != 0.0).count() as u64);
                        let (na, nb) = (a.len() as u64, b.len() as u64);
                        c.statistic = Some(kb as f64 / nb as f64 - ka as f64 / na as f64);
                        c.p_value = Some(fisher_exact(ka, na - ka, kb, nb - kb));
                    }
                }
                out.push(c);
            }
        }
    }
    let tested: Vec<usize> = (0..out.len()).filter(|&i| out[i].p_value.is_some()).collect();
    let adjusted = holm(&tested.iter().map(|&i| out[i].p_value.unwrap_or(1.0)).collect::<Vec<_>>());
    for (&i, p) in tested.iter().zip(adjusted) {
        let c = &mut out[i];
        c.p_adjusted = Some(p);
        let floor = match c.test {
            Test::Continuous => cfg.min_effect_ks,
            Test::Rate => cfg.min_effect_rate,
        };
        let effect = c.statistic.map_or(0.0, f64::abs);
        c.verdict = if p < cfg.alpha && effect >= floor { Verdict::Shifted } else { Verdict::Same };
    }
    StudyReport {
        study: study.name.clone(),
        baseline: prov.clone(),
        check_seed: seed,
        overrides: overrides.iter().map(|o| o.to_string()).collect(),
        alpha: cfg.alpha,
        min_effect: (cfg.min_effect_ks, cfg.min_effect_rate),
        rows_now: now.len(),
        family: tested.len(),
        comparisons: out,
    }
}

fn num(x: Option<f64>) -> String {
    match x {
        None => "-".into(),
        Some(v) if v != 0.0 && v.abs() < 1e-3 => format!("{v:.2e}"),
        Some(v) if v.abs() >= 1e4 => format!("{v:.0}"),
        Some(v) => format!("{v:.4}").trim_end_matches('0').trim_end_matches('.').to_string(),
    }
}

impl StudyReport {
    /// The comparisons that failed (shifted or a missing cell).
    pub fn shifted(&self) -> impl Iterator<Item = &Comparison> {
        self.comparisons.iter().filter(|c| matches!(c.verdict, Verdict::Shifted | Verdict::Missing))
    }

    /// Whether nothing shifted.
    pub fn passed(&self) -> bool {
        self.shifted().next().is_none()
    }

    /// The most significant comparisons first (untested ones last).
    fn ranked(&self) -> Vec<&Comparison> {
        let mut v: Vec<&Comparison> = self.comparisons.iter().collect();
        v.sort_by(|a, b| {
            let key = |c: &Comparison| (c.verdict != Verdict::Missing, c.p_adjusted.unwrap_or(2.0), c.p_value.unwrap_or(2.0));
            let (ka, kb) = (key(a), key(b));
            ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1)).then(ka.2.total_cmp(&kb.2))
        });
        v
    }

    fn table(rows: &[&Comparison]) -> String {
        let mut t = String::from("| metric | cell | n (base/now) | baseline | now | statistic | adj. p | verdict |\n|---|---|---|---|---|---|---|---|\n");
        for c in rows {
            let stat = c.statistic.map(|s| match c.test {
                Test::Continuous => format!("D = {}", num(Some(s))),
                Test::Rate => format!("Δ = {s:+.3}"),
            });
            t += &format!(
                "| {} | {} | {}/{} | {} | {} | {} | {} | {} |\n",
                c.metric,
                c.cell,
                c.n_baseline,
                c.n_now,
                num(c.baseline),
                num(c.now),
                stat.unwrap_or_else(|| "-".into()),
                num(c.p_adjusted),
                c.verdict.word()
            );
        }
        t
    }

    fn head(&self) -> String {
        let o = if self.overrides.is_empty() { String::new() } else { format!("; settings changed: {}", self.overrides.join(", ")) };
        format!(
            "{}: {} — {} tests (Holm, family-wise α = {}; floors D ≥ {}, |Δ rate| ≥ {}), {} shifted; baseline {} rows (commit {}, seed {}, {}), now {} rows (seed {}){o}",
            self.study,
            if self.passed() { "PASS" } else { "FAIL" },
            self.family,
            self.alpha,
            self.min_effect.0,
            self.min_effect.1,
            self.shifted().count(),
            self.baseline.rows,
            self.baseline.commit,
            self.baseline.master_seed,
            self.baseline.date,
            self.rows_now,
            self.check_seed
        )
    }

    /// The terminal's view: the head line and the `top` most significant comparisons (every
    /// failed one among them).
    pub fn terminal(&self, top: usize) -> String {
        let ranked = self.ranked();
        let n = top.max(self.shifted().count()).min(ranked.len());
        format!("{}\n{}", self.head(), Self::table(&ranked[..n]))
    }

    /// The full Markdown report, most significant first.
    pub fn markdown(&self) -> String {
        format!("# Regression check: {}\n\n{}\n\n{}", self.study, self.head(), Self::table(&self.ranked()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn cfg(min_effect_ks: f64) -> Config {
        Config { alpha: 0.01, min_effect_ks, min_effect_rate: 0.05, min_samples: 5, check_seed: 1, studies: vec![study()], path: "regress.toml".into() }
    }

    fn study() -> StudyConfig {
        StudyConfig {
            name: "s".into(),
            experiment: "e.toml".into(),
            repetitions: None,
            cells: vec![vec!["algorithm".into()]],
            continuous: vec!["calls".into()],
            rates: vec!["success".into()],
        }
    }

    fn prov() -> Provenance {
        Provenance {
            study: "s".into(),
            version: "0".into(),
            commit: "c".into(),
            master_seed: 7,
            repetitions: None,
            rows: 0,
            date: "2026-12-16".into(),
            experiment_hash: "0".into(),
        }
    }

    /// `n` rows per algorithm: calls ~ exp(mean), success with probability `p`.
    fn frame(seed: u64, algorithms: &[&str], n: usize, mean: f64, p: f64) -> Frame {
        let mut rng = Pcg64::seed_from_u64(seed);
        let (mut a, mut calls, mut ok) = (Vec::new(), Vec::new(), Vec::new());
        for alg in algorithms {
            for _ in 0..n {
                a.push(Some(alg.to_string()));
                calls.push(Some((-mean * (1.0 - rng.random::<f64>()).ln()).round()));
                ok.push(Some(if rng.random::<f64>() < p { 1.0 } else { 0.0 }));
            }
        }
        let mut f = Frame::new(std::path::Path::new("t"));
        f.insert("algorithm", Col::Str(a));
        f.insert("calls", Col::Num(calls));
        f.insert("success", Col::Num(ok));
        f
    }

    #[test]
    fn same_law_passes_and_a_doubled_mean_is_named() {
        let base = frame(1, &["x", "y"], 200, 100.0, 0.8);
        let same = compare(&cfg(0.1), &study(), &base, &frame(2, &["x", "y"], 200, 100.0, 0.8), &prov(), 2, &[]);
        assert!(same.passed(), "{}", same.markdown());
        assert_eq!(same.family, 4);
        let doubled = compare(&cfg(0.1), &study(), &base, &frame(3, &["x", "y"], 200, 200.0, 0.8), &prov(), 3, &[]);
        let names: Vec<(&str, &str)> = doubled.shifted().map(|c| (c.metric.as_str(), c.cell.as_str())).collect();
        assert_eq!(names, [("calls", "algorithm=x"), ("calls", "algorithm=y")]);
        let rate = compare(&cfg(0.1), &study(), &base, &frame(4, &["x", "y"], 200, 100.0, 0.4), &prov(), 4, &[]);
        assert!(rate.shifted().all(|c| c.metric == "success") && rate.shifted().count() == 2, "{}", rate.markdown());
    }

    #[test]
    fn a_missing_cell_fails_and_the_effect_floor_spares_tiny_shifts() {
        let base = frame(1, &["x", "y"], 50, 100.0, 0.8);
        let r = compare(&cfg(0.1), &study(), &base, &frame(2, &["x"], 50, 100.0, 0.8), &prov(), 2, &[]);
        assert!(r.shifted().all(|c| c.verdict == Verdict::Missing && c.cell == "algorithm=y") && r.shifted().count() == 2);
        // 20,000 values a side: a 3 % longer mean is significant, but D stays below 0.1.
        let big = frame(5, &["x"], 20_000, 100.0, 0.8);
        let nudged = frame(6, &["x"], 20_000, 103.0, 0.8);
        let strict = compare(&cfg(0.0), &study(), &big, &nudged, &prov(), 6, &[]);
        assert!(!strict.passed(), "without a floor the nudge is flagged");
        let floored = compare(&cfg(0.1), &study(), &big, &nudged, &prov(), 6, &[]);
        assert!(floored.passed(), "{}", floored.markdown());
    }
}
