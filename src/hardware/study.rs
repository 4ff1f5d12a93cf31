//! The `hardware` study kind (thesis ch. 5): each trial plans a reach-to-grasp path as the
//! reach study does, smooths it, appends the final approach when asked, and executes it
//! through a simulated UP6 controller over loopback, recording how the execution went.
//!
//! Factors: `algorithm`, `scene`, `target` (as in reach-to-grasp studies), `approach`
//! ([`Approach`]: `none`, `final` or `object-aware`) and `d_min` (the planner's clearance,
//! scene units). Every
//! execution gets a fresh controller on its own free port with a stepped clock, so a trial's
//! rows depend only on its seed, at any thread count.

use std::collections::BTreeMap;
use std::sync::Arc;

use nalgebra::Isometry3;
use parry3d_f64::shape::SharedShape;
use serde::{Deserialize, Serialize};

use super::account::{account, approach_comparison};
use super::client::{time_parameterize, ClientError, MotoClient, Outcome, Profile, StepClock};
use super::controller::Controller;
use super::protocol::TrajPoint;
pub use super::row::{Approach, HardwareColumns, HardwareRow};
use super::server::{ClockMode, Server, ServerConfig};
use super::world::SceneWorld;
use crate::base::{InputError, Result};
use crate::collision::cloud::CloudChecker;
use crate::collision::solid::WithSolid;
use crate::collision::{CountingChecker, MotionValidator, ValidityChecker};
use crate::grasp::quality::{evaluate, gripper_parts};
use crate::planner::pose_goals::{straight_approach, ApproachCheck};
use crate::runner::experiment::{DesignPoint, Experiment, Factor, FactorValues, Trial, WorldKind};
use crate::runner::reach::ReachColumns;
use crate::runner::reach::ReachPlan;
use crate::runner::reach::{ReachLevels, ReachResources};
use crate::runner::view::{self, TrialView};
use crate::runner::{record_trial, RunOptions, Study, TrialOutput};

/// `[world]` of a hardware study.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HardwareWorld {
    /// `hardware`.
    pub kind: WorldKind,
    /// Folder of scene files, relative to the experiment file.
    pub scenes_dir: String,
    /// Share of each axis's maximum speed the trajectory may use.
    #[serde(default = "default_speed_scale")]
    pub speed_scale: f64,
    /// How trajectory points get their velocities.
    #[serde(default = "default_profile")]
    pub profile: Profile,
    /// Spacing of the final approach's waypoints along the approach axis (scene units).
    #[serde(default = "default_approach_step")]
    pub approach_step: f64,
    /// Clearance the straight final approach is checked with (scene units): it ends with the
    /// fingers around an object standing on a table, nearer to it than any planning margin.
    #[serde(default)]
    pub approach_clearance: f64,
    /// Whether the planner's collision model carries the open gripper (adapter, palm and
    /// fingers as capsules) against the obstacles, as the thesis's arm model did.
    #[serde(default = "default_true")]
    pub gripper_in_model: bool,
    /// Clearance the `object-aware` approach keeps between the target object and the links
    /// and open gripper (scene units); while planning the object gets the trial's d_min.
    #[serde(default = "default_object_clearance")]
    pub object_clearance: f64,
}

fn default_object_clearance() -> f64 {
    2.0
}

fn default_true() -> bool {
    true
}

fn default_speed_scale() -> f64 {
    0.25
}
fn default_profile() -> Profile {
    Profile::StopAtVertices
}
fn default_approach_step() -> f64 {
    10.0
}

/// A hardware trial's levels.
#[derive(Debug, Clone)]
pub struct HardwareLevels {
    /// Planner, scene, target.
    pub reach: ReachLevels,
    /// How the grasp is reached.
    pub approach: Approach,
    /// The planner's clearance.
    pub d_min: f64,
}

impl HardwareLevels {
    /// The `approach` level's name.
    pub fn approach_name(&self) -> &'static str {
        self.approach.name()
    }
}

/// The object-aware checkers: an obstacle checker with the target object beside it.
type AwareChecker = WithSolid<Arc<CloudChecker>>;

