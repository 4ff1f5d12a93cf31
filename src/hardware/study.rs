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
use std::fmt::Write as _;
use std::sync::Arc;

use nalgebra::Isometry3;
use parry3d_f64::shape::SharedShape;
use serde::{Deserialize, Serialize};

use super::client::{time_parameterize, ClientError, MotoClient, Outcome, Profile, StepClock};
use super::controller::Controller;
use super::protocol::TrajPoint;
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
use crate::store::Row;

crate::row_schema! {
    /// The hardware stage's columns, after the reach columns: the trial's execution settings
    /// and how executing its smoothed path through the simulated controller went. Columns
    /// undefined for a path that was not executed are null.
    pub struct HardwareColumns {
        /// `none`: planned to the grasp itself; `final`: planned to the grasp backed off by
        /// twice the finger length, then a straight approach; `object-aware`: as `final`,
        /// with the target object in the planner's model and each goal's approach checked by
        /// the planner itself.
        pub approach: String,
        /// The planner's clearance d_min (scene units).
        pub d_min: f64,
        /// Goal configurations the planner refused because their straight approach was
        /// blocked (`object-aware` only; 0 otherwise).
        pub approaches_refused: u64,
        /// How execution went: `completed`, `alarm`, `rejected`, `no_path`,
        /// `approach_blocked` (no collision-free straight approach) or `client_error`.
        pub execution: String,
        /// Whether the whole trajectory was accepted and the arm came to rest.
        pub executed: bool,
        /// The alarm number, when an alarm stopped the arm.
        pub alarm_code: Option<i64>,
        /// What touched what (`finger-left touched mug`).
        pub alarm: Option<String>,
        /// The alarm's class: `finger-object`, `arm-object`, `wire-obstacle`,
        /// `gripper-obstacle`, `arm-obstacle`, `wire-object` or `limit`.
        pub contact: Option<String>,
        /// A refused request: its result and subcode.
        pub reject_result: Option<i64>,
        /// The subcode of the refusal.
        pub reject_subcode: Option<i64>,
        /// Trajectory points streamed (point 0 included).
        pub trajectory_points: Option<u64>,
        /// BUSY replies, each answered by a resend.
        pub busy_replies: Option<u64>,
        /// The trajectory's planned duration, seconds.
        pub planned_duration_s: Option<f64>,
        /// Simulated time from the first increment until the arm rested or stopped, seconds.
        pub execution_time_s: Option<f64>,
        /// Largest |commanded − fed back| over joints during the motion, degrees.
        pub tracking_error_max_deg: Option<f64>,
        /// Largest |final fed-back − planned final| over joints, degrees.
        pub final_error_deg: Option<f64>,
        /// Grade of the grasp at the executed final pose.
        pub executed_grade: Option<f64>,
        /// Grasp success at the executed final pose (a completed execution graded ≥ 0.7).
        pub executed_grasp_success: bool,
    }
}

/// A row of the hardware stage.
pub type HardwareRow = Row<(ReachColumns, HardwareColumns)>;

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

/// How a hardware trial reaches its grasp (the `approach` factor).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Approach {
    /// `none`: the planner's goal is the grasp itself; the gripper is in its model against
    /// the obstacles, the target object is not.
    None,
    /// `final` (thesis ch. 5): the goal is the grasp backed off by twice the finger length,
    /// then a straight approach checked against the obstacles after planning. A blocked
    /// approach ends the trial (`approach_blocked`): the grasp needs a second planning step.
    Final,
    /// `object-aware` (beyond the thesis): as `final`, with the target object in the
    /// planner's model ([`WithSolid`]: the links and the open gripper keep d_min from it, the
    /// space between the pads excepted) and each goal's straight approach checked by the
    /// planner before the goal becomes a root ([`ApproachCheck`]), against the obstacles and
    /// the object; a goal whose approach is blocked is refused and another is drawn.
    ObjectAware,
}

impl Approach {
    /// Every level, in the order the help lists them.
    pub const ALL: [Approach; 3] = [Approach::None, Approach::Final, Approach::ObjectAware];

    /// The level's name in experiment files and rows.
    pub fn name(self) -> &'static str {
        match self {
            Approach::None => "none",
            Approach::Final => "final",
            Approach::ObjectAware => "object-aware",
        }
    }

    /// The level named `name`.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name() == name)
    }

    /// Whether the planner's goal is backed off and reached by a straight approach.
    pub fn backs_off(self) -> bool {
        self != Approach::None
    }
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

/// One row per trial (a study with several smoothers executes each; the first counts).
pub(crate) fn per_trial(rows: &[HardwareRow]) -> Vec<&HardwareRow> {
    let mut seen = std::collections::HashSet::new();
    rows.iter().filter(|r| seen.insert(r.core.trial)).collect()
}

