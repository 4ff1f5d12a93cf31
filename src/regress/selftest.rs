//! `reachgrasp regress --selftest`: both error rates of the check. (a) The unchanged code
//! rerun with many master seeds against the committed baseline: the share of seeds that
//! fail estimates the family-wise false-alarm rate (designed: the configuration's α), with
//! its Clopper–Pearson interval. (b) Each perturbation of `tests/baselines/perturbations.toml`
//! (settings changed through the experiment files, no source edited) must make the check
//! fail — flag a shift in at least one of the studies it is applied to — naming the metrics
//! that moved.

use std::path::Path;

use serde::Serialize;

use super::config::Perturbations;
use super::{compare, read_baseline, run_design, CheckOptions, Config, StudyReport};
use crate::analysis::shift::clopper_pearson;
use crate::base::{write_bytes_atomically, Error, Result};

/// What one perturbation did in one study.
#[derive(Debug, Clone, Serialize)]
pub struct Caught {
    /// Perturbation.
    pub perturbation: String,
    /// Study.
    pub study: String,
    /// Whether the check failed.
    pub caught: bool,
    /// Shifted comparisons.
    pub shifted: usize,
    /// The most significant shifted metrics (metric [cell]: baseline → now).
    pub top: Vec<String>,
}

/// The self-test's findings.
#[derive(Debug, Clone, Serialize)]
pub struct SelfTest {
    /// Study of the false-alarm runs.
    pub study: String,
    /// Designed family-wise α.
    pub alpha: f64,
    /// Seeds run.
    pub seeds: u64,
    /// Seeds whose check failed.
    pub false_alarms: u64,
    /// 95 % Clopper–Pearson interval of the false-alarm rate.
    pub interval: (f64, f64),
    /// The failing seeds and what they flagged.
    pub alarms: Vec<String>,
    /// Every perturbation × study.
    pub perturbations: Vec<Caught>,
}

impl SelfTest {
    /// The perturbations the check missed in every study they were applied to.
    pub fn missed(&self) -> Vec<&str> {
        let mut names: Vec<&str> = self.perturbations.iter().map(|c| c.perturbation.as_str()).collect();
        names.dedup();
        names.retain(|n| !self.perturbations.iter().any(|c| c.perturbation == *n && c.caught));
        names
    }

    /// Whether both error rates are as designed: every perturbation caught, and a
    /// false-alarm rate whose interval reaches down to α.
    pub fn passed(&self) -> bool {
        self.missed().is_empty() && self.interval.0 <= self.alpha
    }

    /// The Markdown report.
    pub fn markdown(&self) -> String {
        let rate = self.false_alarms as f64 / self.seeds.max(1) as f64;
        let mut s = format!(
            "# Regression check: self-test\n\n## (a) False alarms\n\nThe unchanged code, {} rerun with {} master seeds against the committed baseline: {} of {} failed, a family-wise false-alarm rate of {:.1} % (95 % Clopper–Pearson interval {:.1}–{:.1} %; designed α = {} %).\n",
            self.study,
            self.seeds,
            self.false_alarms,
            self.seeds,
            100.0 * rate,
            100.0 * self.interval.0,
            100.0 * self.interval.1,
            100.0 * self.alpha
        );
        for a in &self.alarms {
            s += &format!("- {a}\n");
        }
        s += "\n## (b) Perturbations\n\nEach is applied to the studies listed; the check catches it when any of them fails.\n\n| perturbation | study | fails | shifted tests | most significant shifts |\n|---|---|---|---|---|\n";
        for c in &self.perturbations {
            s += &format!("| {} | {} | {} | {} | {} |\n", c.perturbation, c.study, if c.caught { "yes" } else { "no" }, c.shifted, c.top.join("; "));
        }
        let missed = self.missed();
        s += &format!(
            "\nCaught: {} of {} perturbations{}.\n",
            self.perturbations.iter().filter(|c| c.caught).map(|c| &c.perturbation).collect::<std::collections::BTreeSet<_>>().len(),
            self.perturbations.iter().map(|c| &c.perturbation).collect::<std::collections::BTreeSet<_>>().len(),
            if missed.is_empty() { String::new() } else { format!(" (missed: {})", missed.join(", ")) }
        );
        s += &format!("\nSelf-test {}.\n", if self.passed() { "passed" } else { "FAILED" });
        s
    }
}

