//! What `reachgrasp view` draws of one trial, computed by the harness so that the page has no
//! kinematics of its own: the scene (a subsampled cloud, its solids, or the planar map), the
//! arm's parts posed frame by frame by the study's own forward kinematics, the raw and
//! smoothed paths as TCP traces, the planner's trees (recorded by re-running the trial, which
//! is deterministic), the goal roots, the grasp regions and a sample of their draws.
//!
//! A kind draws its trials through [`super::Study::view`]; the hardware stage adds the
//! commanded and executed arm and the contact point of an alarm. The page itself is the
//! report stage's (`report::viewer`). Positions are in the scene's unit (mm, or map pixels
//! for the planar studies), rounded to 0.1; rotations are unit quaternions `(x, y, z, w)`.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::grasp::mvbb::Obb;
use crate::grasp::object::Gripper;
use crate::grasp::quality::gripper_parts;
use crate::planner::tree::{TreeSnapshot, NO_PARENT};
use crate::robot::SerialChain;
use crate::store::{CoreRow, PathRow};
use crate::world::planar_arm::PlanarArm;

/// At most this many animation frames per motion (the path is resampled to fit).
pub const MAX_FRAMES: usize = 180;
/// At most this many tree edges drawn per tree (every k-th beyond it; the legend says so).
pub const MAX_TREE_EDGES: usize = 6000;
/// At most this many cloud points drawn (a voxel subsample keeps the density even).
pub const MAX_CLOUD_POINTS: usize = 6000;
/// Playback speed of a planned path in joint space, degrees per second (a drawing clock:
/// planned paths carry no timing; the hardware stage's motions use the controller's clock).
pub const DISPLAY_SPEED_DEG_S: f64 = 60.0;

/// One trial, as the page draws it.
#[derive(Debug, Clone, Serialize)]
pub struct TrialView {
    /// The study.
    pub study: String,
    /// The trial's key (`block=…;…;rep=n`).
    pub key: String,
    /// Why it was chosen (`median plan`, `slowest plan`, …; empty when asked for by key).
    pub label: String,
    /// One line naming it.
    pub title: String,
    /// Name and value of the row's headline columns.
    pub facts: Vec<[String; 2]>,
    /// A planar study: drawn from above, in map pixels.
    pub planar: bool,
    /// `mm` or `px`.
    pub unit: String,
    /// What stands still (the same for every trial in one scene: a page holds it once).
    pub scene: SceneView,
    /// Lower and upper corner of what the camera frames: the scene, the traces and the arm.
    pub bounds: [f32; 6],
    /// Link frames of the arm (each motion frame poses this many).
    pub links: usize,
    /// The arm's parts, each in one link frame.
    pub bodies: Vec<Body>,
    /// What can be played (the first one plays first).
    pub motions: Vec<Motion>,
    /// TCP traces.
    pub traces: Vec<Polyline>,
    /// The planner's trees as TCP edges.
    pub trees: Vec<TreeLines>,
    /// Goal roots, grasp draws, a contact.
    pub markers: Vec<Markers>,
    /// Grasp regions' boxes.
    pub boxes: Vec<BoxView>,
    /// Differences between the re-run and the stored row (empty when they agree).
    pub rerun_differs: Vec<String>,
    /// The motion played first.
    pub first_motion: usize,
}

/// The still scene.
#[derive(Debug, Clone, Default, Serialize)]
pub struct SceneView {
    /// Obstacle cloud points, `x y z` after each other.
    pub points: Vec<f32>,
    /// The target object's cloud points.
    pub target_points: Vec<f32>,
    /// Boxes, cylinders and spheres of the scene file.
    pub solids: Vec<Solid>,
    /// The planar map.
    pub map: Option<MapImage>,
}

/// A solid of the scene.
#[derive(Debug, Clone, Serialize)]
pub struct Solid {
    /// `box`, `cylinder` (along its local y, as three.js draws it) or `sphere`.
    pub shape: &'static str,
    /// Centre and rotation.
    pub pose: [f32; 7],
    /// Box: edge lengths; cylinder: radius, height; sphere: radius.
    pub size: [f32; 3],
}

