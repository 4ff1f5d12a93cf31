//! Grasp-aware anytime planning (beyond the thesis, its ch. 6: "trading planning time for
//! better results ... a cost function that accounts for grasp quality, in addition to path
//! length"): a first path as fast as the thesis's planners find one, then RRT* (Karaman &
//! Frazzoli 2011) improving it until the budget is spent.
//!
//! 1. **First path.** GR-RRT's engine (or RRT-Connect, to a goal configuration) runs until it
//!    connects, as the thesis's planner does.
//! 2. **Refinement.** Its vertices seed a single tree from the start whose nodes carry their
//!    cost-to-come (path length, degrees). Each iteration draws a new goal pose with
//!    probability `p_sample` (the goal configurations become pending goals, each with the
//!    grade of the grasp it reaches), steers towards a pending goal with probability
//!    `anytime_goal_bias` or else towards a uniform sample, chooses the new node's parent
//!    among its k nearest (k = ⌈e(1 + 1/d) ln n⌉, OMPL's default for RRT*) and rewires them
//!    through it. A pending goal within ε of a new node joins the tree through it.
//! 3. **Cost.** A path to goal g costs its length + λ·(1 − grade(g)) (`anytime_lambda_deg`,
//!    degrees of path worth one unit of grade; λ = 0 is path length alone, and a goal
//!    configuration has no grade). The best path is the cheapest goal node's branch.
//!
//! Each improvement of the best cost is a [`Progress`] sample (time, iterations, cost, grade,
//! length), as OMPL's benchmark records its planners' progress properties. The run stops at
//! the budget: the study's `time_limit_s` and `max_iterations`, or the name's own budget
//! (`gr-rrt-star-0.5s`); it is `Solved` when it holds a path then. With a wall-clock budget the
//! rows depend on the machine's speed; an iteration budget keeps them bit for bit.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::entry::{OwnSettings, PlannerEntry, SettingError};
use super::goal_regions::{self, GoalRegionSettings};
use super::tree::TreeSnapshot;
use super::{
    rrt_connect, sample_uniform, with_nn_for_dim, Context, Goal, GoalKind, GoalSampler, NearestNeighbors, Path, PlanStats, Planner, PlannerSettings, Progress,
    Request, Status, StopCondition, WithNn,
};
use crate::base::JointBounds;
use crate::collision::{euclidean, MotionValidator};
use crate::grasp::sampler::{pose_source, PoseSourceKind};

/// The anytime planner's own settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnytimeSettings {
    /// λ: degrees of path length one unit of grasp grade is worth (default 100).
    pub anytime_lambda_deg: f64,
    /// Probability per refinement iteration of steering towards a pending goal (default 0.05,
    /// OMPL's goal bias).
    pub anytime_goal_bias: f64,
}

impl Default for AnytimeSettings {
    fn default() -> Self {
        Self { anytime_lambda_deg: 100.0, anytime_goal_bias: 0.05 }
    }
}

impl OwnSettings for AnytimeSettings {
    fn validate(&self) -> Result<(), SettingError> {
        if !(self.anytime_lambda_deg.is_finite() && self.anytime_lambda_deg >= 0.0) {
            return Err(SettingError::new("anytime_lambda_deg", format!("must be a finite number of degrees ≥ 0, got {}", self.anytime_lambda_deg)));
        }
        if !(0.0..=1.0).contains(&self.anytime_goal_bias) {
            return Err(SettingError::new("anytime_goal_bias", format!("must lie in [0, 1], got {}", self.anytime_goal_bias)));
        }
        Ok(())
    }
}

/// The anytime planner: RRT-Connect's or GR-RRT's first path, then RRT* refinement.
#[derive(Debug)]
pub struct AnytimePlanner {
    /// The name written to rows.
    pub name: String,
    /// Its own settings.
    pub settings: AnytimeSettings,
    /// The goal-region engine's settings (its `p_sample`).
    pub engine: GoalRegionSettings,
    /// A budget of its own, seconds (from the name), below the study's time limit.
    pub budget_s: Option<f64>,
    /// Where goal poses come from (`None`: plans to a goal configuration).
    pub poses: Option<Box<dyn PoseSourceKind>>,
}

