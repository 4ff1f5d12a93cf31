//! `reachgrasp hardware report`: the hardware stage's account (thesis ch. 5) as a table, and
//! its figures, from a study's rows. Figures re-execute the chosen trials' stored paths
//! through a fresh controller with a trace (executions are deterministic, so the trace is the
//! one the row came from): joint trajectories commanded against fed back, the arm at the
//! initial pose, the offset pose and the final grasp for the mug and the pan (Figs 31–32), a
//! finger–object collision without the final approach, and a cable-loop collision (Fig. 33).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};

use super::account::{approach_comparison, approach_goals, per_trial, ApproachTally};
use super::row::{Approach, HardwareColumns, HardwareRow};
use super::study::{HardwareLevels, HardwareStudy};
use crate::base::{write_bytes_atomically, InputError, Result};
use crate::plots::charts::{write_categorical, CategoricalChart, Estimate};
use crate::plots::hardware_figures::{write_poses, write_traces, JointTraces, PoseFigure, PosePanel};
use crate::runner::reach::ReachColumns;
use crate::runner::{self, RunOptions, Study};
use crate::store::{self, PathRow};

type Segments = Vec<(Vector3<f64>, Vector3<f64>)>;

/// A short name of a row's trial for captions.
fn label(r: &HardwareRow) -> String {
    format!("{}, {}, approach {}, d_min {}, rep {}", r.core.environment, r.kind.0.object, r.kind.1.approach, r.kind.1.d_min, r.core.repetition)
}

/// The arm's links and open gripper at `q_deg` as segments, and its unmodelled parts.
fn body(study: &HardwareStudy, t: &HardwareLevels, q_deg: &[f64]) -> (Segments, Segments) {
    let arm = study.res.arm_for(&t.reach);
    let q: Vec<f64> = q_deg.iter().map(|v| v.to_radians()).collect();
    let frames = arm.frames(&q);
    let mut segs: Segments = arm.link_segments(&frames).into_iter().map(|(a, b, _)| (a, b)).collect();
    let flange = frames.last().copied().unwrap_or(arm.base);
    let g = &study.res.models[&t.reach.object].object.gripper;
    let p = |v: Vector3<f64>| (flange * Point3::from(v)).coords;
    segs.extend(g.body_segments(0.0).into_iter().map(|(a, b, _)| (p(a), p(b))));
    let wires = arm.unmodelled_segments(&frames).into_iter().map(|(a, b, _)| (a, b)).collect();
    (segs, wires)
}

