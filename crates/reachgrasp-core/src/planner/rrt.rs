//! Goal-biased RRT (LaValle 1998; thesis §2.4.3 and Fig. 12, goal bias from Urmson & Simmons
//! 2003): one tree from the start; with probability K the sample is the goal itself.

use rand::Rng;

use super::tree::Tree;
use super::{extend, sample_uniform, Extend, NearestNeighbors, Path, PlanStats, PlannerSettings, Problem, Status, StopCondition};
use crate::collision::{euclidean, CountingChecker, MotionValidator, ValidityChecker};

/// Grows one tree until a node reaches the goal, or connects to it from within ε through a
/// segment checked at the settings' resolution.
pub(super) fn solve<N: NearestNeighbors, V: ValidityChecker + ?Sized, R: Rng>(
    problem: &Problem,
    settings: &PlannerSettings,
    checker: &CountingChecker<V>,
    stop: &StopCondition,
    rng: &mut R,
    stats: &mut PlanStats,
) -> (Status, Option<Path>) {
    let eps = settings.epsilon_deg;
    let motion = MotionValidator::new(checker, settings.resolution());
    let mut tree: Tree<N> = Tree::new(&problem.start);
    let (mut q_rand, mut scratch) = (Vec::with_capacity(problem.start.len()), Vec::new());
    let mut done = 0u64;
    let result = loop {
        if let Some(s) = stop.check(done) {
            break (s, None);
        }
        done += 1;
        // 1. Sample: the goal with probability K, else uniform in the joint ranges.
        let towards_goal = rng.random::<f64>() < settings.goal_bias;
        if towards_goal {
            q_rand.clear();
            q_rand.extend_from_slice(&problem.goal);
        } else {
            sample_uniform(&problem.bounds, rng, &mut q_rand);
        }
        // 2. EXTEND towards it.
        let new = match extend(&mut tree, &q_rand, eps, &motion, &mut scratch) {
            Extend::Trapped => continue,
            Extend::Reached(i) | Extend::Advanced(i) => i,
        };
        // 3. Goal test: reached exactly, or within ε with a valid connecting segment.
        let q_new = tree.config(new);
        if q_new == problem.goal.as_slice() {
            break (Status::Solved, Some(branch_path(&tree, new)));
        }
        if euclidean(q_new, &problem.goal) <= eps && motion.check_motion(q_new, &problem.goal) {
            let g = tree.add(&problem.goal, new);
            break (Status::Solved, Some(branch_path(&tree, g)));
        }
    };
    stats.iterations = done;
    stats.nodes_start_tree = tree.len() as u64;
    debug_assert!(tree.well_formed());
    result
}

fn branch_path<N: NearestNeighbors>(tree: &Tree<N>, leaf: u32) -> Path {
    let ids = tree.branch_to(leaf);
    Path::from_vertices(&ids.iter().map(|&i| tree.config(i)).collect::<Vec<_>>())
}
