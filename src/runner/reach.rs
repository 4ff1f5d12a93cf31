//! Reach-to-grasp studies (thesis ch. 4 and Appendix II): IKBiRRT and GR-RRT planning from the
//! arm's initial configuration to grasps of a target object in a point-cloud scene.
//!
//! The experiment file (`world.kind = "reach-to-grasp"`) names its factors: `algorithm`
//! (`gr-rrt`, `ikbirrt` = every shape WGR by volume, `ikbirrt-<wgr>` = one named WGR such as
//! the apple's `bounding` or `bounded`), `scene` (files under `world.scenes_dir`) and
//! `target` (target names inside the scenes). Grasp models come from
//! [`crate::grasp::learn::load_or_learn`] (cached). Each trial plans once; each smoother
//! gives one [`ReachRow`] whose grade is evaluated on the path's final TCP pose.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Isometry3, Translation3};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::experiment::{validate_planner, StudySection};
use super::{seed, RunOptions};
use crate::collision::cloud::CloudChecker;
use crate::collision::{CountingChecker, MotionValidator};
use crate::error::InputError;
use crate::grasp::learn::{load_or_learn, Learned};
use crate::grasp::quality::{evaluate, GraspVerdict};
use crate::grasp::sampler::{GoalSource, PoseGoalSampler};
use crate::metrics::PathMetrics;
use crate::planner::goal_regions::{self, GoalPlanOutcome};
use crate::planner::{with_nn_for_dim, NearestNeighbors, Path as CPath, PlannerSettings, WithNn};
use crate::robot::ik::IkSolver;
use crate::robot::SerialChain;
use crate::smoothing::{self, Smoother, SmoothingSettings};
use crate::store::{PathRow, ReachRow};
use crate::world::scene::SceneFile;
use crate::world::JointBounds;

/// `[world]` of a reach-to-grasp study.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReachWorld {
    /// `reach-to-grasp`.
    pub kind: String,
    /// Folder of scene files, relative to the experiment file.
    pub scenes_dir: String,
}

/// `[grasp]`: how goals relate to grasps.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GraspSection {
    /// The final approach of thesis ch. 5: plan to the grasp backed off by twice the finger
    /// length along the approach axis; the grasp is then reached by a straight motion.
    pub final_approach: bool,
    /// Plan against the target's own points too (the thesis planned against obstacles only).
    pub target_as_obstacle: bool,
}

/// `[smoothing]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReachSmoothing {
    /// Smoothers, one row each.
    pub methods: Vec<String>,
    /// Parameters.
    #[serde(flatten)]
    pub settings: SmoothingSettings,
}

/// `[[blocks]]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReachBlockSection {
    /// Name.
    pub name: String,
    /// Repetitions per combination.
    pub repetitions: u32,
    /// Factor levels.
    pub factors: ReachFactors,
}

/// The factors of a block.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReachFactors {
    /// Planners.
    pub algorithm: Vec<String>,
    /// Scenes.
    pub scene: Vec<String>,
    /// Targets.
    pub target: Vec<String>,
}

/// The experiment file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReachFile {
    /// Identity and master seed.
    pub study: StudySection,
    /// Scenes.
    pub world: ReachWorld,
    /// Planner settings.
    #[serde(default)]
    pub planner: PlannerSettings,
    /// Smoothing.
    pub smoothing: ReachSmoothing,
    /// Goals and grasps.
    #[serde(default)]
    pub grasp: GraspSection,
    /// Design blocks.
    pub blocks: Vec<ReachBlockSection>,
}

/// A reach-to-grasp planner.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReachAlgorithm {
    /// Grasp regions (thesis §3.2).
    GrRrt,
    /// IKBiRRT over every shape WGR (`None`) or the named one.
    IkBiRrt(Option<String>),
}

impl ReachAlgorithm {
    /// The experiment-file (and result-row) name.
    pub fn name(&self) -> String {
        match self {
            Self::GrRrt => "gr-rrt".into(),
            Self::IkBiRrt(None) => "ikbirrt".into(),
            Self::IkBiRrt(Some(w)) => format!("ikbirrt-{w}"),
        }
    }