/// A resolved hardware study.
pub struct HardwareStudy {
    /// The experiment.
    pub exp: Experiment<HardwareWorld>,
    /// Scenes, grasp models and IK.
    pub res: ReachResources,
    /// Checkers by (scene, object, d_min bits).
    pub checkers: BTreeMap<(String, String, u64), Arc<CloudChecker>>,
    /// Object-aware checkers by (scene, target, obstacle clearance bits, object clearance
    /// bits): the planner's (the object at the same d_min) and the approach's (the object at
    /// `object_clearance`).
    pub aware: BTreeMap<(String, usize, u64, u64), Arc<AwareChecker>>,
    /// The physical worlds by (scene, target).
    pub worlds: BTreeMap<(String, usize), Arc<SceneWorld>>,
    /// Trials in design order.
    pub trials: Vec<Trial<HardwareLevels>>,
}

/// The class of an alarm number (see [`super::world`]).
pub fn contact_class(code: i32) -> &'static str {
    match code {
        4011..=4019 => "arm-obstacle",
        4021..=4029 => "arm-object",
        4031..=4033 => "finger-object",
        4041..=4043 => "gripper-obstacle",
        4051..=4059 => "wire-obstacle",
        4061..=4069 => "wire-object",
        4091..=4099 => "limit",
        _ => "other",
    }
}

/// What executing one trajectory gave.
pub struct Executed {
    /// The columns.
    pub columns: HardwareColumns,
    /// The controller's trace (when asked for).
    pub trace: Vec<super::controller::TraceSample>,
    /// The executed joint angles when the last alarm was raised, degrees.
    pub alarm_q_deg: Option<Vec<f64>>,
}

impl HardwareStudy {
    /// The checker of a trial's obstacles at `clearance` and, when the planner knows the
    /// object, of the object at `object_clearance`.
    fn checker_at(&self, t: &HardwareLevels, clearance: f64, object_clearance: f64) -> &dyn ValidityChecker {
        match t.approach {
            Approach::ObjectAware => self.aware[&(t.reach.scene.0.clone(), t.reach.target, clearance.to_bits(), object_clearance.to_bits())].as_ref(),
            Approach::None | Approach::Final => self.checkers[&(t.reach.scene.0.clone(), t.reach.object.clone(), clearance.to_bits())].as_ref(),
        }
    }

    /// The checker a trial plans and smooths with.
    fn checker(&self, t: &HardwareLevels) -> &dyn ValidityChecker {
        self.checker_at(t, t.d_min, t.d_min)
    }

    /// The checker a trial's straight approach is checked with.
    fn approach_checker(&self, t: &HardwareLevels) -> &dyn ValidityChecker {
        let w = &self.exp.file.world;
        self.checker_at(t, w.approach_clearance, w.object_clearance)
    }

    /// The executed joint path of a trial's smoothed path `path_deg`: the path, then the
    /// straight approach when the trial has one (`None`: the approach is blocked).
    pub fn executed_path(&self, t: &HardwareLevels, path_deg: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
        let mut q = path_deg.to_vec();
        if t.approach.backs_off() {
            let learned = &self.res.models[&t.reach.object];
            let cc = CountingChecker::new(self.approach_checker(t));
            let mv = MotionValidator::new(&cc, self.exp.file.planner.resolution());
            let last = q.last()?.clone();
            q.extend(straight_approach(self.res.solver(&t.reach), &last, learned.object.gripper.approach_offset(), self.exp.file.world.approach_step, &mv)?);
        }
        Some(q)
    }

    /// The trajectory points of an executed path.
    pub fn trajectory(&self, t: &HardwareLevels, q: &[Vec<f64>]) -> Vec<TrajPoint> {
        let arm = self.res.arm_for(&t.reach);
        let w = &self.exp.file.world;
        let dt = arm.file.controller.interpolation_period_s;
        time_parameterize(q, &arm.file.max_speed_deg_s, w.speed_scale, w.profile, 10.0 * dt)
    }

