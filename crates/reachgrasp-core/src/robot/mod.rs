//! Serial manipulators from Denavit–Hartenberg parameters (standard convention,
//! A_i = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i), or the modified (Craig) one,
//! A_i = Rx(α_{i−1})·Tx(a_{i−1})·Rz(θ_i)·Tz(d_i), θ_i = q_i + offset_i): forward kinematics to every
//! joint frame and the TCP (tool offset T_e^w, thesis eq. 4), joint limits and speeds, and
//! the collision skeleton (points along every link). Robots are data files under
//! `experiments/robots/`; closed-form inverse kinematics lives in [`ik`], robots read from
//! URDF (joint origins and axes, collision primitives) in [`urdf`].

pub mod ik;
pub mod urdf;

use std::path::Path;

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::base::parse_toml;
use crate::base::{InputError, Layout};
use crate::world::scene::SceneFile;

/// One DH row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhRow {
    /// Link length a_i (scene units).
    pub a: f64,
    /// Link twist α_i, radians.
    pub alpha: f64,
    /// Link offset d_i (scene units).
    pub d: f64,
    /// Joint-angle offset, radians: θ_i = q_i + offset_i.
    #[serde(default)]
    pub offset: f64,
}

/// A robot file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Name used on the command line.
    pub name: String,
    /// Where the numbers come from.
    #[serde(default)]
    pub source: String,
    /// Length unit of a, d, the tool and the skeleton (`mm`, `scene`).
    pub unit: String,
    /// How the rows read: `standard` (default) or `modified` (Craig: row i holds a_{i−1},
    /// α_{i−1}, d_i, as Franka publishes the Panda's).
    #[serde(default)]
    pub convention: DhConvention,
    /// DH rows, base to flange.
    pub dh: Vec<DhRow>,
    /// Joint limits [lo, hi], degrees.
    pub limits_deg: Vec<[f64; 2]>,
    /// Maximum joint speeds, degrees per second.
    pub max_speed_deg_s: Vec<f64>,
    /// Tool offset T_e^w from the flange: translation (units) and roll-pitch-yaw (degrees).
    #[serde(default)]
    pub tool_xyz: [f64; 3],
    /// Tool rotation, extrinsic roll-pitch-yaw about x, y, z, degrees.
    #[serde(default)]
    pub tool_rpy_deg: [f64; 3],
    /// Collision radius of each link, units.
    pub link_radius: Vec<f64>,
    /// Base pose in the world: translation.
    #[serde(default)]
    pub base_xyz: [f64; 3],
    /// The controller's parameters (the hardware stage's simulated controller).
    #[serde(default)]
    pub controller: ControllerParams,
    /// Parts of the real arm its planning model lacks (cable loops, wires): checked only by
    /// the simulated controller, never by a planner (thesis ch. 5, Fig. 33).
    #[serde(default)]
    pub unmodelled: Vec<Attachment>,
    /// Whether IK also returns each solution's ±2π copies that lie inside a joint range wider
    /// than 2π (the UP6's T axis: up to 16 solutions a pose), so a goal-region planner roots
    /// its goal tree at each (default true; false keeps one angle per joint, an ablation of
    /// the goal roots).
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub ik_turn_copies: bool,
}

fn yes() -> bool {
    true
}

fn is_yes(b: &bool) -> bool {
    *b
}

/// The Denavit–Hartenberg convention of a robot file's rows.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DhConvention {
    /// A_i = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i): the row's constant part after its joint.
    #[default]
    Standard,
    /// A_i = Rx(α_{i−1})·Tx(a_{i−1})·Rz(θ_i)·Tz(d_i): the row's constant part before its joint.
    Modified,
}