    /// Parses an experiment-file name.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "gr-rrt" => Some(Self::GrRrt),
            "ikbirrt" => Some(Self::IkBiRrt(None)),
            _ => s.strip_prefix("ikbirrt-").filter(|w| !w.is_empty()).map(|w| Self::IkBiRrt(Some(w.to_string()))),
        }
    }
}

/// A scene ready for planning: its file, arm and checkers.
pub struct LoadedScene {
    /// The file.
    pub file: SceneFile,
    /// The scene's arm (base placed; the tool comes from each target's gripper).
    pub arm: SerialChain,
    /// Its path.
    pub path: PathBuf,
    /// Collision checker (obstacles; plus a target's points when asked, per target).
    pub checkers: Vec<Arc<CloudChecker>>,
}

/// One trial.
#[derive(Debug, Clone)]
pub struct ReachTrial {
    /// Design-order index.
    pub index: u64,
    /// Block.
    pub block: String,
    /// Planner.
    pub algorithm: ReachAlgorithm,
    /// Scene name and number in the block (from 1).
    pub scene: (String, i64),
    /// Target index in the scene.
    pub target: usize,
    /// The target's grasp model.
    pub object: String,
    /// Repetition.
    pub repetition: u32,
    /// Key.
    pub key: String,
    /// Seed.
    pub seed: u64,
}

/// A resolved study.
pub struct ReachExperiment {
    /// File path.
    pub path: PathBuf,
    /// File text.
    pub source: String,
    /// Parsed file.
    pub file: ReachFile,
    /// Smoothers.
    pub smoothers: Vec<Smoother>,
    /// Scenes by name.
    pub scenes: BTreeMap<String, LoadedScene>,
    /// Grasp models by object name.
    pub models: BTreeMap<String, Learned>,
    /// IK per (scene, object): the scene's arm carrying the object's gripper as its tool.
    pub solvers: BTreeMap<(String, String), IkSolver>,
    /// Trials in design order.
    pub trials: Vec<ReachTrial>,
}

/// Whether a file is a reach-to-grasp experiment (its `world.kind`).
pub fn is_reach_file(text: &str) -> bool {
    toml::from_str::<toml::Value>(text).ok().and_then(|v| v.get("world")?.get("kind")?.as_str().map(|k| k == "reach-to-grasp")).unwrap_or(false)
}

