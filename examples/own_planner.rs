//! A planner written outside the harness, with only its public API: a greedy RRT (goal bias
//! `greed`, default 0.5) registered under `greedy-rrt`, run on the smoothing study's twelve
//! maps beside RRT-Connect, and written to Parquet like any study.
//!
//! ```sh
//! cargo run --release --example own_planner     # writes results/own-planner/runs.parquet
//! ```
//!
//! docs/EXTENDING.md walks through it; `tests/it/extending.rs` runs it in `make test`.

use std::path::Path;
use std::sync::Arc;

use reachgrasp::collision::{euclidean, MotionValidator};
use reachgrasp::planner::tree::Tree;
use reachgrasp::planner::{
    extend, sample_uniform, solve_to_config, ConfigLoop, Context, Extend, GoalKind, Named, NearestNeighbors, OwnSettings, Path as CPath, Planner, Registry,
    Request, SettingError, Status,
};
use reachgrasp::runner::{self, OutputOptions, RunOptions, RunReport};
use reachgrasp::store::Format;
use serde::{Deserialize, Serialize};

/// The planner's own settings: read from the experiment's `[planner]` table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GreedySettings {
    /// Probability of extending towards the goal instead of a uniform sample.
    pub greed: f64,
}

impl Default for GreedySettings {
    fn default() -> Self {
        Self { greed: 0.5 }
    }
}

impl OwnSettings for GreedySettings {
    fn validate(&self) -> Result<(), SettingError> {
        if (0.0..=1.0).contains(&self.greed) {
            Ok(())
        } else {
            Err(SettingError::new("greed", format!("must lie in [0, 1], got {}", self.greed)))
        }
    }
}

/// The planner: one tree from the start, extended towards the goal with probability `greed`.
pub struct GreedyRrt(pub GreedySettings);

impl Planner for GreedyRrt {
    fn name(&self) -> String {
        "greedy-rrt".into()
    }
    fn goal_kind(&self) -> GoalKind {
        GoalKind::Config
    }
    fn solve(&self, request: &mut Request<'_>, ctx: &mut Context<'_, '_>) -> (Status, Option<CPath>) {
        // The goal configuration out of the request, and the loop below run with the
        // KD-tree of the arm's dimension (the structure is a type parameter).
        solve_to_config(self, request, ctx)
    }
}

impl ConfigLoop for GreedyRrt {
    fn grow<N: NearestNeighbors>(
        &self,
        start: &[f64],
        goal: &[f64],
        bounds: &reachgrasp::base::JointBounds,
        c: &mut Context<'_, '_>,
    ) -> (Status, Option<CPath>) {
        use rand::Rng;
        let eps = c.settings.epsilon_deg;
        let motion = MotionValidator::new(c.checker, c.settings.resolution());
        let mut tree: Tree<N> = Tree::new(start);
        let (mut q, mut scratch) = (Vec::new(), Vec::new());
        let mut done = 0;
        loop {
            if let Some(s) = c.stop.check(done) {
                c.stats.iterations = done;
                c.stats.nodes_start_tree = tree.len() as u64;
                return (s, None);
            }
            done += 1;
            if c.rng.random::<f64>() < self.0.greed {
                q.clear();
                q.extend_from_slice(goal);
            } else {
                sample_uniform(bounds, &mut *c.rng, &mut q);
            }
            let (Extend::Reached(i) | Extend::Advanced(i)) = extend(&mut tree, &q, eps, &motion, &mut scratch) else { continue };
            let near = tree.config(i).to_vec();
            if near == goal || (euclidean(&near, goal) <= eps && motion.check_motion(&near, goal)) {
                let leaf = if near == goal { i } else { tree.add(goal, i) };
                let ids = tree.branch_to(leaf);
                let vs: Vec<&[f64]> = ids.iter().map(|&k| tree.config(k)).collect();
                c.stats.iterations = done;
                c.stats.nodes_start_tree = tree.len() as u64;
                return (Status::Solved, Some(CPath::from_vertices(&vs)));
            }
        }
    }
}

/// The thesis's planners plus `greedy-rrt`.
pub fn registry() -> Registry {
    let mut r = Registry::builtin();
    r.register(Box::new(Named::<GreedySettings> { name: "greedy-rrt", goal_kind: GoalKind::Config, make: |s| Box::new(GreedyRrt(s)) }));
    r
}

/// Writes an experiment over the tree's committed maps (greedy-rrt and rrt-connect, triple
/// smoothing, `reps` repetitions) into `out` and runs it there: `out/runs.parquet`.
pub fn run(root: &Path, out: &Path, reps: u32, quiet: bool) -> reachgrasp::Result<RunReport> {
    std::fs::create_dir_all(out).map_err(|e| reachgrasp::Error::io(out, e))?;
    let maps = std::fs::canonicalize(root.join("experiments/maps")).map_err(|e| reachgrasp::Error::io(root.join("experiments/maps"), e))?;
    let exp = out.join("own-planner.toml");
    let text = format!(
        r#"[study]
name = "own-planner"
master_seed = 2026

[world]
kind = "planar-arm"
maps_dir = "{maps}"

[world.arm]
base = [500.0, 500.0]
link_lengths = [200.0, 150.0, 100.0]
joint_ranges_deg = [[-180.0, 180.0], [-160.0, 160.0], [-160.0, 160.0]]

[planner]
epsilon_deg = 10.0
greed = 0.3
max_iterations = 20000
time_limit_s = 30.0

[smoothing]
methods = ["triple"]

[[blocks]]
name = "main"
repetitions = {reps}
factors.algorithm = ["greedy-rrt", "rrt-connect"]
factors.map = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]
"#,
        maps = maps.display()
    );
    std::fs::write(&exp, text).map_err(|e| reachgrasp::Error::io(&exp, e))?;
    let opts = RunOptions { quiet, planners: Arc::new(registry()), ..Default::default() };
    runner::run_experiment(&exp, &opts, &OutputOptions::new(Some(out.to_path_buf()), Format::Parquet))
}

#[allow(dead_code)]
fn main() -> reachgrasp::Result<()> {
    let report = run(Path::new("."), Path::new("results/own-planner"), 5, false)?;
    println!("{} rows in {}\n{}", report.rows, report.file.display(), report.summary);
    Ok(())
}
