//! Reach-to-grasp studies (thesis ch. 4 and Appendix II): IKBiRRT and GR-RRT planning from the
//! arm's initial configuration to grasps of a target object in a point-cloud scene.
//!
//! The experiment file (`world.kind = "reach-to-grasp"`) crosses `algorithm` (`gr-rrt`,
//! `ikbirrt` = every shape WGR by volume, `ikbirrt-<wgr>` = one named WGR such as the apple's
//! `bounding` or `bounded`) × `scene` (files under `world.scenes_dir`) × `target` (target
//! names inside the scenes). Grasp models come from [`crate::store::models::load_or_learn_with`].
//! Each trial plans once; each smoother gives one row whose grade is evaluated on the path's
//! final TCP pose.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use nalgebra::{Isometry3, Vector3};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::experiment::{DesignPoint, Experiment, Factor, FactorValues, GraspSection, PlannerCache, Trial, WorldKind};
use super::scene::PlanningScene;
use super::summary::fmt_opt;
use super::view::{self, TrialView};
use super::{progress_rows, record_trial, Identity, RunOptions, Study, TrialOutput};
use crate::base::stats::{mean, median};
use crate::base::JointBounds;
use crate::base::{InputError, Result};
use crate::collision::cloud::CloudChecker;
use crate::collision::ValidityChecker;
use crate::grasp::informed;
use crate::grasp::learn::LearnSettings;
use crate::grasp::model::GraspModel;
use crate::grasp::quality::{evaluate, GraspVerdict};
use crate::grasp::sampler::PoseSource;
use crate::planner::pose_goals::ApproachCheck;
use crate::planner::{self, Goal, GoalKind, Planner, PoseGoalSampler, Request};
use crate::robot::ik::IkSolver;
use crate::robot::SerialChain;
use crate::store::models::{load_or_learn_with, Learned};
use crate::store::{CoreRow, PathRow, Row};

crate::row_schema! {
    /// The reach-to-grasp columns of a row (IKBiRRT or GR-RRT runs of the apple-harvest and
    /// home-environment studies, thesis ch. 4 and Appendix II).
    pub struct ReachColumns {
        /// Scene name (`orchard`, `home-3`).
        pub scene: String,
        /// Target name in the scene (`location-4`, `mug`).
        pub target: String,
        /// Target number in the scene, from 1 (the apple's location id).
        pub location_id: i64,
        /// Grasp model (`apple`, `mug`, `pan`).
        pub object: String,
        /// Goal poses drawn.
        pub goal_samples: u64,
        /// IK solutions of those poses.
        pub ik_solutions: u64,
        /// Collision-free solutions added as goal roots.
        pub goal_roots: u64,
        /// Final grasp TCP in the object frame: x.
        pub tcp_x: Option<f64>,
        /// Final grasp TCP in the object frame: y.
        pub tcp_y: Option<f64>,
        /// Final grasp TCP in the object frame: z.
        pub tcp_z: Option<f64>,
        /// Final grasp TCP: roll (extrinsic x), radians.
        pub tcp_roll: Option<f64>,
        /// Final grasp TCP: pitch (extrinsic y), radians.
        pub tcp_pitch: Option<f64>,
        /// Final grasp TCP: yaw (extrinsic z), radians.
        pub tcp_yaw: Option<f64>,
        /// Grade of the final grasp from the evaluator (0 for a failed path).
        pub grade: f64,
        /// The evaluator's verdict (`graded`, `penetration`, ...; `no_path` without a path).
        pub grasp_verdict: String,
        /// Grade ≥ 0.7 on a found path.
        pub grasp_success: bool,
    }
}

/// A row of a reach-to-grasp study.
pub type ReachRow = Row<ReachColumns>;

/// `[world]` of a reach-to-grasp study.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReachWorld {
    /// `reach-to-grasp`.
    pub kind: WorldKind,
    /// Folder of scene files, relative to the experiment file.
    pub scenes_dir: String,
    /// Whether the planner's collision model carries the open gripper (adapter, palm and
    /// fingers as capsules, [`crate::grasp::object::Gripper::body_segments`]) against the
    /// obstacles, as the thesis's arm did (ch. 5: the fingers were kept clear of the
    /// obstacles, not of the object, which the workspace cloud left out). Default false: the
    /// skeleton ends at the flange.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub gripper_in_model: bool,
}