/// `[controller]` of a robot file: what the arm's controller does between the trajectory
/// points a client sends (docs/PROTOCOL.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerParams {
    /// Encoder pulses per degree of each axis.
    pub pulses_per_degree: Vec<f64>,
    /// Interpolation period: one queue increment per period, seconds.
    pub interpolation_period_s: f64,
    /// State-server period (JOINT_FEEDBACK, then ROBOT_STATUS), seconds.
    pub feedback_period_s: f64,
    /// Increment queue length.
    pub queue_size: usize,
    /// A trajectory's point 0 must lie this close to the commanded position, pulses.
    pub start_tolerance_pulses: f64,
    /// Servo model: each joint follows its commanded position as a first-order lag with this
    /// time constant (1 / position-loop gain), seconds.
    pub servo_time_constant_s: f64,
    /// The arm is at rest when every axis is within this many pulses of its command.
    pub settle_pulses: f64,
}

impl Default for ControllerParams {
    fn default() -> Self {
        // MA1440 pulses (docs/PROTOCOL.md); DX100's 4 ms interpolation; a 40 1/s position
        // loop (docs/RECONSTRUCTION.md).
        Self {
            pulses_per_degree: vec![1435.350459, 1300.317471, 1422.222174, 969.9555508, 980.2392898, 454.754161],
            interpolation_period_s: 0.004,
            feedback_period_s: 0.025,
            queue_size: 200,
            start_tolerance_pulses: 30.0,
            servo_time_constant_s: 0.025,
            settle_pulses: 2.0,
        }
    }
}

/// A capsule fixed to one of the arm's frames that the planning model does not have.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Attachment {
    /// Name (alarms name it).
    pub name: String,
    /// The frame it is fixed in: 0 the base, i the frame after joint i (the flange is the
    /// last).
    pub frame: usize,
    /// Capsule axis start, in that frame (units).
    pub from: [f64; 3],
    /// Capsule axis end.
    pub to: [f64; 3],
    /// Capsule radius.
    pub radius: f64,
}

/// A serial chain ready for kinematics.
#[derive(Debug, Clone)]
pub struct SerialChain {
    /// The file it came from.
    pub file: RobotFile,
    /// Base pose in the world.
    pub base: Isometry3<f64>,
    /// Flange → TCP.
    pub tool: Isometry3<f64>,
    /// Solid parts carried at the flange that the collision skeleton includes, as (start,
    /// end, radius) segments in the flange frame (empty: the model ends at the flange).
    pub tool_body: Vec<(Vector3<f64>, Vector3<f64>, f64)>,
}

/// Builds a pose from a translation and extrinsic roll-pitch-yaw angles (radians).
pub fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]))
}

/// The DH transform of one row at DH angle θ: [`dh_joint`] · [`dh_constant`].
pub fn dh_transform(r: &DhRow, theta: f64) -> Isometry3<f64> {
    dh_joint(r, theta) * dh_constant(r)
}

/// The part of a row's DH transform that moves with its joint: Tz(d)·Rz(θ).
#[inline]
pub fn dh_joint(r: &DhRow, theta: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(0.0, 0.0, r.d), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta))
}

/// The constant part of a row's DH transform: Tx(a)·Rx(α) (hot loops cache it per row).
pub fn dh_constant(r: &DhRow) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(r.a, 0.0, 0.0), UnitQuaternion::from_axis_angle(&Vector3::x_axis(), r.alpha))
}

/// How many steps a segment of `length` is sampled in at spacing ≤ `spacing` (at least one):
/// ⌈length / spacing⌉, without a libm call (it sits in the collision checker's hot loop).
#[inline]
pub fn segment_steps(length: f64, spacing: f64) -> usize {
    let x = length / spacing;
    let t = x as usize;
    (t + usize::from((t as f64) < x)).max(1)
}

/// Sample point `k` of `n` steps from `a` to `b`.
#[inline]
pub fn segment_point(a: &Vector3<f64>, b: &Vector3<f64>, k: usize, n: usize) -> Vector3<f64> {
    a + (b - a) * (k as f64 / n as f64)
}