/// The planar map as a PNG.
#[derive(Debug, Clone, Serialize)]
pub struct MapImage {
    /// Base64 PNG, top row first (y = height − 1).
    pub png: String,
    /// Pixels.
    pub width: u32,
    /// Pixels.
    pub height: u32,
}

/// One part of the arm, rigid in one of its link frames.
#[derive(Debug, Clone, Serialize)]
pub struct Body {
    /// `capsule` (along its local y) or `box`.
    pub shape: &'static str,
    /// Capsule: radius, length; box: edge lengths.
    pub size: [f32; 3],
    /// `link 3`, `finger-left`, a `[[unmodelled]]` part's name.
    pub part: String,
    /// The link frame it moves with (an index into each frame's link poses).
    pub frame: usize,
    /// Its pose in that frame.
    pub local: [f32; 7],
}

/// A motion: frames in time, each posing every arm drawn.
#[derive(Debug, Clone, Serialize)]
pub struct Motion {
    /// What it plays (`smoothed (triple)`, `raw`, `execution`).
    pub name: String,
    /// Time of each frame, seconds.
    pub times: Vec<f32>,
    /// The arms it poses (the hardware's commanded and executed arm together).
    pub arms: Vec<ArmTrack>,
}

/// One arm along a motion.
#[derive(Debug, Clone, Serialize)]
pub struct ArmTrack {
    /// `planned`, `commanded`, `executed`.
    pub name: String,
    /// Drawn see-through.
    pub ghost: bool,
    /// The link frames' world poses, frame after frame: frames × [`TrialView::links`] × 7
    /// (position, quaternion), from the study's forward kinematics.
    pub poses: Vec<f32>,
    /// The TCP of each frame (the scrubber's trail).
    pub tcp: Vec<f32>,
}

/// A polyline.
#[derive(Debug, Clone, Serialize)]
pub struct Polyline {
    /// Legend entry.
    pub name: String,
    /// CSS colour.
    pub color: &'static str,
    /// Points.
    pub points: Vec<f32>,
}

/// A tree drawn as the TCP positions of its edges.
#[derive(Debug, Clone, Serialize)]
pub struct TreeLines {
    /// Legend entry.
    pub name: String,
    /// CSS colour.
    pub color: &'static str,
    /// Nodes in the tree.
    pub nodes: usize,
    /// Edges drawn (every edge up to [`MAX_TREE_EDGES`]).
    pub drawn: usize,
    /// Segment ends, two points per edge.
    pub segments: Vec<f32>,
}

/// Points with an optional direction each (drawn as short sticks).
#[derive(Debug, Clone, Serialize)]
pub struct Markers {
    /// Legend entry.
    pub name: String,
    /// CSS colour.
    pub color: &'static str,
    /// Marker size in the scene's unit.
    pub size: f32,
    /// Points.
    pub points: Vec<f32>,
    /// Unit directions, one per point (may be empty).
    pub dirs: Vec<f32>,
}

/// A box drawn as its edges.
#[derive(Debug, Clone, Serialize)]
pub struct BoxView {
    /// Legend entry.
    pub name: String,
    /// CSS colour.
    pub color: &'static str,
    /// Centre and rotation.
    pub pose: [f32; 7],
    /// Edge lengths.
    pub size: [f32; 3],
}

/// Rounds to 0.1 (positions) or 1e-4 (unit quantities) so the page stays small.
fn r1(v: f64) -> f32 {
    ((v * 10.0).round() / 10.0) as f32
}

fn r4(v: f64) -> f32 {
    ((v * 1e4).round() / 1e4) as f32
}

/// Appends a point, rounded to 0.1.
pub fn push_point(out: &mut Vec<f32>, p: &Vector3<f64>) {
    out.extend([r1(p.x), r1(p.y), r1(p.z)]);
}

/// A pose as `[x, y, z, qx, qy, qz, qw]`.
pub fn pose7(iso: &Isometry3<f64>) -> [f32; 7] {
    let (t, q) = (iso.translation.vector, iso.rotation);
    [r1(t.x), r1(t.y), r1(t.z), r4(q.i), r4(q.j), r4(q.k), r4(q.w)]
}