/// A table as aligned text (right-aligned columns) and as Markdown.
fn text_and_markdown(title: &str, head: &[String], lines: &[Vec<String>]) -> (String, String) {
    let mut text = format!("{title}\n");
    let widths: Vec<usize> = (0..head.len()).map(|i| lines.iter().map(|l| l[i].chars().count()).chain([head[i].chars().count()]).max().unwrap_or(0)).collect();
    let row = |cells: &[String]| cells.iter().zip(&widths).map(|(c, w)| format!("{c:>w$}", w = w)).collect::<Vec<_>>().join("  ");
    let _ = writeln!(text, "{}", row(head));
    for l in lines {
        let _ = writeln!(text, "{}", row(l));
    }
    let mut md = format!("| {} |\n|{}|\n", head.join(" | "), head.iter().map(|_| "---").collect::<Vec<_>>().join("|"));
    for l in lines {
        let _ = writeln!(md, "| {} |", l.join(" | "));
    }
    (text, md)
}

/// The thesis's account of its hardware runs (ch. 5), per object × approach × d_min (and
/// planner, when the rows hold several): trials, paths found, final approaches blocked,
/// executions completed, finger–object and wire alarms, other alarms, grasp success at the
/// executed pose, median tracking error. Text and Markdown.
pub fn account(rows: &[HardwareRow]) -> (String, String) {
    let mut by: BTreeMap<(String, String, String, i64), Vec<&HardwareRow>> = BTreeMap::new();
    for r in per_trial(rows) {
        by.entry((r.core.algorithm.clone(), r.kind.0.object.clone(), r.kind.1.approach.clone(), r.kind.1.d_min as i64)).or_default().push(r);
    }
    let planners = by.keys().map(|k| &k.0).collect::<std::collections::BTreeSet<_>>().len() > 1;
    let head = [
        "planner",
        "object",
        "approach",
        "d_min",
        "trials",
        "path found",
        "approach blocked",
        "executed",
        "finger–object",
        "wire–obstacle",
        "other alarm",
        "grasp at executed pose",
        "median tracking err [deg]",
    ];
    let mut lines = Vec::new();
    for ((alg, obj, app, d), rs) in &by {
        let n = rs.len();
        let pct = |k: usize| format!("{:.1}% ({k})", 100.0 * k as f64 / n.max(1) as f64);
        let count = |f: &dyn Fn(&HardwareRow) -> bool| rs.iter().filter(|r| f(r)).count();
        let paths = count(&|r| r.core.success);
        let contact = |c: &'static str| move |r: &HardwareRow| r.kind.1.contact.as_deref() == Some(c);
        let other = count(&|r| r.kind.1.execution == "alarm" && !matches!(r.kind.1.contact.as_deref(), Some("finger-object" | "wire-obstacle")));
        let mut te: Vec<f64> = rs.iter().filter_map(|r| r.kind.1.tracking_error_max_deg).collect();
        te.sort_by(f64::total_cmp);
        let med = if te.is_empty() { "-".to_string() } else { format!("{:.2}", crate::base::stats::median(&te)) };
        lines.push(vec![
            alg.clone(),
            obj.clone(),
            app.clone(),
            d.to_string(),
            n.to_string(),
            pct(paths),
            pct(count(&|r| r.kind.1.execution == "approach_blocked")),
            pct(count(&|r| r.kind.1.executed)),
            pct(count(&contact("finger-object"))),
            pct(count(&contact("wire-obstacle"))),
            pct(other),
            pct(count(&|r| r.kind.1.executed_grasp_success)),
            med,
        ]);
    }
    let skip = usize::from(!planners);
    let head: Vec<String> = head[skip..].iter().map(|s| s.to_string()).collect();
    let lines: Vec<Vec<String>> = lines.into_iter().map(|l| l[skip..].to_vec()).collect();
    text_and_markdown("Hardware stage (thesis ch. 5): executions through the simulated UP6 controller", &head, &lines)
}

/// The counts of one group of trials the approach comparison reports.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ApproachTally {
    /// Trials.
    pub trials: usize,
    /// Executions completed.
    pub executed: usize,
    /// Finger–object alarms (a pad or the palm touched the target).
    pub finger_object: usize,
    /// Alarms of the unmodelled cable loop (against an obstacle or the target).
    pub wire: usize,
    /// Every alarm.
    pub alarms: usize,
    /// Straight approaches found blocked after planning (each needs a second planning step).
    pub blocked: usize,
    /// Goal configurations the planner refused for a blocked approach, in all.
    pub refused: u64,
    /// Grasps that succeed at the executed pose.
    pub grasped: usize,
    /// Median planning time of the trials that found a path, seconds.
    pub median_planning_s: Option<f64>,
}

