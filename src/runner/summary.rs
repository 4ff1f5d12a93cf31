//! The plain-text summary printed at the end of a sweep: success rate and mean planning time
//! by block × algorithm × density level (each trial counted once), and mean PIC and JAIC by
//! algorithm × smoother over successful runs.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::base::stats::{mean, median};
use crate::store::RunRow;

fn fmt_opt(x: f64, prec: usize) -> String {
    if x.is_finite() {
        format!("{x:.prec$}")
    } else {
        "-".to_string()
    }
}

/// Renders the summary of `rows` as aligned text.
pub fn render(rows: &[RunRow]) -> String {
    let mut s = String::new();
    // Each trial once: the rows of the first smoother seen for it.
    let mut seen = std::collections::HashSet::new();
    let trials: Vec<&RunRow> = rows.iter().filter(|r| seen.insert(r.trial)).collect();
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
        e.0.extend(r.pic);
        e.1.extend(r.jaic);
    }
    let _ = writeln!(s, "\nPath quality by algorithm × smoother (successful runs, all blocks)");
    let _ = writeln!(s, "{:<16} {:<10} {:>6} {:>8} {:>8}", "algorithm", "smoother", "n", "PIC", "JAIC");
    for ((alg, sm), (pic, jaic)) in &q {
        let _ = writeln!(s, "{alg:<16} {sm:<10} {:>6} {:>8} {:>8}", pic.len(), fmt_opt(mean(pic), 3), fmt_opt(mean(jaic), 3));
    }
    s
}

/// Summary of a reach-to-grasp sweep by algorithm × object (each trial once): path success,
/// grasp success, planning time and line-of-sight rate, then the planning time per plan.
pub fn render_reach(rows: &[crate::store::ReachRow]) -> String {
    let mut s = String::new();
    let mut seen = std::collections::HashSet::new();
    let mut by: BTreeMap<(String, String), Vec<&crate::store::ReachRow>> = BTreeMap::new();
    let mut times = Vec::new();
    for r in rows.iter().filter(|r| seen.insert(r.trial)) {
        by.entry((r.algorithm.clone(), r.kind.object.clone())).or_default().push(r);
        times.push(r.planning_time_s);
    }
    let _ = writeln!(s, "Reach-to-grasp by algorithm × object (each trial once)");
    let _ = writeln!(
        s,
        "{:<18} {:<8} {:>6} {:>9} {:>9} {:>12} {:>12} {:>7} {:>7}",
        "algorithm", "object", "runs", "path ok", "grasp ok", "mean t [s]", "median [s]", "IsLOS", "ND_e"
    );
    for ((alg, obj), rs) in &by {
        let n = rs.len() as f64;
        let t: Vec<f64> = rs.iter().map(|r| r.planning_time_s).collect();
        let ok = rs.iter().filter(|r| r.success).count() as f64;
        let gs = rs.iter().filter(|r| r.kind.grasp_success).count() as f64;
        let los: Vec<f64> = rs.iter().filter_map(|r| r.is_los.map(|b| b as u8 as f64)).collect();
        let nde: Vec<f64> = rs.iter().filter_map(|r| r.nd_e).collect();
        let _ = writeln!(
            s,
            "{alg:<18} {obj:<8} {:>6} {:>8.1}% {:>8.1}% {:>12} {:>12} {:>6.1}% {:>7}",
            rs.len(),
            100.0 * ok / n,
            100.0 * gs / n,
            fmt_opt(mean(&t), 4),
            fmt_opt(median(&t), 4),
            100.0 * mean(&los),
            fmt_opt(mean(&nde), 3)
        );
    }
    let _ = writeln!(s, "planning time per plan: mean {} s, median {} s over {} plans", fmt_opt(mean(&times), 4), fmt_opt(median(&times), 4), times.len());
    s
}