/// The pose of a capsule from `a` to `b`: its centre, and its local y turned onto `b − a`.
pub fn segment_pose(a: &Vector3<f64>, b: &Vector3<f64>) -> Isometry3<f64> {
    let d = b - a;
    let rot = if d.norm() < 1e-9 {
        UnitQuaternion::identity()
    } else {
        UnitQuaternion::rotation_between(&Vector3::y(), &d).unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
    };
    Isometry3::from_parts(((a + b) / 2.0).into(), rot)
}

/// An arm the page can draw: its parts, each rigid in one of its link frames, and those
/// frames' poses at a configuration (its forward kinematics), and its TCP.
pub trait DrawnArm {
    /// The parts and the link frame each moves with.
    fn bodies(&self) -> Vec<Body>;
    /// Link frames.
    fn links(&self) -> usize;
    /// Appends every link frame's world pose at `q_deg` (7 values each) and returns the TCP
    /// there (from the same kinematics, so a frame's TCP costs nothing more).
    fn frames_into(&self, q_deg: &[f64], out: &mut Vec<f32>) -> Vector3<f64>;
    /// The TCP (or the planar arm's tip) at `q_deg`.
    fn tcp(&self, q_deg: &[f64]) -> Vector3<f64>;
}

/// A capsule from `a` to `b` (given in the world) as a body of link frame `k` (pose `frame`).
fn segment_body(part: String, k: usize, frame: &Isometry3<f64>, a: &Vector3<f64>, b: &Vector3<f64>, r: f64) -> Body {
    let inv = frame.inverse();
    let (la, lb) = ((inv * Point3::from(*a)).coords, (inv * Point3::from(*b)).coords);
    Body { shape: "capsule", size: [r1(r), r1((b - a).norm()), 0.0], part, frame: k, local: pose7(&segment_pose(&la, &lb)) }
}

/// A serial arm with, optionally, the open gripper at its TCP: each DH row's two segments and
/// the tool body as capsules (at least 4 mm thick so that a thin tool shows), the gripper's
/// fingers and palm as boxes, and the robot file's `[[unmodelled]]` parts. The link frames
/// are the chain's base and joint frames ([`SerialChain::frames`]): a row's first segment is
/// rigid in the frame before its joint, its second in the frame after it (standard and
/// modified DH alike), the tool body and gripper in the flange's.
pub struct SerialArm<'a> {
    /// The chain (its tool the gripper's TCP).
    pub chain: &'a SerialChain,
    /// The gripper drawn at the TCP.
    pub gripper: Option<&'a Gripper>,
}

impl DrawnArm for SerialArm<'_> {
    fn bodies(&self) -> Vec<Body> {
        let frames = self.chain.frames(&vec![0.0; self.chain.dof()]);
        let last = frames.len() - 1;
        let segs = self.chain.link_segments(&frames);
        let rows = 2 * self.chain.dof();
        let mut out = Vec::new();
        for (k, (a, b, r)) in segs.iter().enumerate() {
            let (part, f) = if k < rows { (format!("link {}", k / 2 + 1), k / 2 + k % 2) } else { ("tool".to_string(), last) };
            out.push(segment_body(part, f, &frames[f], a, b, r.max(4.0)));
        }
        for (u, (a, b, r)) in self.chain.file.unmodelled.iter().zip(self.chain.unmodelled_segments(&frames)) {
            let f = if u.frame < frames.len() { u.frame } else { last };
            out.push(segment_body(u.name.clone(), f, &frames[f], &a, &b, r.max(4.0)));
        }
        if let Some(g) = self.gripper {
            let flange = frames[last];
            for (name, pose, c) in gripper_parts(g, &(flange * self.chain.tool)) {
                let h = c.half_extents * 2.0;
                out.push(Body {
                    shape: "box",
                    size: [r1(h.x), r1(h.y), r1(h.z)],
                    part: name.to_string(),
                    frame: last,
                    local: pose7(&(flange.inverse() * pose)),
                });
            }
        }
        out
    }

    fn links(&self) -> usize {
        self.chain.dof() + 1
    }

    fn frames_into(&self, q_deg: &[f64], out: &mut Vec<f32>) -> Vector3<f64> {
        let q: Vec<f64> = q_deg.iter().map(|v| v.to_radians()).collect();
        let frames = self.chain.frames(&q);
        for f in &frames {
            out.extend(pose7(f));
        }
        frames.last().map_or(self.chain.base, |f| *f * self.chain.tool).translation.vector
    }

    fn tcp(&self, q_deg: &[f64]) -> Vector3<f64> {
        self.chain.tcp(&q_deg.iter().map(|v| v.to_radians()).collect::<Vec<_>>()).translation.vector
    }
}