impl Experiment<ReachWorld> {
    /// The file of scene `name`: `<scenes_dir>/<name>.toml` beside the experiment file.
    pub fn scene_path(&self, name: &str) -> std::path::PathBuf {
        self.path.parent().unwrap_or(Path::new(".")).join(&self.file.world.scenes_dir).join(format!("{name}.toml"))
    }
}

/// A scene ready for the study: the loaded scene and its checkers (obstacles; or, planning
/// against the target too, one per target).
pub struct LoadedScene {
    /// Scene, arm and clouds.
    pub scene: PlanningScene,
    /// Collision checkers.
    pub checkers: Vec<Arc<CloudChecker>>,
    /// The arm's joint limits, degrees (the tool does not change them).
    pub bounds: JointBounds,
}

/// A reach trial's levels.
#[derive(Clone)]
pub struct ReachLevels {
    /// Planner (a goal-region planner with a pose source).
    pub algorithm: Arc<dyn Planner>,
    /// Scene name and number in the block (from 1).
    pub scene: (String, i64),
    /// Target index in the scene.
    pub target: usize,
    /// The target's grasp model.
    pub object: String,
}

impl std::fmt::Debug for ReachLevels {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReachLevels")
            .field("algorithm", &self.algorithm.name())
            .field("scene", &self.scene)
            .field("target", &self.target)
            .field("object", &self.object)
            .finish()
    }
}

impl ReachLevels {
    /// The trial's pose source over `model` (its planner's, checked when resolved).
    pub fn pose_source<'m>(&self, model: &'m GraspModel) -> Box<dyn PoseSource + 'm> {
        match self.algorithm.pose_source() {
            Some(k) => k.source(model),
            None => Box::new(crate::grasp::sampler::WgrDraws(&[])),
        }
    }
}

/// The scenes, grasp models and IK solvers a set of reach trials needs, loaded once each as
/// the design names them. The reach-to-grasp study and the hardware stage resolve their
/// planner × scene × target levels through it.
pub struct ReachResources {
    /// `[grasp]` settings.
    pub grasp: GraspSection,
    /// Scenes by name.
    pub scenes: BTreeMap<String, LoadedScene>,
    /// Grasp models by object name.
    pub models: BTreeMap<String, Learned>,
    /// IK per (scene, object): the scene's arm carrying the object's gripper as its tool.
    pub solvers: BTreeMap<(String, String), IkSolver>,
    /// The planners, once per name (set by [`Self::planners_for`]).
    planners: PlannerCache,
    /// Whether the planner's model carries each object's gripper ([`ReachWorld::gripper_in_model`]).
    pub gripper_in_model: bool,
    /// With the gripper in the model: the checkers per (scene, gripper file, checker index
    /// as in [`LoadedScene::checkers`]).
    tool_checkers: BTreeMap<(String, String, usize), Arc<CloudChecker>>,
}

/// The stream of a trial's seed the viewer's sample of grasp draws comes from (the plan
/// draws from the seed's default stream, so the sample changes nothing of the plan).
pub const VIEW_STREAM: u128 = 0x7669_6577;
/// Grasp draws the viewer shows per trial.
pub const VIEW_DRAWS: usize = 150;

/// What one reach plan produced: the planner's outcome and the row's reach columns.
pub struct ReachPlan {
    /// The plan.
    pub planned: planner::Planned,
    /// The reach columns (grasp graded at the path's end, moved forward by the approach).
    pub columns: ReachColumns,
    /// The grasp pose in the object frame.
    pub grasp: Option<Isometry3<f64>>,
    /// Goal configurations the planner refused because their straight approach was blocked
    /// (0 unless it checked the approaches).
    pub approaches_refused: u64,
}

impl ReachResources {
    /// Empty resources for a study's `[grasp]` settings, its `[planner]` keys checked against
    /// the registry of `opts`.
    pub fn new<W>(exp: &Experiment<W>, grasp: GraspSection, opts: &RunOptions) -> Result<Self> {
        let planners = PlannerCache::new(exp, &opts.planners, GoalKind::Region)?;
        Ok(Self {
            grasp,
            scenes: BTreeMap::new(),
            models: BTreeMap::new(),
            solvers: BTreeMap::new(),
            planners,
            gripper_in_model: false,
            tool_checkers: BTreeMap::new(),
        })
    }