    /// Executes joint path `q` (degrees) of trial `t` through a fresh simulated controller
    /// over loopback, with a stepped clock; `trace` keeps the controller's per-tick trace.
    pub fn execute(&self, t: &HardwareLevels, q: &[Vec<f64>], trace: bool) -> std::result::Result<Executed, ClientError> {
        let arm = self.res.arm_for(&t.reach);
        let scene = &self.res.scenes[&t.reach.scene.0].scene;
        let world = self.worlds[&(t.reach.scene.0.clone(), t.reach.target)].clone();
        let mut ctrl = Controller::new(arm, &scene.file.q_init_deg, Some(Box::new(world)));
        if trace {
            ctrl = ctrl.with_trace();
        }
        let cfg = ServerConfig { motion_port: 0, state_port: 0, clock: ClockMode::Step, ..Default::default() };
        let server = Arc::new(Server::start(ctrl, &cfg)?);
        let points = self.trajectory(t, q);
        let mut client = MotoClient::connect(server.motion_addr(), server.state_addr(), StepClock(server.clone()))?;
        // A stepped clock sends feedback only to connections already accepted.
        if !server.wait_for_state_clients(1, std::time::Duration::from_secs(5)) {
            return Err(ClientError::Timeout("the controller to accept the state connection"));
        }
        let ex = client.execute(&points)?;
        client.close()?;
        let (record, alarm, trace) =
            server.with_controller(|c| (c.records().last().cloned(), c.alarms().last().cloned(), c.trace().map(<[_]>::to_vec).unwrap_or_default()));
        let dof = arm.dof();
        let final_deg: Vec<f64> = ex.final_position[..dof].iter().map(|v| v.to_degrees()).collect();
        let planned_final = q.last().cloned().unwrap_or_default();
        let completed = ex.outcome == Outcome::Completed;
        let learned = &self.res.models[&t.reach.object];
        let object_pose = scene.file.targets[t.reach.target].object_pose();
        let tcp: Isometry3<f64> = object_pose.inverse() * arm.tcp(&ex.final_position[..dof]);
        let grade = evaluate(&learned.object, &tcp);
        let (execution, code, reject) = match ex.outcome {
            Outcome::Completed => ("completed", None, None),
            Outcome::Alarm { code } => ("alarm", Some(code as i64), None),
            Outcome::Rejected { result, subcode, .. } => ("rejected", None, Some((result as i64, subcode as i64))),
        };
        let columns = HardwareColumns {
            executed: completed,
            alarm_code: code,
            alarm: code.and(alarm.as_ref().map(|a| a.text.clone())),
            contact: code.map(|c| contact_class(c as i32).to_string()),
            reject_result: reject.map(|r| r.0),
            reject_subcode: reject.map(|r| r.1),
            trajectory_points: Some(points.len() as u64),
            busy_replies: Some(ex.busy as u64),
            planned_duration_s: points.last().map(|p| p.time as f64),
            execution_time_s: record.as_ref().map(|r| r.end_s - r.start_s),
            tracking_error_max_deg: record.as_ref().map(|r| r.max_tracking_error_deg),
            final_error_deg: Some(final_deg.iter().zip(&planned_final).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)),
            executed_grade: Some(grade.grade),
            executed_grasp_success: completed && grade.grade >= self.res.grasp.success_grade,
            ..not_executed(t, execution)
        };
        // The last handle: dropping it stops the server's threads and closes its sockets.
        drop(server);
        Ok(Executed { columns, trace, alarm_q_deg: alarm.map(|a| a.q_deg) })
    }
}