/// The planar arm: its links as capsules in the map's plane (z = 0), one frame per link at
/// its joint, x along the link.
pub struct PlanarDrawn<'a>(pub &'a PlanarArm);

/// The last of the planar arm's joint positions, in the map's plane.
fn tip(joints: &[[f64; 2]]) -> Vector3<f64> {
    joints.last().map_or_else(Vector3::zeros, |p| Vector3::new(p[0], p[1], 0.0))
}

/// Drawn thickness of the planar arm's links, pixels (the checker's links are lines).
const PLANAR_LINK_RADIUS: f64 = 5.0;

impl DrawnArm for PlanarDrawn<'_> {
    fn bodies(&self) -> Vec<Body> {
        let along_x = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_2);
        self.0
            .link_lengths
            .iter()
            .enumerate()
            .map(|(i, l)| Body {
                shape: "capsule",
                size: [PLANAR_LINK_RADIUS as f32, r1(*l), 0.0],
                part: format!("link {}", i + 1),
                frame: i,
                local: pose7(&Isometry3::from_parts(Vector3::new(l / 2.0, 0.0, 0.0).into(), along_x)),
            })
            .collect()
    }

    fn links(&self) -> usize {
        self.0.link_lengths.len()
    }

    fn frames_into(&self, q_deg: &[f64], out: &mut Vec<f32>) -> Vector3<f64> {
        let joints = self.0.forward(q_deg);
        for w in joints.windows(2) {
            let angle = (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]);
            out.extend(pose7(&Isometry3::new(Vector3::new(w[0][0], w[0][1], 0.0), Vector3::z() * angle)));
        }
        tip(&joints)
    }

    fn tcp(&self, q_deg: &[f64]) -> Vector3<f64> {
        tip(&self.0.forward(q_deg))
    }
}

/// A joint path resampled for playing: configurations at most `step` degrees apart along it
/// (at most [`MAX_FRAMES`]), with their times at [`DISPLAY_SPEED_DEG_S`].
pub fn resample(path: &[Vec<f64>]) -> (Vec<f32>, Vec<Vec<f64>>) {
    let total: f64 = path.windows(2).map(|w| crate::base::euclidean(&w[0], &w[1])).sum();
    let step = (total / (MAX_FRAMES - 1) as f64).max(1.0);
    let (mut times, mut qs) = (Vec::new(), Vec::new());
    let mut along = 0.0;
    for w in path.windows(2) {
        let len = crate::base::euclidean(&w[0], &w[1]);
        let n = (len / step).ceil().max(1.0) as usize;
        for k in 0..n {
            let s = k as f64 / n as f64;
            qs.push(w[0].iter().zip(&w[1]).map(|(a, b)| a + (b - a) * s).collect());
            times.push((along + len * s) / DISPLAY_SPEED_DEG_S);
        }
        along += len;
    }
    if let Some(last) = path.last() {
        qs.push(last.clone());
        times.push(along / DISPLAY_SPEED_DEG_S);
    }
    (times.into_iter().map(|t| t as f32).collect(), qs)
}

/// One arm posed along configurations `qs`.
pub fn track(arm: &dyn DrawnArm, name: &str, ghost: bool, qs: &[Vec<f64>]) -> ArmTrack {
    let mut poses = Vec::new();
    let mut tcp = Vec::new();
    for q in qs {
        let at = arm.frames_into(q, &mut poses);
        push_point(&mut tcp, &at);
    }
    ArmTrack { name: name.to_string(), ghost, poses, tcp }
}