impl ReachExperiment {
    /// Reads, validates and resolves a study; learns (or loads) every grasp model it needs.
    pub fn load(path: &Path, repetitions: Option<u32>, quiet: bool) -> Result<Self, anyhow::Error> {
        let source = std::fs::read_to_string(path).map_err(|e| InputError::new(path, "file", format!("cannot read experiment file: {e}")))?;
        let file: ReachFile = crate::world::map_file::parse_toml(path, &source)?;
        let bad = |field: &str, msg: String| -> anyhow::Error { InputError::new(path, field, msg).into() };
        if file.world.kind != "reach-to-grasp" {
            return Err(bad("world.kind", format!("expected `reach-to-grasp`, got `{}`", file.world.kind)));
        }
        validate_planner(path, &file.planner)?;
        if file.smoothing.methods.is_empty() {
            return Err(bad("smoothing.methods", "needs at least one method".into()));
        }
        let smoothers = file
            .smoothing
            .methods
            .iter()
            .map(|m| Smoother::from_name(m).ok_or_else(|| bad("smoothing.methods", format!("unknown smoother `{m}` (known: classical, triple)"))))
            .collect::<Result<Vec<_>, _>>()?;
        if file.blocks.is_empty() {
            return Err(bad("blocks", "needs at least one [[blocks]] table".into()));
        }
        let root = repo_root(path);
        let scenes_dir = path.parent().unwrap_or(Path::new(".")).join(&file.world.scenes_dir);
        let mut scenes: BTreeMap<String, LoadedScene> = BTreeMap::new();
        let mut models: BTreeMap<String, Learned> = BTreeMap::new();
        let mut solvers: BTreeMap<(String, String), IkSolver> = BTreeMap::new();
        let mut trials = Vec::new();
        for (b, blk) in file.blocks.iter().enumerate() {
            let f = |k: &str| format!("blocks[{b}].{k}");
            if blk.repetitions == 0 {
                return Err(bad(&f("repetitions"), "must be at least 1".into()));
            }
            let fac = &blk.factors;
            if fac.algorithm.is_empty() || fac.scene.is_empty() || fac.target.is_empty() {
                return Err(bad(&f("factors"), "every factor needs at least one level".into()));
            }
            let algorithms = fac
                .algorithm
                .iter()
                .map(|a| ReachAlgorithm::from_name(a).ok_or_else(|| bad(&f("factors.algorithm"), format!("unknown algorithm `{a}` (known: gr-rrt, ikbirrt, ikbirrt-<wgr name>)"))))
                .collect::<Result<Vec<_>, _>>()?;
            for name in &fac.scene {
                if scenes.contains_key(name) {
                    continue;
                }
                let sp = scenes_dir.join(format!("{name}.toml"));
                if !sp.exists() {
                    return Err(bad(&f("factors.scene"), format!("no scene file {}", sp.display())));
                }
                let sf = SceneFile::read(&sp)?;
                let arm = sf.arm(root, &sp)?;
                let (base, clouds) = sf.checker(root, &sp, None)?;
                // Planning against obstacles only needs one checker; against a target too, one
                // per target.
                let checkers: Vec<Arc<CloudChecker>> = if file.grasp.target_as_obstacle {
                    clouds.targets.iter().map(|t| Arc::new(CloudChecker::new(base.arm.clone(), &[clouds.obstacles.as_slice(), t.as_slice()].concat()))).collect()
                } else {
                    vec![Arc::new(base)]
                };
                if !crate::collision::ValidityChecker::is_valid(checkers[0].as_ref(), &sf.q_init_deg) {
                    return Err(InputError::new(&sp, "q_init_deg", "the initial configuration collides or leaves the limits").into());
                }
                scenes.insert(name.clone(), LoadedScene { file: sf, arm, path: sp, checkers });
            }
            let mut combos = Vec::new();
            for algorithm in &algorithms {
                for (si, scene) in fac.scene.iter().enumerate() {
                    for target in &fac.target {
                        combos.push((algorithm, si as i64 + 1, scene, target));
                    }
                }
            }
            for (algorithm, scene_id, scene, target) in combos {
                let ls = &scenes[scene];
                let ti = ls.file.targets.iter().position(|x| &x.name == target).ok_or_else(|| bad(&f("factors.target"), format!("scene `{scene}` has no target `{target}`")))?;
                let obj = ls.file.targets[ti].object.clone().ok_or_else(|| InputError::new(&ls.path, format!("targets.{target}.object"), "a reach-to-grasp target needs an object model"))?;
                if !models.contains_key(&obj) {
                    if !quiet {
                        eprintln!("grasp model `{obj}`: results/grasp-models/{obj}.json (learned first if missing or stale)");
                    }
                    models.insert(obj.clone(), load_or_learn(root, &obj, false, false)?);
                }
                let learned = &models[&obj];
                if let ReachAlgorithm::IkBiRrt(Some(w)) = algorithm {
                    if !learned.model.wgrs.iter().any(|g| &g.name == w) {
                        let names: Vec<&str> = learned.model.wgrs.iter().map(|g| g.name.as_str()).collect();
                        return Err(bad(&f("factors.algorithm"), format!("`ikbirrt-{w}`: object `{obj}` has no WGR `{w}` (has: {})", names.join(", "))));
                    }
                }
                if !solvers.contains_key(&(scene.clone(), obj.clone())) {
                    let mut arm = ls.arm.clone();
                    arm.tool = learned.object.gripper.tool_transform();
                    let ik = IkSolver::new(&arm).map_err(|e| InputError::new(&ls.path, "robot", e.to_string()))?;
                    solvers.insert((scene.clone(), obj.clone()), ik);
                }
                for rep in 1..=repetitions.unwrap_or(blk.repetitions) {
                    let key = format!("block={};algorithm={};scene={scene};target={target};rep={rep}", blk.name, algorithm.name());
                    let s = seed::trial_seed(file.study.master_seed, &key);
                    trials.push(ReachTrial { index: trials.len() as u64, block: blk.name.clone(), algorithm: algorithm.clone(), scene: (scene.clone(), scene_id), target: ti, object: obj.clone(), repetition: rep, key, seed: s });
                }
            }
        }
        let dofs: std::collections::BTreeSet<usize> = scenes.values().map(|s| s.arm.dof()).collect();
        if dofs.len() > 1 {
            return Err(bad("blocks.factors.scene", format!("the scenes' arms have different numbers of joints ({dofs:?}); one study plans for one joint count")));
        }
        Ok(Self { path: path.to_path_buf(), source, file, smoothers, scenes, models, solvers, trials })
    }

