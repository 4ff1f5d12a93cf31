//! What the search scores: a group of plans' line-of-sight share and path-length measures
//! ([`scores`]), their distance to the targets ([`objective`]), and the one candidate per slot
//! whose combination comes closest ([`choose`]).

use std::path::PathBuf;

use super::geometry::Candidate;
use super::schema::{Composition, Targets};
use crate::runner::reach::ReachRow;

/// A candidate's scores (over the plans with a path, where a path is needed).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Scores {
    /// Plans.
    pub plans: usize,
    /// Share with a path (recorded, not scored: F6 is held out).
    pub success: f64,
    /// Line-of-sight share of the paths.
    pub is_los: f64,
    /// Mean ND_e of the paths.
    pub nd_e: f64,
    /// Mean ND_cb of the paths.
    pub nd_cb: f64,
    /// Median iterations.
    pub median_iterations: f64,
    /// 90th percentile of iterations.
    pub p90_iterations: f64,
    /// Median planning time, ms (recorded, not scored).
    pub median_planning_ms: f64,
}

/// Scores of a group of rows.
pub fn scores(rows: &[&ReachRow]) -> Scores {
    let paths: Vec<&&ReachRow> = rows.iter().filter(|r| r.core.success).collect();
    let mean = |f: &dyn Fn(&ReachRow) -> Option<f64>| {
        let v: Vec<f64> = paths.iter().filter_map(|r| f(r)).collect();
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let quantile = |mut v: Vec<f64>, q: f64| {
        if v.is_empty() {
            return f64::NAN;
        }
        v.sort_by(f64::total_cmp);
        v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)]
    };
    let iters: Vec<f64> = rows.iter().map(|r| r.core.iterations as f64).collect();
    Scores {
        plans: rows.len(),
        success: paths.len() as f64 / rows.len().max(1) as f64,
        is_los: mean(&|r| r.core.smoothed.is_los.map(|b| b as u8 as f64)),
        nd_e: mean(&|r| r.core.smoothed.nd_e),
        nd_cb: mean(&|r| r.core.smoothed.nd_cb),
        median_iterations: quantile(iters.clone(), 0.5),
        p90_iterations: quantile(iters, 0.9),
        median_planning_ms: quantile(rows.iter().map(|r| 1e3 * r.core.planning_time_s).collect(), 0.5),
    }
}

/// The distance of overall figures from the targets: the sum of squared z-scores (each
/// within its tolerance when |z| ≤ 1).
pub fn objective(t: &Targets, is_los: f64, nd_e: f64, nd_cb: f64) -> f64 {
    let z = |v: f64, target: f64, tol: f64| ((v - target) / tol).powi(2);
    let j = z(is_los, t.is_los, t.is_los_tolerance) + z(nd_e, t.nd, t.nd_tolerance) + z(nd_cb, t.nd, t.nd_tolerance);
    if j.is_finite() {
        j
    } else {
        f64::INFINITY
    }
}

