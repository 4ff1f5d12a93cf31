//! A goal-region planner of one's own on the home scenes, beside GR-RRT, through the whole
//! command line: `run`, `analyze`, `view` and `regress` all know it, because this example's
//! `main` is the reachgrasp command line with one more registry entry.
//!
//! The planner, `gr-rrt-biased`, is GR-RRT with a bias: its goal tree gains roots from the
//! same learned grasp regions (the pose source `grasp-regions`), and on a share `root_bias` of
//! the iterations the start tree CONNECTs straight towards one of the goal roots instead of
//! growing towards a uniform sample (the other iterations are GR-RRT's RRT-Connect steps).
//! It is written with the public building blocks only: `add_goal_roots`, `iterate`,
//! `connect`, `join`.
//!
//! ```sh
//! cargo run --release --example own_home_planner -- run experiments/home-own-planner.toml
//! cargo run --release --example own_home_planner -- analyze home-own-planner
//! cargo run --release --example own_home_planner -- view results/home-own-planner/runs.parquet
//! cargo run --release --example own_home_planner -- regress --config experiments/regress/home-own-planner.toml --update-baseline
//! cargo run --release --example own_home_planner -- regress --config experiments/regress/home-own-planner.toml
//! ```
//!
//! docs/EXTENDING.md ("A planner on the home scenes") walks through it; `tests/it/extending.rs`
//! runs those commands in `make test`.

use rand::Rng;
use serde::{Deserialize, Serialize};

use reachgrasp::base::JointBounds;
use reachgrasp::cli::Extensions;
use reachgrasp::collision::MotionValidator;
use reachgrasp::grasp::sampler::{pose_source, PoseSourceKind};
use reachgrasp::planner::tree::{keep, Tree};
use reachgrasp::planner::{
    add_goal_roots, connect, iterate, join, with_nn_for_dim, Context, Extend, Goal, GoalKind, GoalSampler, Named, NearestNeighbors, OwnSettings, Path as CPath,
    Planner, Registry, Request, Scratch, SettingError, Status, WithNn,
};

/// The planner's own settings, read from the experiment's `[planner]` table. `p_sample` is
/// the key GR-RRT reads too, so both draw goal poses at the same rate.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BiasedSettings {
    /// Probability per iteration of drawing a new goal pose (GR-RRT's `p_sample`).
    pub p_sample: f64,
    /// Probability per iteration of CONNECTing the start tree towards a goal root.
    pub root_bias: f64,
}

impl Default for BiasedSettings {
    fn default() -> Self {
        Self { p_sample: 0.1, root_bias: 0.2 }
    }
}

impl OwnSettings for BiasedSettings {
    fn validate(&self) -> Result<(), SettingError> {
        if !(self.p_sample > 0.0 && self.p_sample <= 1.0) {
            return Err(SettingError::new("p_sample", format!("must lie in (0, 1], got {}", self.p_sample)));
        }
        if !(0.0..=1.0).contains(&self.root_bias) {
            return Err(SettingError::new("root_bias", format!("must lie in [0, 1], got {}", self.root_bias)));
        }
        Ok(())
    }
}

/// GR-RRT with a bias towards its goal roots.
pub struct BiasedGrRrt {
    settings: BiasedSettings,
    /// Where the goal poses come from in the object's grasp model: a reach-to-grasp study
    /// takes only a goal-region planner with a pose source.
    poses: Box<dyn PoseSourceKind>,
}

