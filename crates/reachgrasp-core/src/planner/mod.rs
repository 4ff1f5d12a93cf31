//! Sampling-based planners in configuration space (thesis §2.4.3, Figs 12–13; IKBiRRT and
//! GR-RRT, §2.6.3 and §3.2), behind one seam.
//!
//! A [`Planner`] grows a path from a start to a [`Goal`]: a configuration (goal-biased RRT,
//! RRT-Connect) or a goal region sampled while planning (the goal-region engine of IKBiRRT
//! and GR-RRT, which differ only in their pose source). [`plan`] is the one wrapper every run
//! goes through: it checks the endpoints, times the run, counts every configuration check as
//! one CD call (through the one [`CountingChecker`]) and calls a path solved only after
//! [`verified`] passes it. The [`registry`] resolves the names experiment files use (and
//! `ikbirrt-<wgr>` families); each planner's own settings live beside it. Failures such as
//! the iteration limit are statuses in the outcome, never errors.
//!
//! Hot loops stay monomorphic in the nearest-neighbour structure ([`with_nn_for_dim`] picks
//! the kiddo KD-tree for the dimension inside each planner) and the RNG (every trial draws
//! from its own [`Pcg64`]); the checker is one virtual call per CD call.

pub mod anytime;
pub mod entry;
pub mod goal_regions;
pub mod nn;
pub mod pose_goals;
pub mod registry;
pub mod rrt;
pub mod rrt_connect;
pub mod steps;
pub mod tree;

use std::path::Path as FsPath;
use std::time::Instant;

use rand::RngCore;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

pub use crate::base::path::Path;
use crate::base::{InputError, JointBounds};
use crate::collision::{CountingChecker, MotionValidator, ValidityChecker};
pub use entry::{Named, OwnSettings, PlannerEntry, SettingError};
pub use goal_regions::{add_goal_roots, GoalRegionPlanner, GoalRegionSettings};
pub use nn::{with_nn_for_dim, KiddoNn, LinearNn, NearestNeighbors, WithNn};
pub use pose_goals::PoseGoalSampler;
pub use registry::Registry;
pub use rrt::{GoalBiasedRrt, RrtSettings};
pub use rrt_connect::{iterate, join, RrtConnect, Scratch};
pub use steps::{connect, extend, sample_uniform, Extend};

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

impl Problem {
    /// The problem as a [`Request`] to its goal configuration.
    pub fn request(&self) -> Request<'_> {
        Request { start: &self.start, bounds: &self.bounds, goal: Goal::Config(&self.goal) }
    }
}

/// The `[planner]` table: the settings every planner shares (step, segment resolution, stop
/// condition), validated here, and the planners' own keys, which each planner reads and
/// checks itself ([`OwnSettings`]; a key no *registered* planner reads is bad input,
/// [`Registry::check_keys`], also when the study names no planner that reads it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlannerSettings {
    /// EXTEND step ε, degrees (default 10, thesis Appendix I).
    pub epsilon_deg: f64,
    /// Iteration limit per run (default 50,000).
    pub max_iterations: u64,
    /// Wall-clock limit per run, seconds (default 30).
    pub time_limit_s: f64,
    /// Resolution of straight-segment checks (goal connection, smoothing, final path check),
    /// degrees; defaults to `epsilon_deg`.
    pub resolution_deg: Option<f64>,
    /// The planners' own keys (`goal_bias` of the goal-biased RRT, `p_sample` of the
    /// goal-region engine, any key of a planner of one's own), as written.
    #[serde(flatten)]
    pub own: toml::Table,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self { epsilon_deg: 10.0, max_iterations: 50_000, time_limit_s: 30.0, resolution_deg: None, own: toml::Table::new() }
    }
}

impl PlannerSettings {
    /// The segment-check resolution actually used, degrees.
    pub fn resolution(&self) -> f64 {
        self.resolution_deg.unwrap_or(self.epsilon_deg)
    }

    /// Checks the shared settings: every step and limit finite and in range. Errors name
    /// `planner.<key>` of `file`.
    pub fn validate(&self, file: &FsPath) -> Result<(), InputError> {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        let bad = |k: &str, m: String| Err(InputError::new(file, format!("planner.{k}"), m));
        if !pos(self.epsilon_deg) {
            return bad("epsilon_deg", format!("must be a positive number of degrees, got {}", self.epsilon_deg));
        }
        if let Some(r) = self.resolution_deg.filter(|r| !pos(*r)) {
            return bad("resolution_deg", format!("must be a positive number of degrees, got {r}"));
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1".into());
        }
        if !pos(self.time_limit_s) {
            return bad("time_limit_s", format!("must be a positive number of seconds, got {}", self.time_limit_s));
        }
        Ok(())
    }
}

/// Draws goal configurations: one goal pose per call, mapped to every IK solution.
pub trait GoalSampler {
    /// Pushes the configurations (degrees) of one freshly drawn goal pose onto `out`; none
    /// when the pose is unreachable. Every random draw comes from `rng`.
    fn sample_goals(&mut self, rng: &mut dyn RngCore, out: &mut Vec<Vec<f64>>);

