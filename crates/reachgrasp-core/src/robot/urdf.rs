//! Robots from URDF: the kinematic tree from joint origins and axes (not DH), the joint
//! limits of the chain from a base link to a tip link, and each link's collision geometry
//! as spheres, capsules, cylinders and boxes.
//!
//! The file is read with `urdf-rs` (the OpenRR project's parser). What it gives is turned
//! into a [`UrdfRobot`]: links in an order where every parent comes before its children, the
//! joint that places each link in its parent's frame, and the chain's actuated joints
//! (revolute, continuous, prismatic) in base-to-tip order, which are the configuration's
//! coordinates. Joints off that chain keep their zero position (or the limit nearest it when
//! zero lies outside its limits), so a hand's fingers on a branch stay where the file puts
//! them. Lengths are the file's (metres); configurations are radians for revolute joints
//! and metres for prismatic ones, as URDF defines them.
//!
//! Self-collision pairs are the pairs of links that both carry geometry, less the links a
//! joint joins (adjacent links touch by construction, as every planner treats them) and
//! the pairs an SRDF's `<disable_collisions>` lists ([`UrdfRobot::self_collision_pairs`]).
//!
//! Bad input names the file and the field: a mesh collision element (`links[<name>]
//! .collision[<i>].geometry`; this model has no mesh approximation), a floating or planar
//! joint, a base or tip link the file does not have, a tip that is not below the base.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use super::pose;
use crate::base::fs::read_input;
use crate::base::InputError;
use crate::world::solid::Solid;

/// How a joint moves its child link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// Not at all.
    Fixed,
    /// Rotation by the coordinate (radians) about the unit axis, in the joint's frame.
    Revolute(Unit<Vector3<f64>>),
    /// Translation by the coordinate (metres) along the unit axis, in the joint's frame.
    Prismatic(Unit<Vector3<f64>>),
}

/// One collision element: a shape placed in its link's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// The shape's pose in the link's frame.
    pub origin: Isometry3<f64>,
    /// The shape.
    pub shape: Solid,
}

/// One link and the joint that places it in its parent's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Its name in the file.
    pub name: String,
    /// Index of its parent link (`None` for the root).
    pub parent: Option<usize>,
    /// The name of the joint from the parent (empty for the root).
    pub joint: String,
    /// The joint's origin in the parent's frame.
    pub origin: Isometry3<f64>,
    /// How the joint moves.
    pub motion: Motion,
    /// The coordinate of the configuration that drives the joint (`None`: fixed, or off the
    /// chain and held at [`Link::held`]).
    pub coordinate: Option<usize>,
    /// The joint's position when no coordinate drives it.
    pub held: f64,
    /// Its collision elements.
    pub collision: Vec<Collision>,
}

/// One coordinate of the configuration: an actuated joint of the base-to-tip chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    /// Its name in the file.
    pub name: String,
    /// Lower limit (radians or metres; −∞ for a continuous joint).
    pub lower: f64,
    /// Upper limit.
    pub upper: f64,
    /// Whether it is prismatic (its coordinate is a length, not an angle).
    pub prismatic: bool,
}

/// A robot read from URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfRobot {
    /// The robot's name in the file.
    pub name: String,
    /// Every link, parents before children; the root first.
    pub links: Vec<Link>,
    /// The chain's actuated joints, base to tip: the configuration's coordinates.
    pub joints: Vec<ChainJoint>,
    /// Index of the base link.
    pub base: usize,
    /// Index of the tip link.
    pub tip: usize,
}

impl UrdfRobot {
    /// Reads the URDF at `path`; the configuration is the chain of actuated joints from link
    /// `base` to link `tip`.
    pub fn load(path: &Path, base: &str, tip: &str) -> Result<Self, InputError> {
        let text = read_input(path, "a URDF robot")?;
        Self::parse(path, &text, base, tip)
    }

