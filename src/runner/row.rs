//! The row core: the shared tail of every trial ([`record_trial`]: store the raw path, smooth
//! it with each smoother, fill the core columns beside the kind's).

use super::experiment::{Experiment, Trial};
use super::output::TrialOutput;
use crate::collision::{CountingChecker, MotionValidator, ValidityChecker};
use crate::metrics::PathMetrics;
use crate::planner::{Path as CPath, PlanOutcome};
use crate::smoothing::{self, Smoother};
use crate::store::{CoreRow, PathColumns, PathRow, Row};

/// The identity columns a study kind fills in for a trial.
#[derive(Debug, Clone)]
pub struct Identity {
    /// Planner name.
    pub algorithm: String,
    /// Environment name (`map-06`, `home-3`).
    pub environment: String,
    /// Environment number.
    pub environment_id: i64,
    /// Level number.
    pub level: i64,
    /// Level name.
    pub level_name: String,
}

/// The shared tail of every trial: stores the raw path, smooths it with each of the
/// experiment's smoothers (a fresh CD counter each), and returns one row per smoother with
/// the core columns filled and the kind's columns `kind` beside them.
pub fn record_trial<W, L, V: ValidityChecker + ?Sized, K: Clone>(
    exp: &Experiment<W>,
    trial: &Trial<L>,
    id: &Identity,
    outcome: &PlanOutcome,
    checker: &V,
    kind: K,
) -> TrialOutput<K> {
    let raw = outcome.path.as_ref().map(PathMetrics::of);
    let mut paths = Vec::new();
    if let Some(p) = &outcome.path {
        push_path(&mut paths, trial.index, "raw", p);
    }
    let s = &outcome.stats;
    // A trial of an independent design has its own smoother; a paired one smooths its raw
    // path with every method.
    let methods: &[Smoother] = match &trial.smoother {
        Some(s) => std::slice::from_ref(s),
        None => &exp.smoothers,
    };
    let rows = methods
        .iter()
        .map(|&method| {
            let smoothed = outcome.path.as_ref().map(|p| {
                let sc = CountingChecker::new(checker);
                let mv = MotionValidator::new(&sc, exp.file.planner.resolution());
                smoothing::smooth(method, p, &exp.file.smoothing.settings, &mv)
            });
            if let Some(o) = &smoothed {
                push_path(&mut paths, trial.index, method.name(), &o.path);
            }
            let m = smoothed.as_ref().map(|o| PathMetrics::of(&o.path));
            let core = CoreRow {
                study: exp.file.study.name.clone(),
                block: trial.block.clone(),
                trial: trial.index,
                trial_key: trial.key.clone(),
                seed: trial.seed,
                algorithm: id.algorithm.clone(),
                smoother: method.name().to_string(),
                environment: id.environment.clone(),
                environment_id: id.environment_id,
                level: id.level,
                level_name: id.level_name.clone(),
                repetition: trial.repetition as i64,
                status: outcome.status.name().to_string(),
                success: outcome.path.is_some(),
                planning_time_s: s.planning_time_s,
                smoothing_time_s: smoothed.as_ref().map(|o| o.smoothing_time_s),
                total_time_s: smoothed.as_ref().map(|o| o.smoothing_time_s + s.planning_time_s),
                iterations: s.iterations,
                nodes: s.nodes_start_tree + s.nodes_goal_tree,
                nodes_start_tree: s.nodes_start_tree,
                nodes_goal_tree: s.nodes_goal_tree,
                cd_calls_planning: s.cd_calls,
                cd_calls_smoothing: smoothed.as_ref().map(|o| o.cd_calls),
                smoothing_passes: smoothed.as_ref().map(|o| o.passes as u64),
                shifted_splits_tried: smoothed.as_ref().map(|o| o.shifted_tried),
                shifted_splits_won: smoothed.as_ref().map(|o| o.shifted_won),
                raw: PathColumns::of(raw.as_ref()),
                smoothed: PathColumns::of(m.as_ref()),
            };
            Row { core, kind: kind.clone() }
        })
        .collect();
    TrialOutput { rows, paths, progress: Vec::new() }
}

/// An anytime planner's progress samples as rows of trial `trial`.
pub fn progress_rows(trial: u64, samples: &[crate::planner::Progress]) -> Vec<crate::store::ProgressRow> {
    samples
        .iter()
        .enumerate()
        .map(|(i, p)| crate::store::ProgressRow {
            trial,
            sample: i as u64,
            time_s: p.time_s,
            iterations: p.iterations,
            best_cost: p.best_cost,
            best_grade: p.best_grade,
            best_length_deg: p.best_length_deg,
        })
        .collect()
}

fn push_path(out: &mut Vec<PathRow>, trial: u64, name: &str, p: &CPath) {
    for (i, v) in p.vertices().iter().enumerate() {
        out.push(PathRow { trial, path: name.to_string(), vertex: i as u64, q_deg: v.to_vec() });
    }
}