    /// Resolves the (algorithm, scene, target) levels of design point `p` (its first three
    /// levels), loading what they name; errors name the experiment file's field.
    pub fn resolve_levels<W>(&mut self, exp: &Experiment<W>, scenes_dir: &str, p: &DesignPoint, opts: &RunOptions) -> Result<ReachLevels> {
        let (algorithm, ti, obj) = self.check_levels(exp, scenes_dir, p, opts)?;
        let path = exp.path.clone();
        let bad = |field: &str, msg: String| -> crate::base::Error { InputError::new(&path, field, msg).into() };
        let f = |k: &str| format!("blocks[{}].{k}", p.block);
        let (a, (scene, scene_pos)) = (&p.levels[0].0, &p.levels[1]);
        let ls = &self.scenes[scene].scene;
        // A source that draws against the graspability map (GR-RRT-all) gets the model's map
        // indexed by region, once per object; the map itself is not kept.
        let needs_map = algorithm.pose_source().is_some_and(|s| s.needs_map());
        let loaded = self.models.get(&obj).map(|l| l.model.index.is_some());
        if loaded.is_none() || (needs_map && loaded == Some(false)) {
            if !opts.quiet && loaded.is_none() {
                eprintln!("grasp model `{obj}`: {} (learned first if missing or stale)", exp.layout.grasp_model(&obj).display());
            }
            let settings = LearnSettings { success_grade: self.grasp.success_grade, ..LearnSettings::default() };
            let mut learned = load_or_learn_with(&exp.layout, &obj, &settings, false, needs_map)?;
            if needs_map {
                let index = informed::index_map(&learned.model, &learned.map, learned.object.file.map_spacing);
                learned.model.index = Some(Arc::new(index));
                learned.map = Vec::new();
            }
            self.models.insert(obj.clone(), learned);
        }
        let learned = &self.models[&obj];
        if let Some(source) = algorithm.pose_source() {
            source.check(&learned.model).map_err(|m| bad(&f("factors.algorithm"), format!("`{a}`: object `{obj}` {m}")))?;
        }
        let key = (scene.clone(), obj.clone());
        if let std::collections::btree_map::Entry::Vacant(slot) = self.solvers.entry(key) {
            let mut arm = ls.arm.clone();
            arm.tool = learned.object.gripper.tool_transform();
            slot.insert(IkSolver::new(&arm).map_err(|e| InputError::new(&ls.path, "robot", e.to_string()))?);
        }
        if self.gripper_in_model {
            let which = if self.grasp.target_as_obstacle { ti } else { 0 };
            let key = (scene.clone(), learned.object.file.gripper.clone(), which);
            if let std::collections::btree_map::Entry::Vacant(slot) = self.tool_checkers.entry(key) {
                let mut arm = ls.arm.clone();
                let adapter = arm.file.link_radius.last().copied().unwrap_or(0.0);
                arm.tool_body = learned.object.gripper.body_segments(adapter);
                let c = ls.checker_for(arm, self.grasp.target_as_obstacle.then_some(ti), ls.file.d_min)?;
                if !c.is_valid(&ls.file.q_init_deg) {
                    let msg = format!("the initial configuration collides with gripper `{}` in the arm's model", learned.object.file.gripper);
                    return Err(InputError::new(&ls.path, "q_init_deg", msg).into());
                }
                slot.insert(Arc::new(c));
            }
        }
        Ok(ReachLevels { algorithm, scene: (scene.clone(), *scene_pos as i64 + 1), target: ti, object: obj })
    }