/// Writes the account and the figures; returns what it wrote.
pub fn report(experiment: &Path, results: Option<PathBuf>) -> Result<String> {
    let study: HardwareStudy = runner::load(experiment, &RunOptions { quiet: true, ..Default::default() })?;
    let dir = results.unwrap_or_else(|| study.exp.layout.study_results(&study.exp.file.study.name));
    let rows: Vec<HardwareRow> = runner::read_rows::<(ReachColumns, HardwareColumns)>(&dir.join("runs.parquet"))?;
    let paths_file = dir.join("paths.parquet");
    let df = store::read_parquet(&paths_file).map_err(|e| InputError::new(&paths_file, "file", format!("not a readable Parquet file: {e}")))?;
    let paths = PathRow::from_dataframe(&df).map_err(|e| InputError::new(&paths_file, "columns", e.to_string()))?;
    let mut by_trial: BTreeMap<(u64, String), Vec<Vec<f64>>> = BTreeMap::new();
    for p in paths {
        by_trial.entry((p.trial, p.path)).or_default().push(p.q_deg);
    }
    let levels: BTreeMap<&str, &HardwareLevels> = study.trials().iter().map(|t| (t.key.as_str(), &t.levels)).collect();
    let (text, md) = super::account::account(&rows);
    let tables = dir.join("tables");
    write_bytes_atomically(&tables.join("account.md"), format!("# Hardware stage — account (thesis ch. 5)\n\n{md}").as_bytes())?;
    let mut out = format!("{text}\nwrote {}\n", tables.join("account.md").display());
    let figs = dir.join("figures");
    let mut written = Vec::new();
    // Beyond the thesis: the approaches compared, their goals judged, and the executed grasps.
    if rows.iter().any(|r| r.kind.1.approach == Approach::ObjectAware.name()) {
        let (text, md) = approach_comparison(&rows);
        let goals = approach_goals(&rows).map(|g| format!("\n#### Goals (GR-RRT, object-aware against final)\n\n{g}")).unwrap_or_default();
        let file = tables.join("approaches.md");
        write_bytes_atomically(&file, format!("# Approaches compared (beyond the thesis)\n\n{md}{goals}").as_bytes())?;
        out += &format!("\n{text}{goals}\nwrote {}\n", file.display());
        write_categorical(&figs.join("executed-grasps"), &executed_grasps_chart(&rows))?;
        written.push("executed-grasps.png".to_string());
    }
    let scene_points = |t: &HardwareLevels| {
        let s = &study.res.scenes[&t.reach.scene.0].scene;
        (s.clouds.obstacles.clone(), s.clouds.targets[t.reach.target].clone())
    };
    // The executed path of a row: its smoother's path, then the approach.
    let executed = |r: &HardwareRow| {
        let mut q = by_trial.get(&(r.core.trial, r.core.smoother.clone())).cloned().unwrap_or_default();
        let n = q.len();
        q.extend(by_trial.get(&(r.core.trial, format!("{}+approach", r.core.smoother))).cloned().unwrap_or_default());
        (q, n)
    };
    let find = |pred: &dyn Fn(&HardwareRow) -> bool| rows.iter().find(|r| pred(r) && levels.contains_key(r.core.trial_key.as_str()));
    for (stem, obj, fig) in [("fig31-mug-grasp", "mug", "31"), ("fig32-pan-grasp", "pan", "32")] {
        let Some(r) = find(&|r| r.kind.0.object == obj && r.kind.1.approach == "final" && r.kind.1.executed) else { continue };
        let t = levels[r.core.trial_key.as_str()];
        let (q, n) = executed(r);
        let (Some(first), Some(offset), Some(last)) = (q.first(), q.get(n.saturating_sub(1)), q.last()) else { continue };
        let (obstacles, target) = scene_points(t);
        let panel = |caption: &str, qd: &[f64]| PosePanel { caption: caption.to_string(), body: body(&study, t, qd).0, highlight: Vec::new() };
        let f = PoseFigure {
            title: format!("Fig. {fig} — reach-to-grasp of the {obj} ({})", label(r)),
            obstacles,
            target,
            panels: vec![panel("(a) initial pose", first), panel("(b) offset pose", offset), panel("(c) final grasp", last)],
        };
        write_poses(&figs.join(stem), &f)?;
        written.push(format!("{stem}.png"));
        let e = study.execute(t, &q, true).map_err(|e| crate::base::Error::failed(format!("re-executing {}: {e}", r.core.trial_key)))?;
        let traces = JointTraces {
            title: format!("Joint trajectories ({}): commanded vs fed back", label(r)),
            time_s: e.trace.iter().map(|s| s.time_s).collect(),
            commanded: e.trace.iter().map(|s| s.commanded_deg.clone()).collect(),
            executed: e.trace.iter().map(|s| s.executed_deg.clone()).collect(),
        };
        let ts = format!("joint-trajectories-{obj}");
        write_traces(&figs.join(&ts), &traces)?;
        written.push(format!("{ts}.png"));
    }
    let mut omitted: Vec<String> = Vec::new();
    for (stem, class, title) in [
        ("fig33-wire-collision", "wire-obstacle", "Fig. 33 — the unmodelled cable loop (red) touches an obstacle"),
        ("finger-object-collision", "finger-object", "Without the final approach: a finger runs into the object"),
    ] {
        // A pad, not the palm, for the finger figure.
        let Some(r) = find(&|r| {
            r.kind.1.contact.as_deref() == Some(class) && (class != "finger-object" || r.kind.1.alarm.as_deref().is_some_and(|a| a.starts_with("finger")))
        }) else {
            // Said, not silently left out: the figure needs an execution with that contact.
            let fig = title.split(" — ").next().unwrap_or(title);
            omitted.push(format!(
                "{stem} ({fig}): no execution of these {} rows ended in a {class} contact (rare at few repetitions; the full design has them)",
                rows.len()
            ));
            continue;
        };
        let t = levels[r.core.trial_key.as_str()];
        let (q, _) = executed(r);
        let e = study.execute(t, &q, false).map_err(|e| crate::base::Error::failed(format!("re-executing {}: {e}", r.core.trial_key)))?;
        let (Some(first), Some(at)) = (q.first(), e.alarm_q_deg.as_ref()) else { continue };
        let (obstacles, target) = scene_points(t);
        let (b0, _) = body(&study, t, first);
        let (b1, wires) = body(&study, t, at);
        let f = PoseFigure {
            title: format!("{title} ({})", label(r)),
            obstacles,
            target,
            panels: vec![
                PosePanel { caption: "(a) initial pose".into(), body: b0, highlight: Vec::new() },
                PosePanel {
                    caption: "(b) where the alarm stopped the arm".into(),
                    body: b1,
                    highlight: if class == "wire-obstacle" { wires } else { Vec::new() },
                },
            ],
        };
        write_poses(&figs.join(stem), &f)?;
        written.push(format!("{stem}.png"));
    }
    out += &format!("wrote {} figures to {}: {}\n", written.len(), figs.display(), written.join(", "));
    for o in &omitted {
        out += &format!("not drawn: {o}\n");
    }
    Ok(out)
}

