//! Sampling-based planners in configuration space (thesis §2.4.3, Figs 12–13; IKBiRRT and
//! GR-RRT, §2.6.3 and §3.2).
//!
//! [`plan`] is the one entry: a [`Query`] (a goal configuration for goal-biased RRT and
//! RRT-Connect, or a [`GoalSampler`] for the goal-region engine), the settings, a
//! [`CountingChecker`] (every configuration check is one CD call) and the trial's own RNG
//! give a [`Planned`] run. It picks the nearest-neighbour structure for the dimension, so
//! callers never see it. Failures such as the iteration limit are statuses in the outcome,
//! never errors.

pub mod goal_regions;
pub mod nn;
pub mod pose_goals;
pub mod rrt;
pub mod rrt_connect;
pub mod tree;

use std::time::Instant;

use rand::Rng;
use serde::{Deserialize, Serialize};

pub use crate::base::path::Path;
use crate::base::JointBounds;
use crate::collision::{euclidean, CountingChecker, MotionValidator, ValidityChecker};
pub use goal_regions::{GoalSampler, GoalStats};
pub use nn::{with_nn_for_dim, KiddoNn, LinearNn, NearestNeighbors, WithNn};
pub use pose_goals::{PoseGoalSampler, ReachAlgorithm};
use tree::Tree;

/// A single-query problem: start, goal and the joint limits to sample within.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Start configuration, degrees.
    pub start: Vec<f64>,
    /// Goal configuration, degrees.
    pub goal: Vec<f64>,
    /// Sampling bounds, degrees.
    pub bounds: JointBounds,
}

/// Settings shared by the RRT planners; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerSettings {
    /// EXTEND step ε, degrees (default 10, thesis Appendix I).
    pub epsilon_deg: f64,
    /// Goal bias K of the goal-biased RRT: probability of sampling the goal (default 0.10).
    pub goal_bias: f64,
    /// Iteration limit per run (default 50,000).
    pub max_iterations: u64,
    /// Wall-clock limit per run, seconds (default 30).
    pub time_limit_s: f64,
    /// Resolution of straight-segment checks (goal connection, smoothing, final path check),
    /// degrees; defaults to `epsilon_deg`.
    pub resolution_deg: Option<f64>,
    /// IKBiRRT / GR-RRT: probability per iteration of drawing a new goal pose (default 0.1).
    pub p_sample: f64,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self { epsilon_deg: 10.0, goal_bias: 0.10, max_iterations: 50_000, time_limit_s: 30.0, resolution_deg: None, p_sample: 0.1 }
    }
}

impl PlannerSettings {
    /// The segment-check resolution actually used, degrees.
    pub fn resolution(&self) -> f64 {
        self.resolution_deg.unwrap_or(self.epsilon_deg)
    }
}

/// The planners the runner knows, by the names used in experiment files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Algorithm {
    /// Goal-biased single-tree RRT (LaValle 1998; thesis Fig. 12).
    #[serde(rename = "goal-biased-rrt")]
    GoalBiasedRrt,
    /// Bidirectional RRT-Connect (Kuffner & LaValle 2000; thesis Fig. 13).
    #[serde(rename = "rrt-connect")]
    RrtConnect,
}

impl Algorithm {
    /// Every registered planner.
    pub const ALL: [Algorithm; 2] = [Algorithm::GoalBiasedRrt, Algorithm::RrtConnect];

    /// The name used in experiment files and result rows.
    pub fn name(self) -> &'static str {
        match self {
            Self::GoalBiasedRrt => "goal-biased-rrt",
            Self::RrtConnect => "rrt-connect",
        }
    }

    /// Looks a planner up by name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name() == name)
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// A path was found and verified.
    Solved,
    /// The iteration limit was reached.
    IterationLimit,
    /// The wall-clock limit was reached.
    TimeLimit,
    /// The start configuration is invalid.
    InvalidStart,
    /// The goal configuration is invalid.
    InvalidGoal,
    /// A path was found but failed the final check at the segment resolution.
    PathInvalid,
}

impl Status {
    /// The name written to result rows.
    pub fn name(self) -> &'static str {
        match self {
            Self::Solved => "solved",
            Self::IterationLimit => "iteration_limit",
            Self::TimeLimit => "time_limit",
            Self::InvalidStart => "invalid_start",
            Self::InvalidGoal => "invalid_goal",
            Self::PathInvalid => "path_invalid",
        }
    }
}