    /// The cheap part of [`Self::resolve_levels`]: the planner (one of a reach study's kind,
    /// with a pose source), the scene (loaded once) and the target in it, with the target's
    /// object. A study checks every design point this way before any grasp model is learned,
    /// so a misspelt level is reported at once rather than after minutes of learning.
    pub fn check_levels<W>(&mut self, exp: &Experiment<W>, scenes_dir: &str, p: &DesignPoint, opts: &RunOptions) -> Result<(Arc<dyn Planner>, usize, String)> {
        let path = exp.path.clone();
        let bad = |field: &str, msg: String| -> crate::base::Error { InputError::new(&path, field, msg).into() };
        let f = |k: &str| format!("blocks[{}].{k}", p.block);
        let (a, (scene, _), target) = (&p.levels[0].0, &p.levels[1], &p.levels[2].0);
        let algorithm = self.planners.get(exp, &opts.planners, p)?;
        if algorithm.pose_source().is_none() {
            return Err(bad(
                &f("factors.algorithm"),
                format!("`{a}` draws no goal poses from a grasp model; a reach-to-grasp study needs a planner with a pose source"),
            ));
        }
        if !self.scenes.contains_key(scene) {
            let sp = exp.path.parent().unwrap_or(Path::new(".")).join(scenes_dir).join(format!("{scene}.toml"));
            let ls = load_scene(&exp.layout, &exp.path, &sp, &self.grasp, &f("factors.scene"))?;
            self.scenes.insert(scene.clone(), ls);
        }
        let ls = &self.scenes[scene].scene;
        let ti = ls
            .file
            .targets
            .iter()
            .position(|x| &x.name == target)
            .ok_or_else(|| bad(&f("factors.target"), format!("scene `{scene}` has no target `{target}`")))?;
        let obj = ls.file.targets[ti]
            .object
            .clone()
            .ok_or_else(|| InputError::new(&ls.path, format!("targets.{target}.object"), "a reach-to-grasp target needs an object model"))?;
        Ok((algorithm, ti, obj))
    }

    /// Checks that every scene's arm has the same joint count.
    pub fn check_one_dof(&self, exp_path: &Path) -> Result<()> {
        let dofs: std::collections::BTreeSet<usize> = self.scenes.values().map(|s| s.scene.arm.dof()).collect();
        if dofs.len() > 1 {
            return Err(InputError::new(
                exp_path,
                "blocks.factors.scene",
                format!("the scenes' arms have different numbers of joints ({dofs:?}); one study plans for one joint count"),
            )
            .into());
        }
        Ok(())
    }

    /// IK of a trial: its scene's arm carrying its object's gripper (T_e^w as the tool).
    pub fn solver(&self, t: &ReachLevels) -> &IkSolver {
        &self.solvers[&(t.scene.0.clone(), t.object.clone())]
    }

    /// The arm of a trial's scene with its object's gripper as the tool.
    pub fn arm_for(&self, t: &ReachLevels) -> &SerialChain {
        self.solver(t).chain()
    }

    /// The checker the planner uses for a trial (obstacles; the target too when asked).
    pub fn checker(&self, t: &ReachLevels) -> &CloudChecker {
        let which = if self.grasp.target_as_obstacle { t.target } else { 0 };
        if self.gripper_in_model {
            let gripper = &self.models[&t.object].object.file.gripper;
            return &self.tool_checkers[&(t.scene.0.clone(), gripper.clone(), which)];
        }
        &self.scenes[&t.scene.0].checkers[which]
    }

    /// Joints of the arm.
    pub fn dof(&self) -> usize {
        self.scenes.values().map(|s| s.scene.arm.dof()).max().unwrap_or(0)
    }

    /// Plans trial `t` with `seed` against `checker`: goals from the algorithm's source, each
    /// backed off by `approach` along its approach axis; the grasp is the path's final TCP in
    /// the object frame moved forward by `approach`, graded by the evaluator. With
    /// `approach_check` the planner checks each goal's straight approach itself and refuses
    /// the blocked ones; those checks count among the plan's CD calls. With `record_trees` the
    /// planner's trees are kept ([`planner::Planned::trees`], for the viewer).
    #[allow(clippy::too_many_arguments)]
    pub fn plan(
        &self,
        planner_settings: &planner::PlannerSettings,
        t: &ReachLevels,
        seed: u64,
        checker: &dyn ValidityChecker,
        approach: f64,
        approach_check: Option<ApproachCheck<'_>>,
        record_trees: bool,
    ) -> ReachPlan {
        let loaded = &self.scenes[&t.scene.0];
        let scene = &loaded.scene;
        let target = &scene.file.targets[t.target];
        let learned = &self.models[&t.object];
        let object_pose = target.object_pose();
        let mut sampler = PoseGoalSampler {
            source: t.pose_source(&learned.model),
            object_pose,
            ik: self.solver(t),
            approach_offset: approach,
            approach_check,
            grader: Some(&learned.object),
        };
        let mut rng = Pcg64::seed_from_u64(seed);
        let start = &scene.file.q_init_deg;
        let request = Request { start, bounds: &loaded.bounds, goal: Goal::Region(&mut sampler) };
        let mut planned = planner::plan_recording(t.algorithm.as_ref(), request, planner_settings, checker, &mut rng, record_trees);
        let approaches_refused = sampler.approach_check.as_ref().map_or(0, |a| {
            planned.outcome.stats.cd_calls += a.checker.calls();
            a.refused
        });
        let p = &planned.outcome;
        let grasp: Option<Isometry3<f64>> = p.path.as_ref().map(|path| sampler.grasp_at(path.vertex(path.len() - 1)));
        let quality = grasp.as_ref().map(|g| evaluate(&learned.object, g));
        let columns = ReachColumns {
            scene: t.scene.0.clone(),
            target: target.name.clone(),
            location_id: t.target as i64 + 1,
            object: t.object.clone(),
            goal_samples: planned.goals.samples,
            ik_solutions: planned.goals.ik_solutions,
            goal_roots: planned.goals.roots,
            tcp_x: grasp.map(|g| g.translation.x),
            tcp_y: grasp.map(|g| g.translation.y),
            tcp_z: grasp.map(|g| g.translation.z),
            tcp_roll: grasp.map(|g| g.rotation.euler_angles().0),
            tcp_pitch: grasp.map(|g| g.rotation.euler_angles().1),
            tcp_yaw: grasp.map(|g| g.rotation.euler_angles().2),
            grade: quality.map_or(0.0, |q| q.grade),
            grasp_verdict: verdict_name(quality.map(|q| q.verdict)).to_string(),
            grasp_success: quality.is_some_and(|q| q.grade >= self.grasp.success_grade),
        };
        ReachPlan { planned, columns, grasp, approaches_refused }
    }