impl ApproachTally {
    /// The tally of `rows` (one per trial).
    pub fn of(rows: &[&HardwareRow]) -> Self {
        let count = |f: &dyn Fn(&HardwareRow) -> bool| rows.iter().filter(|r| f(r)).count();
        let mut times: Vec<f64> = rows.iter().filter(|r| r.core.success).map(|r| r.core.planning_time_s).collect();
        times.sort_by(f64::total_cmp);
        Self {
            trials: rows.len(),
            executed: count(&|r| r.kind.1.executed),
            finger_object: count(&|r| r.kind.1.contact.as_deref() == Some("finger-object")),
            wire: count(&|r| matches!(r.kind.1.contact.as_deref(), Some("wire-obstacle" | "wire-object"))),
            alarms: count(&|r| r.kind.1.execution == "alarm"),
            blocked: count(&|r| r.kind.1.execution == "approach_blocked"),
            refused: rows.iter().map(|r| r.kind.1.approaches_refused).sum(),
            grasped: count(&|r| r.kind.1.executed_grasp_success),
            median_planning_s: (!times.is_empty()).then(|| crate::base::stats::median(&times)),
        }
    }

    /// Grasp success at the executed pose, as a share of the trials.
    pub fn grasp_share(&self) -> f64 {
        self.grasped as f64 / self.trials.max(1) as f64
    }
}

/// The approaches compared (beyond the thesis: object-aware reaching beside none and final), per
/// planner × approach × d_min over scenes and objects: executed share, finger–object and wire
/// alarms, every alarm, approaches blocked after planning, goals the planner refused itself,
/// grasp success at the executed pose and median planning time. Text and Markdown.
pub fn approach_comparison(rows: &[HardwareRow]) -> (String, String) {
    let mut by: BTreeMap<(String, String, i64), Vec<&HardwareRow>> = BTreeMap::new();
    for r in per_trial(rows) {
        by.entry((r.core.algorithm.clone(), r.kind.1.approach.clone(), r.kind.1.d_min as i64)).or_default().push(r);
    }
    let head: Vec<String> = [
        "planner",
        "approach",
        "d_min",
        "trials",
        "executed",
        "finger–object alarms",
        "wire alarms",
        "all alarms",
        "approach blocked",
        "goals refused / trial",
        "grasp at executed pose",
        "median planning [ms]",
    ]
    .map(String::from)
    .to_vec();
    let lines: Vec<Vec<String>> = by
        .iter()
        .map(|((alg, app, d), rs)| {
            let t = ApproachTally::of(rs);
            let pct = |k: usize| format!("{:.1}% ({k})", 100.0 * k as f64 / t.trials.max(1) as f64);
            vec![
                alg.clone(),
                app.clone(),
                d.to_string(),
                t.trials.to_string(),
                pct(t.executed),
                pct(t.finger_object),
                pct(t.wire),
                pct(t.alarms),
                pct(t.blocked),
                format!("{:.2}", t.refused as f64 / t.trials.max(1) as f64),
                pct(t.grasped),
                t.median_planning_s.map_or_else(|| "-".into(), |s| format!("{:.2}", 1e3 * s)),
            ]
        })
        .collect();
    text_and_markdown("Approaches compared: executions through the simulated UP6 controller, scenes and objects pooled", &head, &lines)
}

/// The goals set for the object-aware reach (GR-RRT), judged per d_min against the final
/// approach on the same trials' levels: executed grasp success at least the final approach's,
/// fewer alarms, and no approach blocked after planning (no second planning step). A
/// Markdown table; `None` when the rows hold no `final` and `object-aware` pair.
pub fn approach_goals(rows: &[HardwareRow]) -> Option<String> {
    let mut by: BTreeMap<(String, i64), Vec<&HardwareRow>> = BTreeMap::new();
    for r in per_trial(rows).into_iter().filter(|r| r.core.algorithm == "gr-rrt") {
        by.entry((r.kind.1.approach.clone(), r.kind.1.d_min as i64)).or_default().push(r);
    }
    let d_mins: std::collections::BTreeSet<i64> = by.keys().filter(|k| k.0 == Approach::ObjectAware.name()).map(|k| k.1).collect();
    let mut md = String::from("| d_min | goal | final | object-aware | verdict |\n|---|---|---|---|---|\n");
    let mut any = false;
    for d in d_mins {
        let (Some(f), Some(a)) = (by.get(&("final".to_string(), d)), by.get(&(Approach::ObjectAware.name().to_string(), d))) else { continue };
        any = true;
        let (f, a) = (ApproachTally::of(f), ApproachTally::of(a));
        let verdict = |ok: bool| if ok { "met" } else { "not met" };
        let share = |t: &ApproachTally| format!("{:.1}% ({}/{})", 100.0 * t.grasp_share(), t.grasped, t.trials);
        let _ = writeln!(
            md,
            "| {d} | executed grasp success at least the final approach's | {} | {} | {} |",
            share(&f),
            share(&a),
            verdict(a.grasp_share() >= f.grasp_share())
        );
        let _ = writeln!(md, "| {d} | fewer alarms | {} | {} | {} |", f.alarms, a.alarms, verdict(a.alarms < f.alarms || a.alarms == 0));
        let _ =
            writeln!(md, "| {d} | no second planning step (approaches blocked after planning) | {} | {} | {} |", f.blocked, a.blocked, verdict(a.blocked == 0));
    }
    any.then_some(md)
}