/// Counters of one planning run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlanStats {
    /// Main-loop iterations.
    pub iterations: u64,
    /// Nodes in the start tree.
    pub nodes_start_tree: u64,
    /// Nodes in the goal tree (0 for single-tree planners).
    pub nodes_goal_tree: u64,
    /// CD calls, including the start/goal checks and the final path check.
    pub cd_calls: u64,
    /// Wall-clock planning time, seconds.
    pub planning_time_s: f64,
}

/// Result of one planning run: status, the raw path when solved, and counters.
#[derive(Debug, Clone)]
pub struct PlanOutcome {
    /// How the run ended.
    pub status: Status,
    /// The raw (unsmoothed) path, start to goal, when `status` is `Solved`.
    pub path: Option<Path>,
    /// Counters.
    pub stats: PlanStats,
}

/// Iteration and wall-clock limits, checked once per iteration.
pub struct StopCondition {
    started: Instant,
    max_iterations: u64,
    time_limit_s: f64,
}

impl StopCondition {
    /// Starts the clock now.
    pub fn new(settings: &PlannerSettings) -> Self {
        Self { started: Instant::now(), max_iterations: settings.max_iterations, time_limit_s: settings.time_limit_s }
    }

    /// `Some(status)` when iteration `done` (already completed) or the clock says stop.
    #[inline]
    pub fn check(&self, done: u64) -> Option<Status> {
        if done >= self.max_iterations {
            Some(Status::IterationLimit)
        } else if self.started.elapsed().as_secs_f64() >= self.time_limit_s {
            Some(Status::TimeLimit)
        } else {
            None
        }
    }

    /// Seconds since the start.
    pub fn elapsed_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }
}

/// Result of one EXTEND (thesis Fig. 12).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extend {
    /// `q` itself was added (or was already a node).
    Reached(u32),
    /// A node ε towards `q` was added.
    Advanced(u32),
    /// The step collided; nothing was added.
    Trapped,
}

/// EXTEND(τ, q): step ε from the nearest node towards `q`.
///
/// As in the thesis, q_new costs one CD call. When the segment resolution is finer than ε,
/// the step's interior is checked at that resolution too, so every tree edge passes the
/// final path check; at the default resolution (= ε) that adds no CD call.
pub fn extend<N: NearestNeighbors, V: ValidityChecker + ?Sized>(
    tree: &mut Tree<N>,
    q: &[f64],
    epsilon: f64,
    motion: &MotionValidator<V>,
    scratch: &mut Vec<f64>,
) -> Extend {
    let near = tree.nearest(q);
    let qn = tree.config(near);
    let d = euclidean(qn, q);
    if d == 0.0 {
        return Extend::Reached(near);
    }
    scratch.clear();
    let reached = d <= epsilon;
    if reached {
        scratch.extend_from_slice(q);
    } else {
        let s = epsilon / d;
        scratch.extend(qn.iter().zip(q).map(|(a, b)| a + (b - a) * s));
    }
    if !motion.checker().check(scratch) || !motion.check_motion(qn, scratch) {
        return Extend::Trapped;
    }
    let idx = tree.add(scratch, near);
    if reached {
        Extend::Reached(idx)
    } else {
        Extend::Advanced(idx)
    }
}

/// A uniform sample inside `bounds`.
pub fn sample_uniform<R: Rng>(bounds: &JointBounds, rng: &mut R, out: &mut Vec<f64>) {
    out.clear();
    out.extend(bounds.lo.iter().zip(&bounds.hi).map(|(l, h)| l + (h - l) * rng.random::<f64>()));
}

/// A planner's path becomes a result only after every segment passes a check at the segment
/// resolution; one that does not is `PathInvalid`.
pub fn verified<V: ValidityChecker + ?Sized>(
    status: Status,
    path: Option<Path>,
    checker: &CountingChecker<V>,
    settings: &PlannerSettings,
) -> (Status, Option<Path>) {
    match path {
        Some(p) if MotionValidator::new(checker, settings.resolution()).check_path(&p.vertices()) => (status, Some(p)),
        Some(_) => (Status::PathInvalid, None),
        None => (status, None),
    }
}

