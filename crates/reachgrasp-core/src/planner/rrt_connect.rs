//! RRT-Connect (Kuffner & LaValle 2000; thesis Fig. 13): a tree from each end; each iteration
//! EXTENDs one tree towards a uniform sample and CONNECTs the other to the new node, then the
//! trees swap roles.

use rand::Rng;

use super::entry::{Named, PlannerEntry};
use super::steps::{connect, extend, sample_uniform, Extend};
use super::tree::{keep, Tree};
use super::{solve_to_config, ConfigLoop, Context, GoalKind, NearestNeighbors, Path, Planner, Request, Status};
use crate::base::JointBounds;
use crate::collision::{MotionValidator, ValidityChecker};

/// Reusable buffers of one planning run of [`iterate`].
#[derive(Debug, Default)]
pub struct Scratch {
    q_rand: Vec<f64>,
    q_new: Vec<f64>,
    step: Vec<f64>,
}

/// One RRT-Connect iteration: sample uniformly, EXTEND τ_a (2.2), CONNECT τ_b to the new node
/// (2.2.1; a Reached joins the trees and returns the start-to-goal path), SWAP (2.2.2).
/// `trees[0]` grows from the start; `a` is the tree extended this iteration. The goal tree may
/// have many roots (a goal region's): the path ends at the root of the branch it joined.
pub fn iterate<N: NearestNeighbors, V: ValidityChecker + ?Sized, R: Rng>(
    trees: &mut [Tree<N>; 2],
    a: &mut usize,
    bounds: &JointBounds,
    eps: f64,
    motion: &MotionValidator<V>,
    rng: &mut R,
    buf: &mut Scratch,
) -> Option<Path> {
    sample_uniform(bounds, rng, &mut buf.q_rand);
    let new_a = match extend(&mut trees[*a], &buf.q_rand, eps, motion, &mut buf.step) {
        Extend::Trapped => {
            *a = 1 - *a;
            return None;
        }
        Extend::Reached(i) | Extend::Advanced(i) => i,
    };
    buf.q_new.clear();
    buf.q_new.extend_from_slice(trees[*a].config(new_a));
    if let Extend::Reached(new_b) = connect(&mut trees[1 - *a], &buf.q_new, eps, motion, &mut buf.step) {
        let (start_leaf, goal_leaf) = if *a == 0 { (new_a, new_b) } else { (new_b, new_a) };
        return Some(join(&trees[0], start_leaf, &trees[1], goal_leaf));
    }
    *a = 1 - *a;
    None
}

/// RRT-Connect from `start` to `goal` inside `bounds`, reading and writing the trial's
/// [`Context`] (the anytime planner hands it one with its own stop and stats).
pub(super) fn solve<N: NearestNeighbors>(start: &[f64], goal: &[f64], bounds: &JointBounds, ctx: &mut Context<'_, '_>) -> (Status, Option<Path>) {
    let eps = ctx.settings.epsilon_deg;
    let motion = MotionValidator::new(ctx.checker, ctx.settings.resolution());
    let (stop, rng) = (ctx.stop, &mut *ctx.rng);
    let mut trees: [Tree<N>; 2] = [Tree::new(start), Tree::new(goal)];
    // `a` is the tree extended towards the sample this iteration; trees[0] grows from the start.
    let mut a = 0usize;
    let mut buf = Scratch::default();
    let mut done = 0u64;
    let result = loop {
        if let Some(s) = stop.check(done) {
            break (s, None);
        }
        done += 1;
        if let Some(p) = iterate(&mut trees, &mut a, bounds, eps, &motion, rng, &mut buf) {
            break (Status::Solved, Some(p));
        }
    };
    ctx.stats.iterations = done;
    ctx.stats.nodes_start_tree = trees[0].len() as u64;
    ctx.stats.nodes_goal_tree = trees[1].len() as u64;
    debug_assert!(trees[0].well_formed() && trees[1].well_formed());
    keep(&mut ctx.trees, &[("start", &trees[0]), ("goal", &trees[1])]);
    result
}

/// Start-tree branch to `s`, then the goal-tree branch from `g` back to its root; `s` and `g`
/// hold the same configuration, which appears once. With a many-rooted goal tree the path
/// ends at `g`'s root.
pub fn join<N: NearestNeighbors>(start: &Tree<N>, s: u32, goal: &Tree<N>, g: u32) -> Path {
    let mut verts: Vec<&[f64]> = start.branch_to(s).iter().map(|&i| start.config(i)).collect();
    let mut back = goal.branch_to(g);
    back.reverse();
    verts.extend(back.iter().skip(1).map(|&i| goal.config(i)));
    Path::from_vertices(&verts)
}

/// RRT-Connect as a [`Planner`] (no settings of its own).
#[derive(Debug, Clone, Copy, Default)]
pub struct RrtConnect;

/// The registry's entry: `rrt-connect`.
pub fn entry() -> Box<dyn PlannerEntry> {
    Box::new(Named::<()> { name: "rrt-connect", goal_kind: GoalKind::Config, make: |()| Box::new(RrtConnect) })
}

impl Planner for RrtConnect {
    fn name(&self) -> String {
        "rrt-connect".into()
    }
    fn goal_kind(&self) -> GoalKind {
        GoalKind::Config
    }
    fn solve(&self, request: &mut Request<'_>, ctx: &mut Context<'_, '_>) -> (Status, Option<Path>) {
        solve_to_config(self, request, ctx)
    }
}

impl ConfigLoop for RrtConnect {
    fn grow<N: NearestNeighbors>(&self, start: &[f64], goal: &[f64], bounds: &JointBounds, c: &mut Context<'_, '_>) -> (Status, Option<Path>) {
        solve::<N>(start, goal, bounds, c)
    }
}