impl Planner for AnytimePlanner {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn goal_kind(&self) -> GoalKind {
        if self.poses.is_some() {
            GoalKind::Region
        } else {
            GoalKind::Config
        }
    }
    fn pose_source(&self) -> Option<&dyn PoseSourceKind> {
        self.poses.as_deref()
    }
    fn solve(&self, request: &mut Request<'_>, ctx: &mut Context<'_, '_>) -> (Status, Option<Path>) {
        struct Run<'a, 'r, 'c, 's> {
            planner: &'a AnytimePlanner,
            start: &'a [f64],
            bounds: &'a JointBounds,
            goal: &'a mut Goal<'s>,
            ctx: &'a mut Context<'r, 'c>,
        }
        impl WithNn for Run<'_, '_, '_, '_> {
            type Output = (Status, Option<Path>);
            fn run<N: NearestNeighbors>(self) -> Self::Output {
                self.planner.run::<N>(self.start, self.bounds, self.goal, self.ctx)
            }
        }
        let (start, bounds) = (request.start, request.bounds);
        with_nn_for_dim(start.len(), Run { planner: self, start, bounds, goal: &mut request.goal, ctx })
    }
}

/// The refinement tree: configurations, parents, children, cost-to-come and, for a goal
/// node, its grade (`Some(None)`: a goal configuration without a grade).
struct StarTree<N> {
    dim: usize,
    configs: Vec<f64>,
    parent: Vec<u32>,
    children: Vec<Vec<u32>>,
    cost: Vec<f64>,
    goal: Vec<Option<Option<f64>>>,
    nn: N,
}

impl<N: NearestNeighbors> StarTree<N> {
    fn new(start: &[f64]) -> Self {
        let mut nn = N::with_dim(start.len());
        nn.add(start, 0);
        Self { dim: start.len(), configs: start.to_vec(), parent: vec![u32::MAX], children: vec![Vec::new()], cost: vec![0.0], goal: vec![None], nn }
    }
    fn len(&self) -> usize {
        self.parent.len()
    }
    fn config(&self, i: u32) -> &[f64] {
        let s = i as usize * self.dim;
        &self.configs[s..s + self.dim]
    }
    fn add(&mut self, q: &[f64], parent: u32, goal: Option<Option<f64>>) -> u32 {
        let i = self.len() as u32;
        let c = self.cost[parent as usize] + euclidean(self.config(parent), q);
        self.configs.extend_from_slice(q);
        self.parent.push(parent);
        self.children.push(Vec::new());
        self.children[parent as usize].push(i);
        self.cost.push(c);
        self.goal.push(goal);
        self.nn.add(q, i);
        i
    }
    /// Moves `i` under `p`, lowering the cost of its whole subtree.
    fn reparent(&mut self, i: u32, p: u32, cost: f64) {
        let old = self.parent[i as usize] as usize;
        self.children[old].retain(|&c| c != i);
        self.children[p as usize].push(i);
        self.parent[i as usize] = p;
        let delta = self.cost[i as usize] - cost;
        let mut stack = vec![i];
        while let Some(j) = stack.pop() {
            self.cost[j as usize] -= delta;
            stack.extend_from_slice(&self.children[j as usize]);
        }
    }
    fn branch(&self, i: u32) -> Path {
        let mut idx = vec![i];
        let mut cur = i;
        while self.parent[cur as usize] != u32::MAX {
            cur = self.parent[cur as usize];
            idx.push(cur);
        }
        idx.reverse();
        let verts: Vec<&[f64]> = idx.iter().map(|&j| self.config(j)).collect();
        Path::from_vertices(&verts)
    }
}