    /// IK of a trial: its scene's arm carrying its object's gripper (T_e^w as the tool).
    pub fn solver(&self, t: &ReachTrial) -> &IkSolver {
        &self.solvers[&(t.scene.0.clone(), t.object.clone())]
    }

    /// The arm of a trial's scene with its object's gripper as the tool.
    pub fn arm_for(&self, t: &ReachTrial) -> &SerialChain {
        self.solver(t).chain()
    }

    /// Joints of the study's arms (one count per study, checked when loading).
    pub fn dof(&self) -> usize {
        self.scenes.values().map(|s| s.arm.dof()).max().unwrap_or(0)
    }

    fn checker(&self, t: &ReachTrial) -> &CloudChecker {
        let s = &self.scenes[&t.scene.0];
        &s.checkers[if self.file.grasp.target_as_obstacle { t.target } else { 0 }]
    }
}

/// Everything one trial produced.
pub struct ReachTrialResult {
    /// One row per smoother.
    pub rows: Vec<ReachRow>,
    /// Raw and smoothed paths.
    pub paths: Vec<PathRow>,
}

fn plan(exp: &ReachExperiment, t: &ReachTrial, sampler: &mut PoseGoalSampler, rng: &mut Pcg64) -> GoalPlanOutcome {
    struct Solve<'a, 's> {
        start: &'a [f64],
        bounds: JointBounds,
        settings: &'a PlannerSettings,
        sampler: &'a mut PoseGoalSampler<'s>,
        checker: &'a CountingChecker<'a, CloudChecker>,
        rng: &'a mut Pcg64,
    }
    impl WithNn for Solve<'_, '_> {
        type Output = GoalPlanOutcome;
        fn run<N: NearestNeighbors>(self) -> GoalPlanOutcome {
            goal_regions::solve::<N, _, _>(self.start, &self.bounds, self.settings, self.sampler, self.checker, self.rng)
        }
    }
    let checker = CountingChecker::new(exp.checker(t));
    let lims = &exp.arm_for(t).file.limits_deg;
    let bounds = JointBounds { lo: lims.iter().map(|l| l[0]).collect(), hi: lims.iter().map(|l| l[1]).collect() };
    let start = &exp.scenes[&t.scene.0].file.q_init_deg;
    with_nn_for_dim(start.len(), Solve { start, bounds, settings: &exp.file.planner, sampler, checker: &checker, rng })
}