    /// A reach trial drawn ([`super::view`]): the plan's parts shared by every kind, the
    /// scene's cloud (subsampled) and solids, the target object's cloud, the grasp regions'
    /// boxes, a sample of draws from the trial's pose source (its own stream of the trial's
    /// seed, apart from the plan's) and the grasp the path reached.
    pub fn view(&self, t: &ReachLevels, seed: u64, core: &CoreRow, paths: &[PathRow], plan: &ReachPlan) -> TrialView {
        let loaded = &self.scenes[&t.scene.0];
        let scene = &loaded.scene;
        let target = &scene.file.targets[t.target];
        let learned = &self.models[&t.object];
        let chain = self.arm_for(t);
        let arm = view::SerialArm { chain, gripper: Some(&learned.object.gripper) };
        let approach = |q: &[f64]| Some(chain.tcp(&q.iter().map(|v| v.to_radians()).collect::<Vec<_>>()).rotation * Vector3::z());
        let mut v = view::planned_view(core, &arm, paths, &plan.planned.trees, None, &approach);
        v.title = format!("{} · trial {} · {} · {} · {} · rep {}", core.study, core.trial, core.algorithm, t.scene.0, target.name, core.repetition);
        v.scene.points = view::subsample(&scene.clouds.obstacles);
        v.scene.target_points = view::subsample(&scene.clouds.targets[t.target]);
        let mut shapes = scene.file.obstacles.clone();
        shapes.extend(target.shapes.iter().cloned());
        v.scene.solids = view::solids(&shapes);
        let object_pose = target.object_pose();
        for (i, r) in learned.model.regions.iter().enumerate() {
            v.boxes.push(view::obb_box(&format!("grasp region {}", i + 1), "#e377c2", &object_pose, &r.obb));
        }
        let source = t.pose_source(&learned.model);
        let mut rng = Pcg64::new(seed as u128, VIEW_STREAM);
        let mut draws = view::Markers {
            name: format!("draws of {} (a sample)", t.algorithm.pose_source().map_or_else(|| "its source".into(), |s| s.name())),
            color: "#bcbd22",
            size: 6.0,
            points: Vec::new(),
            dirs: Vec::new(),
        };
        for _ in 0..VIEW_DRAWS {
            if let Some(g) = source.draw(&mut rng) {
                let w = object_pose * g;
                view::push_point(&mut draws.points, &w.translation.vector);
                let z = w.rotation * Vector3::z();
                draws.dirs.extend([z.x as f32, z.y as f32, z.z as f32]);
            }
        }
        if !draws.points.is_empty() {
            v.markers.push(draws);
        }
        if let Some(g) = &plan.grasp {
            let w = object_pose * g;
            let mut points = Vec::new();
            view::push_point(&mut points, &w.translation.vector);
            let z = w.rotation * Vector3::z();
            v.markers.push(view::Markers {
                name: "grasp reached".into(),
                color: "#17becf",
                size: 16.0,
                points,
                dirs: vec![z.x as f32, z.y as f32, z.z as f32],
            });
        }
        v.facts.push([
            "goal poses drawn / IK solutions / roots".into(),
            format!("{} / {} / {}", plan.columns.goal_samples, plan.columns.ik_solutions, plan.columns.goal_roots),
        ]);
        v.facts.push(["grasp".into(), format!("{} (grade {:.2})", plan.columns.grasp_verdict, plan.columns.grade)]);
        v.frame_bounds();
        v
    }

