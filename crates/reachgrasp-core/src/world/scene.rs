//! 3D scenes as data (`experiments/scenes/*.toml`): boxes, cylinders, spheres and
//! procedurally generated trees, turned into surface point clouds at a resolution
//! (thesis §3.3.1: "every physical object contributes a set of points"), with the target
//! object's cloud kept apart from the obstacles'.

use std::path::Path;

use nalgebra::{Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::base::parse_toml;
use crate::base::{segment_distance, InputError};

/// One primitive or generated object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Shape {
    /// An axis-aligned box (optionally turned about z by `yaw_deg`).
    Box {
        /// Centre.
        center: [f64; 3],
        /// Edge lengths.
        size: [f64; 3],
        /// Rotation about z, degrees.
        #[serde(default)]
        yaw_deg: f64,
    },
    /// A cylinder from `base` along +z.
    Cylinder {
        /// Centre of the bottom disc.
        base: [f64; 3],
        /// Radius.
        radius: f64,
        /// Height.
        height: f64,
    },
    /// A sphere.
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// A procedural tree: trunk, branches and foliage clusters inside a bounding box.
    Tree {
        /// Trunk foot.
        base: [f64; 3],
        /// Bounding box (x, y, z).
        size: [f64; 3],
        /// Generator seed.
        seed: u64,
        /// Foliage clusters.
        #[serde(default = "default_clusters")]
        clusters: usize,
    },
}

fn default_clusters() -> usize {
    14
}

/// How hard a target is to reach (thesis Appendix II's apple locations); home targets have
/// no level (`object`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TargetLevel {
    /// Reachable in the open.
    Simple,
    /// Partly hidden.
    Moderate,
    /// Deep in the foliage.
    Difficult,
    /// No reachability level (the home objects).
    #[default]
    Object,
}

impl TargetLevel {
    /// The name in files and rows.
    pub fn name(self) -> &'static str {
        match self {
            Self::Simple => "simple",
            Self::Moderate => "moderate",
            Self::Difficult => "difficult",
            Self::Object => "object",
        }
    }

    /// 1–3, or 0 without a level.
    pub fn number(self) -> i64 {
        match self {
            Self::Simple => 1,
            Self::Moderate => 2,
            Self::Difficult => 3,
            Self::Object => 0,
        }
    }
}

/// A named target object (the apple, the mug, the pan) with its reachability level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// Name (e.g. `location-1`, `mug`).
    pub name: String,
    /// Reachability level (`simple`, `moderate`, `difficult`; `object`, the default, for a
    /// target without one).
    #[serde(default)]
    pub level: TargetLevel,
    /// Its shapes; the first is the body whose centre is the grasp reference. Optional when
    /// `object` names a model, whose surface then gives the target's cloud.
    #[serde(default)]
    pub shapes: Vec<Shape>,
    /// The grasp model (`experiments/objects/<object>.toml`) the reach-to-grasp planners use.
    #[serde(default)]
    pub object: Option<String>,
    /// Where the object frame's origin sits in the scene; default the first shape's centre.
    #[serde(default)]
    pub position: Option<[f64; 3]>,
    /// The object frame's rotation about the scene's z axis, degrees.
    #[serde(default)]
    pub yaw_deg: f64,
    /// Radius of obstacle points cleared around its centre (the pocket an apple hangs in).
    #[serde(default)]
    pub clearance: f64,
    /// A gap in the foliage: obstacle points within `corridor_radius` of the segment from the
    /// target's centre to this point are removed.
    #[serde(default)]
    pub corridor_to: Option<[f64; 3]>,
    /// Radius of that gap.
    #[serde(default)]
    pub corridor_radius: f64,
}

impl Target {
    /// The object frame in the scene: `position` (or the body's centre) turned by `yaw_deg`.
    pub fn object_pose(&self) -> nalgebra::Isometry3<f64> {
        let p = self.position.map(Vector3::from).unwrap_or_else(|| self.center());
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::from(p),
            nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw_deg.to_radians()),
        )
    }

    /// Centre of the target's body (its `position` when it has no shapes).
    pub fn center(&self) -> Vector3<f64> {
        if self.shapes.is_empty() {
            if let Some(p) = self.position {
                return Vector3::from(p);
            }
        }
        match self.shapes.first() {
            Some(Shape::Sphere { center, .. }) | Some(Shape::Box { center, .. }) => Vector3::from(*center),
            Some(Shape::Cylinder { base, height, .. }) => Vector3::from(*base) + Vector3::z() * (height / 2.0),
            Some(Shape::Tree { base, .. }) => Vector3::from(*base),
            None => Vector3::zeros(),
        }
    }
}

