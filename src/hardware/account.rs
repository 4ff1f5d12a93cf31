//! The thesis's account of its hardware runs (ch. 5) from a study's rows, as aligned text and
//! Markdown: per object × approach × d_min the trials, paths, executions and alarms
//! ([`account`]), and the approaches compared ([`approach_comparison`], [`approach_goals`]).
//! The study kind's summary prints the first; `reachgrasp hardware report` all three.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::row::{Approach, HardwareRow};

/// One row per trial (a study with several smoothers executes each; the first counts).
pub(crate) fn per_trial(rows: &[HardwareRow]) -> Vec<&HardwareRow> {
    let mut seen = std::collections::HashSet::new();
    rows.iter().filter(|r| seen.insert(r.core.trial)).collect()
}

/// A table as aligned text (right-aligned columns) and as Markdown.
fn text_and_markdown(title: &str, head: &[String], lines: &[Vec<String>]) -> (String, String) {
    let mut text = format!("{title}\n");
    let widths: Vec<usize> = (0..head.len()).map(|i| lines.iter().map(|l| l[i].chars().count()).chain([head[i].chars().count()]).max().unwrap_or(0)).collect();
    let row = |cells: &[String]| cells.iter().zip(&widths).map(|(c, w)| format!("{c:>w$}", w = w)).collect::<Vec<_>>().join("  ");
    let _ = writeln!(text, "{}", row(head));
    for l in lines {
        let _ = writeln!(text, "{}", row(l));
    }
    let mut md = format!("| {} |\n|{}|\n", head.join(" | "), head.iter().map(|_| "---").collect::<Vec<_>>().join("|"));
    for l in lines {
        let _ = writeln!(md, "| {} |", l.join(" | "));
    }
    (text, md)
}

/// The thesis's account of its hardware runs (ch. 5), per object × approach × d_min (and
/// planner, when the rows hold several): trials, paths found, final approaches blocked,
/// executions completed, finger–object and wire alarms, other alarms, grasp success at the
/// executed pose, median tracking error. Text and Markdown.
pub fn account(rows: &[HardwareRow]) -> (String, String) {
    let mut by: BTreeMap<(String, String, String, i64), Vec<&HardwareRow>> = BTreeMap::new();
    for r in per_trial(rows) {
        by.entry((r.core.algorithm.clone(), r.kind.0.object.clone(), r.kind.1.approach.clone(), r.kind.1.d_min as i64)).or_default().push(r);
    }
    let planners = by.keys().map(|k| &k.0).collect::<std::collections::BTreeSet<_>>().len() > 1;
    let head = [
        "planner",
        "object",
        "approach",
        "d_min",
        "trials",
        "path found",
        "approach blocked",
        "executed",
        "finger–object",
        "wire–obstacle",
        "other alarm",
        "grasp at executed pose",
        "median tracking err [deg]",
    ];
    let mut lines = Vec::new();
    for ((alg, obj, app, d), rs) in &by {
        let n = rs.len();
        let pct = |k: usize| format!("{:.1}% ({k})", 100.0 * k as f64 / n.max(1) as f64);
        let count = |f: &dyn Fn(&HardwareRow) -> bool| rs.iter().filter(|r| f(r)).count();
        let paths = count(&|r| r.core.success);
        let contact = |c: &'static str| move |r: &HardwareRow| r.kind.1.contact.as_deref() == Some(c);
        let other = count(&|r| r.kind.1.execution == "alarm" && !matches!(r.kind.1.contact.as_deref(), Some("finger-object" | "wire-obstacle")));
        let mut te: Vec<f64> = rs.iter().filter_map(|r| r.kind.1.tracking_error_max_deg).collect();
        te.sort_by(f64::total_cmp);
        let med = if te.is_empty() { "-".to_string() } else { format!("{:.2}", crate::base::stats::median(&te)) };
        lines.push(vec![
            alg.clone(),
            obj.clone(),
            app.clone(),
            d.to_string(),
            n.to_string(),
            pct(paths),
            pct(count(&|r| r.kind.1.execution == "approach_blocked")),
            pct(count(&|r| r.kind.1.executed)),
            pct(count(&contact("finger-object"))),
            pct(count(&contact("wire-obstacle"))),
            pct(other),
            pct(count(&|r| r.kind.1.executed_grasp_success)),
            med,
        ]);
    }
    let skip = usize::from(!planners);
    let head: Vec<String> = head[skip..].iter().map(|s| s.to_string()).collect();
    let lines: Vec<Vec<String>> = lines.into_iter().map(|l| l[skip..].to_vec()).collect();
    text_and_markdown("Hardware stage (thesis ch. 5): executions through the simulated UP6 controller", &head, &lines)
}

/// The counts of one group of trials the approach comparison reports.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ApproachTally {
    /// Trials.
    pub trials: usize,
    /// Executions completed.
    pub executed: usize,
    /// Finger–object alarms (a pad or the palm touched the target).
    pub finger_object: usize,
    /// Alarms of the unmodelled cable loop (against an obstacle or the target).
    pub wire: usize,
    /// Every alarm.
    pub alarms: usize,
    /// Straight approaches found blocked after planning (each needs a second planning step).
    pub blocked: usize,
    /// Goal configurations the planner refused for a blocked approach, in all.
    pub refused: u64,
    /// Grasps that succeed at the executed pose.
    pub grasped: usize,
    /// Median planning time of the trials that found a path, seconds.
    pub median_planning_s: Option<f64>,
}