fn top_shifts(r: &StudyReport, n: usize) -> Vec<String> {
    let mut v: Vec<_> = r.shifted().collect();
    v.sort_by(|a, b| a.p_adjusted.unwrap_or(0.0).total_cmp(&b.p_adjusted.unwrap_or(0.0)));
    v.iter()
        .take(n)
        .map(|c| {
            let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
            format!("{} [{}] {} → {}", c.metric, c.cell, f(c.baseline), f(c.now))
        })
        .collect()
}

/// Runs the self-test with the perturbations file at `file`; writes `<out>/selftest.md` and
/// `.json`.
pub fn run(o: &CheckOptions, file: &Path) -> Result<SelfTest> {
    let cfg = Config::load(&o.config)?;
    let dir = cfg.baseline_dir();
    let p = Perturbations::load(file, &cfg)?;
    crate::base::fs::check_writable(&o.out)?;
    let study = cfg.select(std::slice::from_ref(&p.false_alarm_study))?[0];
    let (base, prov) = read_baseline(&dir, study)?;
    let quiet = crate::runner::RunOptions { quiet: true, ..o.run.clone() };
    let (mut false_alarms, mut alarms) = (0, Vec::new());
    let first = o.seed.unwrap_or(cfg.check_seed) + 1;
    for (k, seed) in (first..).filter(|&s| s != prov.master_seed).take(p.false_alarm_seeds as usize).enumerate() {
        let now = run_design(&o.root, &cfg, study, seed, &[], &quiet)?;
        let r = compare(&cfg, study, &base, &now, &prov, seed, &[]);
        if !r.passed() {
            false_alarms += 1;
            alarms.push(format!("seed {seed}: {}", top_shifts(&r, 3).join("; ")));
        }
        if !o.run.quiet {
            eprintln!("selftest: seed {seed} ({}/{}): {}", k + 1, p.false_alarm_seeds, if r.passed() { "pass" } else { "FALSE ALARM" });
        }
    }
    let mut caught = Vec::new();
    for x in &p.perturbations {
        for sname in &x.studies {
            let s = cfg.select(std::slice::from_ref(sname))?[0];
            let (base, prov) = read_baseline(&dir, s)?;
            let seed = o.seed.unwrap_or(cfg.check_seed);
            let now = run_design(&o.root, &cfg, s, seed, &x.overrides(), &quiet)?;
            let r = compare(&cfg, s, &base, &now, &prov, seed, &x.overrides());
            if !o.run.quiet {
                eprintln!("selftest: {} in {}: {}", x.name, s.name, if r.passed() { "passes" } else { "fails (caught)" });
            }
            caught.push(Caught {
                perturbation: x.name.clone(),
                study: s.name.clone(),
                caught: !r.passed(),
                shifted: r.shifted().count(),
                top: top_shifts(&r, 3),
            });
        }
    }
    let t = SelfTest {
        study: study.name.clone(),
        alpha: cfg.alpha,
        seeds: p.false_alarm_seeds,
        false_alarms,
        interval: clopper_pearson(false_alarms, p.false_alarm_seeds, 0.95),
        alarms,
        perturbations: caught,
    };
    write_bytes_atomically(&o.out.join("selftest.md"), t.markdown().as_bytes())?;
    write_bytes_atomically(&o.out.join("selftest.json"), (serde_json::to_string_pretty(&t)? + "\n").as_bytes())?;
    Ok(t)
}

/// The error of a failed self-test.
pub fn failure(t: &SelfTest) -> Option<Error> {
    (!t.passed()).then(|| {
        let missed = t.missed();
        Error::failed(format!(
            "regress self-test failed: {} false alarms in {} seeds; not caught: {}",
            t.false_alarms,
            t.seeds,
            if missed.is_empty() { "none".into() } else { missed.join(", ") }
        ))
    })
}
