//! The search file (`experiments/calibration/home-difficulty.toml`): what to run, the targets
//! to meet, and the ranges the initial configurations, the objects' pose and the cubes are
//! drawn from, per composition slot.

use serde::Deserialize;

/// The search file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchFile {
    /// What to run.
    pub search: SearchSection,
    /// What to meet.
    pub targets: Targets,
    /// The initial configurations tried.
    pub q_init: QInitRanges,
    /// The objects' shared pose on the table.
    pub object: ObjectRanges,
    /// The wooden cubes.
    pub cubes: CubeRanges,
    /// The composition slots, in order (home-1 … home-6).
    pub compositions: Vec<Composition>,
}

/// `[search]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchSection {
    /// Name of the run (its results folder).
    pub name: String,
    /// Master seed of the candidates and of the calibration plans.
    pub seed: u64,
    /// The home study's experiment file (planner, smoothing, grasp settings, algorithms and
    /// targets), relative to this file.
    pub experiment: String,
    /// The scene the compositions are built on (robot, table, workspace, resolution, d_min,
    /// collision settings), relative to this file.
    pub base_scene: String,
    /// Initial configurations tried.
    pub q_init_candidates: usize,
    /// Candidates per composition slot with obstacles, per initial configuration.
    pub candidates: usize,
    /// Candidates per all-line-of-sight slot (#1, #3), per initial configuration.
    pub open_candidates: usize,
    /// Plans per algorithm × object for each candidate.
    pub repetitions: u32,
    /// Plans per algorithm × object when the chosen compositions are rechecked.
    pub final_repetitions: u32,
    /// Master seed of that recheck (another seed set than the search's).
    pub final_seed: u64,
    /// Whether each composition may keep the initial configuration of its own candidate (the
    /// thesis gives none, shared or not: a "problem" of Fig. 22 is a composition and a start);
    /// false: one initial configuration for all six, the best one's combination.
    #[serde(default)]
    pub q_init_per_composition: bool,
    /// A rule on the problem, not a score: every algorithm × object of a candidate must reach
    /// its grasp, i.e. of the `reachability_draws` seeded goal draws from the algorithm's source
    /// that have IK solutions within the limits, at least this share has a collision-free one
    /// (the planner's goal roots). 0: no rule.
    #[serde(default)]
    pub min_reachable: f64,
    /// Goal draws per algorithm × object for that rule.
    #[serde(default = "default_draws")]
    pub reachability_draws: u32,
    /// The rule's share is taken relative to the same objects' pose on the bare table (no
    /// cubes, same q_init): the cubes must leave at least `min_reachable` of the collision-free
    /// goal draws the table alone leaves. With the gripper in the planner's model the table
    /// itself blocks most of the uniform WGR draws around a pan, so an absolute share would
    /// refuse the compositions without cubes. Default false: the absolute share.
    #[serde(default)]
    pub reachable_relative_to_table: bool,
    /// A rule on the start: the arm carrying each target's gripper must be free at q_init
    /// with this clearance too (the hardware stage plans these compositions with the gripper
    /// in the model and d_min up to 50 mm). 0: the arm alone at the scene's d_min.
    #[serde(default)]
    pub start_clearance: f64,
}

fn default_draws() -> u32 {
    500
}

/// `[targets]`: the thesis's figures the search scores (§4.6).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Targets {
    /// Line-of-sight share of all paths.
    pub is_los: f64,
    /// Its tolerance.
    pub is_los_tolerance: f64,
    /// Mean ND_e and ND_cb over all paths.
    pub nd: f64,
    /// Their tolerance.
    pub nd_tolerance: f64,
    /// The least line-of-sight share of the slots marked `all_los`.
    pub all_los_min: f64,
}

/// `[q_init]`: degrees, uniform in [lo, hi] per joint.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QInitRanges {
    /// Lower ends.
    pub lo: Vec<f64>,
    /// Upper ends.
    pub hi: Vec<f64>,
}

/// `[object]`: where the mug and pan stand (table frame of the scene), uniform.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectRanges {
    /// x range.
    pub x: [f64; 2],
    /// y range.
    pub y: [f64; 2],
    /// Rotation about z, degrees.
    pub yaw_deg: [f64; 2],
}

/// `[cubes]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CubeRanges {
    /// Edge length range (one size per composition).
    pub edge: [f64; 2],
    /// Stack heights in cubes, inclusive.
    pub height: [u32; 2],
    /// Stack lengths in cubes side by side (1: a tower; more: a wall), inclusive.
    #[serde(default = "one_one")]
    pub length: [u32; 2],
    /// Towers stand within this distance of the objects' origin, in x and in y.
    pub offset: f64,
    /// Least gap between a tower and the objects' footprint, and between towers.
    pub clearance: f64,
    /// Gap between the handle's end and the cube of an `handle_cube` slot.
    pub handle_gap: [f64; 2],
}

/// One composition slot.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Composition {
    /// Scene name (`home-1`).
    pub name: String,
    /// The scene file's description.
    pub description: String,
    /// Towers of cubes, inclusive range.
    #[serde(default)]
    pub towers: [u32; 2],
    /// One cube at the end of the handle (thesis #3).
    #[serde(default)]
    pub handle_cube: bool,
    /// A slot whose paths the thesis reports all line of sight (#1, #3).
    #[serde(default)]
    pub all_los: bool,
}

fn one_one() -> [u32; 2] {
    [1, 1]
}