/// Runs one trial: plan once, smooth with each method, grade the final grasp.
pub fn run_trial(exp: &ReachExperiment, t: &ReachTrial) -> ReachTrialResult {
    let scene = &exp.scenes[&t.scene.0];
    let target = &scene.file.targets[t.target];
    let learned = &exp.models[&t.object];
    let wgrs = &learned.model.wgrs;
    let source = match &t.algorithm {
        ReachAlgorithm::GrRrt => GoalSource::GraspRegions(&learned.model),
        // A named WGR exists (checked when loading); an empty slice would only sample nothing.
        ReachAlgorithm::IkBiRrt(Some(w)) => GoalSource::Wgrs(wgrs.iter().position(|g| &g.name == w).map_or(&[], |i| &wgrs[i..=i])),
        ReachAlgorithm::IkBiRrt(None) => GoalSource::Wgrs(wgrs),
    };
    let approach = if exp.file.grasp.final_approach { 2.0 * learned.object.gripper.finger_length } else { 0.0 };
    let object_pose = target.object_pose();
    let mut sampler = PoseGoalSampler { source, object_pose, ik: exp.solver(t), approach_offset: approach };
    let mut rng = Pcg64::seed_from_u64(t.seed);
    let out = plan(exp, t, &mut sampler, &mut rng);
    let p = &out.plan;
    let mut paths = Vec::new();
    if let Some(path) = &p.path {
        push_path(&mut paths, t.index, "raw", path);
    }
    // The grasp: the final configuration's TCP in the object frame (moved forward by the
    // final approach), graded by the evaluator.
    let grasp: Option<Isometry3<f64>> = p.path.as_ref().map(|path| {
        let q: Vec<f64> = path.vertex(path.len() - 1).iter().map(|v| v.to_radians()).collect();
        object_pose.inverse() * exp.arm_for(t).tcp(&q) * Translation3::new(0.0, 0.0, approach)
    });
    let quality = grasp.as_ref().map(|g| evaluate(&learned.object, g));
    let raw = p.path.as_ref().map(PathMetrics::of);
    let s = &p.stats;
    let rows = exp
        .smoothers
        .iter()
        .map(|&method| {
            let smoothed = p.path.as_ref().map(|path| {
                let sc = CountingChecker::new(exp.checker(t));
                let mv = MotionValidator::new(&sc, exp.file.planner.resolution());
                smoothing::smooth(method, path, &exp.file.smoothing.settings, &mv)
            });
            if let Some(o) = &smoothed {
                push_path(&mut paths, t.index, method.name(), &o.path);
            }
            let m = smoothed.as_ref().map(|o| PathMetrics::of(&o.path));
            let rpy = grasp.map(|g| g.rotation.euler_angles());
            let level = match target.level.as_str() {
                "simple" => 1,
                "moderate" => 2,
                "difficult" => 3,
                _ => 0,
            };
            ReachRow {
                study: exp.file.study.name.clone(),
                block: t.block.clone(),
                trial: t.index,
                trial_key: t.key.clone(),
                seed: t.seed,
                algorithm: t.algorithm.name(),
                smoother: method.name().to_string(),
                scene: t.scene.0.clone(),
                environment_id: t.scene.1,
                target: target.name.clone(),
                location_id: t.target as i64 + 1,
                object: t.object.clone(),
                level_name: target.level.clone(),
                level,
                repetition: t.repetition as i64,
                status: p.status.name().to_string(),
                success: p.path.is_some(),
                planning_time_s: s.planning_time_s,
                smoothing_time_s: smoothed.as_ref().map(|o| o.smoothing_time_s),
                total_time_s: smoothed.as_ref().map(|o| o.smoothing_time_s + s.planning_time_s),
                iterations: s.iterations,
                nodes: s.nodes_start_tree + s.nodes_goal_tree,
                goal_samples: out.goals.samples,
                ik_solutions: out.goals.ik_solutions,
                goal_roots: out.goals.roots,
                cd_calls_planning: s.cd_calls,
                cd_calls_smoothing: smoothed.as_ref().map(|o| o.cd_calls),
                vertices_raw: raw.map(|r| r.vertices),
                vertices_smoothed: m.map(|x| x.vertices),
                raw_path_length_deg: raw.map(|r| r.length_deg),
                raw_path_length_cb_deg: raw.map(|r| r.length_cb_deg),
                raw_pic: raw.map(|r| r.pic),
                raw_jaic: raw.map(|r| r.jaic),
                raw_nd_e: raw.map(|r| r.nd_e),
                raw_nd_cb: raw.map(|r| r.nd_cb),
                path_length_deg: m.map(|x| x.length_deg),
                path_length_cb_deg: m.map(|x| x.length_cb_deg),
                pic: m.map(|x| x.pic),
                jaic: m.map(|x| x.jaic),
                nd_e: m.map(|x| x.nd_e),
                nd_cb: m.map(|x| x.nd_cb),
                is_los: m.map(|x| x.is_los),
                tcp_x: grasp.map(|g| g.translation.x),
                tcp_y: grasp.map(|g| g.translation.y),
                tcp_z: grasp.map(|g| g.translation.z),
                tcp_roll: rpy.map(|r| r.0),
                tcp_pitch: rpy.map(|r| r.1),
                tcp_yaw: rpy.map(|r| r.2),
                grade: quality.map_or(0.0, |q| q.grade),
                grasp_verdict: quality.map_or("no_path", |q| match q.verdict {
                    GraspVerdict::Graded => "graded",
                    GraspVerdict::Penetration => "penetration",
                    GraspVerdict::Empty => "empty",
                    GraspVerdict::NoForceClosure => "no_force_closure",
                }).to_string(),
                grasp_success: quality.is_some_and(|q| q.success()),
            }
        })
        .collect();
    ReachTrialResult { rows, paths }
}

