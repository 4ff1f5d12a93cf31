//! The regression check on metric distributions (`reachgrasp regress`): a reduced design of
//! each study, derived from its own experiment file, is rerun with a master seed other than
//! the baseline's, and every metric is compared per cell with the committed baseline sample
//! — two-sample Kolmogorov–Smirnov for continuous metrics, Fisher's exact test for rates —
//! with Holm's adjustment over each study's family and an effect-size floor, so that a
//! changed algorithm or setting fails while a new random stream does not.
//!
//! What is compared lives in a data file (`tests/baselines/regress.toml`, [`Config`]); the
//! baselines are small Parquet files of per-trial metric values beside it, with their
//! provenance (version, commit, master seed, date) in the footer and in a JSON file.
//! [`selftest`] measures both error rates: false alarms over many seeds, and the named
//! perturbations of `tests/baselines/perturbations.toml`.

pub mod baseline;
pub mod compare;
pub mod config;
pub mod selftest;

use std::path::Path;

use crate::base::{write_bytes_atomically, Error, InputError, Result};
pub use baseline::{baseline_path, read_baseline, run_design, update_baseline, update_baselines, Provenance};
pub use compare::{compare, Comparison, StudyReport, Verdict};
pub use config::{patched_experiment, CheckOptions, Config, Override, StudyConfig, CONFIG};

/// Checks the selected studies against their baselines and writes each report
/// (`<out>/<study>.md`, `.json`); returns the reports in configuration order.
pub fn check(o: &CheckOptions) -> Result<Vec<StudyReport>> {
    let cfg = Config::load(&o.config)?;
    let dir = cfg.baseline_dir();
    let seed = o.seed.unwrap_or(cfg.check_seed);
    crate::base::fs::check_writable(&o.out)?;
    let mut out = Vec::new();
    for s in cfg.select(&o.only)? {
        let (base, prov) = read_baseline(&dir, s)?;
        if seed == prov.master_seed {
            return Err(InputError::flag("--seed", format!("{seed} is the baseline's master seed: the check must draw other random streams")).into());
        }
        if !o.run.quiet {
            eprintln!("regress: {} (baseline {} rows, commit {}, seed {}; check seed {seed})", s.name, prov.rows, prov.commit, prov.master_seed);
        }
        let now = run_design(&o.root, &cfg, s, seed, &o.overrides, &o.run)?;
        let report = compare(&cfg, s, &base, &now, &prov, seed, &o.overrides);
        write_report(&o.out, &report)?;
        out.push(report);
    }
    Ok(out)
}

/// Writes `<out>/<study>.md` and `<out>/<study>.json`.
pub fn write_report(out: &Path, r: &StudyReport) -> Result<()> {
    write_bytes_atomically(&out.join(format!("{}.md", r.study)), r.markdown().as_bytes())?;
    Ok(write_bytes_atomically(&out.join(format!("{}.json", r.study)), (serde_json::to_string_pretty(r)? + "\n").as_bytes())?)
}

/// The failure of a check that found shifts: one line naming every shifted metric and cell.
pub fn failure(reports: &[StudyReport]) -> Option<Error> {
    let shifted: Vec<String> = reports
        .iter()
        .filter(|r| !r.passed())
        .map(|r| format!("{}: {}", r.study, r.shifted().map(|c| format!("{} [{}]", c.metric, c.cell)).collect::<Vec<_>>().join(", ")))
        .collect();
    (!shifted.is_empty()).then(|| Error::failed(format!("regress: distributions shifted: {}", shifted.join("; "))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_parse_toml_values() {
        let o: Override = "planner.goal_bias=0.3".parse().unwrap();
        assert_eq!((o.key.as_str(), o.value.as_float()), ("planner.goal_bias", Some(0.3)));
        let o: Override = "smoothing.triple_memory_matrix = false".parse().unwrap();
        assert_eq!(o.value.as_bool(), Some(false));
        let o: Override = "world.profile=blended".parse().unwrap();
        assert_eq!(o.value.as_str(), Some("blended"));
        assert!("planner..x=1".parse::<Override>().is_err());
        assert!("nokey".parse::<Override>().is_err());
    }
}