impl Planner for BiasedGrRrt {
    fn name(&self) -> String {
        "gr-rrt-biased".into()
    }
    fn goal_kind(&self) -> GoalKind {
        GoalKind::Region
    }
    fn pose_source(&self) -> Option<&dyn PoseSourceKind> {
        Some(self.poses.as_ref())
    }
    fn solve(&self, request: &mut Request<'_>, ctx: &mut Context<'_, '_>) -> (Status, Option<CPath>) {
        // The loop is generic in the nearest-neighbour structure; `with_nn_for_dim` picks the
        // KD-tree of the arm's dimension.
        struct Run<'a, 'r, 'c, 's> {
            planner: &'a BiasedGrRrt,
            start: &'a [f64],
            bounds: &'a JointBounds,
            sampler: &'a mut (dyn GoalSampler + 's),
            ctx: &'a mut Context<'r, 'c>,
        }
        impl WithNn for Run<'_, '_, '_, '_> {
            type Output = (Status, Option<CPath>);
            fn run<N: NearestNeighbors>(self) -> Self::Output {
                self.planner.grow::<N>(self.start, self.bounds, self.sampler, self.ctx)
            }
        }
        let (start, bounds) = (request.start, request.bounds);
        let Goal::Region(sampler) = &mut request.goal else { return (Status::InvalidGoal, None) };
        with_nn_for_dim(start.len(), Run { planner: self, start, bounds, sampler: &mut **sampler, ctx })
    }
}

impl BiasedGrRrt {
    fn grow<N: NearestNeighbors>(
        &self,
        start: &[f64],
        bounds: &JointBounds,
        sampler: &mut dyn GoalSampler,
        c: &mut Context<'_, '_>,
    ) -> (Status, Option<CPath>) {
        let eps = c.settings.epsilon_deg;
        let motion = MotionValidator::new(c.checker, c.settings.resolution());
        // trees[0] from the start; trees[1] starts empty and gains a root per accepted goal.
        let mut trees: [Tree<N>; 2] = [Tree::new(start), Tree::empty(start.len())];
        let mut roots: Vec<u32> = Vec::new();
        let (mut a, mut buf, mut drawn, mut step) = (0usize, Scratch::default(), Vec::new(), Vec::new());
        let mut done = 0u64;
        let result = loop {
            if let Some(s) = c.stop.check(done) {
                break (s, None);
            }
            done += 1;
            // New goal roots, as GR-RRT draws them: always while there are none, then with
            // probability p_sample. Each collision-free solution is one CD call.
            if trees[1].is_empty() || c.rng.random::<f64>() < self.settings.p_sample {
                let before = trees[1].len() as u32;
                let added = add_goal_roots(&mut trees[1], sampler, c.checker, &mut *c.rng, c.goals, &mut drawn);
                roots.extend(before..before + added as u32);
                if trees[1].is_empty() {
                    continue;
                }
            }
            if c.rng.random::<f64>() < self.settings.root_bias {
                // The bias: CONNECT the start tree towards a goal root drawn at random.
                let root = roots[c.rng.random_range(0..roots.len())];
                let target = trees[1].config(root).to_vec();
                if let Extend::Reached(leaf) = connect(&mut trees[0], &target, eps, &motion, &mut step) {
                    break (Status::Solved, Some(join(&trees[0], leaf, &trees[1], root)));
                }
                continue;
            }
            // Otherwise one RRT-Connect iteration, as GR-RRT's.
            if let Some(p) = iterate(&mut trees, &mut a, bounds, eps, &motion, &mut *c.rng, &mut buf) {
                break (Status::Solved, Some(p));
            }
        };
        c.stats.iterations = done;
        c.stats.nodes_start_tree = trees[0].len() as u64;
        c.stats.nodes_goal_tree = trees[1].len() as u64;
        // Recorded for `reachgrasp view` (a no-op in a sweep).
        keep(&mut c.trees, &[("start", &trees[0]), ("goal", &trees[1])]);
        result
    }
}

/// The harness's planners plus `gr-rrt-biased`: one entry, whose planner carries the
/// pose source it draws its goal poses from.
pub fn registry() -> Registry {
    let mut r = Registry::builtin();
    r.register(Box::new(Named::<BiasedSettings> {
        name: "gr-rrt-biased",
        goal_kind: GoalKind::Region,
        make: |settings| Box::new(BiasedGrRrt { settings, poses: pose_source("grasp-regions", None).expect("a built-in pose source") }),
    }));
    r
}

/// The reachgrasp command line with this registry (and every built-in study kind).
pub fn extensions() -> Extensions {
    Extensions { planners: registry(), ..Default::default() }
}

#[allow(dead_code)]
fn main() {
    reachgrasp::cli::main_with(extensions())
}
