//! The plain-text summary printed at the end of a sweep: success rate and mean planning time
//! by block × algorithm × density level (each trial counted once), and mean PIC and JAIC by
//! algorithm × smoother over successful runs.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::base::stats::mean;
use crate::store::Row;

pub(crate) fn fmt_opt(x: f64, prec: usize) -> String {
    if x.is_finite() {
        format!("{x:.prec$}")
    } else {
        "-".to_string()
    }
}

/// Renders the summary of `rows` as aligned text.
pub fn render<K>(rows: &[Row<K>]) -> String {
    let mut s = String::new();
    // Each trial once: the rows of the first smoother seen for it.
    let mut seen = std::collections::HashSet::new();
    let trials: Vec<&Row<K>> = rows.iter().filter(|r| seen.insert(r.trial)).collect();
    // (block, algorithm, level) → (runs, successes, planning times of the successes).
    type Cell = (usize, usize, Vec<f64>);
    let mut by: BTreeMap<(String, String, i64), Cell> = BTreeMap::new();
    for r in &trials {
        let e = by.entry((r.block.clone(), r.algorithm.clone(), r.level)).or_default();
        e.0 += 1;
        if r.success {
            e.1 += 1;
            e.2.push(r.planning_time_s);
        }
    }
    let _ = writeln!(s, "Planning by block × algorithm × level (each trial once; times over successful runs)");
    let _ = writeln!(s, "{:<16} {:<16} {:>5} {:>6} {:>9} {:>16}", "block", "algorithm", "level", "runs", "success", "mean time [ms]");
    for ((block, alg, level), (n, ok, times)) in &by {
        let _ = writeln!(s, "{block:<16} {alg:<16} {level:>5} {n:>6} {:>8.1}% {:>16}", 100.0 * *ok as f64 / *n as f64, fmt_opt(1e3 * mean(times), 3));
    }
    let mut q: BTreeMap<(String, String), (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.success) {
        let e = q.entry((r.algorithm.clone(), r.smoother.clone())).or_default();
        e.0.extend(r.smoothed.pic);
        e.1.extend(r.smoothed.jaic);
    }
    let _ = writeln!(s, "\nPath quality by algorithm × smoother (successful runs, all blocks)");
    let _ = writeln!(s, "{:<16} {:<10} {:>6} {:>8} {:>8}", "algorithm", "smoother", "n", "PIC", "JAIC");
    for ((alg, sm), (pic, jaic)) in &q {
        let _ = writeln!(s, "{alg:<16} {sm:<10} {:>6} {:>8} {:>8}", pic.len(), fmt_opt(mean(pic), 3), fmt_opt(mean(jaic), 3));
    }
    s
}