    /// The identity columns of a reach trial.
    pub fn identity(&self, t: &ReachLevels) -> Identity {
        let target = &self.scenes[&t.scene.0].scene.file.targets[t.target];
        Identity {
            algorithm: t.algorithm.name(),
            environment: t.scene.0.clone(),
            environment_id: t.scene.1,
            level: target.level.number(),
            level_name: target.level.name().to_string(),
        }
    }

    /// The `[grasp]` settings and each model's input key, for the metadata.
    pub fn extra_settings(&self) -> serde_json::Map<String, serde_json::Value> {
        let keys: BTreeMap<&str, &str> = self.models.iter().map(|(k, v)| (k.as_str(), v.model.input_key.as_str())).collect();
        let mut m = serde_json::Map::new();
        m.insert("grasp".into(), serde_json::to_value(&self.grasp).unwrap_or_default());
        m.insert("grasp_models".into(), serde_json::to_value(keys).unwrap_or_default());
        m
    }
}

/// The row's name of a grade verdict (`no_path` without a path).
pub fn verdict_name(v: Option<GraspVerdict>) -> &'static str {
    match v {
        None => "no_path",
        Some(GraspVerdict::Graded) => "graded",
        Some(GraspVerdict::Penetration) => "penetration",
        Some(GraspVerdict::Empty) => "empty",
        Some(GraspVerdict::NoForceClosure) => "no_force_closure",
    }
}

/// Loads scene file `sp` (named by `field` of the experiment at `exp_path`) with the checkers
/// a reach study plans against.
pub fn load_scene(layout: &crate::base::Layout, exp_path: &Path, sp: &Path, grasp: &GraspSection, field: &str) -> Result<LoadedScene> {
    if !sp.exists() {
        return Err(InputError::new(exp_path, field, format!("no scene file {}", sp.display())).into());
    }
    let scene = PlanningScene::load(layout, sp)?;
    // Planning against obstacles only needs one checker; against a target too, one per
    // target.
    let checkers: Vec<Arc<CloudChecker>> = if grasp.target_as_obstacle {
        (0..scene.clouds.targets.len()).map(|i| scene.checker(Some(i)).map(Arc::new)).collect::<Result<_, _>>()?
    } else {
        vec![Arc::new(scene.checker(None)?)]
    };
    if !checkers[0].is_valid(&scene.file.q_init_deg) {
        return Err(InputError::new(sp, "q_init_deg", "the initial configuration collides or leaves the limits").into());
    }
    let bounds = scene.arm.joint_bounds();
    Ok(LoadedScene { scene, checkers, bounds })
}

/// A resolved reach-to-grasp study.
pub struct ReachStudy {
    /// The experiment.
    pub exp: Experiment<ReachWorld>,
    /// Scenes, models and solvers.
    pub res: ReachResources,
    /// Trials in design order.
    pub trials: Vec<Trial<ReachLevels>>,
}

impl ReachStudy {
    /// One trial's rows and paths, and its plan; with `record_trees`, the planner's trees
    /// too (for the viewer).
    fn trial_output(&self, trial: &Trial<ReachLevels>, record_trees: bool) -> (TrialOutput<ReachColumns>, ReachPlan) {
        let t = &trial.levels;
        let learned = &self.res.models[&t.object];
        let approach = if self.res.grasp.final_approach { learned.object.gripper.approach_offset() } else { 0.0 };
        let checker = self.res.checker(t);
        let plan = self.res.plan(&self.exp.file.planner, t, trial.seed, checker, approach, None, record_trees);
        let mut out = record_trial(&self.exp, trial, &self.res.identity(t), &plan.planned.outcome, checker, plan.columns.clone());
        out.progress = progress_rows(trial.index, &plan.planned.progress);
        (out, plan)
    }
}

