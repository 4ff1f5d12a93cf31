//! The physical world the simulated controller checks the executed arm against: what the
//! planner knew (the scene's obstacles, as solids rather than the planner's point cloud)
//! and what it did not (the gripper's fingers and palm, the target object itself, and the
//! robot file's `[[unmodelled]]` attachments such as cable loops). A contact names the part
//! and what it touched; the controller turns it into an alarm.
//!
//! Alarm numbers: 4010 + i link i touched an obstacle, 4020 + i link i touched the target,
//! 4031–4033 a finger or the palm touched the target, 4041–4043 a finger or the palm touched
//! an obstacle, 4050 + k the k-th unmodelled attachment touched an obstacle (4060 + k: the
//! target), 4090 + i axis i past its soft limit.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query::intersection_test;
use parry3d_f64::shape::{Ball, Capsule, Compound, Cuboid, Cylinder, Shape as ParryShape, SharedShape};

use crate::base::InputError;
use crate::grasp::object::{GraspObject, Gripper};
use crate::grasp::quality::gripper_parts;
use crate::robot::SerialChain;
use crate::world::scene::{SceneFile, Shape};

/// A contact: the alarm number and what touched what.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Alarm number.
    pub code: i32,
    /// `<part> touched <thing>`.
    pub text: String,
}

/// What the controller checks the executed arm against.
pub trait PhysicalWorld: Send + Sync {
    /// The first contact of the arm at joint angles `q` (radians), if any.
    fn contact(&self, q: &[f64]) -> Option<Contact>;
}

/// A world shared between controllers (one per execution, on many threads).
impl<W: PhysicalWorld + ?Sized> PhysicalWorld for std::sync::Arc<W> {
    fn contact(&self, q: &[f64]) -> Option<Contact> {
        (**self).contact(q)
    }
}

/// A scene's obstacles, its target object and the arm's full body.
pub struct SceneWorld {
    arm: SerialChain,
    gripper: Option<Gripper>,
    obstacles: Vec<(String, Isometry3<f64>, SharedShape)>,
    target: Option<(String, Isometry3<f64>, Arc<Compound>)>,
}

fn solid(s: &Shape) -> Option<(Isometry3<f64>, SharedShape)> {
    let to_z = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    match s {
        Shape::Box { center, size, yaw_deg } => Some((
            Isometry3::from_parts(Translation3::from(Vector3::from(*center)), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians())),
            SharedShape::new(Cuboid::new(Vector3::new(size[0], size[1], size[2]) / 2.0)),
        )),
        Shape::Cylinder { base, radius, height } => Some((
            Isometry3::from_parts(Translation3::new(base[0], base[1], base[2] + height / 2.0), to_z),
            SharedShape::new(Cylinder::new(height / 2.0, *radius)),
        )),
        Shape::Sphere { center, radius } => Some((Isometry3::translation(center[0], center[1], center[2]), SharedShape::new(Ball::new(*radius)))),
        Shape::Tree { .. } => None,
    }
}

fn kind_name(s: &Shape) -> &'static str {
    match s {
        Shape::Box { .. } => "box",
        Shape::Cylinder { .. } => "cylinder",
        Shape::Sphere { .. } => "sphere",
        Shape::Tree { .. } => "tree",
    }
}

impl SceneWorld {
    /// The world of `scene` (read from `path`) for `arm` (tool set to the gripper's TCP when
    /// `object` is given), with target `target` (the object it holds) as a solid.
    pub fn new(scene: &SceneFile, path: &std::path::Path, arm: SerialChain, target: Option<(usize, &GraspObject)>) -> Result<Self, InputError> {
        let mut obstacles = Vec::new();
        for (i, s) in scene.obstacles.iter().enumerate() {
            let (pose, shape) = solid(s).ok_or_else(|| {
                InputError::new(path, format!("obstacles[{i}]"), "the hardware stage models box, cylinder and sphere obstacles, not generated trees")
            })?;
            obstacles.push((format!("obstacle {} ({})", i + 1, kind_name(s)), pose, shape));
        }
        let gripper = target.map(|(_, o)| o.gripper.clone());
        let target = target.map(|(i, o)| (scene.targets[i].name.clone(), scene.targets[i].object_pose(), o.shape.clone()));
        Ok(Self { arm, gripper, obstacles, target })
    }