/// Runs `algorithm` on `problem`, timing it and verifying the path before calling it solved.
pub fn solve<N: NearestNeighbors, V: ValidityChecker + ?Sized, R: Rng>(
    algorithm: Algorithm,
    problem: &Problem,
    settings: &PlannerSettings,
    checker: &CountingChecker<V>,
    rng: &mut R,
) -> PlanOutcome {
    let stop = StopCondition::new(settings);
    let calls0 = checker.calls();
    let mut stats = PlanStats::default();
    let (status, path) = if !checker.check(&problem.start) {
        (Status::InvalidStart, None)
    } else if !checker.check(&problem.goal) {
        (Status::InvalidGoal, None)
    } else if problem.start == problem.goal {
        stats.nodes_start_tree = 1;
        (Status::Solved, Some(Path::from_vertices(&[&problem.start])))
    } else {
        let (status, path) = match algorithm {
            Algorithm::GoalBiasedRrt => rrt::solve::<N, V, R>(problem, settings, checker, &stop, rng, &mut stats),
            Algorithm::RrtConnect => rrt_connect::solve::<N, V, R>(problem, settings, checker, &stop, rng, &mut stats),
        };
        verified(status, path, checker, settings)
    };
    stats.cd_calls = checker.calls() - calls0;
    stats.planning_time_s = stop.elapsed_s();
    PlanOutcome { status, path, stats }
}

/// A planning query.
pub enum Query<'a> {
    /// From `problem.start` to `problem.goal` with goal-biased RRT or RRT-Connect.
    Config {
        /// The planner.
        algorithm: Algorithm,
        /// Start, goal and bounds.
        problem: &'a Problem,
    },
    /// From `start` to any configuration `sampler` draws while planning: the goal-region
    /// engine of IKBiRRT and GR-RRT (they differ only in the sampler).
    Sampled {
        /// Start configuration, degrees.
        start: &'a [f64],
        /// Sampling bounds, degrees.
        bounds: &'a JointBounds,
        /// Goal configurations.
        sampler: &'a mut dyn GoalSampler,
    },
}

/// One planning run: the outcome and the goal-tree root counters (zero for a goal
/// configuration).
#[derive(Debug, Clone)]
pub struct Planned {
    /// Status, raw path and counters.
    pub outcome: PlanOutcome,
    /// Goal poses drawn, their IK solutions and the roots they gave.
    pub goals: GoalStats,
}

/// Plans `query`, timing the run and verifying the path before calling it solved, with the
/// kiddo KD-tree of the query's dimension.
pub fn plan<V: ValidityChecker + ?Sized, R: Rng>(query: Query<'_>, settings: &PlannerSettings, checker: &CountingChecker<V>, rng: &mut R) -> Planned {
    struct Run<'a, 'q, 'c, V: ValidityChecker + ?Sized, R: Rng> {
        query: Query<'q>,
        settings: &'a PlannerSettings,
        checker: &'a CountingChecker<'c, V>,
        rng: &'a mut R,
    }
    impl<V: ValidityChecker + ?Sized, R: Rng> WithNn for Run<'_, '_, '_, V, R> {
        type Output = Planned;
        fn run<N: NearestNeighbors>(self) -> Planned {
            match self.query {
                Query::Config { algorithm, problem } => {
                    Planned { outcome: solve::<N, V, R>(algorithm, problem, self.settings, self.checker, self.rng), goals: GoalStats::default() }
                }
                Query::Sampled { start, bounds, sampler } => {
                    let o = goal_regions::solve::<N, V, R>(start, bounds, self.settings, sampler, self.checker, self.rng);
                    Planned { outcome: o.plan, goals: o.goals }
                }
            }
        }
    }
    let dim = match &query {
        Query::Config { problem, .. } => problem.start.len(),
        Query::Sampled { start, .. } => start.len(),
    };
    with_nn_for_dim(dim, Run { query, settings, checker, rng })
}

/// [`plan`] for a goal configuration, returning just the outcome.
pub fn plan_to<V: ValidityChecker + ?Sized, R: Rng>(
    algorithm: Algorithm,
    problem: &Problem,
    settings: &PlannerSettings,
    checker: &CountingChecker<V>,
    rng: &mut R,
) -> PlanOutcome {
    plan(Query::Config { algorithm, problem }, settings, checker, rng).outcome
}
