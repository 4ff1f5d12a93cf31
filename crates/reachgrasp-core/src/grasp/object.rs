//! Target objects as parry3d shapes (compounds of primitives) with a centre of mass, the
//! two-finger parallel gripper, and surface point clouds with normals (thesis §2.6.2,
//! Appendix III). Dimensions live in `experiments/objects/` and `experiments/grippers/`.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::{Ball, Compound, Cuboid, Cylinder, Shape, SharedShape};
use serde::{Deserialize, Serialize};

use crate::base::parse_toml;
use crate::base::{InputError, Layout};

/// One primitive of an object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Part {
    /// A ball.
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// An axis-aligned box.
    Cuboid {
        /// Centre.
        center: [f64; 3],
        /// Half edge lengths.
        half_extents: [f64; 3],
    },
    /// A solid cylinder along z.
    Cylinder {
        /// Centre.
        center: [f64; 3],
        /// Radius.
        radius: f64,
        /// Half height.
        half_height: f64,
    },
    /// An open-topped cylindrical vessel along z: a floor disc and a wall of 36 staves.
    Tube {
        /// Centre of the floor's underside.
        base: [f64; 3],
        /// Outer radius.
        outer_radius: f64,
        /// Inner radius.
        inner_radius: f64,
        /// Height.
        height: f64,
        /// Floor thickness.
        floor: f64,
    },
}

/// The gripper file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gripper {
    /// Name.
    pub name: String,
    /// Length unit.
    pub unit: String,
    /// Pad width (TCP y).
    pub finger_width: f64,
    /// Pad length (TCP z, the approach axis).
    pub finger_length: f64,
    /// Finger thickness (TCP x, the closing axis).
    pub finger_thickness: f64,
    /// Distance between the open pads.
    pub max_opening: f64,
    /// Palm depth behind the pads.
    pub palm_depth: f64,
    /// T_e^w: distance from the last joint's frame (the flange) to the TCP along its z axis;
    /// the planners use it as the arm's tool transform.
    pub tcp_offset: f64,
    /// Distance from the TCP forward to the pads' tips along the approach axis. Absent, the
    /// TCP is at the pads' centre (half the pad length), as for the thesis's grippers; a hand
    /// whose TCP sits near its fingertips (the Franka Hand's) says so here, so the palm stands
    /// `finger_length - tcp_to_tip` behind the closing line instead of half the pad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tcp_to_tip: Option<f64>,
}

/// The object file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectFile {
    /// Name.
    pub name: String,
    /// Length unit.
    pub unit: String,
    /// Gripper (`experiments/grippers/<name>.toml`).
    pub gripper: String,
    /// Friction coefficient μ (friction angle atan μ).
    pub friction: f64,
    /// Parts.
    pub parts: Vec<Part>,
    /// The object stands on a surface at its frame's z = 0 (a table, a shelf, a stove): a
    /// gripper reaching below that plane penetrates the support.
    #[serde(default)]
    pub on_surface: bool,
    /// Graspability map: how its poses are laid out.
    #[serde(default)]
    pub map: MapKind,
    /// Graspability map: spacing of TCP positions (`lattice`) or of the surface scan
    /// (`contacts`).
    pub map_spacing: f64,
    /// Graspability map (`lattice`): margin around the object's box.
    #[serde(default)]
    pub map_margin: f64,
    /// Graspability map (`lattice`): approach directions.
    #[serde(default)]
    pub map_directions: usize,
    /// Graspability map: rolls in [0, π) about each approach direction (`lattice`), or
    /// approach directions in [0, 2π) about each closing axis (`contacts`).
    pub map_rolls: usize,
    /// Graspability map (`contacts`): grasp depths, the TCP's offsets along the approach axis
    /// from the midpoint of the contacts (positive: deeper, the palm nearer the object).
    #[serde(default = "default_depths")]
    pub map_depths: Vec<f64>,
    /// A `lattice` map's poses stand for cells of the lattice: the mixtures are fitted with a
    /// variance floor of Δ²/12 per dimension (a uniform spread over the cell: the map spacing
    /// for positions, the approach directions' spacing √(4π/N) for angles), so components
    /// cannot collapse onto lattice planes.
    #[serde(default)]
    pub map_dequantise: bool,
    /// Numbers of mixture components tried, every K of [lo, hi] (default: the learning
    /// settings' list).
    #[serde(default)]
    pub gmm_components: Option<[usize; 2]>,
    /// The K search stops once BIC's minimum has held for this many further K (default:
    /// every K of the range is fitted; [`super::gmm::GmmSettings::bic_patience`]).
    #[serde(default)]
    pub gmm_patience: Option<usize>,
}

fn default_depths() -> Vec<f64> {
    vec![0.0]
}

/// The layout of a graspability map's poses.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapKind {
    /// TCP positions on a grid over the object's box × approach directions on a sphere × rolls.
    #[default]
    Lattice,
    /// Contact points scanned on the object's surface, then the wrist poses that close on
    /// them (thesis §2.6.2, after Eizicovits and Berman 2014): for each scanned point, the
    /// closing axis along its normal, the TCP midway to where that line leaves the object on
    /// the far side, approach directions around the axis.
    Contacts,
}