    /// [`Self::load`] of a file's text (`path` names it in errors).
    pub fn parse(path: &Path, text: &str, base: &str, tip: &str) -> Result<Self, InputError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| InputError::new(path, "file", format!("not a URDF robot: {e}")))?;
        let index: BTreeMap<&str, usize> = robot.links.iter().enumerate().map(|(i, l)| (l.name.as_str(), i)).collect();
        // The joint that has each link as its child.
        let mut from_parent: BTreeMap<usize, usize> = BTreeMap::new();
        for (j, joint) in robot.joints.iter().enumerate() {
            let field = |f: &str| format!("joints[{}].{f}", joint.name);
            let child =
                *index.get(joint.child.link.as_str()).ok_or_else(|| InputError::new(path, field("child"), format!("no link `{}`", joint.child.link)))?;
            index.get(joint.parent.link.as_str()).ok_or_else(|| InputError::new(path, field("parent"), format!("no link `{}`", joint.parent.link)))?;
            if from_parent.insert(child, j).is_some() {
                return Err(InputError::new(path, field("child"), format!("link `{}` has two parent joints", joint.child.link)));
            }
        }
        let roots: Vec<usize> = (0..robot.links.len()).filter(|i| !from_parent.contains_key(i)).collect();
        let [root] = roots[..] else {
            return Err(InputError::new(path, "links", format!("a robot is one tree of links; {} have no parent joint", roots.len())));
        };
        // Parents before children: walk down from the root. Every link has at most one
        // parent, so the walk meets each link once; links it never meets hang in a cycle.
        let mut children: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for (&child, &j) in &from_parent {
            children.entry(index[robot.joints[j].parent.link.as_str()]).or_default().push(child);
        }
        let mut order = vec![root];
        let mut k = 0;
        while k < order.len() {
            order.extend(children.get(&order[k]).into_iter().flatten().copied());
            k += 1;
        }
        if order.len() != robot.links.len() {
            return Err(InputError::new(path, "joints", "the joints make a cycle"));
        }
        let at: BTreeMap<usize, usize> = order.iter().enumerate().map(|(k, &i)| (i, k)).collect();
        let base_i = *index.get(base).ok_or_else(|| InputError::new(path, "base", format!("no link `{base}` in the file")))?;
        let tip_i = *index.get(tip).ok_or_else(|| InputError::new(path, "tip", format!("no link `{tip}` in the file")))?;
        // The chain: from the tip up to the base.
        let mut chain = Vec::new();
        let mut cur = tip_i;
        while cur != base_i {
            let Some(&j) = from_parent.get(&cur) else {
                return Err(InputError::new(path, "tip", format!("link `{tip}` is not below link `{base}`")));
            };
            chain.push(j);
            cur = index[robot.joints[j].parent.link.as_str()];
        }
        chain.reverse();
        let mut joints = Vec::new();
        let mut coordinate_of: BTreeMap<usize, usize> = BTreeMap::new();
        for &j in &chain {
            let joint = &robot.joints[j];
            let (lower, upper, prismatic) = match &joint.joint_type {
                urdf_rs::JointType::Revolute => (joint.limit.lower, joint.limit.upper, false),
                urdf_rs::JointType::Continuous => (f64::NEG_INFINITY, f64::INFINITY, false),
                urdf_rs::JointType::Prismatic => (joint.limit.lower, joint.limit.upper, true),
                _ => continue,
            };
            if lower.is_nan() || upper.is_nan() || lower > upper {
                return Err(InputError::new(path, format!("joints[{}].limit", joint.name), format!("lower {lower} above upper {upper}")));
            }
            coordinate_of.insert(j, joints.len());
            joints.push(ChainJoint { name: joint.name.clone(), lower, upper, prismatic });
        }
        let mut links = Vec::with_capacity(order.len());
        for &i in &order {
            let l = &robot.links[i];
            let mut collision = Vec::with_capacity(l.collision.len());
            for (c, el) in l.collision.iter().enumerate() {
                let field = format!("links[{}].collision[{c}].geometry", l.name);
                let positive = |v: f64, what: &str| {
                    if v.is_finite() && v > 0.0 {
                        Ok(v)
                    } else {
                        Err(InputError::new(path, &field, format!("{what} must be a positive length, got {v}")))
                    }
                };
                let shape = match &el.geometry {
                    urdf_rs::Geometry::Sphere { radius } => Solid::Sphere { radius: positive(*radius, "radius")? },
                    urdf_rs::Geometry::Capsule { radius, length } => {
                        Solid::Capsule { radius: positive(*radius, "radius")?, length: positive(*length, "length")? }
                    }
                    urdf_rs::Geometry::Cylinder { radius, length } => {
                        Solid::Cylinder { radius: positive(*radius, "radius")?, length: positive(*length, "length")? }
                    }
                    urdf_rs::Geometry::Box { size } => {
                        Solid::Cuboid { half: [positive(size[0], "size")? / 2.0, positive(size[1], "size")? / 2.0, positive(size[2], "size")? / 2.0] }
                    }
                    urdf_rs::Geometry::Mesh { filename, .. } => {
                        return Err(InputError::new(
                            path,
                            field,
                            format!(
                            "a mesh collision element (`{filename}`) is not supported: give the link spheres, capsules, cylinders or boxes (a spherized URDF)"
                        ),
                        ))
                    }
                };
                collision.push(Collision { origin: pose(*el.origin.xyz, *el.origin.rpy), shape });
            }
            let (parent, joint, origin, motion, coordinate, held) = match from_parent.get(&i) {
                None => (None, String::new(), Isometry3::identity(), Motion::Fixed, None, 0.0),
                Some(&j) => {
                    let joint = &robot.joints[j];
                    let field = format!("joints[{}]", joint.name);
                    let axis = || {
                        let a = Vector3::from(*joint.axis.xyz);
                        Unit::try_new(a, 1e-12).ok_or_else(|| InputError::new(path, format!("{field}.axis"), "the axis must not be zero"))
                    };
                    let motion = match &joint.joint_type {
                        urdf_rs::JointType::Fixed => Motion::Fixed,
                        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Motion::Revolute(axis()?),
                        urdf_rs::JointType::Prismatic => Motion::Prismatic(axis()?),
                        other => {
                            return Err(InputError::new(
                                path,
                                format!("{field}.type"),
                                format!("a {other:?} joint is not supported (revolute, continuous, prismatic, fixed)"),
                            ))
                        }
                    };
                    let held = if motion == Motion::Fixed || matches!(joint.joint_type, urdf_rs::JointType::Continuous) {
                        0.0
                    } else {
                        0.0f64.clamp(joint.limit.lower.min(joint.limit.upper), joint.limit.upper.max(joint.limit.lower))
                    };
                    let parent = at[&index[joint.parent.link.as_str()]];
                    (Some(parent), joint.name.clone(), pose(*joint.origin.xyz, *joint.origin.rpy), motion, coordinate_of.get(&j).copied(), held)
                }
            };
            links.push(Link { name: l.name.clone(), parent, joint, origin, motion, coordinate, held, collision });
        }
        Ok(Self { name: robot.name, links, joints, base: at[&base_i], tip: at[&tip_i] })
    }

    /// The number of coordinates.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The index of link `name`.
    pub fn link(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Every link's frame in the root's frame at configuration `q` (radians, metres), in
    /// [`Self::links`]' order.
    pub fn link_frames(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        assert_eq!(q.len(), self.dof(), "a configuration of {} coordinates", self.dof());
        let mut out: Vec<Isometry3<f64>> = Vec::with_capacity(self.links.len());
        for l in &self.links {
            let value = l.coordinate.map_or(l.held, |c| q[c]);
            let moved = match l.motion {
                Motion::Fixed => Isometry3::identity(),
                Motion::Revolute(axis) => Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&axis, value)),
                Motion::Prismatic(axis) => Isometry3::from_parts(Translation3::from(axis.into_inner() * value), UnitQuaternion::identity()),
            };
            let local = l.origin * moved;
            out.push(match l.parent {
                None => local,
                Some(p) => out[p] * local,
            });
        }
        out
    }

    /// The tip link's frame in the base link's frame at `q`.
    pub fn tip_pose(&self, q: &[f64]) -> Isometry3<f64> {
        let f = self.link_frames(q);
        f[self.base].inverse() * f[self.tip]
    }

    /// The pairs of links (indices into [`Self::links`], smaller first) checked against each
    /// other: both carry collision geometry, no joint joins them, and `disabled` (an SRDF's
    /// pairs, by link name) does not list them.
    pub fn self_collision_pairs(&self, disabled: &[(String, String)]) -> Vec<(usize, usize)> {
        let off = |a: &str, b: &str| disabled.iter().any(|(x, y)| (x == a && y == b) || (x == b && y == a));
        let mut out = Vec::new();
        for i in 0..self.links.len() {
            for j in i + 1..self.links.len() {
                let (a, b) = (&self.links[i], &self.links[j]);
                let adjacent = a.parent == Some(j) || b.parent == Some(i);
                if !a.collision.is_empty() && !b.collision.is_empty() && !adjacent && !off(&a.name, &b.name) {
                    out.push((i, j));
                }
            }
        }
        out
    }

    /// How many collision elements of each kind the robot has: spheres, capsules,
    /// cylinders, boxes.
    pub fn shape_counts(&self) -> [usize; 4] {
        let mut n = [0; 4];
        for c in self.links.iter().flat_map(|l| &l.collision) {
            n[match c.shape {
                Solid::Sphere { .. } => 0,
                Solid::Capsule { .. } => 1,
                Solid::Cylinder { .. } => 2,
                Solid::Cuboid { .. } => 3,
            }] += 1;
        }
        n
    }
}

