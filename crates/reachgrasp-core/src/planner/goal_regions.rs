//! The engine IKBiRRT (Berenson et al. 2009; thesis §2.6.3) and GR-RRT (thesis §3.2) share:
//! RRT-Connect whose goal tree starts empty and gains roots while planning. With probability
//! `p_sample` per iteration (and on every iteration while the goal tree is still empty) a
//! [`GoalSampler`] draws a goal pose and returns its inverse-kinematics solutions; each
//! collision-free one becomes a new root of the goal tree. The path ends at whichever root
//! the trees connect through.
//!
//! The two planners differ only in the sampler: IKBiRRT draws uniformly inside shape-based
//! workspace goal regions, GR-RRT from the mixtures of learned grasp regions
//! (`crate::grasp::sampler`).

use rand::{Rng, RngCore};

use super::rrt_connect::{iterate, Scratch};
use super::tree::Tree;
use super::{verified, NearestNeighbors, Path, PlanOutcome, PlanStats, PlannerSettings, Status, StopCondition};
use crate::base::JointBounds;
use crate::collision::{CountingChecker, MotionValidator, ValidityChecker};

/// Draws goal configurations: one goal pose per call, mapped to every IK solution.
pub trait GoalSampler {
    /// Pushes the configurations (degrees) of one freshly drawn goal pose onto `out`; none
    /// when the pose is unreachable. Every random draw comes from `rng`.
    fn sample_goals(&mut self, rng: &mut dyn RngCore, out: &mut Vec<Vec<f64>>);
}

/// Counters of the goal tree's roots.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GoalStats {
    /// Goal poses drawn.
    pub samples: u64,
    /// IK solutions returned for them.
    pub ik_solutions: u64,
    /// Collision-free solutions added as roots.
    pub roots: u64,
}

/// A planning run towards goal regions: the outcome (its path ends at the root reached) and
/// the root counters.
#[derive(Debug, Clone)]
pub struct GoalPlanOutcome {
    /// Status, raw path (start to the goal root) and counters.
    pub plan: PlanOutcome,
    /// Goal-tree root counters.
    pub goals: GoalStats,
}

/// Plans from `start` to any goal the sampler produces, verifying the path before calling it
/// solved (as [`super::solve`] does).
#[allow(clippy::too_many_arguments)]
pub fn solve<N: NearestNeighbors, V: ValidityChecker + ?Sized, R: Rng>(
    start: &[f64],
    bounds: &JointBounds,
    settings: &PlannerSettings,
    sampler: &mut dyn GoalSampler,
    checker: &CountingChecker<V>,
    rng: &mut R,
) -> GoalPlanOutcome {
    let stop = StopCondition::new(settings);
    let calls0 = checker.calls();
    let mut stats = PlanStats::default();
    let mut goals = GoalStats::default();
    let (status, path) = if !checker.check(start) {
        (Status::InvalidStart, None)
    } else {
        let (status, path) = grow::<N, V, R>(start, bounds, settings, sampler, checker, &stop, rng, &mut stats, &mut goals);
        verified(status, path, checker, settings)
    };
    stats.cd_calls = checker.calls() - calls0;
    stats.planning_time_s = stop.elapsed_s();
    GoalPlanOutcome { plan: PlanOutcome { status, path, stats }, goals }
}

#[allow(clippy::too_many_arguments)]
fn grow<N: NearestNeighbors, V: ValidityChecker + ?Sized, R: Rng>(
    start: &[f64],
    bounds: &JointBounds,
    settings: &PlannerSettings,
    sampler: &mut dyn GoalSampler,
    checker: &CountingChecker<V>,
    stop: &StopCondition,
    rng: &mut R,
    stats: &mut PlanStats,
    goals: &mut GoalStats,
) -> (Status, Option<Path>) {
    let eps = settings.epsilon_deg;
    let motion = MotionValidator::new(checker, settings.resolution());
    let mut trees: [Tree<N>; 2] = [Tree::new(start), Tree::empty(start.len())];
    let mut a = 0usize;
    let mut buf = Scratch::default();
    let mut drawn = Vec::new();
    let mut done = 0u64;
    let result = loop {
        if let Some(s) = stop.check(done) {
            break (s, None);
        }
        done += 1;
        // New goal roots: always while there are none, then with probability p_sample.
        if trees[1].is_empty() || rng.random::<f64>() < settings.p_sample {
            drawn.clear();
            sampler.sample_goals(rng, &mut drawn);
            goals.samples += 1;
            goals.ik_solutions += drawn.len() as u64;
            for g in &drawn {
                if checker.check(g) {
                    trees[1].add_root(g);
                    goals.roots += 1;
                }
            }
            if trees[1].is_empty() {
                continue;
            }
        }
        // One RRT-Connect iteration (thesis Fig. 13), shared with plain RRT-Connect.
        if let Some(p) = iterate(&mut trees, &mut a, bounds, eps, &motion, rng, &mut buf) {
            break (Status::Solved, Some(p));
        }
    };
    stats.iterations = done;
    stats.nodes_start_tree = trees[0].len() as u64;
    stats.nodes_goal_tree = trees[1].len() as u64;
    debug_assert!(trees[0].well_formed() && trees[1].well_formed_with_roots(goals.roots as usize));
    result
}