/// Points along each (start, end, radius) segment at spacing ≤ `spacing`, both ends included.
pub fn sample_segments(segs: &[(Vector3<f64>, Vector3<f64>, f64)], spacing: f64) -> Vec<(Vector3<f64>, f64)> {
    let mut pts = Vec::with_capacity(64);
    for (a, b, r) in segs {
        let n = segment_steps((b - a).norm(), spacing);
        pts.extend((0..=n).map(|k| (segment_point(a, b, k, n), *r)));
    }
    pts
}

impl SerialChain {
    /// Loads and validates a robot file.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::new(path, "file", format!("cannot read robot file: {e}")))?;
        let file: RobotFile = parse_toml(path, &text)?;
        let n = file.dh.len();
        for (field, len) in [("limits_deg", file.limits_deg.len()), ("max_speed_deg_s", file.max_speed_deg_s.len()), ("link_radius", file.link_radius.len())] {
            if len != n {
                return Err(InputError::new(path, field, format!("has {len} entries for {n} joints")));
            }
        }
        if let Some(i) = file.limits_deg.iter().position(|l| !(l[0].is_finite() && l[1].is_finite() && l[0] < l[1])) {
            return Err(InputError::new(path, format!("limits_deg[{i}]"), "must be [lo, hi] with lo < hi"));
        }
        if let Some(i) = file.max_speed_deg_s.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(InputError::new(path, format!("max_speed_deg_s[{i}]"), "must be a positive number of degrees per second"));
        }
        if let Some(i) = file.link_radius.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(InputError::new(path, format!("link_radius[{i}]"), "must not be negative"));
        }
        let c = &file.controller;
        if c.pulses_per_degree.len() != n || c.pulses_per_degree.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(InputError::new(path, "controller.pulses_per_degree", format!("needs {n} positive numbers")));
        }
        for (field, v) in [
            ("controller.interpolation_period_s", c.interpolation_period_s),
            ("controller.feedback_period_s", c.feedback_period_s),
            ("controller.servo_time_constant_s", c.servo_time_constant_s),
            ("controller.start_tolerance_pulses", c.start_tolerance_pulses),
            ("controller.settle_pulses", c.settle_pulses),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(InputError::new(path, field, format!("must be a positive number, got {v}")));
            }
        }
        if c.queue_size == 0 {
            return Err(InputError::new(path, "controller.queue_size", "must be at least 1"));
        }
        for (i, a) in file.unmodelled.iter().enumerate() {
            if a.frame > n || !(a.radius.is_finite() && a.radius > 0.0) || a.from.iter().chain(&a.to).any(|v| !v.is_finite()) {
                return Err(InputError::new(path, format!("unmodelled[{i}]"), format!("needs a frame in 0..={n}, finite ends and a positive radius")));
            }
        }
        let rpy = file.tool_rpy_deg.map(f64::to_radians);
        Ok(Self { base: pose(file.base_xyz, [0.0; 3]), tool: pose(file.tool_xyz, rpy), tool_body: Vec::new(), file })
    }

    /// Loads a robot by name from `experiments/robots/<name>.toml`.
    pub fn by_name(layout: &Layout, name: &str) -> Result<Self, InputError> {
        let p = layout.robot(name);
        if !p.exists() {
            let known = Layout::names_in(&layout.experiments().join("robots"));
            return Err(InputError::new(&p, "robot", format!("unknown robot `{name}` (known: {})", known.join(", "))));
        }
        Self::load(&p)
    }

    /// A scene's arm: its robot file with the base moved to the scene's `robot_base`.
    pub fn for_scene(layout: &Layout, scene: &SceneFile, path: &Path) -> Result<Self, InputError> {
        let mut chain = Self::by_name(layout, &scene.robot).map_err(|e| InputError::new(path, "robot", e.message))?;
        chain.base = pose(scene.robot_base, [0.0; 3]);
        if scene.q_init_deg.len() != chain.dof() {
            return Err(InputError::new(path, "q_init_deg", format!("has {} values for a {}-joint arm", scene.q_init_deg.len(), chain.dof())));
        }
        Ok(chain)
    }

    /// The joint limits in degrees, the box planners sample in.
    pub fn joint_bounds(&self) -> crate::base::JointBounds {
        let l = &self.file.limits_deg;
        crate::base::JointBounds { lo: l.iter().map(|r| r[0]).collect(), hi: l.iter().map(|r| r[1]).collect() }
    }

    /// Joints.
    pub fn dof(&self) -> usize {
        self.file.dh.len()
    }

    /// Joint limits in radians.
    pub fn limits(&self) -> Vec<(f64, f64)> {
        self.file.limits_deg.iter().map(|l| (l[0].to_radians(), l[1].to_radians())).collect()
    }

    /// Whether `q` (radians) lies within the limits (with a 1e-9 rad tolerance).
    pub fn within_limits(&self, q: &[f64]) -> bool {
        self.limits().iter().zip(q).all(|((lo, hi), v)| *v >= lo - 1e-9 && *v <= hi + 1e-9)
    }

    /// World poses of the base frame and every joint frame 1..n (n + 1 poses); `q` in radians.
    pub fn frames(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        let mut out = Vec::with_capacity(self.dof() + 1);
        self.frames_into(q, &mut out);
        out
    }

    /// [`Self::frames`] into `out` (cleared first; no allocation once it has the capacity).
    pub fn frames_into(&self, q: &[f64], out: &mut Vec<Isometry3<f64>>) {
        out.clear();
        let mut t = self.base;
        out.push(t);
        for (r, qi) in self.file.dh.iter().zip(q) {
            t *= match self.file.convention {
                DhConvention::Standard => dh_transform(r, qi + r.offset),
                DhConvention::Modified => dh_constant(r) * dh_joint(r, qi + r.offset),
            };
            out.push(t);
        }
    }

    /// Every row's [`dh_constant`], for [`Self::frames_with`].
    pub fn dh_constants(&self) -> Vec<Isometry3<f64>> {
        self.file.dh.iter().map(dh_constant).collect()
    }

    /// [`Self::frames_into`] with the rows' constant factors computed once beforehand
    /// (`constants` from [`Self::dh_constants`]): the same frames, bit for bit.
    #[inline]
    pub fn frames_with(&self, constants: &[Isometry3<f64>], q: &[f64], out: &mut Vec<Isometry3<f64>>) {
        out.clear();
        let mut t = self.base;
        out.push(t);
        let modified = self.file.convention == DhConvention::Modified;
        for ((r, qi), c) in self.file.dh.iter().zip(q).zip(constants) {
            t *= if modified { c * dh_joint(r, qi + r.offset) } else { dh_joint(r, qi + r.offset) * c };
            out.push(t);
        }
    }

    /// World pose of the flange.
    pub fn flange(&self, q: &[f64]) -> Isometry3<f64> {
        *self.frames(q).last().expect("at least the base frame")
    }

    /// World pose of the TCP: flange · T_e^w.
    pub fn tcp(&self, q: &[f64]) -> Isometry3<f64> {
        self.flange(q) * self.tool
    }

    /// Collision skeleton: points along every link (both the d and the a segment of each DH
    /// row) at spacing ≤ `spacing`, each with its link's radius.
    pub fn skeleton(&self, q: &[f64], spacing: f64) -> Vec<(Vector3<f64>, f64)> {
        sample_segments(&self.link_segments(&self.frames(q)), spacing)
    }

    /// The two segments of every DH row (standard: along z_{i-1} by d_i, then along x_i by
    /// a_i; modified: along x_{i-1} by a_{i-1}, then along z_i by d_i) with the link's radius,
    /// from frames computed by [`Self::frames`]; zero-length ones included; then the
    /// [`Self::tool_body`] segments.
    pub fn link_segments(&self, frames: &[Isometry3<f64>]) -> Vec<(Vector3<f64>, Vector3<f64>, f64)> {
        let mut out = Vec::with_capacity(2 * self.dof());
        self.link_segments_into(frames, &mut out);
        out
    }

    /// [`Self::link_segments`] into `out` (cleared first; no allocation once it has the
    /// capacity).
    pub fn link_segments_into(&self, frames: &[Isometry3<f64>], out: &mut Vec<(Vector3<f64>, Vector3<f64>, f64)>) {
        out.clear();
        for (i, r) in self.file.dh.iter().enumerate() {
            let (a, c) = (frames[i].translation.vector, frames[i + 1].translation.vector);
            // The end of the first part, which does not depend on θ_i: the d part along
            // z_{i-1} (standard), or the a part along x_{i-1} (modified).
            let first = match self.file.convention {
                DhConvention::Standard => nalgebra::Point3::new(0.0, 0.0, r.d),
                DhConvention::Modified => nalgebra::Point3::new(r.a, 0.0, 0.0),
            };
            let b = (frames[i] * first).coords;
            out.push((a, b, self.file.link_radius[i]));
            out.push((b, c, self.file.link_radius[i]));
        }
        if let Some(f) = frames.last() {
            out.extend(self.tool_body.iter().map(|(a, b, r)| ((f * nalgebra::Point3::from(*a)).coords, (f * nalgebra::Point3::from(*b)).coords, *r)));
        }
    }

    /// The `[[unmodelled]]` parts as (start, end, radius) segments in the world, from frames
    /// computed by [`Self::frames`] (the part's frame is validated on load).
    pub fn unmodelled_segments(&self, frames: &[Isometry3<f64>]) -> Vec<(Vector3<f64>, Vector3<f64>, f64)> {
        let last = frames.last().copied().unwrap_or(self.base);
        self.file
            .unmodelled
            .iter()
            .map(|a| {
                let f = frames.get(a.frame).copied().unwrap_or(last);
                ((f * nalgebra::Point3::from(a.from)).coords, (f * nalgebra::Point3::from(a.to)).coords, a.radius)
            })
            .collect()
    }

    /// The arm as a polyline for drawing: every joint frame's origin along the DH segments,
    /// then the flange and the TCP; `q_deg` in degrees.
    pub fn polyline(&self, q_deg: &[f64]) -> Vec<Vector3<f64>> {
        let q: Vec<f64> = q_deg.iter().map(|v| v.to_radians()).collect();
        let frames = self.frames(&q);
        let mut out: Vec<Vector3<f64>> = self.link_segments(&frames).iter().map(|s| s.0).collect();
        if let Some(flange) = frames.last() {
            out.push(flange.translation.vector);
            out.push((flange * self.tool).translation.vector);
        }
        out
    }

    /// TCP positions along a joint path (degrees), each segment interpolated at steps of at
    /// most `step_deg` (for drawing where the gripper travels).
    pub fn tcp_trace(&self, path: &[Vec<f64>], step_deg: f64) -> Vec<Vector3<f64>> {
        let tcp = |q: &[f64]| self.tcp(&q.iter().map(|v| v.to_radians()).collect::<Vec<_>>()).translation.vector;
        let mut out = Vec::new();
        for w in path.windows(2) {
            let n = (crate::base::euclidean(&w[0], &w[1]) / step_deg).ceil().max(1.0) as usize;
            for k in 0..n {
                let s = k as f64 / n as f64;
                out.push(tcp(&w[0].iter().zip(&w[1]).map(|(a, b)| a + (b - a) * s).collect::<Vec<_>>()));
            }
        }
        out.extend(path.last().map(|l| tcp(l)));
        out
    }

    /// The rotation part of a pose as a matrix, row by row (for printing).
    pub fn rotation_rows(p: &Isometry3<f64>) -> [[f64; 3]; 3] {
        let m: Rotation3<f64> = p.rotation.to_rotation_matrix();
        let m = m.matrix();
        [[m[(0, 0)], m[(0, 1)], m[(0, 2)]], [m[(1, 0)], m[(1, 1)], m[(1, 2)]], [m[(2, 0)], m[(2, 1)], m[(2, 2)]]]
    }
}