/// A motion along one joint path at the drawing clock.
pub fn path_motion(arm: &dyn DrawnArm, name: &str, path: &[Vec<f64>]) -> Motion {
    let (times, qs) = resample(path);
    Motion { name: name.to_string(), times, arms: vec![track(arm, "planned", false, &qs)] }
}

/// The TCP trace of a joint path (interpolated at ≤ 2° steps).
pub fn tcp_trace(arm: &dyn DrawnArm, name: &str, color: &'static str, path: &[Vec<f64>]) -> Polyline {
    let (_, qs) = resample(path);
    let mut points = Vec::new();
    for q in &qs {
        push_point(&mut points, &arm.tcp(q));
    }
    Polyline { name: name.to_string(), color, points }
}

/// Colours of the trees by role.
fn tree_color(role: &str) -> &'static str {
    match role {
        "start" => "#2a7ab0",
        "goal" => "#d9822b",
        _ => "#7a5bb0",
    }
}

/// A planner's trees as TCP edges, and the goal tree's roots as markers (with the TCP's
/// approach axis, z, for a serial arm).
pub fn trees(arm: &dyn DrawnArm, snaps: &[TreeSnapshot], approach: &dyn Fn(&[f64]) -> Option<Vector3<f64>>) -> (Vec<TreeLines>, Option<Markers>) {
    let mut lines = Vec::new();
    let mut roots = Markers { name: "goal roots".into(), color: "#d62728", size: 12.0, points: Vec::new(), dirs: Vec::new() };
    for s in snaps {
        let n = s.len();
        let tcps: Vec<Vector3<f64>> = (0..n).map(|i| arm.tcp(s.config(i))).collect();
        let edges: Vec<usize> = (0..n).filter(|&i| s.parents[i] != NO_PARENT).collect();
        let every = edges.len().div_ceil(MAX_TREE_EDGES).max(1);
        let mut segments = Vec::new();
        let mut drawn = 0;
        for &i in edges.iter().step_by(every) {
            push_point(&mut segments, &tcps[s.parents[i] as usize]);
            push_point(&mut segments, &tcps[i]);
            drawn += 1;
        }
        if s.role == "goal" {
            for i in (0..n).filter(|&i| s.parents[i] == NO_PARENT) {
                push_point(&mut roots.points, &tcps[i]);
                if let Some(d) = approach(s.config(i)) {
                    roots.dirs.extend([r4(d.x), r4(d.y), r4(d.z)]);
                }
            }
        }
        let name = format!("{} tree ({} nodes{})", s.role, n, if every > 1 { format!(", every {every}th edge drawn") } else { String::new() });
        lines.push(TreeLines { name, color: tree_color(&s.role), nodes: n, drawn, segments });
    }
    (lines, (!roots.points.is_empty()).then_some(roots))
}

/// At most [`MAX_CLOUD_POINTS`] of `points`: one per voxel, the voxel grown until they fit.
pub fn subsample(points: &[[f64; 3]]) -> Vec<f32> {
    let mut cell = 1.0;
    loop {
        let mut seen = std::collections::HashSet::new();
        let kept: Vec<&[f64; 3]> = points.iter().filter(|p| seen.insert(p.map(|v| (v / cell).floor() as i64))).collect();
        if kept.len() <= MAX_CLOUD_POINTS {
            let mut out = Vec::with_capacity(3 * kept.len());
            for p in kept {
                push_point(&mut out, &Vector3::from(*p));
            }
            return out;
        }
        cell *= 1.25;
    }
}

/// The scene file's boxes, cylinders and spheres (generated trees are drawn by their cloud).
pub fn solids(shapes: &[crate::world::scene::Shape]) -> Vec<Solid> {
    use crate::world::scene::Shape;
    let to_y = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    shapes
        .iter()
        .filter_map(|s| match s {
            Shape::Box { center, size, yaw_deg } => Some(Solid {
                shape: "box",
                pose: pose7(&Isometry3::from_parts(Vector3::from(*center).into(), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians()))),
                size: size.map(r1),
            }),
            Shape::Cylinder { base, radius, height } => Some(Solid {
                shape: "cylinder",
                pose: pose7(&Isometry3::from_parts(Vector3::new(base[0], base[1], base[2] + height / 2.0).into(), to_y)),
                size: [r1(*radius), r1(*height), 0.0],
            }),
            Shape::Sphere { center, radius } => {
                Some(Solid { shape: "sphere", pose: pose7(&Isometry3::translation(center[0], center[1], center[2])), size: [r1(*radius), 0.0, 0.0] })
            }
            Shape::Tree { .. } => None,
        })
        .collect()
}