/// The Wilson score interval (95 %) of `k` successes in `n` trials, as a share.
fn wilson(k: usize, n: usize) -> Estimate {
    if n == 0 {
        return Estimate { mean: 0.0, lo: 0.0, hi: 0.0 };
    }
    let (n, p, z) = (n as f64, k as f64 / n as f64, 1.959_963_984_540_054);
    let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let half = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    Estimate { mean: p, lo: (centre - half).max(0.0), hi: (centre + half).min(1.0) }
}

/// The executed grasps of a study with several approaches: per planner × approach × d_min,
/// the share of trials whose grasp succeeds at the executed pose, that end in a finger–object
/// alarm, in another alarm, or with the approach blocked after planning (95 % Wilson
/// intervals).
fn executed_grasps_chart(rows: &[HardwareRow]) -> CategoricalChart {
    // Planner, then the approaches in the order none, final, object-aware, then d_min.
    let mut by: BTreeMap<(String, usize, i64), (String, Vec<&HardwareRow>)> = BTreeMap::new();
    for r in per_trial(rows) {
        let order = Approach::ALL.iter().position(|a| a.name() == r.kind.1.approach).unwrap_or(Approach::ALL.len());
        let short = if r.kind.1.approach == Approach::ObjectAware.name() { "aware" } else { r.kind.1.approach.as_str() };
        let mark = match r.core.algorithm.as_str() {
            "gr-rrt" => String::new(),
            "gr-rrt-all" => "*".into(),
            other => format!(" {other}"),
        };
        let label = format!("{short}{mark} {}", r.kind.1.d_min);
        by.entry((r.core.algorithm.clone(), order, r.kind.1.d_min as i64)).or_insert_with(|| (label, Vec::new())).1.push(r);
    }
    let tallies: Vec<ApproachTally> = by.values().map(|(_, rs)| ApproachTally::of(rs)).collect();
    let series = |name: &str, k: &dyn Fn(&ApproachTally) -> usize| (name.to_string(), tallies.iter().map(|t| Some(wilson(k(t), t.trials))).collect());
    CategoricalChart {
        title: "Executed grasps by approach (beyond the thesis): shares of trials, 95 % intervals".into(),
        x_label: "approach (aware: object-aware), d_min [mm]; GR-RRT's goals, *: GR-RRT-all's".into(),
        y_label: "share of trials".into(),
        categories: by.values().map(|(label, _)| label.clone()).collect(),
        series: vec![
            series("grasp at executed pose", &|t| t.grasped),
            series("finger–object alarm", &|t| t.finger_object),
            series("other alarm", &|t| t.alarms - t.finger_object),
            series("approach blocked", &|t| t.blocked),
        ],
        bars: true,
        from_zero: true,
    }
}