impl HardwareStudy {
    /// One trial's rows and paths, each row's path executed; with `view`, the planner's trees
    /// and each execution's controller trace are kept (for the viewer).
    #[allow(clippy::type_complexity)]
    fn trial_output(&self, trial: &Trial<HardwareLevels>, view: bool) -> (TrialOutput<(ReachColumns, HardwareColumns)>, ReachPlan, Vec<(String, Executed)>) {
        let t = &trial.levels;
        let learned = &self.res.models[&t.reach.object];
        let approach = if t.approach.backs_off() { learned.object.gripper.approach_offset() } else { 0.0 };
        let checker = self.checker(t);
        let check = (t.approach == Approach::ObjectAware)
            .then(|| ApproachCheck::new(self.approach_checker(t), self.exp.file.world.approach_step, self.exp.file.planner.resolution()));
        let plan = self.res.plan(&self.exp.file.planner, &t.reach, trial.seed, checker, approach, check, view);
        let refused = plan.approaches_refused;
        let placeholder = (plan.columns.clone(), not_executed(t, "no_path"));
        let mut executions = Vec::new();
        let mut out = record_trial(&self.exp, trial, &self.res.identity(&t.reach), &plan.planned.outcome, checker, placeholder);
        // Each row executes its own smoother's path.
        for row in &mut out.rows {
            let path: Vec<Vec<f64>> = out.paths.iter().filter(|p| p.path == row.core.smoother).map(|p| p.q_deg.clone()).collect();
            if path.is_empty() {
                continue;
            }
            let Some(q) = self.executed_path(t, &path) else {
                row.kind.1 = not_executed(t, "approach_blocked");
                continue;
            };
            if t.approach.backs_off() {
                let name = format!("{}+approach", row.core.smoother);
                for (i, v) in q.iter().enumerate().skip(path.len()) {
                    out.paths.push(crate::store::PathRow { trial: trial.index, path: name.clone(), vertex: (i - path.len()) as u64, q_deg: v.clone() });
                }
            }
            row.kind.1 = match self.execute(t, &q, view) {
                Ok(e) => {
                    let columns = e.columns.clone();
                    if view {
                        executions.push((row.core.smoother.clone(), e));
                    }
                    columns
                }
                Err(e) => {
                    eprintln!("{}: trial {}: {e}", self.exp.file.study.name, trial.key);
                    not_executed(t, "client_error")
                }
            };
        }
        // The plan's refusals hold for every row, whatever its execution.
        for row in &mut out.rows {
            row.kind.1.approaches_refused = refused;
        }
        (out, plan, executions)
    }

    /// Each execution as a motion on the controller's clock: the commanded arm (see-through)
    /// and the executed one, with the contact point of an alarm marked.
    fn draw_executions(&self, t: &HardwareLevels, v: &mut TrialView, executions: &[(String, Executed)]) {
        let learned = &self.res.models[&t.reach.object];
        let chain = self.res.arm_for(&t.reach);
        let arm = view::SerialArm { chain, gripper: Some(&learned.object.gripper) };
        let world = &self.worlds[&(t.reach.scene.0.clone(), t.reach.target)];
        let mut motions = Vec::new();
        for (smoother, e) in executions {
            let every = e.trace.len().div_ceil(view::MAX_FRAMES).max(1);
            let mut samples: Vec<&super::controller::TraceSample> = e.trace.iter().step_by(every).collect();
            if let Some(last) = e.trace.last().filter(|l| samples.last().is_none_or(|s| !std::ptr::eq(*s, *l))) {
                samples.push(last);
            }
            let commanded: Vec<Vec<f64>> = samples.iter().map(|s| s.commanded_deg.clone()).collect();
            let executed: Vec<Vec<f64>> = samples.iter().map(|s| s.executed_deg.clone()).collect();
            let outcome = match (&e.columns.contact, &e.columns.alarm) {
                (Some(c), Some(a)) => format!("alarm, {c}: {a}"),
                _ => e.columns.execution.clone(),
            };
            let executed = view::track(&arm, "executed", false, &executed);
            v.traces.push(view::Polyline { name: format!("TCP, executed ({smoother})"), color: "#ff7f0e", points: executed.tcp.clone() });
            motions.push(view::Motion {
                name: format!("execution ({smoother}): {outcome}"),
                times: samples.iter().map(|s| s.time_s as f32).collect(),
                arms: vec![view::track(&arm, "commanded", true, &commanded), executed],
            });
            if let Some(q) = &e.alarm_q_deg {
                let rad: Vec<f64> = q.iter().map(|d| d.to_radians()).collect();
                if let Some(p) = world.contact_point(&rad) {
                    let mut points = Vec::new();
                    view::push_point(&mut points, &p);
                    v.markers.push(view::Markers {
                        name: format!("contact ({smoother}): {}", e.columns.alarm.clone().unwrap_or_default()),
                        color: "#ff0000",
                        size: 22.0,
                        points,
                        dirs: Vec::new(),
                    });
                }
            }
            v.facts.push([format!("execution ({smoother})"), outcome]);
        }
        // The executions play first: they are what the hardware stage is about.
        let planned = std::mem::take(&mut v.motions);
        v.motions = motions;
        v.motions.extend(planned);
        v.frame_bounds();
    }
}