/// The bounds of everything drawn: the scene's and the arm's reach.
pub fn bounds_of(lists: &[&[f32]]) -> [f32; 6] {
    let mut b = [f32::INFINITY, f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY];
    for l in lists {
        for p in l.chunks_exact(3) {
            for k in 0..3 {
                b[k] = b[k].min(p[k]);
                b[k + 3] = b[k + 3].max(p[k]);
            }
        }
    }
    if !b[0].is_finite() {
        return [-1.0, -1.0, -1.0, 1.0, 1.0, 1.0];
    }
    b
}

/// A box `obb` of the object frame (a grasp region's) moved into the world by `object_pose`.
pub fn obb_box(name: &str, color: &'static str, object_pose: &Isometry3<f64>, obb: &Obb) -> BoxView {
    let m = nalgebra::Matrix3::from_columns(&obb.axes.map(Vector3::from));
    let local = Isometry3::from_parts(Vector3::from(obb.center).into(), UnitQuaternion::from_matrix(&m));
    BoxView { name: name.to_string(), color, pose: pose7(&(object_pose * local)), size: obb.half_extents.map(|h| r1(2.0 * h)) }
}

/// The headline facts of a row.
pub fn facts(core: &CoreRow) -> Vec<[String; 2]> {
    let mut f = vec![
        ["status".to_string(), core.status.clone()],
        ["planning time".into(), format!("{:.3} s (this run)", core.planning_time_s)],
        ["iterations".into(), core.iterations.to_string()],
        ["nodes (start + goal tree)".into(), format!("{} ({} + {})", core.nodes, core.nodes_start_tree, core.nodes_goal_tree)],
        ["CD calls (planning)".into(), core.cd_calls_planning.to_string()],
    ];
    if let Some(l) = core.smoothed.length_deg {
        f.push([format!("path length ({})", core.smoother), format!("{l:.1}°")]);
    }
    f
}

/// The joint paths of a trial's outputs by name (`raw`, each smoother's), in first-seen order.
pub fn paths_by_name(rows: &[PathRow]) -> Vec<(String, Vec<Vec<f64>>)> {
    let mut out: Vec<(String, Vec<Vec<f64>>)> = Vec::new();
    for r in rows {
        match out.iter_mut().find(|(n, _)| n == &r.path) {
            Some((_, v)) => v.push(r.q_deg.clone()),
            None => out.push((r.path.clone(), vec![r.q_deg.clone()])),
        }
    }
    out
}

/// What the re-run of a trial changed against its stored row: the columns that do not
/// depend on the clock.
pub fn rerun_differences(stored: &CoreRow, rerun: &CoreRow) -> Vec<String> {
    let mut out = Vec::new();
    let mut cmp = |name: &str, a: String, b: String| {
        if a != b {
            out.push(format!("{name}: stored {a}, re-run {b}"));
        }
    };
    cmp("status", stored.status.clone(), rerun.status.clone());
    cmp("iterations", stored.iterations.to_string(), rerun.iterations.to_string());
    cmp("nodes", stored.nodes.to_string(), rerun.nodes.to_string());
    cmp("cd_calls_planning", stored.cd_calls_planning.to_string(), rerun.cd_calls_planning.to_string());
    cmp("vertices_smoothed", format!("{:?}", stored.smoothed.vertices), format!("{:?}", rerun.smoothed.vertices));
    out
}

/// Colours of the smoothed paths' traces, in smoother order.
const PATH_COLORS: [&str; 4] = ["#2ca02c", "#1f77b4", "#9467bd", "#8c564b"];