/// A scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Scene name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Length unit.
    pub unit: String,
    /// Workspace bounds: min corner.
    pub workspace_min: [f64; 3],
    /// Workspace bounds: max corner.
    pub workspace_max: [f64; 3],
    /// Surface sampling spacing (units).
    pub resolution: f64,
    /// Minimum clearance d_min between the arm skeleton and any obstacle point (units).
    pub d_min: f64,
    /// Robot name (`experiments/robots/<robot>.toml`).
    pub robot: String,
    /// Robot base position in the scene.
    pub robot_base: [f64; 3],
    /// The arm's initial configuration, degrees.
    pub q_init_deg: Vec<f64>,
    /// Obstacles.
    #[serde(default)]
    pub obstacles: Vec<Shape>,
    /// Target objects (planned against as obstacles only when asked).
    #[serde(default)]
    pub targets: Vec<Target>,
    /// How collisions are checked against the cloud.
    #[serde(default)]
    pub collision: CollisionSection,
}

/// The collision backend of a scene.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CollisionBackend {
    /// A distance grid in front of the KD-tree (default): the same verdicts, faster.
    #[default]
    Grid,
    /// The KD-tree alone (the reference).
    Kdtree,
}

/// `[collision]` of a scene file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollisionSection {
    /// Backend.
    pub backend: CollisionBackend,
    /// Cell of the distance grid, in scene units (default: d_min, at least a fifth of the
    /// resolution); coarsened if the grid would exceed 16 Mi cells.
    pub grid_cell: Option<f64>,
}

impl SceneFile {
    /// The distance grid's cell size.
    pub fn grid_cell(&self) -> f64 {
        self.collision.grid_cell.unwrap_or(self.d_min.max(self.resolution / 5.0))
    }
}

impl SceneFile {
    /// Reads and validates a scene file.
    pub fn read(path: &Path) -> Result<Self, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::new(path, "file", format!("cannot read scene file: {e}")))?;
        let s: SceneFile = parse_toml(path, &text)?;
        for (i, t) in s.targets.iter().enumerate() {
            if t.shapes.is_empty() && (t.object.is_none() || t.position.is_none()) {
                return Err(InputError::new(path, format!("targets[{i}].shapes"), "a target needs shapes, or an object and its position"));
            }
        }
        if !(s.resolution.is_finite() && s.resolution > 0.0) {
            return Err(InputError::new(path, "resolution", format!("must be a positive number, got {}", s.resolution)));
        }
        if let Some(c) = s.collision.grid_cell.filter(|c| !(c.is_finite() && *c > 0.0)) {
            return Err(InputError::new(path, "collision.grid_cell", format!("must be a positive number, got {c}")));
        }
        if !(s.d_min.is_finite() && s.d_min >= 0.0) {
            return Err(InputError::new(path, "d_min", format!("must be a non-negative number, got {}", s.d_min)));
        }
        if let Some(k) = (0..3).find(|&k| s.workspace_min[k] >= s.workspace_max[k]) {
            return Err(InputError::new(
                path,
                "workspace_max",
                format!("must exceed workspace_min on every axis (axis {k}: {} ≤ {})", s.workspace_max[k], s.workspace_min[k]),
            ));
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        for (list, shapes) in std::iter::once(("obstacles".to_string(), &s.obstacles))
            .chain(s.targets.iter().enumerate().map(|(i, t)| (format!("targets[{i}].shapes"), &t.shapes)))
        {
            for (j, sh) in shapes.iter().enumerate() {
                let ok = match sh {
                    Shape::Box { size, .. } | Shape::Tree { size, .. } => size.iter().all(|v| positive(*v)),
                    Shape::Cylinder { radius, height, .. } => positive(*radius) && positive(*height),
                    Shape::Sphere { radius, .. } => positive(*radius),
                };
                if !ok {
                    return Err(InputError::new(path, format!("{list}[{j}]"), "sizes, radii and heights must be positive"));
                }
            }
        }
        for (i, t) in s.targets.iter().enumerate() {
            if t.clearance < 0.0 || t.corridor_radius < 0.0 {
                return Err(InputError::new(path, format!("targets[{i}]"), "clearance and corridor_radius must not be negative"));
            }
        }
        Ok(s)
    }
}