impl AnytimePlanner {
    fn run<N: NearestNeighbors>(&self, start: &[f64], bounds: &JointBounds, goal: &mut Goal<'_>, ctx: &mut Context<'_, '_>) -> (Status, Option<Path>) {
        let mut limits: PlannerSettings = ctx.settings.clone();
        if let Some(b) = self.budget_s {
            limits.time_limit_s = limits.time_limit_s.min(b);
        }
        let stop = StopCondition::new(&limits);
        // 1. The first path, as the thesis's planner finds it: the trial's context with this
        //    planner's budget and its own counts.
        let mut first_stats = PlanStats::default();
        let (status, first) = {
            let mut first_ctx = Context {
                checker: ctx.checker,
                settings: ctx.settings,
                stop: &stop,
                rng: &mut *ctx.rng,
                stats: &mut first_stats,
                goals: &mut *ctx.goals,
                progress: &mut *ctx.progress,
                trees: ctx.trees.as_deref_mut(),
            };
            match goal {
                Goal::Config(g) => rrt_connect::solve::<N>(start, g, bounds, &mut first_ctx),
                Goal::Region(s) => goal_regions::grow::<N>(start, bounds, &self.engine, &mut **s, &mut first_ctx),
            }
        };
        let settings = ctx.settings;
        let checker = ctx.checker;
        let rng = &mut *ctx.rng;
        let Some(first) = first else {
            *ctx.stats = first_stats;
            return (status, None);
        };
        let mut sampler: Option<&mut dyn GoalSampler> = match goal {
            Goal::Config(_) => None,
            Goal::Region(s) => Some(&mut **s),
        };
        // 2. The refinement tree, seeded with the first path.
        let lambda = self.settings.anytime_lambda_deg;
        let mut tree = StarTree::<N>::new(start);
        let mut last = 0u32;
        for k in 1..first.len() {
            let is_goal = k + 1 == first.len();
            let grade = if is_goal { Some(sampler.as_mut().and_then(|s| s.grade(first.vertex(k)))) } else { None };
            last = tree.add(first.vertex(k), last, grade);
        }
        let total = |t: &StarTree<N>, i: u32| t.cost[i as usize] + t.goal[i as usize].flatten().map_or(0.0, |g| lambda * (1.0 - g));
        let mut goal_nodes = vec![last];
        let mut best = (total(&tree, last), last);
        let record = |tree: &StarTree<N>, best: (f64, u32), done: u64, progress: &mut Vec<Progress>| {
            let i = best.1 as usize;
            progress.push(Progress {
                time_s: stop.elapsed_s(),
                iterations: done,
                best_cost: best.0,
                best_grade: tree.goal[i].flatten(),
                best_length_deg: tree.cost[i],
            });
        };
        let mut done = first_stats.iterations;
        record(&tree, best, done, ctx.progress);
        let motion = MotionValidator::new(checker, settings.resolution());
        let eps = settings.epsilon_deg;
        let d = start.len() as f64;
        let k_rrt = std::f64::consts::E * (1.0 + 1.0 / d);
        let mut pending: Vec<(Vec<f64>, Option<f64>)> = Vec::new();
        let (mut drawn, mut q_rand, mut q_new, mut near) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        while stop.check(done).is_none() {
            done += 1;
            // New goals, graded.
            if let Some(s) = sampler.as_mut().filter(|_| rng.random::<f64>() < self.engine.p_sample) {
                drawn.clear();
                s.sample_goals(rng, &mut drawn);
                ctx.goals.samples += 1;
                ctx.goals.ik_solutions += drawn.len() as u64;
                for g in &drawn {
                    if checker.check(g) && s.accept(g) {
                        ctx.goals.roots += 1;
                        let grade = s.grade(g);
                        pending.push((g.clone(), grade));
                    }
                }
            }
            // Steer towards a pending goal or a uniform sample.
            if !pending.is_empty() && rng.random::<f64>() < self.settings.anytime_goal_bias {
                let j = rng.random_range(0..pending.len());
                q_rand.clear();
                q_rand.extend_from_slice(&pending[j].0);
            } else {
                sample_uniform(bounds, rng, &mut q_rand);
            }
            let Some(nearest) = tree.nn.nearest(&q_rand) else { break };
            let qn = tree.config(nearest);
            let dist = euclidean(qn, &q_rand);
            if dist == 0.0 {
                continue;
            }
            q_new.clear();
            let frac = (eps / dist).min(1.0);
            q_new.extend(qn.iter().zip(&q_rand).map(|(a, b)| a + (b - a) * frac));
            if !motion.check_step(qn, &q_new) {
                continue;
            }
            // Choose the parent among the k nearest, then rewire them through the new node.
            let n = tree.len() as f64;
            let k = ((k_rrt * n.ln()).ceil() as usize).clamp(1, tree.len());
            tree.nn.nearest_k(&q_new, k, &mut near);
            let mut parent = (tree.cost[nearest as usize] + euclidean(tree.config(nearest), &q_new), nearest);
            for &j in &near {
                let c = tree.cost[j as usize] + euclidean(tree.config(j), &q_new);
                if c < parent.0 && motion.check_motion(tree.config(j), &q_new) {
                    parent = (c, j);
                }
            }
            let new = tree.add(&q_new, parent.1, None);
            // Costs fall only through a rewire or a goal joining: the best is looked for then.
            let mut changed = false;
            for &j in &near {
                if j == parent.1 || j == 0 {
                    continue;
                }
                let c = tree.cost[new as usize] + euclidean(&q_new, tree.config(j));
                if c < tree.cost[j as usize] && motion.check_motion(&q_new, tree.config(j)) {
                    tree.reparent(j, new, c);
                    changed = true;
                }
            }
            // Pending goals within ε join the tree through the new node.
            let mut p = 0;
            while p < pending.len() {
                if euclidean(&q_new, &pending[p].0) <= eps && motion.check_motion(&q_new, &pending[p].0) {
                    let (g, grade) = pending.swap_remove(p);
                    goal_nodes.push(tree.add(&g, new, Some(grade)));
                    changed = true;
                } else {
                    p += 1;
                }
            }
            if !changed {
                continue;
            }
            let now = goal_nodes.iter().map(|&g| (total(&tree, g), g)).fold(best, |a, b| if b.0 < a.0 { b } else { a });
            if now.0 < best.0 {
                best = now;
                record(&tree, best, done, ctx.progress);
            }
        }
        ctx.stats.iterations = done;
        if let Some(out) = ctx.trees.as_deref_mut() {
            out.push(TreeSnapshot { role: "refinement".into(), dim: tree.dim, configs: tree.configs.clone(), parents: tree.parent.clone() });
        }
        // The start tree is the refinement tree (the first path's start tree is left behind);
        // the goal tree is the first path's.
        ctx.stats.nodes_start_tree = tree.len() as u64;
        ctx.stats.nodes_goal_tree = first_stats.nodes_goal_tree;
        (Status::Solved, Some(tree.branch(best.1)))
    }
}