/// An object ready for queries.
#[derive(Clone)]
pub struct GraspObject {
    /// The file.
    pub file: ObjectFile,
    /// Its gripper.
    pub gripper: Gripper,
    /// The shape (object frame).
    pub shape: Arc<Compound>,
    /// Centre of mass (uniform density).
    pub com: Vector3<f64>,
    /// Source texts (for cache keys).
    pub source: String,
}

fn at(c: [f64; 3]) -> Isometry3<f64> {
    Isometry3::translation(c[0], c[1], c[2])
}

/// Parts as (pose, shape) pairs; cylinders are turned from parry's y axis to z.
fn shapes(parts: &[Part]) -> Vec<(Isometry3<f64>, SharedShape)> {
    let to_z = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    let mut out = Vec::new();
    for p in parts {
        match p {
            Part::Sphere { center, radius } => out.push((at(*center), SharedShape::new(Ball::new(*radius)))),
            Part::Cuboid { center, half_extents } => out.push((at(*center), SharedShape::new(Cuboid::new(Vector3::from(*half_extents))))),
            Part::Cylinder { center, radius, half_height } => {
                out.push((Isometry3::from_parts(Translation3::from(Vector3::from(*center)), to_z), SharedShape::new(Cylinder::new(*half_height, *radius))))
            }
            Part::Tube { base, outer_radius, inner_radius, height, floor } => {
                let b = Vector3::from(*base);
                out.push((
                    Isometry3::from_parts(Translation3::from(b + Vector3::z() * (floor / 2.0)), to_z),
                    SharedShape::new(Cylinder::new(floor / 2.0, *outer_radius)),
                ));
                let n = 36;
                let r = (outer_radius + inner_radius) / 2.0;
                let t = (outer_radius - inner_radius) / 2.0;
                let w = std::f64::consts::PI * outer_radius / n as f64 * 1.05;
                for i in 0..n {
                    let a = std::f64::consts::TAU * i as f64 / n as f64;
                    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a);
                    let c = b + Vector3::new(r * a.cos(), r * a.sin(), height / 2.0);
                    out.push((Isometry3::from_parts(Translation3::from(c), rot), SharedShape::new(Cuboid::new(Vector3::new(t, w, height / 2.0)))));
                }
            }
        }
    }
    out
}

impl Gripper {
    /// The pads' centre along the approach axis, in the TCP frame: 0 when the TCP is at the
    /// pads' centre, negative when it sits nearer the tips.
    pub fn pad_centre_z(&self) -> f64 {
        self.tcp_to_tip.map_or(0.0, |t| t - self.finger_length / 2.0)
    }

    /// The open gripper as capsules in the flange frame, for a collision skeleton: the
    /// adapter from the flange to the palm (of radius `adapter_radius`), the palm across, and
    /// each finger along the approach axis; each radius covers its box's cross-section.
    pub fn body_segments(&self, adapter_radius: f64) -> Vec<(Vector3<f64>, Vector3<f64>, f64)> {
        let (half_open, t, w, l) = (self.max_opening / 2.0, self.finger_thickness, self.finger_width, self.finger_length);
        let base = self.tcp_offset + self.pad_centre_z() - l / 2.0;
        let palm_z = base - self.palm_depth / 2.0;
        let fx = half_open + t / 2.0;
        let finger_r = (t / 2.0).hypot(w / 2.0);
        // The finger's axis stops one radius short of the tip, so the rounded end stays
        // within the pad's length (a grasp may hold its fingertips just above a table).
        let tip = base + l - finger_r;
        vec![
            (Vector3::zeros(), Vector3::new(0.0, 0.0, palm_z - self.palm_depth / 2.0), adapter_radius),
            (Vector3::new(-fx, 0.0, palm_z), Vector3::new(fx, 0.0, palm_z), (self.palm_depth / 2.0).hypot(w / 2.0)),
            (Vector3::new(-fx, 0.0, base), Vector3::new(-fx, 0.0, tip), finger_r),
            (Vector3::new(fx, 0.0, base), Vector3::new(fx, 0.0, tip), finger_r),
        ]
    }

    /// The final approach of thesis chapter 5: the planner's IK target is the grasp backed
    /// off along its approach axis by twice the finger length, reached by a straight motion.
    pub fn approach_offset(&self) -> f64 {
        2.0 * self.finger_length
    }

    /// T_e^w: the flange → TCP transform an arm carrying this gripper uses as its tool.
    pub fn tool_transform(&self) -> Isometry3<f64> {
        Isometry3::translation(0.0, 0.0, self.tcp_offset)
    }
}