/// The columns of a trial whose path was not executed (`why`): its settings, nulls.
fn not_executed(t: &HardwareLevels, why: &str) -> HardwareColumns {
    HardwareColumns {
        approach: t.approach_name().to_string(),
        d_min: t.d_min,
        approaches_refused: 0,
        execution: why.to_string(),
        executed: false,
        alarm_code: None,
        alarm: None,
        contact: None,
        reject_result: None,
        reject_subcode: None,
        trajectory_points: None,
        busy_replies: None,
        planned_duration_s: None,
        execution_time_s: None,
        tracking_error_max_deg: None,
        final_error_deg: None,
        executed_grade: None,
        executed_grasp_success: false,
    }
}

impl Study for HardwareStudy {
    type World = HardwareWorld;
    type Levels = HardwareLevels;
    type Columns = (ReachColumns, HardwareColumns);
    const KIND: WorldKind = WorldKind::HARDWARE;
    const FACTORS: &'static [Factor] = &[
        Factor { name: "algorithm", values: FactorValues::Names },
        Factor { name: "scene", values: FactorValues::Names },
        Factor { name: "target", values: FactorValues::Names },
        Factor { name: "approach", values: FactorValues::Names },
        Factor { name: "d_min", values: FactorValues::Numbers },
    ];

    fn resolve(exp: Experiment<HardwareWorld>, design: Vec<DesignPoint>, opts: &RunOptions) -> Result<Self> {
        let w = &exp.file.world;
        if !(w.speed_scale.is_finite() && w.speed_scale > 0.0 && w.speed_scale <= 1.0) {
            return Err(InputError::new(&exp.path, "world.speed_scale", format!("must lie in (0, 1], got {}", w.speed_scale)).into());
        }
        if !(w.approach_clearance.is_finite() && w.approach_clearance >= 0.0) {
            return Err(InputError::new(&exp.path, "world.approach_clearance", format!("must be a non-negative length, got {}", w.approach_clearance)).into());
        }
        if !(w.object_clearance.is_finite() && w.object_clearance >= 0.0) {
            return Err(InputError::new(&exp.path, "world.object_clearance", format!("must be a non-negative length, got {}", w.object_clearance)).into());
        }
        if !(w.approach_step.is_finite() && w.approach_step > 0.0) {
            return Err(InputError::new(&exp.path, "world.approach_step", format!("must be a positive length, got {}", w.approach_step)).into());
        }
        let grasp = exp.file.grasp.clone().unwrap_or_default();
        if grasp.final_approach {
            return Err(InputError::new(&exp.path, "grasp.final_approach", "a hardware study sets the approach per trial with the `approach` factor").into());
        }
        let mut res = ReachResources::new(&exp, grasp, opts)?;
        let (mut checkers, mut aware, mut worlds) = (BTreeMap::new(), BTreeMap::new(), BTreeMap::new());
        let mut trials = Vec::with_capacity(design.len());
        // The hardware factors first: a bad level is reported before any model is learned.
        let mut hw = Vec::with_capacity(design.len());
        for p in &design {
            let f = |k: &str| format!("blocks[{}].factors.{k}", p.block);
            let Some(approach) = Approach::parse(&p.levels[3].0) else {
                let known = Approach::ALL.map(Approach::name).join(", ");
                return Err(InputError::new(&exp.path, f("approach"), format!("unknown approach `{}` (known: {known})", p.levels[3].0)).into());
            };
            let d_min: f64 = p.levels[4].0.parse().map_err(|_| InputError::new(&exp.path, f("d_min"), "must be whole numbers"))?;
            if d_min < 0.0 {
                return Err(InputError::new(&exp.path, f("d_min"), "must not be negative").into());
            }
            hw.push((approach, d_min));
        }
        // Every level checked before any grasp model is learned.
        for p in &design {
            res.check_levels(&exp, &exp.file.world.scenes_dir, p, opts)?;
        }
        for (p, &(approach, d_min)) in design.iter().zip(&hw) {
            let f = |k: &str| format!("blocks[{}].factors.{k}", p.block);
            let reach = res.resolve_levels(&exp, &exp.file.world.scenes_dir, p, opts)?;
            let ls = &res.scenes[&reach.scene.0];
            for (clearance, plans) in [(d_min, true), (exp.file.world.approach_clearance, false)] {
                let key = (reach.scene.0.clone(), reach.object.clone(), clearance.to_bits());
                if let std::collections::btree_map::Entry::Vacant(slot) = checkers.entry(key) {
                    let mut arm = ls.scene.arm.clone();
                    if exp.file.world.gripper_in_model {
                        let adapter = arm.file.link_radius.last().copied().unwrap_or(0.0);
                        arm.tool_body = res.models[&reach.object].object.gripper.body_segments(adapter);
                    }
                    let c = ls.scene.checker_for(arm, None, clearance)?;
                    if plans && !c.is_valid(&ls.scene.file.q_init_deg) {
                        let msg = format!("with d_min {clearance} the initial configuration of `{}` collides", reach.scene.0);
                        return Err(InputError::new(&exp.path, f("d_min"), msg).into());
                    }
                    slot.insert(Arc::new(c));
                }
            }
            if approach == Approach::ObjectAware {
                let learned = &res.models[&reach.object];
                let parts: Vec<_> = gripper_parts(&learned.object.gripper, &Isometry3::identity()).into_iter().map(|(_, p, c)| (p, c)).collect();
                let object_pose = ls.scene.file.targets[reach.target].object_pose();
                let w = &exp.file.world;
                for (clearance, object_clearance) in [(d_min, d_min), (w.approach_clearance, w.object_clearance)] {
                    // Keyed by both clearances: an approach clearance equal to a d_min must not
                    // share the planner's checker, whose object clearance differs.
                    let key = (reach.scene.0.clone(), reach.target, clearance.to_bits(), object_clearance.to_bits());
                    if let std::collections::btree_map::Entry::Vacant(slot) = aware.entry(key) {
                        let base = checkers[&(reach.scene.0.clone(), reach.object.clone(), clearance.to_bits())].clone();
                        let solid = SharedShape(learned.object.shape.clone());
                        slot.insert(Arc::new(WithSolid::new(base, res.arm_for(&reach).clone(), &parts, object_pose, solid, object_clearance)));
                    }
                }
            }
            let wkey = (reach.scene.0.clone(), reach.target);
            if let std::collections::btree_map::Entry::Vacant(slot) = worlds.entry(wkey) {
                let learned = &res.models[&reach.object];
                let world = SceneWorld::new(&ls.scene.file, &ls.scene.path, res.arm_for(&reach).clone(), Some((reach.target, &learned.object)))?;
                slot.insert(Arc::new(world));
            }
            trials.push(exp.trial(p, HardwareLevels { reach, approach, d_min }));
        }
        res.check_one_dof(&exp.path)?;
        Ok(Self { exp, res, checkers, aware, worlds, trials })
    }

    fn experiment(&self) -> &Experiment<HardwareWorld> {
        &self.exp
    }

    fn trials(&self) -> &[Trial<HardwareLevels>] {
        &self.trials
    }

    fn run_trial(&self, trial: &Trial<HardwareLevels>) -> TrialOutput<(ReachColumns, HardwareColumns)> {
        self.trial_output(trial, false).0
    }

    fn view(&self, trial: &Trial<HardwareLevels>) -> Option<(TrialView, Vec<HardwareRow>)> {
        let (out, plan, executions) = self.trial_output(trial, true);
        let t = &trial.levels;
        let core = &out.rows.first()?.core;
        let mut v = self.res.view(&t.reach, trial.seed, core, &out.paths, &plan);
        v.title = format!("{} · {}", v.title, t.approach_name());
        self.draw_executions(t, &mut v, &executions);
        Some((v, out.rows))
    }

    fn dof(&self) -> usize {
        self.res.dof()
    }

    fn extra_settings(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut m = self.res.extra_settings();
        let arm = self.res.scenes.values().next().map(|s| s.scene.arm.file.clone());
        m.insert("controller".into(), serde_json::to_value(arm.as_ref().map(|a| &a.controller)).unwrap_or_default());
        m.insert("unmodelled".into(), serde_json::to_value(arm.as_ref().map(|a| &a.unmodelled)).unwrap_or_default());
        m
    }

    fn summary(rows: &[HardwareRow]) -> String {
        let mut out = account(rows).0;
        if rows.iter().any(|r| r.kind.1.approach == Approach::ObjectAware.name()) {
            out += &approach_comparison(rows).0;
        }
        out
    }
}
