//! k of triple smoothing ("a predetermined constant", thesis Appendix I, line 777): the
//! triple method checks the two extra split points of a sub-path while it holds at most k
//! vertices. The thesis does not give k. The sweep (`experiments/calibration/triple-k.toml`,
//! `reachgrasp calibrate smoothing`) reruns the smoothing study for each candidate k on its
//! own seed and measures, per planner, what the thesis weighs triple smoothing by: the CD
//! calls smoothing costs and the vertices it keeps, each against classical smoothing of the
//! same design. Chosen: the k with the fewest smoothing CD calls relative to classical on
//! RRT-Connect's paths (the planner the thesis recommends the method for) among those keeping
//! no more vertices than classical smoothing; `--write` sets it in the studies' experiment
//! files. Planning and smoothing times (finding F4) are not read.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::base::{parse_toml, write_bytes_atomically, InputError, IoContext, Layout, Result};
use crate::runner::experiment::Experiment;
use crate::runner::planar::PlanarStudy;
use crate::runner::{self, RunOptions, Study};

/// The sweep file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmoothingSweepFile {
    /// `[search]`.
    pub search: SmoothingSweep,
}

/// `[search]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmoothingSweep {
    /// Name of the run (its results folder).
    pub name: String,
    /// The smoothing study's experiment file, relative to this file.
    pub experiment: String,
    /// Candidate k.
    pub values: Vec<u32>,
    /// Repetitions of every block.
    pub repetitions: u32,
    /// Master seed of the sweep's runs (not the study's own).
    pub seed: u64,
    /// The planner the choice is made on.
    pub planner: String,
    /// Experiment files whose `smoothing.triple_k` `--write` sets, relative to this file.
    #[serde(default)]
    pub write_to: Vec<String>,
}

/// One k's measurements per planner: mean smoothing CD calls and kept vertices, triple and
/// classical.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct KPoint {
    /// k.
    pub k: u32,
    /// Per planner: (triple CD calls, classical CD calls, triple vertices, classical vertices).
    pub by_planner: BTreeMap<String, (f64, f64, f64, f64)>,
}

/// The k chosen: fewest triple / classical CD calls on `planner` among the k whose triple
/// paths keep no more vertices than classical ones.
pub fn choose(points: &[KPoint], planner: &str) -> Option<usize> {
    (0..points.len()).filter(|&i| points[i].by_planner.get(planner).is_some_and(|p| p.2 <= p.3 + 1e-9)).min_by(|&a, &b| {
        let r = |i: usize| points[i].by_planner.get(planner).map_or(f64::INFINITY, |p| p.0 / p.1);
        r(a).total_cmp(&r(b))
    })
}