/// The `<disable_collisions link1 link2>` pairs of the SRDF at `path` (MoveIt's semantic robot
/// description); its other elements (groups, states, end effectors) are not read. A pair
/// naming a link `robot` does not have is bad input.
pub fn srdf_disabled_pairs(path: &Path, robot: &UrdfRobot) -> Result<Vec<(String, String)>, InputError> {
    let text = read_input(path, "an SRDF")?;
    parse_srdf_disabled(path, &text, robot)
}

/// [`srdf_disabled_pairs`] of a file's text (`path` names it in errors).
pub fn parse_srdf_disabled(path: &Path, text: &str, robot: &UrdfRobot) -> Result<Vec<(String, String)>, InputError> {
    #[derive(serde::Deserialize)]
    struct Srdf {
        #[serde(rename = "disable_collisions", default)]
        disabled: Vec<Disable>,
    }
    #[derive(serde::Deserialize)]
    struct Disable {
        #[serde(rename = "@link1")]
        link1: String,
        #[serde(rename = "@link2")]
        link2: String,
    }
    let s: Srdf = quick_xml::de::from_str(text).map_err(|e| InputError::new(path, "file", format!("not an SRDF: {e}")))?;
    for (i, d) in s.disabled.iter().enumerate() {
        for (field, link) in [("link1", &d.link1), ("link2", &d.link2)] {
            if robot.link(link).is_none() {
                return Err(InputError::new(path, format!("disable_collisions[{i}].{field}"), format!("no link `{link}` in robot `{}`", robot.name)));
            }
        }
    }
    Ok(s.disabled.into_iter().map(|d| (d.link1, d.link2)).collect())
}