    /// A last test of a collision-free goal configuration before it becomes a root, such as
    /// its straight final approach (the object-aware reach of [`pose_goals`]). The
    /// default accepts every one.
    fn accept(&mut self, _q_deg: &[f64]) -> bool {
        true
    }

    /// The grade of the grasp a goal configuration reaches, for planners whose cost counts
    /// it (the grasp-aware anytime planner); `None` when the sampler cannot grade.
    fn grade(&mut self, _q_deg: &[f64]) -> Option<f64> {
        None
    }
}

/// Counters of the goal tree's roots.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GoalStats {
    /// Goal poses drawn.
    pub samples: u64,
    /// IK solutions returned for them.
    pub ik_solutions: u64,
    /// Collision-free solutions the sampler accepted, added as roots.
    pub roots: u64,
}

/// One sample of an anytime run's progress: taken when the best cost improves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Seconds since planning began.
    pub time_s: f64,
    /// Iterations done (the first path's included).
    pub iterations: u64,
    /// Best cost: length + λ·(1 − grade).
    pub best_cost: f64,
    /// Grade of the best path's goal (`None` for a goal configuration).
    pub best_grade: Option<f64>,
    /// Length of the best path, degrees.
    pub best_length_deg: f64,
}

/// What a plan must reach.
pub enum Goal<'a> {
    /// One goal configuration, degrees.
    Config(&'a [f64]),
    /// Any configuration the sampler draws while planning (a goal region).
    Region(&'a mut dyn GoalSampler),
}

/// The kind of goal a planner plans to; a study offers one and takes only planners of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalKind {
    /// A goal configuration (the planar studies).
    Config,
    /// A sampled goal region (the reach-to-grasp studies).
    Region,
}

impl GoalKind {
    /// How the kind reads in messages.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Config => "a goal configuration",
            Self::Region => "sampled goal regions",
        }
    }
}

/// One planning request: start, sampling bounds and goal.
pub struct Request<'a> {
    /// Start configuration, degrees.
    pub start: &'a [f64],
    /// Sampling bounds, degrees.
    pub bounds: &'a JointBounds,
    /// The goal.
    pub goal: Goal<'a>,
}

/// What [`plan`] gives a planner for one run: the CD-counting checker, the shared settings,
/// the stop condition, the trial's RNG and the counters to fill.
pub struct Context<'r, 'c> {
    /// Every configuration check goes through it (one CD call each).
    pub checker: &'r CountingChecker<'c, dyn ValidityChecker + 'c>,
    /// Step, resolution and limits.
    pub settings: &'r PlannerSettings,
    /// Iteration and wall-clock limits; check once per iteration.
    pub stop: &'r StopCondition,
    /// The trial's own stream.
    pub rng: &'r mut Pcg64,
    /// Iterations and tree sizes (the wrapper fills CD calls and time).
    pub stats: &'r mut PlanStats,
    /// Goal-region counters (untouched by configuration planners).
    pub goals: &'r mut GoalStats,
    /// Progress samples of an anytime planner (others leave it empty).
    pub progress: &'r mut Vec<Progress>,
    /// Where the planner leaves its trees when it stops, when they are recorded
    /// ([`plan_recording`]; `None` in a sweep). [`tree::keep`] fills it.
    pub trees: tree::TreeSink<'r>,
}

/// A planner: one file with its settings beside it, one line in the [`registry`].
pub trait Planner: Send + Sync {
    /// The name written to result rows (the one the experiment file used).
    fn name(&self) -> String;
    /// The goals it plans to.
    fn goal_kind(&self) -> GoalKind;
    /// Where a goal-region planner's poses come from, when it draws them from an object's
    /// grasp model (the reach study builds its [`PoseGoalSampler`] from it).
    fn pose_source(&self) -> Option<&dyn crate::grasp::sampler::PoseSourceKind> {
        None
    }
    /// Grows a path from `request.start` to the goal. Called by [`plan`] only with a valid
    /// start (and a valid goal configuration different from it), with a goal of
    /// [`Self::goal_kind`]; the path it returns is verified there.
    fn solve(&self, request: &mut Request<'_>, ctx: &mut Context<'_, '_>) -> (Status, Option<Path>);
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

/// The main loop of a planner to a goal configuration, written once for any nearest-neighbour
/// structure `N`; [`solve_to_config`] picks the structure for the dimension (the kiddo
/// KD-tree, so the loop stays monomorphic) and calls it.
pub trait ConfigLoop: Sync {
    /// Grows a path from `start` to `goal` inside `bounds`.
    fn grow<N: NearestNeighbors>(&self, start: &[f64], goal: &[f64], bounds: &JointBounds, ctx: &mut Context<'_, '_>) -> (Status, Option<Path>);
}

/// [`Planner::solve`] of a [`ConfigLoop`]: the goal configuration out of the request, the
/// nearest-neighbour structure for its dimension. A goal region is `InvalidGoal`.
pub fn solve_to_config<P: ConfigLoop>(planner: &P, request: &Request<'_>, ctx: &mut Context<'_, '_>) -> (Status, Option<Path>) {
    struct Run<'a, 'r, 'c, P> {
        planner: &'a P,
        start: &'a [f64],
        goal: &'a [f64],
        bounds: &'a JointBounds,
        ctx: &'a mut Context<'r, 'c>,
    }
    impl<P: ConfigLoop> WithNn for Run<'_, '_, '_, P> {
        type Output = (Status, Option<Path>);
        fn run<N: NearestNeighbors>(self) -> Self::Output {
            self.planner.grow::<N>(self.start, self.goal, self.bounds, self.ctx)
        }
    }
    let Goal::Config(goal) = request.goal else { return (Status::InvalidGoal, None) };
    with_nn_for_dim(request.start.len(), Run { planner, start: request.start, goal, bounds: request.bounds, ctx })
}

