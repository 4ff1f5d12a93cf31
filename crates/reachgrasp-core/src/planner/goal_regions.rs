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

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::entry::{OwnSettings, SettingError};
use super::rrt_connect::{iterate, Scratch};
use super::tree::{keep, Tree};
use super::{with_nn_for_dim, Context, Goal, GoalKind, GoalSampler, GoalStats, NearestNeighbors, Path, Planner, Request, Status, WithNn};
use crate::base::JointBounds;
use crate::collision::{CountingChecker, MotionValidator, ValidityChecker};
use crate::grasp::sampler::PoseSourceKind;

/// The goal-region engine's own settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GoalRegionSettings {
    /// Probability per iteration of drawing a new goal pose (default 0.1).
    pub p_sample: f64,
}

impl Default for GoalRegionSettings {
    fn default() -> Self {
        Self { p_sample: 0.1 }
    }
}

impl OwnSettings for GoalRegionSettings {
    fn validate(&self) -> Result<(), SettingError> {
        if !(self.p_sample > 0.0 && self.p_sample <= 1.0) {
            return Err(SettingError::new("p_sample", format!("must lie in (0, 1], got {}", self.p_sample)));
        }
        Ok(())
    }
}

/// The goal-region engine as a [`Planner`]: a name (`gr-rrt`, `ikbirrt-bounded`), its
/// settings and, for the reach studies, the kind of pose source its goals come from.
#[derive(Debug)]
pub struct GoalRegionPlanner {
    /// The name written to rows.
    pub name: String,
    /// Its settings.
    pub settings: GoalRegionSettings,
    /// Where the goal poses come from in an object's grasp model (`None`: the caller's
    /// sampler alone decides, for direct [`super::plan`] calls; the reach-to-grasp studies
    /// refuse such a planner).
    pub poses: Option<Box<dyn PoseSourceKind>>,
}

impl Planner for GoalRegionPlanner {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn goal_kind(&self) -> GoalKind {
        GoalKind::Region
    }
    fn pose_source(&self) -> Option<&dyn PoseSourceKind> {
        self.poses.as_deref()
    }
    fn solve(&self, request: &mut Request<'_>, ctx: &mut Context<'_, '_>) -> (Status, Option<Path>) {
        struct Run<'a, 'r, 'c, 's> {
            start: &'a [f64],
            bounds: &'a JointBounds,
            own: &'a GoalRegionSettings,
            sampler: &'a mut (dyn GoalSampler + 's),
            ctx: &'a mut Context<'r, 'c>,
        }
        impl WithNn for Run<'_, '_, '_, '_> {
            type Output = (Status, Option<Path>);
            fn run<N: NearestNeighbors>(self) -> Self::Output {
                grow::<N>(self.start, self.bounds, self.own, self.sampler, self.ctx)
            }
        }
        let (start, bounds) = (request.start, request.bounds);
        let Goal::Region(sampler) = &mut request.goal else { return (Status::InvalidGoal, None) };
        with_nn_for_dim(start.len(), Run { start, bounds, own: &self.settings, sampler: &mut **sampler, ctx })
    }
}

/// Draws one goal pose from `sampler` and adds each of its IK solutions that is collision
/// free (one CD call each, through `checker`) and accepted by the sampler as a root of
/// `goal_tree`, counting the draw, the solutions and the roots in `goals`. `drawn` is a
/// reusable buffer. Returns the roots added. The goal-region engine's step, public so a
/// planner of one's own grows its goal tree the same way (docs/EXTENDING.md).
pub fn add_goal_roots<N: NearestNeighbors, V: ValidityChecker + ?Sized, R: Rng>(
    goal_tree: &mut Tree<N>,
    sampler: &mut dyn GoalSampler,
    checker: &CountingChecker<V>,
    rng: &mut R,
    goals: &mut GoalStats,
    drawn: &mut Vec<Vec<f64>>,
) -> u64 {
    drawn.clear();
    sampler.sample_goals(rng, drawn);
    goals.samples += 1;
    goals.ik_solutions += drawn.len() as u64;
    let mut added = 0;
    for g in drawn.iter() {
        if checker.check(g) && sampler.accept(g) {
            goal_tree.add_root(g);
            added += 1;
        }
    }
    goals.roots += added;
    added
}

/// The engine's loop from `start` inside `bounds`, its goal roots from `sampler`; counts go
/// to the trial's [`Context`] (the anytime planner hands it one with its own stop and stats).
pub(super) fn grow<N: NearestNeighbors>(
    start: &[f64],
    bounds: &JointBounds,
    own: &GoalRegionSettings,
    sampler: &mut dyn GoalSampler,
    ctx: &mut Context<'_, '_>,
) -> (Status, Option<Path>) {
    let eps = ctx.settings.epsilon_deg;
    let (checker, stop) = (ctx.checker, ctx.stop);
    let motion = MotionValidator::new(checker, ctx.settings.resolution());
    let (rng, goals) = (&mut *ctx.rng, &mut *ctx.goals);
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
        if trees[1].is_empty() || rng.random::<f64>() < own.p_sample {
            add_goal_roots(&mut trees[1], sampler, checker, rng, goals, &mut drawn);
            if trees[1].is_empty() {
                continue;
            }
        }
        // One RRT-Connect iteration (thesis Fig. 13), shared with plain RRT-Connect.
        if let Some(p) = iterate(&mut trees, &mut a, bounds, eps, &motion, rng, &mut buf) {
            break (Status::Solved, Some(p));
        }
    };
    ctx.stats.iterations = done;
    ctx.stats.nodes_start_tree = trees[0].len() as u64;
    ctx.stats.nodes_goal_tree = trees[1].len() as u64;
    debug_assert!(trees[0].well_formed() && trees[1].well_formed_with_roots(ctx.goals.roots as usize));
    keep(&mut ctx.trees, &[("start", &trees[0]), ("goal", &trees[1])]);
    result
}