impl Study for ReachStudy {
    type World = ReachWorld;
    type Levels = ReachLevels;
    type Columns = ReachColumns;
    const KIND: WorldKind = WorldKind::REACH_TO_GRASP;
    const FACTORS: &'static [Factor] = &[
        Factor { name: "algorithm", values: FactorValues::Names },
        Factor { name: "scene", values: FactorValues::Names },
        Factor { name: "target", values: FactorValues::Names },
    ];

    fn resolve(exp: Experiment<ReachWorld>, design: Vec<DesignPoint>, opts: &RunOptions) -> Result<Self> {
        let mut res = ReachResources::new(&exp, exp.file.grasp.clone().unwrap_or_default(), opts)?;
        res.gripper_in_model = exp.file.world.gripper_in_model;
        let mut trials = Vec::with_capacity(design.len());
        for p in &design {
            res.check_levels(&exp, &exp.file.world.scenes_dir, p, opts)?;
        }
        for p in &design {
            let levels = res.resolve_levels(&exp, &exp.file.world.scenes_dir, p, opts)?;
            trials.push(exp.trial(p, levels));
        }
        res.check_one_dof(&exp.path)?;
        Ok(Self { exp, res, trials })
    }

    fn experiment(&self) -> &Experiment<ReachWorld> {
        &self.exp
    }

    fn trials(&self) -> &[Trial<ReachLevels>] {
        &self.trials
    }

    fn run_trial(&self, trial: &Trial<ReachLevels>) -> TrialOutput<ReachColumns> {
        self.trial_output(trial, false).0
    }

    fn view(&self, trial: &Trial<ReachLevels>) -> Option<(TrialView, Vec<ReachRow>)> {
        let (out, plan) = self.trial_output(trial, true);
        let v = self.res.view(&trial.levels, trial.seed, &out.rows.first()?.core, &out.paths, &plan);
        Some((v, out.rows))
    }

    fn dof(&self) -> usize {
        self.res.dof()
    }

    fn extra_settings(&self) -> serde_json::Map<String, serde_json::Value> {
        self.res.extra_settings()
    }

    fn summary(rows: &[ReachRow]) -> String {
        render_summary(rows)
    }
}

/// Summary of a reach-to-grasp sweep by algorithm × object (each trial once): path success,
/// grasp success, planning time and line-of-sight rate, then the planning time per plan.
pub fn render_summary(rows: &[ReachRow]) -> String {
    let mut s = String::new();
    let mut seen = std::collections::HashSet::new();
    let mut by: BTreeMap<(String, String), Vec<&ReachRow>> = BTreeMap::new();
    let mut times = Vec::new();
    for r in rows.iter().filter(|r| seen.insert(r.trial)) {
        by.entry((r.algorithm.clone(), r.kind.object.clone())).or_default().push(r);
        times.push(r.planning_time_s);
    }
    let _ = writeln!(s, "Reach-to-grasp by algorithm × object (each trial once)");
    let _ = writeln!(
        s,
        "{:<18} {:<8} {:>6} {:>9} {:>9} {:>12} {:>12} {:>7} {:>7}",
        "algorithm", "object", "runs", "path ok", "grasp ok", "mean t [s]", "median [s]", "IsLOS", "ND_e"
    );
    for ((alg, obj), rs) in &by {
        let n = rs.len() as f64;
        let t: Vec<f64> = rs.iter().map(|r| r.planning_time_s).collect();
        let ok = rs.iter().filter(|r| r.success).count() as f64;
        let gs = rs.iter().filter(|r| r.kind.grasp_success).count() as f64;
        let los: Vec<f64> = rs.iter().filter_map(|r| r.smoothed.is_los.map(|b| b as u8 as f64)).collect();
        let nde: Vec<f64> = rs.iter().filter_map(|r| r.smoothed.nd_e).collect();
        let _ = writeln!(
            s,
            "{alg:<18} {obj:<8} {:>6} {:>8.1}% {:>8.1}% {:>12} {:>12} {:>6.1}% {:>7}",
            rs.len(),
            100.0 * ok / n,
            100.0 * gs / n,
            fmt_opt(mean(&t), 4),
            fmt_opt(median(&t), 4),
            100.0 * mean(&los),
            fmt_opt(mean(&nde), 3)
        );
    }
    let _ = writeln!(s, "planning time per plan: mean {} s, median {} s over {} plans", fmt_opt(mean(&times), 4), fmt_opt(median(&times), 4), times.len());
    s
}