impl ApproachTally {
    /// The tally of `rows` (one per trial).
    pub fn of(rows: &[&HardwareRow]) -> Self {
        let count = |f: &dyn Fn(&HardwareRow) -> bool| rows.iter().filter(|r| f(r)).count();
        let mut times: Vec<f64> = rows.iter().filter(|r| r.core.success).map(|r| r.core.planning_time_s).collect();
        times.sort_by(f64::total_cmp);
        Self {
            trials: rows.len(),
            executed: count(&|r| r.kind.1.executed),
            finger_object: count(&|r| r.kind.1.contact.as_deref() == Some("finger-object")),
            wire: count(&|r| matches!(r.kind.1.contact.as_deref(), Some("wire-obstacle" | "wire-object"))),
            alarms: count(&|r| r.kind.1.execution == "alarm"),
            blocked: count(&|r| r.kind.1.execution == "approach_blocked"),
            refused: rows.iter().map(|r| r.kind.1.approaches_refused).sum(),
            grasped: count(&|r| r.kind.1.executed_grasp_success),
            median_planning_s: (!times.is_empty()).then(|| crate::base::stats::median(&times)),
        }
    }

    /// Grasp success at the executed pose, as a share of the trials.
    pub fn grasp_share(&self) -> f64 {
        self.grasped as f64 / self.trials.max(1) as f64
    }
}

/// The approaches compared (beyond the thesis: object-aware reaching beside none and final), per
/// planner × approach × d_min over scenes and objects: executed share, finger–object and wire
/// alarms, every alarm, approaches blocked after planning, goals the planner refused itself,
/// grasp success at the executed pose and median planning time. Text and Markdown.
pub fn approach_comparison(rows: &[HardwareRow]) -> (String, String) {
    let mut by: BTreeMap<(String, String, i64), Vec<&HardwareRow>> = BTreeMap::new();
    for r in per_trial(rows) {
        by.entry((r.core.algorithm.clone(), r.kind.1.approach.clone(), r.kind.1.d_min as i64)).or_default().push(r);
    }
    let head: Vec<String> = [
        "planner",
        "approach",
        "d_min",
        "trials",
        "executed",
        "finger–object alarms",
        "wire alarms",
        "all alarms",
        "approach blocked",
        "goals refused / trial",
        "grasp at executed pose",
        "median planning [ms]",
    ]
    .map(String::from)
    .to_vec();
    let lines: Vec<Vec<String>> = by
        .iter()
        .map(|((alg, app, d), rs)| {
            let t = ApproachTally::of(rs);
            let pct = |k: usize| format!("{:.1}% ({k})", 100.0 * k as f64 / t.trials.max(1) as f64);
            vec![
                alg.clone(),
                app.clone(),
                d.to_string(),
                t.trials.to_string(),
                pct(t.executed),
                pct(t.finger_object),
                pct(t.wire),
                pct(t.alarms),
                pct(t.blocked),
                format!("{:.2}", t.refused as f64 / t.trials.max(1) as f64),
                pct(t.grasped),
                t.median_planning_s.map_or_else(|| "-".into(), |s| format!("{:.2}", 1e3 * s)),
            ]
        })
        .collect();
    text_and_markdown("Approaches compared: executions through the simulated UP6 controller, scenes and objects pooled", &head, &lines)
}

/// The goals set for the object-aware reach (GR-RRT), judged per d_min against the final
/// approach on the same trials' levels: executed grasp success at least the final approach's,
/// fewer alarms, and no approach blocked after planning (no second planning step). A
/// Markdown table; `None` when the rows hold no `final` and `object-aware` pair.
pub fn approach_goals(rows: &[HardwareRow]) -> Option<String> {
    let mut by: BTreeMap<(String, i64), Vec<&HardwareRow>> = BTreeMap::new();
    for r in per_trial(rows).into_iter().filter(|r| r.core.algorithm == "gr-rrt") {
        by.entry((r.kind.1.approach.clone(), r.kind.1.d_min as i64)).or_default().push(r);
    }
    let d_mins: std::collections::BTreeSet<i64> = by.keys().filter(|k| k.0 == Approach::ObjectAware.name()).map(|k| k.1).collect();
    let mut md = String::from("| d_min | goal | final | object-aware | verdict |\n|---|---|---|---|---|\n");
    let mut any = false;
    for d in d_mins {
        let (Some(f), Some(a)) = (by.get(&("final".to_string(), d)), by.get(&(Approach::ObjectAware.name().to_string(), d))) else { continue };
        any = true;
        let (f, a) = (ApproachTally::of(f), ApproachTally::of(a));
        let verdict = |ok: bool| if ok { "met" } else { "not met" };
        let share = |t: &ApproachTally| format!("{:.1}% ({}/{})", 100.0 * t.grasp_share(), t.grasped, t.trials);
        let _ = writeln!(
            md,
            "| {d} | executed grasp success at least the final approach's | {} | {} | {} |",
            share(&f),
            share(&a),
            verdict(a.grasp_share() >= f.grasp_share())
        );
        let _ = writeln!(md, "| {d} | fewer alarms | {} | {} | {} |", f.alarms, a.alarms, verdict(a.alarms < f.alarms || a.alarms == 0));
        let _ =
            writeln!(md, "| {d} | no second planning step (approaches blocked after planning) | {} | {} | {} |", f.blocked, a.blocked, verdict(a.blocked == 0));
    }
    any.then_some(md)
}