impl GraspObject {
    /// Loads `experiments/objects/<name>.toml` and its gripper (paths relative to `root`).
    pub fn load(layout: &Layout, name: &str) -> Result<Self, InputError> {
        let path = layout.object(name);
        if !path.exists() {
            let known = Layout::names_in(&layout.experiments().join("objects"));
            return Err(InputError::new(&path, "object", format!("unknown object `{name}` (known: {})", known.join(", "))));
        }
        let text = std::fs::read_to_string(&path).map_err(|e| InputError::new(&path, "file", e.to_string()))?;
        let file: ObjectFile = parse_toml(&path, &text)?;
        if file.parts.is_empty() {
            return Err(InputError::new(&path, "parts", "needs at least one part"));
        }
        if !(file.friction.is_finite() && file.friction > 0.0) {
            return Err(InputError::new(&path, "friction", format!("must be a positive number, got {}", file.friction)));
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        for (i, p) in file.parts.iter().enumerate() {
            let ok = match p {
                Part::Sphere { radius, .. } => positive(*radius),
                Part::Cuboid { half_extents, .. } => half_extents.iter().all(|v| positive(*v)),
                Part::Cylinder { radius, half_height, .. } => positive(*radius) && positive(*half_height),
                Part::Tube { outer_radius, inner_radius, height, floor, .. } => {
                    positive(*inner_radius) && inner_radius < outer_radius && positive(*height) && positive(*floor) && floor < height
                }
            };
            if !ok {
                return Err(InputError::new(
                    &path,
                    format!("parts[{i}]"),
                    "sizes must be positive (a tube's inner radius below its outer, its floor below its height)",
                ));
            }
        }
        if file.map_depths.is_empty() || file.map_depths.iter().any(|d| !d.is_finite()) {
            return Err(InputError::new(&path, "map_depths", "needs at least one finite depth"));
        }
        if !positive(file.map_spacing) || file.map_rolls == 0 || (file.map == MapKind::Lattice && file.map_directions == 0) {
            return Err(InputError::new(&path, "map_spacing", "the map needs a positive spacing and at least one direction and roll"));
        }
        let gpath = layout.gripper(&file.gripper);
        let gtext = std::fs::read_to_string(&gpath).map_err(|e| InputError::new(&path, "gripper", format!("{}: {e}", gpath.display())))?;
        let gripper: Gripper = parse_toml(&gpath, &gtext)?;
        let g = &gripper;
        for (field, v) in
            [("finger_width", g.finger_width), ("finger_length", g.finger_length), ("finger_thickness", g.finger_thickness), ("max_opening", g.max_opening)]
        {
            if !positive(v) {
                return Err(InputError::new(&gpath, field, format!("must be a positive length, got {v}")));
            }
        }
        if g.palm_depth < 0.0 || g.tcp_offset < 0.0 {
            return Err(InputError::new(&gpath, if g.palm_depth < 0.0 { "palm_depth" } else { "tcp_offset" }, "must not be negative"));
        }
        if let Some(t) = g.tcp_to_tip {
            if !(0.0..=g.finger_length).contains(&t) {
                return Err(InputError::new(&gpath, "tcp_to_tip", format!("must lie on the pads (0 to finger_length {}), got {t}", g.finger_length)));
            }
        }
        let shape = Compound::new(shapes(&file.parts));
        let com = shape.mass_properties(1.0).local_com.coords;
        let obj = Self { file, gripper, shape: Arc::new(shape), com, source: format!("{text}\n{gtext}") };
        // A negative margin shrinks the map's box; it must not shrink it away.
        let (lo, hi) = obj.aabb();
        if (0..3).any(|k| hi[k] - lo[k] + 2.0 * obj.file.map_margin <= 0.0) {
            return Err(InputError::new(&path, "map_margin", format!("{} shrinks the object's box to nothing", obj.file.map_margin)));
        }
        Ok(obj)
    }

    /// Local bounding box of the object: (min, max).
    pub fn aabb(&self) -> (Vector3<f64>, Vector3<f64>) {
        let a = self.shape.local_aabb();
        (a.mins.coords, a.maxs.coords)
    }

    /// Surface points with outward normals, by casting parallel ray bundles from 26 directions
    /// at spacing `res` (the outside surface a depth sensor would see).
    pub fn surface_cloud(&self, res: f64) -> Vec<(Vector3<f64>, Vector3<f64>)> {
        let (lo, hi) = self.aabb();
        let c = (lo + hi) / 2.0;
        let r = (hi - lo).norm() / 2.0 + res;
        let mut out = Vec::new();
        let id = Isometry3::identity();
        for dx in -1i32..=1 {
            for dy in -1i32..=1 {
                for dz in -1i32..=1 {
                    if dx == 0 && dy == 0 && dz == 0 {
                        continue;
                    }
                    let d = -Vector3::new(dx as f64, dy as f64, dz as f64).normalize();
                    let helper = if d.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
                    let (u, v) = (d.cross(&helper).normalize(), d.cross(&d.cross(&helper).normalize()));
                    let n = (2.0 * r / res).ceil() as i32;
                    for i in -n / 2..=n / 2 {
                        for j in -n / 2..=n / 2 {
                            let o = c - d * (2.0 * r) + u * (i as f64 * res) + v * (j as f64 * res);
                            if let Some(hit) = self.shape.cast_ray_and_get_normal(&id, &Ray::new(Point3::from(o), d), 4.0 * r, true) {
                                out.push((o + d * hit.time_of_impact, hit.normal));
                            }
                        }
                    }
                }
            }
        }
        out
    }
}