fn push_grid(out: &mut Vec<[f64; 3]>, origin: Vector3<f64>, u: Vector3<f64>, v: Vector3<f64>, res: f64) {
    let (nu, nv) = ((u.norm() / res).ceil().max(1.0) as usize, (v.norm() / res).ceil().max(1.0) as usize);
    for i in 0..=nu {
        for j in 0..=nv {
            let p = origin + u * (i as f64 / nu as f64) + v * (j as f64 / nv as f64);
            out.push([p.x, p.y, p.z]);
        }
    }
}

/// Surface points of a cylinder from `a` to `b` with radius `r`.
fn cylinder_between(out: &mut Vec<[f64; 3]>, a: Vector3<f64>, b: Vector3<f64>, r: f64, res: f64, caps: bool) {
    let axis = b - a;
    let len = axis.norm();
    if len < 1e-12 {
        return;
    }
    let dir = axis / len;
    let helper = if dir.z.abs() < 0.9 { Vector3::z() } else { Vector3::x() };
    let e1 = dir.cross(&helper).normalize();
    let e2 = dir.cross(&e1);
    let nc = ((std::f64::consts::TAU * r / res).ceil() as usize).max(6);
    let nl = (len / res).ceil().max(1.0) as usize;
    for i in 0..nc {
        let t = std::f64::consts::TAU * i as f64 / nc as f64;
        let off = (e1 * t.cos() + e2 * t.sin()) * r;
        for j in 0..=nl {
            let p = a + axis * (j as f64 / nl as f64) + off;
            out.push([p.x, p.y, p.z]);
        }
    }
    if caps {
        let nr = (r / res).ceil() as usize;
        for k in 1..nr {
            let rr = r * k as f64 / nr as f64;
            let n = ((std::f64::consts::TAU * rr / res).ceil() as usize).max(6);
            for i in 0..n {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                for c in [a, b] {
                    let p = c + (e1 * t.cos() + e2 * t.sin()) * rr;
                    out.push([p.x, p.y, p.z]);
                }
            }
        }
        for c in [a, b] {
            out.push([c.x, c.y, c.z]);
        }
    }
}

/// Points of a sphere surface (Fibonacci lattice) at spacing about `res`.
fn sphere_points(out: &mut Vec<[f64; 3]>, c: Vector3<f64>, r: f64, res: f64) {
    let n = ((4.0 * std::f64::consts::PI * r * r / (res * res)).ceil() as usize).max(12);
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for i in 0..n {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
        let rad = (1.0 - z * z).sqrt();
        let t = golden * i as f64;
        out.push([c.x + r * rad * t.cos(), c.y + r * rad * t.sin(), c.z + r * z]);
    }
}

/// Surface (or, for foliage, volume) points of `shape` at spacing `res`, skipping any point
/// within `keep_out` (centre, radius) discs — the pockets cleared around targets.
pub fn shape_points(shape: &Shape, res: f64, keep_out: &[(Vector3<f64>, f64)]) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    match shape {
        Shape::Box { center, size, yaw_deg } => {
            let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians());
            let c = Vector3::from(*center);
            let h = Vector3::from(*size) / 2.0;
            let ax = [rot * Vector3::x() * size[0], rot * Vector3::y() * size[1], rot * Vector3::z() * size[2]];
            let corner = c - rot * h;
            for (i, j, k) in [(0, 1, 2), (1, 2, 0), (0, 2, 1)] {
                push_grid(&mut out, corner, ax[i], ax[j], res);
                push_grid(&mut out, corner + ax[k], ax[i], ax[j], res);
            }
        }
        Shape::Cylinder { base, radius, height } => {
            let a = Vector3::from(*base);
            cylinder_between(&mut out, a, a + Vector3::z() * *height, *radius, res, true);
        }
        Shape::Sphere { center, radius } => sphere_points(&mut out, Vector3::from(*center), *radius, res),
        Shape::Tree { base, size, seed, clusters } => tree_points(&mut out, Vector3::from(*base), *size, *seed, *clusters, res),
    }
    out.retain(|p| keep_out.iter().all(|(c, r)| (Vector3::from(*p) - c).norm() > *r));
    out
}