/// The parts every kind shares: the trial's identity and facts, the arm's bodies, a motion
/// per smoothed path (the raw path's when nothing smoothed it), their TCP traces, the trees,
/// and the start's TCP. A goal configuration `goal` (the planar studies) is marked as the
/// goal; without one the goal tree's roots are, with `approach` giving each root's approach
/// axis. The caller adds the scene and what is its own.
pub fn planned_view(
    core: &CoreRow,
    arm: &dyn DrawnArm,
    paths: &[PathRow],
    snaps: &[TreeSnapshot],
    goal: Option<&[f64]>,
    approach: &dyn Fn(&[f64]) -> Option<Vector3<f64>>,
) -> TrialView {
    let named = paths_by_name(paths);
    let mut motions = Vec::new();
    let mut traces = Vec::new();
    for (k, (name, q)) in named.iter().filter(|(n, _)| n != "raw").enumerate() {
        let m = path_motion(arm, &format!("smoothed ({name})"), q);
        // The played frames are the trace's points.
        traces.push(Polyline { name: format!("TCP, smoothed ({name})"), color: PATH_COLORS[k % PATH_COLORS.len()], points: m.arms[0].tcp.clone() });
        motions.push(m);
    }
    // The raw path is drawn as its trace; it plays only when nothing smoothed it.
    if let Some((_, q)) = named.iter().find(|(n, _)| n == "raw") {
        if motions.is_empty() {
            motions.push(path_motion(arm, "raw", q));
        }
        traces.push(tcp_trace(arm, "TCP, raw path", "#7f7f7f", q));
    }
    let (trees, roots) = trees(arm, snaps, approach);
    let mut markers: Vec<Markers> = if goal.is_none() { roots.into_iter().collect() } else { Vec::new() };
    let mut at = |name: &str, color: &'static str, q: &[f64]| {
        let mut points = Vec::new();
        push_point(&mut points, &arm.tcp(q));
        markers.push(Markers { name: name.into(), color, size: 14.0, points, dirs: Vec::new() });
    };
    // The start tree's root, or a path's first vertex when no tree was recorded.
    let start = snaps.first().filter(|s| !s.is_empty()).map(|s| s.config(0)).or_else(|| named.first().and_then(|(_, q)| q.first()).map(Vec::as_slice));
    if let Some(start) = start {
        at("start", "#111111", start);
    }
    if let Some(g) = goal {
        at("goal", "#d62728", g);
    }
    TrialView {
        study: core.study.clone(),
        key: core.trial_key.clone(),
        label: String::new(),
        title: format!("{} · trial {} · {} · {} · rep {}", core.study, core.trial, core.algorithm, core.environment, core.repetition),
        facts: facts(core),
        planar: false,
        unit: "mm".into(),
        scene: SceneView::default(),
        bounds: [0.0; 6],
        links: arm.links(),
        bodies: arm.bodies(),
        motions,
        traces,
        trees,
        markers,
        boxes: Vec::new(),
        rerun_differs: Vec::new(),
        first_motion: 0,
    }
}