/// One planning run: the outcome and the goal-tree root counters (zero for a goal
/// configuration).
#[derive(Debug, Clone)]
pub struct Planned {
    /// Status, raw path and counters.
    pub outcome: PlanOutcome,
    /// Goal poses drawn, their IK solutions and the roots they gave.
    pub goals: GoalStats,
    /// An anytime planner's progress samples (empty for the others).
    pub progress: Vec<Progress>,
    /// The trees as they stood at the end (only from [`plan_recording`] with `record`).
    pub trees: Vec<tree::TreeSnapshot>,
}

/// Plans `request` with `planner`: endpoint checks (an invalid start, or goal configuration,
/// is a status), timing, the CD count of every check through `checker`, and the path
/// verified at the segment resolution before it is called solved. A goal of the other kind
/// than the planner's is `InvalidGoal` (studies refuse such a pairing when they load).
pub fn plan(planner: &dyn Planner, request: Request<'_>, settings: &PlannerSettings, checker: &dyn ValidityChecker, rng: &mut Pcg64) -> Planned {
    plan_recording(planner, request, settings, checker, rng, false)
}

/// [`plan`], keeping the planner's trees in [`Planned::trees`] when `record` is set (for
/// `reachgrasp view`). Recording draws nothing from `rng` and checks nothing, so the plan is
/// the one [`plan`] makes with the same seed.
pub fn plan_recording(
    planner: &dyn Planner,
    mut request: Request<'_>,
    settings: &PlannerSettings,
    checker: &dyn ValidityChecker,
    rng: &mut Pcg64,
    record: bool,
) -> Planned {
    let stop = StopCondition::new(settings);
    let counting = CountingChecker::new(checker);
    let mut stats = PlanStats::default();
    let mut goals = GoalStats::default();
    let mut progress = Vec::new();
    let mut trees = Vec::new();
    let kind = match request.goal {
        Goal::Config(_) => GoalKind::Config,
        Goal::Region(_) => GoalKind::Region,
    };
    let (status, path) = if !counting.check(request.start) {
        (Status::InvalidStart, None)
    } else if kind != planner.goal_kind() {
        (Status::InvalidGoal, None)
    } else {
        match request.goal {
            Goal::Config(g) if !counting.check(g) => (Status::InvalidGoal, None),
            Goal::Config(g) if request.start == g => {
                stats.nodes_start_tree = 1;
                (Status::Solved, Some(Path::from_vertices(&[request.start])))
            }
            _ => {
                let mut ctx = Context {
                    checker: &counting,
                    settings,
                    stop: &stop,
                    rng,
                    stats: &mut stats,
                    goals: &mut goals,
                    progress: &mut progress,
                    trees: record.then_some(&mut trees),
                };
                let (status, path) = planner.solve(&mut request, &mut ctx);
                let goal = match request.goal {
                    Goal::Config(g) => Some(g),
                    Goal::Region(_) => None,
                };
                let (status, path) = well_formed(status, path, request.start, goal);
                verified(status, path, &counting, settings)
            }
        }
    };
    stats.cd_calls = counting.calls();
    stats.planning_time_s = stop.elapsed_s();
    Planned { outcome: PlanOutcome { status, path, stats }, goals, progress, trees }
}

/// What a planner returned, held to the seam's contract: a path only with `Solved`, and a
/// solved path non-empty, from the start and (for a goal configuration) to the goal; a
/// `Solved` without such a path is `PathInvalid`. The thesis's planners always keep it.
fn well_formed(status: Status, path: Option<Path>, start: &[f64], goal: Option<&[f64]>) -> (Status, Option<Path>) {
    match (status, path) {
        (Status::Solved, Some(p)) if !p.is_empty() && p.vertex(0) == start && goal.is_none_or(|g| p.vertex(p.len() - 1) == g) => (Status::Solved, Some(p)),
        (Status::Solved, _) => (Status::PathInvalid, None),
        (s, _) => (s, None),
    }
}

/// [`plan`] to a goal configuration, returning just the outcome.
pub fn plan_to(planner: &dyn Planner, problem: &Problem, settings: &PlannerSettings, checker: &dyn ValidityChecker, rng: &mut Pcg64) -> PlanOutcome {
    plan(planner, problem.request(), settings, checker, rng).outcome
}