    fn hits(&self, pose: &Isometry3<f64>, shape: &dyn ParryShape) -> Option<(&str, &Isometry3<f64>, &dyn ParryShape)> {
        self.obstacles.iter().find(|(_, p, s)| intersection_test(pose, shape, p, s.as_ref()).unwrap_or(true)).map(|(n, p, s)| (n.as_str(), p, s.as_ref()))
    }

    fn hits_target(&self, pose: &Isometry3<f64>, shape: &dyn ParryShape) -> Option<(&str, &Isometry3<f64>, &dyn ParryShape)> {
        let (n, p, s) = self.target.as_ref()?;
        intersection_test(pose, shape, p, s.as_ref()).unwrap_or(true).then_some((n.as_str(), p, s.as_ref() as &dyn ParryShape))
    }

    /// The first contact of the arm at `q` (radians), in the order the alarms are checked
    /// (links, gripper, attachments), handed to `found` as (alarm number, part, the part's
    /// pose and shape, the touched thing's name, pose and shape).
    fn first_touch<T>(
        &self,
        q: &[f64],
        found: impl Fn(i32, &str, &Isometry3<f64>, &dyn ParryShape, (&str, &Isometry3<f64>, &dyn ParryShape)) -> T,
    ) -> Option<T> {
        let frames = self.arm.frames(q);
        let id = Isometry3::identity();
        // The links (each DH row's two segments) as capsules of their radius.
        for (k, (a, b, r)) in self.arm.link_segments(&frames).into_iter().enumerate() {
            if (b - a).norm() < 1e-9 || r <= 0.0 {
                continue;
            }
            let link = k / 2 + 1;
            let cap = Capsule::new(Point3::from(a), Point3::from(b), r);
            if let Some(o) = self.hits(&id, &cap) {
                return Some(found(4010 + link as i32, &format!("link {link}"), &id, &cap, o));
            }
            // The first links stand far from any target; the wrist and forearm may not.
            if let Some(t) = self.hits_target(&id, &cap) {
                return Some(found(4020 + link as i32, &format!("link {link}"), &id, &cap, t));
            }
        }
        let flange = frames.last().copied().unwrap_or(self.arm.base);
        if let Some(g) = &self.gripper {
            let tcp = flange * self.arm.tool;
            for (k, (name, pose, b)) in gripper_parts(g, &tcp).iter().enumerate() {
                if let Some(t) = self.hits_target(pose, b) {
                    return Some(found(4031 + k as i32, name, pose, b, t));
                }
                if let Some(o) = self.hits(pose, b) {
                    return Some(found(4041 + k as i32, name, pose, b, o));
                }
            }
        }
        for (k, ((a, b, r), part)) in self.arm.unmodelled_segments(&frames).into_iter().zip(&self.arm.file.unmodelled).enumerate() {
            let cap = Capsule::new(Point3::from(a), Point3::from(b), r);
            if let Some(o) = self.hits(&id, &cap) {
                return Some(found(4051 + k as i32, &part.name, &id, &cap, o));
            }
            if let Some(t) = self.hits_target(&id, &cap) {
                return Some(found(4061 + k as i32, &part.name, &id, &cap, t));
            }
        }
        None
    }

    /// Where the arm at `q` (radians) touches what its first contact names: the midpoint of
    /// the two closest points of the part and the thing (inside both when they overlap), for
    /// the viewer's marker of an alarm.
    pub fn contact_point(&self, q: &[f64]) -> Option<Vector3<f64>> {
        self.first_touch(q, |_, _, pa, sa, (_, pb, sb)| {
            parry3d_f64::query::contact(pa, sa, pb, sb, 0.0)
                .ok()
                .flatten()
                .map(|c| (c.point1.coords + c.point2.coords) / 2.0)
                .unwrap_or_else(|| pa.translation.vector)
        })
    }
}

impl PhysicalWorld for SceneWorld {
    fn contact(&self, q: &[f64]) -> Option<Contact> {
        self.first_touch(q, |code, part, _, _, (thing, _, _)| Contact { code, text: format!("{part} touched {thing}") })
    }
}