/// Runs the sweep at `path`; with `write`, sets the chosen k in the `write_to` files.
pub fn run(layout: &Layout, path: &Path, write: bool, opts: &RunOptions) -> Result<(Vec<KPoint>, Option<usize>, String)> {
    let file: SmoothingSweepFile = crate::base::read_toml(path, "smoothing sweep file")?;
    let s = &file.search;
    if s.values.is_empty() || s.repetitions == 0 || s.values.contains(&0) {
        return Err(InputError::new(path, "search", "needs values of k from 1 and repetitions from 1").into());
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let exp_path = dir.join(&s.experiment);
    let source = std::fs::read_to_string(&exp_path).map_err(|e| InputError::new(&exp_path, "file", e.to_string()))?;
    let quiet = RunOptions { quiet: true, repetitions: Some(s.repetitions), ..opts.clone() };
    let started = std::time::Instant::now();
    let mut points = Vec::new();
    for &k in &s.values {
        let mut doc: toml::Table = parse_toml(&exp_path, &source)?;
        let sm = doc.entry("smoothing").or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let sm = sm.as_table_mut().ok_or_else(|| InputError::new(&exp_path, "smoothing", "is not a table"))?;
        sm.insert("triple_k".into(), (k as i64).into());
        sm.insert("methods".into(), toml::Value::Array(vec!["classical".into(), "triple".into()]));
        if let Some(st) = doc.get_mut("study").and_then(|t| t.as_table_mut()) {
            st.insert("master_seed".into(), ((s.seed >> 1) as i64).into());
        }
        let text = toml::to_string(&doc).map_err(|e| InputError::new(&exp_path, "file", e.to_string()))?;
        let study: PlanarStudy = runner::resolve(Experiment::parse(&exp_path, text, PlanarStudy::FACTORS)?, &quiet)?;
        let sweep = runner::sweep(&study, &quiet)?;
        let mut acc: BTreeMap<(String, String), (f64, f64, usize)> = BTreeMap::new();
        for r in sweep.rows.iter().filter(|r| r.core.success) {
            let e = acc.entry((r.core.algorithm.clone(), r.core.smoother.clone())).or_default();
            e.0 += r.core.cd_calls_smoothing.unwrap_or(0) as f64;
            e.1 += r.core.smoothed.vertices.unwrap_or(0) as f64;
            e.2 += 1;
        }
        let mean = |a: &str, m: &str| acc.get(&(a.to_string(), m.to_string())).map_or((f64::NAN, f64::NAN), |e| (e.0 / e.2 as f64, e.1 / e.2 as f64));
        let planners: std::collections::BTreeSet<String> = acc.keys().map(|(a, _)| a.clone()).collect();
        let by_planner = planners
            .into_iter()
            .map(|a| {
                let (t, c) = (mean(&a, "triple"), mean(&a, "classical"));
                (a, (t.0, c.0, t.1, c.1))
            })
            .collect();
        if !opts.quiet {
            eprintln!("{}: k = {k} ({:.0} s)", s.name, started.elapsed().as_secs_f64());
        }
        points.push(KPoint { k, by_planner });
    }
    let chosen = choose(&points, &s.planner);
    let mut report = format!(
        "# Calibration sweep `{}`\n\nThe smoothing study ({}) at {} repetitions per block, seed {}, for each k; means over solved plans. Chosen on {}: the fewest smoothing CD calls relative to classical smoothing among the k whose triple paths keep no more vertices.\n\n| k | planner | CD calls triple | classical | triple / classical | vertices triple | classical |\n| --- | --- | --- | --- | --- | --- | --- |\n",
        s.name, s.experiment, s.repetitions, s.seed, s.planner
    );
    for (i, p) in points.iter().enumerate() {
        for (a, (tc, cc, tv, cv)) in &p.by_planner {
            let mark = if chosen == Some(i) && a == &s.planner { " (chosen)" } else { "" };
            let _ = writeln!(report, "| {}{mark} | {a} | {tc:.1} | {cc:.1} | {:.3} | {tv:.2} | {cv:.2} |", p.k, tc / cc);
        }
    }
    match chosen {
        Some(i) => {
            let k = points[i].k;
            let _ = writeln!(report, "\nChosen: k = {k}.");
            if write {
                let mut written: Vec<PathBuf> = Vec::new();
                for w in &s.write_to {
                    let f = dir.join(w);
                    let text = std::fs::read_to_string(&f).at(&f)?;
                    let mut done = false;
                    let lines: Vec<String> = text
                        .lines()
                        .map(|l| {
                            if !done && l.starts_with("triple_k = ") {
                                done = true;
                                let comment = l.find('#').map(|c| format!("  {}", &l[c..])).unwrap_or_default();
                                format!("triple_k = {k}{comment}")
                            } else {
                                l.to_string()
                            }
                        })
                        .collect();
                    if done {
                        write_bytes_atomically(&f, (lines.join("\n") + "\n").as_bytes())?;
                        written.push(f);
                    }
                }
                let _ = writeln!(report, "Written to {}.", written.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", "));
            }
        }
        None => report += "\nNo k keeps as few vertices as classical smoothing: nothing chosen.\n",
    }
    let out = layout.results().join("calibration").join(&s.name);
    let mut csv = String::from("k,planner,cd_calls_triple,cd_calls_classical,vertices_triple,vertices_classical\n");
    for p in &points {
        for (a, (tc, cc, tv, cv)) in &p.by_planner {
            let _ = writeln!(csv, "{},{a},{tc:.3},{cc:.3},{tv:.4},{cv:.4}", p.k);
        }
    }
    write_bytes_atomically(&out.join("sweep.csv"), csv.as_bytes())?;
    write_bytes_atomically(&out.join("report.md"), report.as_bytes())?;
    Ok((points, chosen, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cheapest_k_keeping_no_more_vertices_is_chosen() {
        let p = |k: u32, tc: f64, tv: f64| KPoint { k, by_planner: BTreeMap::from([("rrt-connect".to_string(), (tc, 100.0, tv, 5.0))]) };
        // k = 3 is cheapest but keeps more vertices than classical (5.0).
        let points = [p(3, 60.0, 5.5), p(4, 80.0, 4.9), p(8, 120.0, 4.8)];
        assert_eq!(choose(&points, "rrt-connect"), Some(1));
        assert_eq!(choose(&points, "goal-biased-rrt"), None);
    }
}