/// A tree inside the box `size` standing on `base`: a trunk to 45 % of the height, five to
/// seven branches rising to the crown, and foliage clusters (balls of leaf points filled at
/// spacing `res`) spread over the crown. Deterministic in `seed`.
fn tree_points(out: &mut Vec<[f64; 3]>, base: Vector3<f64>, size: [f64; 3], seed: u64, clusters: usize, res: f64) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let trunk_h = 0.45 * size[2];
    let trunk_r = 0.06 * size[0].min(size[1]);
    let top = base + Vector3::z() * trunk_h;
    cylinder_between(out, base, top, trunk_r, res, false);
    let (hx, hy) = (size[0] / 2.0, size[1] / 2.0);
    let nb = rng.random_range(5..=7);
    let mut tips = Vec::new();
    for b in 0..nb {
        let ang = std::f64::consts::TAU * (b as f64 + rng.random_range(0.0..0.6)) / nb as f64;
        let reach = rng.random_range(0.55..0.85);
        let tip = base + Vector3::new(hx * reach * ang.cos(), hy * reach * ang.sin(), size[2] * rng.random_range(0.6..0.8));
        cylinder_between(out, top, tip, trunk_r * 0.5, res, false);
        tips.push(tip);
    }
    for k in 0..clusters {
        let centre = if k < tips.len() {
            tips[k]
        } else {
            base + Vector3::new(rng.random_range(-0.7..0.7) * hx, rng.random_range(-0.7..0.7) * hy, size[2] * rng.random_range(0.55..0.85))
        };
        let rad = rng.random_range(0.22..0.32) * size[0].min(size[1]);
        // Leaves: random points in the ball, about one per res³ of volume, capped to the box.
        let n = ((4.0 / 3.0 * std::f64::consts::PI * rad.powi(3)) / res.powi(3) * 0.6).ceil() as usize;
        for _ in 0..n {
            let v = loop {
                let v = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                if v.norm_squared() <= 1.0 {
                    break v;
                }
            };
            let p = centre + v * rad;
            if (p.x - base.x).abs() <= hx && (p.y - base.y).abs() <= hy && p.z >= base.z && p.z <= base.z + size[2] {
                out.push([p.x, p.y, p.z]);
            }
        }
    }
}

/// A scene's clouds.
#[derive(Debug, Clone)]
pub struct SceneClouds {
    /// Obstacle points.
    pub obstacles: Vec<[f64; 3]>,
    /// Each target's own points.
    pub targets: Vec<Vec<[f64; 3]>>,
}

impl SceneFile {
    /// Samples every obstacle and target at the scene's resolution; obstacle points within a
    /// target's clearance or corridor are removed. A target given only by its object model
    /// (no shapes) is sampled by `object_cloud(name, resolution)`: points on the model's
    /// surface in the object frame (the grasp stage knows the models; the world does not).
    pub fn clouds(&self, path: &Path, object_cloud: impl Fn(&str, f64) -> Result<Vec<Vector3<f64>>, InputError>) -> Result<SceneClouds, InputError> {
        let keep_out: Vec<(Vector3<f64>, f64)> = self.targets.iter().filter(|t| t.clearance > 0.0).map(|t| (t.center(), t.clearance)).collect();
        let mut obstacles: Vec<[f64; 3]> = self.obstacles.iter().flat_map(|o| shape_points(o, self.resolution, &keep_out)).collect();
        for t in &self.targets {
            if let Some(to) = t.corridor_to {
                let (a, b) = (t.center(), Vector3::from(to));
                obstacles.retain(|p| segment_distance(Vector3::from(*p), Vector3::from(*p), a, b) > t.corridor_radius);
            }
        }
        let mut targets = Vec::with_capacity(self.targets.len());
        for (i, t) in self.targets.iter().enumerate() {
            if !t.shapes.is_empty() {
                targets.push(t.shapes.iter().flat_map(|s| shape_points(s, self.resolution, &[])).collect());
                continue;
            }
            let name = t.object.as_deref().unwrap_or_default();
            let cloud = object_cloud(name, self.resolution).map_err(|e| InputError::new(path, format!("targets[{i}].object"), e.to_string()))?;
            let pose = t.object_pose();
            targets.push(cloud.into_iter().map(|p| (pose * nalgebra::Point3::from(p)).coords.into()).collect());
        }
        Ok(SceneClouds { obstacles, targets })
    }
}