fn push_path(out: &mut Vec<PathRow>, trial: u64, name: &str, p: &CPath) {
    for (i, v) in p.vertices().iter().enumerate() {
        out.push(PathRow { trial, path: name.to_string(), vertex: i as u64, q_deg: v.to_vec() });
    }
}

/// Rows and paths of a sweep.
pub struct ReachSweep {
    /// Rows in design order.
    pub rows: Vec<ReachRow>,
    /// Path vertices.
    pub paths: Vec<PathRow>,
    /// Wall time of the planning stage, seconds.
    pub wall_time_s: f64,
}

/// Runs every trial in parallel; rows come back in design order.
pub fn run(exp: &ReachExperiment, opts: &RunOptions) -> anyhow::Result<ReachSweep> {
    let (rows, paths, wall_time_s) = super::sweep(&exp.file.study.name, &exp.trials, opts, |t| {
        let r = run_trial(exp, t);
        (r.rows, r.paths)
    })?;
    Ok(ReachSweep { rows, paths, wall_time_s })
}

/// Result metadata: experiment text, version, resolved settings, model keys.
pub fn metadata(exp: &ReachExperiment, opts: &RunOptions) -> BTreeMap<String, String> {
    let keys: BTreeMap<&str, &str> = exp.models.iter().map(|(k, v)| (k.as_str(), v.model.input_key.as_str())).collect();
    let resolved = serde_json::json!({"planner": exp.file.planner, "resolution_deg": exp.file.planner.resolution(), "smoothing": exp.file.smoothing.settings, "grasp": exp.file.grasp, "repetitions_override": opts.repetitions, "grasp_models": keys});
    super::study_metadata(&exp.file.study.name, &exp.path, &exp.source, resolved.to_string())
}

/// Writes `runs.<ext>` and `paths.<ext>` into `dir`; returns the runs file's path.
pub fn write_results(dir: &Path, format: crate::store::Format, sweep: &ReachSweep, meta: &BTreeMap<String, String>, dim: usize) -> anyhow::Result<PathBuf> {
    super::write_rows(dir, format, &sweep.rows, || ReachRow::to_dataframe(&sweep.rows), &sweep.paths, meta, dim)
}

/// What a figure needs of one scene of a reach-to-grasp study: the scene, its clouds, the arm
/// with the gripper's tool transform, and the target's index.
pub struct FigureScene {
    /// Scene file.
    pub file: SceneFile,
    /// Obstacle and target clouds.
    pub clouds: crate::world::scene::SceneClouds,
    /// Arm with T_e^w.
    pub chain: SerialChain,
    /// Target index.
    pub target: usize,
}

impl FigureScene {
    /// Loads scene `scene` of the study in `exp_path` and finds `target` in it.
    pub fn load(exp_path: &Path, scene: &str, target: &str) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(exp_path).map_err(|e| InputError::new(exp_path, "file", format!("cannot read experiment file: {e}")))?;
        let file: ReachFile = crate::world::map_file::parse_toml(exp_path, &text)?;
        let root = repo_root(exp_path);
        let sp = exp_path.parent().unwrap_or(Path::new(".")).join(&file.world.scenes_dir).join(format!("{scene}.toml"));
        let sf = SceneFile::read(&sp)?;
        let ti = sf.targets.iter().position(|t| t.name == target).ok_or_else(|| InputError::new(&sp, "targets", format!("no target `{target}`")))?;
        let obj = crate::grasp::object::GraspObject::load(root, sf.targets[ti].object.as_deref().unwrap_or_default())?;
        let mut chain = sf.arm(root, &sp)?;
        chain.tool = obj.gripper.tool_transform();
        let clouds = sf.clouds(root, &sp)?;
        Ok(Self { file: sf, clouds, chain, target: ti })
    }
}

/// The repository root of an experiment file: the parent of `experiments/` when the file
/// lives there (objects, robots and results/ are found from it), else the working directory.
pub fn repo_root(exp_path: &Path) -> &Path {
    let dir = exp_path.parent().unwrap_or(Path::new("."));
    dir.parent().filter(|_| dir.file_name().is_some_and(|n| n == "experiments")).unwrap_or(Path::new("."))
}