/// The combination of one candidate per slot whose means come closest to the targets: every
/// all-line-of-sight slot takes its candidate with the most line-of-sight paths (it must
/// reach `all_los_min`), the others are searched exhaustively. Returns the chosen index per
/// slot and the objective, or None when an all-line-of-sight slot cannot reach its minimum.
pub fn choose(t: &Targets, slots: &[Composition], scored: &[Vec<Scores>]) -> Option<(Vec<usize>, f64)> {
    let mut pick = vec![usize::MAX; slots.len()];
    let mut free = Vec::new();
    for (s, c) in slots.iter().enumerate() {
        if scored[s].is_empty() {
            return None;
        }
        if c.all_los {
            let best = (0..scored[s].len()).filter(|&i| scored[s][i].is_los.is_finite()).max_by(|&a, &b| {
                let (x, y) = (&scored[s][a], &scored[s][b]);
                x.is_los.total_cmp(&y.is_los).then(y.nd_e.total_cmp(&x.nd_e))
            })?;
            if scored[s][best].is_los < t.all_los_min {
                return None;
            }
            pick[s] = best;
        } else {
            free.push(s);
        }
    }
    let n = slots.len() as f64;
    let fixed = |f: &dyn Fn(&Scores) -> f64| slots.iter().enumerate().filter(|(_, c)| c.all_los).map(|(s, _)| f(&scored[s][pick[s]])).sum::<f64>();
    let (los0, e0, cb0) = (fixed(&|x| x.is_los), fixed(&|x| x.nd_e), fixed(&|x| x.nd_cb));
    let mut idx = vec![0usize; free.len()];
    let mut best: Option<(Vec<usize>, f64)> = None;
    loop {
        let (mut los, mut e, mut cb) = (los0, e0, cb0);
        for (k, &s) in free.iter().enumerate() {
            let x = &scored[s][idx[k]];
            los += x.is_los;
            e += x.nd_e;
            cb += x.nd_cb;
        }
        let j = objective(t, los / n, e / n, cb / n);
        if best.as_ref().is_none_or(|b| j < b.1) {
            best = Some((idx.clone(), j));
        }
        // Next combination (odometer).
        let mut k = 0;
        loop {
            if k == free.len() {
                let (chosen, j) = best?;
                for (k, &s) in free.iter().enumerate() {
                    pick[s] = chosen[k];
                }
                return Some((pick, j));
            }
            idx[k] += 1;
            if idx[k] < scored[free[k]].len() {
                break;
            }
            idx[k] = 0;
            k += 1;
        }
    }
}

/// The pick of one initial configuration: the chosen candidate per slot (indices into
/// `SearchRun::candidates`) and the objective; None where an all-line-of-sight slot missed its
/// minimum.
pub type Pick = Option<(Vec<usize>, f64)>;

/// One run of the search: what was tried and what was chosen.
pub struct SearchRun {
    /// Every candidate that met the rules, with its scores.
    pub candidates: Vec<(Candidate, Scores)>,
    /// Per initial configuration: its angles and its pick.
    pub per_q: Vec<(Vec<f64>, Pick)>,
    /// The best initial configuration (its combination is the chosen one unless each
    /// composition keeps its own).
    pub best_q: Option<usize>,
    /// The chosen candidate per slot (indices into `candidates`) and the objective.
    pub chosen: Pick,
    /// The chosen compositions rechecked on the final seed set: scores per slot and overall.
    pub recheck: Option<(Vec<Scores>, Scores)>,
    /// Where the chosen scene files were written.
    pub chosen_dir: PathBuf,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::home::schema::Composition;

    fn comp(name: &str, all_los: bool) -> Composition {
        Composition { name: name.into(), description: String::new(), towers: [0, 0], handle_cube: false, all_los }
    }

    fn sc(is_los: f64, nd: f64) -> Scores {
        Scores { plans: 10, success: 1.0, is_los, nd_e: nd, nd_cb: nd, ..Default::default() }
    }

    #[test]
    fn the_combination_closest_to_the_targets_is_chosen() {
        let t = Targets { is_los: 0.455, is_los_tolerance: 0.05, nd: 0.66, nd_tolerance: 0.15, all_los_min: 0.95 };
        let slots = [comp("a", true), comp("b", false), comp("c", false)];
        // a: all line of sight. b and c: means over the three slots should reach 0.455 / 0.66.
        let scored = vec![vec![sc(0.9, 0.0), sc(1.0, 0.0)], vec![sc(0.0, 0.3), sc(0.2, 1.0), sc(0.5, 0.1)], vec![sc(0.1, 1.0), sc(0.9, 0.9)]];
        let (pick, j) = choose(&t, &slots, &scored).unwrap();
        // Overall: (1.0 + 0.2 + 0.1) / 3 = 0.433, ND (0 + 1.0 + 1.0) / 3 = 0.667.
        assert_eq!(pick, [1, 1, 0]);
        assert!(j < 0.3, "{j}");
        // An open slot below its minimum: nothing can be chosen.
        let scored = vec![vec![sc(0.9, 0.0)], vec![sc(0.0, 0.3)], vec![sc(0.1, 1.0)]];
        assert!(choose(&t, &slots, &scored).is_none());
        assert_eq!(objective(&t, 0.455, 0.66, 0.66), 0.0);
        assert!((objective(&t, 0.505, 0.66, 0.81) - 2.0).abs() < 1e-9);
    }
}
