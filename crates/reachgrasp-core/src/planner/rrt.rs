//! Goal-biased RRT (LaValle 1998; thesis §2.4.3 and Fig. 12, goal bias from Urmson & Simmons
//! 2003): one tree from the start; with probability K the sample is the goal itself.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::entry::{Named, OwnSettings, PlannerEntry, SettingError};
use super::steps::{extend, sample_uniform, Extend};
use super::tree::{keep, Tree};
use super::{solve_to_config, ConfigLoop, Context, GoalKind, NearestNeighbors, Path, Planner, Request, Status};
use crate::base::JointBounds;
use crate::collision::{euclidean, MotionValidator};

/// The goal-biased RRT's own settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RrtSettings {
    /// Goal bias K: probability of sampling the goal (default 0.10, thesis Appendix I).
    pub goal_bias: f64,
}

impl Default for RrtSettings {
    fn default() -> Self {
        Self { goal_bias: 0.10 }
    }
}

impl OwnSettings for RrtSettings {
    fn validate(&self) -> Result<(), SettingError> {
        if !(0.0..=1.0).contains(&self.goal_bias) {
            return Err(SettingError::new("goal_bias", format!("must lie in [0, 1], got {}", self.goal_bias)));
        }
        Ok(())
    }
}

/// Goal-biased RRT as a [`Planner`].
#[derive(Debug, Clone, Default)]
pub struct GoalBiasedRrt(pub RrtSettings);

/// The registry's entry: `goal-biased-rrt`.
pub fn entry() -> Box<dyn PlannerEntry> {
    Box::new(Named::<RrtSettings> { name: "goal-biased-rrt", goal_kind: GoalKind::Config, make: |s| Box::new(GoalBiasedRrt(s)) })
}

impl Planner for GoalBiasedRrt {
    fn name(&self) -> String {
        "goal-biased-rrt".into()
    }
    fn goal_kind(&self) -> GoalKind {
        GoalKind::Config
    }
    fn solve(&self, request: &mut Request<'_>, ctx: &mut Context<'_, '_>) -> (Status, Option<Path>) {
        solve_to_config(self, request, ctx)
    }
}

impl ConfigLoop for GoalBiasedRrt {
    fn grow<N: NearestNeighbors>(&self, start: &[f64], goal: &[f64], bounds: &JointBounds, c: &mut Context<'_, '_>) -> (Status, Option<Path>) {
        solve::<N>(start, goal, bounds, &self.0, c)
    }
}

/// Grows one tree until a node reaches the goal, or connects to it from within ε through a
/// segment checked at the settings' resolution.
/// Everything else it reads (checker, settings, stop, stream) and writes (stats, the trees
/// when recorded) is the trial's [`Context`].
pub(super) fn solve<N: NearestNeighbors>(
    start: &[f64],
    goal: &[f64],
    bounds: &JointBounds,
    own: &RrtSettings,
    ctx: &mut Context<'_, '_>,
) -> (Status, Option<Path>) {
    let eps = ctx.settings.epsilon_deg;
    let motion = MotionValidator::new(ctx.checker, ctx.settings.resolution());
    let (stop, rng) = (ctx.stop, &mut *ctx.rng);
    let mut tree: Tree<N> = Tree::new(start);
    let (mut q_rand, mut scratch) = (Vec::with_capacity(start.len()), Vec::new());
    let mut done = 0u64;
    let result = loop {
        if let Some(s) = stop.check(done) {
            break (s, None);
        }
        done += 1;
        // 1. Sample: the goal with probability K, else uniform in the joint ranges.
        let towards_goal = rng.random::<f64>() < own.goal_bias;
        if towards_goal {
            q_rand.clear();
            q_rand.extend_from_slice(goal);
        } else {
            sample_uniform(bounds, rng, &mut q_rand);
        }
        // 2. EXTEND towards it.
        let new = match extend(&mut tree, &q_rand, eps, &motion, &mut scratch) {
            Extend::Trapped => continue,
            Extend::Reached(i) | Extend::Advanced(i) => i,
        };
        // 3. Goal test: reached exactly, or within ε with a valid connecting segment.
        let q_new = tree.config(new);
        if q_new == goal {
            break (Status::Solved, Some(branch_path(&tree, new)));
        }
        if euclidean(q_new, goal) <= eps && motion.check_motion(q_new, goal) {
            let g = tree.add(goal, new);
            break (Status::Solved, Some(branch_path(&tree, g)));
        }
    };
    ctx.stats.iterations = done;
    ctx.stats.nodes_start_tree = tree.len() as u64;
    debug_assert!(tree.well_formed());
    keep(&mut ctx.trees, &[("start", &tree)]);
    result
}

fn branch_path<N: NearestNeighbors>(tree: &Tree<N>, leaf: u32) -> Path {
    let ids = tree.branch_to(leaf);
    Path::from_vertices(&ids.iter().map(|&i| tree.config(i)).collect::<Vec<_>>())
}