/// The registry's entry: `rrt-star` (to a goal configuration) or `gr-rrt-star` (GR-RRT's
/// grasp regions), each also as `<name>-<seconds>s` with a budget of its own.
struct AnytimeEntry {
    family: &'static str,
    source: Option<&'static str>,
}

fn budget_of(family: &str, name: &str) -> Option<Option<f64>> {
    if name == family {
        return Some(None);
    }
    let secs: f64 = name.strip_prefix(family)?.strip_prefix('-')?.strip_suffix('s')?.parse().ok()?;
    (secs.is_finite() && secs > 0.0).then_some(Some(secs))
}

impl PlannerEntry for AnytimeEntry {
    fn names(&self) -> Vec<String> {
        vec![self.family.to_string(), format!("{}-<seconds>s", self.family)]
    }
    fn goal_kind(&self) -> GoalKind {
        if self.source.is_some() {
            GoalKind::Region
        } else {
            GoalKind::Config
        }
    }
    fn keys(&self) -> Vec<String> {
        let mut k = AnytimeSettings::keys();
        if self.source.is_some() {
            k.extend(GoalRegionSettings::keys());
        }
        k
    }
    fn build(&self, name: &str, own: &toml::Table) -> Option<Result<Box<dyn Planner>, SettingError>> {
        let budget_s = budget_of(self.family, name)?;
        let poses = match self.source {
            Some(s) => Some(pose_source(s, None)?),
            None => None,
        };
        Some(AnytimeSettings::from_table(own).and_then(|settings| {
            let engine = if poses.is_some() { GoalRegionSettings::from_table(own)? } else { GoalRegionSettings::default() };
            Ok(Box::new(AnytimePlanner { name: name.to_string(), settings, engine, budget_s, poses }) as Box<dyn Planner>)
        }))
    }
    fn check(&self, own: &toml::Table) -> Result<(), SettingError> {
        AnytimeSettings::from_table(own).map(drop)
    }
}

/// `rrt-star`: RRT-Connect's first path, then RRT* on path length, to a goal configuration.
pub fn rrt_star_entry() -> Box<dyn PlannerEntry> {
    Box::new(AnytimeEntry { family: "rrt-star", source: None })
}

/// `gr-rrt-star`: GR-RRT's first path, then RRT* on length + λ·(1 − grade) over GR-RRT's goals.
pub fn gr_rrt_star_entry() -> Box<dyn PlannerEntry> {
    Box::new(AnytimeEntry { family: "gr-rrt-star", source: Some("grasp-regions") })
}