impl TrialView {
    /// Frames the camera on the scene, the traces and the trees.
    pub fn frame_bounds(&mut self) {
        let mut lists: Vec<&[f32]> = vec![&self.scene.points, &self.scene.target_points];
        lists.extend(self.traces.iter().map(|t| t.points.as_slice()));
        lists.extend(self.motions.iter().flat_map(|m| m.arms.iter().map(|a| a.tcp.as_slice())));
        let mut b = bounds_of(&lists);
        if let Some(m) = &self.scene.map {
            b = [0.0, 0.0, 0.0, m.width as f32, m.height as f32, 0.0];
        }
        self.bounds = b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_pose_turns_y_onto_the_segment() {
        let (a, b) = (Vector3::new(1.0, 2.0, 3.0), Vector3::new(1.0, 2.0, -7.0));
        let p = segment_pose(&a, &b);
        assert!((p.translation.vector - Vector3::new(1.0, 2.0, -2.0)).norm() < 1e-12);
        let y = p.rotation * Vector3::y();
        assert!((y - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12, "{y}");
        // Opposite to y: a half turn, not a failure.
        let p = segment_pose(&Vector3::zeros(), &Vector3::new(0.0, -2.0, 0.0));
        assert!((p.rotation * Vector3::y() - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn resampling_keeps_the_ends_and_bounds_the_frames() {
        let path = vec![vec![0.0, 0.0], vec![30.0, 40.0], vec![30.0, 40.0 + 1000.0]];
        let (t, q) = resample(&path);
        assert_eq!(q.first(), Some(&path[0]));
        assert_eq!(q.last(), Some(&path[2]));
        assert!(q.len() <= MAX_FRAMES + 2, "{}", q.len());
        assert_eq!(t.len(), q.len());
        assert!((t[t.len() - 1] as f64 - 1050.0 / DISPLAY_SPEED_DEG_S).abs() < 1e-3);
        assert!(t.windows(2).all(|w| w[0] <= w[1]));
        // A short path is played at 1° steps.
        let (_, q) = resample(&[vec![0.0], vec![10.0]]);
        assert_eq!(q.len(), 11);
    }

    /// Where a body's capsule ends lie when its link frame has the world pose `f`.
    fn ends(f: &[f32], b: &Body) -> (Vector3<f64>, Vector3<f64>) {
        let iso = |p: &[f32]| {
            let q = nalgebra::Quaternion::new(p[6] as f64, p[3] as f64, p[4] as f64, p[5] as f64);
            Isometry3::from_parts(Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64).into(), UnitQuaternion::from_quaternion(q))
        };
        let w = iso(&f[7 * b.frame..7 * b.frame + 7]) * iso(&b.local);
        let h = b.size[1] as f64 / 2.0;
        ((w * Point3::new(0.0, -h, 0.0)).coords, (w * Point3::new(0.0, h, 0.0)).coords)
    }

    #[test]
    fn link_frames_pose_every_part_where_the_kinematics_puts_it() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/robots");
        for robot in ["up6", "panda", "orchard-arm"] {
            let chain = SerialChain::load(&root.join(format!("{robot}.toml"))).unwrap();
            let arm = SerialArm { chain: &chain, gripper: None };
            let bodies = arm.bodies();
            for q in [vec![17.0, -33.0, 41.0, 75.0, -120.0, 9.0, 60.0], vec![-90.0, 20.0, -10.0, 5.0, 30.0, -45.0, 0.0]] {
                let q = &q[..chain.dof()];
                let mut f = Vec::new();
                arm.frames_into(q, &mut f);
                assert_eq!(f.len(), 7 * arm.links());
                let rad: Vec<f64> = q.iter().map(|v| v.to_radians()).collect();
                let world = chain.link_segments(&chain.frames(&rad));
                for (b, (a, c, _)) in bodies.iter().zip(&world) {
                    let (ea, ec) = ends(&f, b);
                    // Rounding to 0.1 and 1e-4 moves an end by well under a millimetre.
                    assert!((ea - a).norm() < 0.5 && (ec - c).norm() < 0.5, "{robot} {}: {ea} {ec} vs {a} {c}", b.part);
                }
            }
        }
        let planar = PlanarArm { base: [500.0, 500.0], link_lengths: vec![200.0, 150.0, 100.0], joint_ranges_deg: vec![[-180.0, 180.0]; 3] };
        let arm = PlanarDrawn(&planar);
        let q = [30.0, -70.0, 110.0];
        let mut f = Vec::new();
        arm.frames_into(&q, &mut f);
        let joints = planar.forward(&q);
        for (b, w) in arm.bodies().iter().zip(joints.windows(2)) {
            let (ea, ec) = ends(&f, b);
            assert!((ea - Vector3::new(w[0][0], w[0][1], 0.0)).norm() < 0.3 && (ec - Vector3::new(w[1][0], w[1][1], 0.0)).norm() < 0.3, "{ea} {ec} {w:?}");
        }
    }

    #[test]
    fn subsampling_caps_the_cloud() {
        let pts: Vec<[f64; 3]> = (0..40_000).map(|i| [(i % 200) as f64, (i / 200) as f64, 0.0]).collect();
        let s = subsample(&pts);
        assert!(s.len() / 3 <= MAX_CLOUD_POINTS && s.len() / 3 > MAX_CLOUD_POINTS / 4, "{}", s.len() / 3);
        let few = subsample(&pts[..100]);
        assert_eq!(few.len(), 300);
    }
}
