//! Grasp quality of a TCP pose relative to the object (thesis §2.6.2, Figs 15–16): close the
//! two fingers along the closing axis by ray casting, reject penetration or an empty grasp,
//! then grade force closure (contact angles against the friction angle atan μ, soft contacts)
//! and stability (distance from the centre of mass to the grasp line, normalised by the
//! finger width).
//!
//! The thesis does not publish its grade (Eizicovits & Berman 2014 give no weights). Ours
//! (force closure: Nguyen 1988, IJRR 7(3); stability distance: Kamon, Flash & Edelman 1996):
//! G = 0 for an invalid pose or α = max(α1, α2) ≥ φ; otherwise
//! G = w·(cos α − cos φ)/(1 − cos φ) + (1 − w)·(1 − min(SD / SD_max, 1)), w = 0.5: the first
//! term is the share of the friction cone's cosine margin left (1 for a force along the
//! normal, 0 on the cone's edge, flat near α = 0 like the normal-force share), with SD_max the
//! larger of the finger width and half the object's longest box edge (so a pan, wider than
//! any opening, can still be held by its rim). The reported stability is SD / finger width.
//! A grasp succeeds when G ≥ 0.7 (thesis §4.4).
//!
//! The contact points are those the fingers impose: where each pad's centre meets the object,
//! on the TCP's closing line (a pad that touches only with an edge closes on nothing), so SD
//! is the distance from the centre of mass to that line and grows with the TCP's offset along
//! the approach axis as much as across it (an apple held near the fingertips or the palm
//! grades lower, as the thesis's Bounded/Bounding rates imply; docs/RECONSTRUCTION.md).
//!
//! TCP frame: x is the closing axis (the fingers sit at ±x), z the approach direction, the TCP
//! at the centre of the open pads.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::query::{intersection_test, Ray, RayCast};
use parry3d_f64::shape::Cuboid;
use serde::{Deserialize, Serialize};

use super::object::{GraspObject, Gripper};

/// The grade threshold of a successful grasp (thesis §4.4).
pub const SUCCESS_GRADE: f64 = 0.7;
/// Weight of the force-closure term.
pub const FC_WEIGHT: f64 = 0.5;
/// How far a soft pad yields after its first contact, as a share of the finger width: the
/// depth of the contact patch.
pub const SOFT_DEPTH: f64 = 0.1;

/// Why a pose scored what it scored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GraspVerdict {
    /// Force closure; graded.
    Graded,
    /// The open gripper intersects the object (or the surface it stands on).
    Penetration,
    /// A finger closes on nothing at its centre (or touches only with an edge).
    Empty,
    /// Contact angles exceed the friction angle.
    NoForceClosure,
}

/// The evaluation of one pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GraspQuality {
    /// Grade in [0, 1].
    pub grade: f64,
    /// Verdict.
    pub verdict: GraspVerdict,
    /// Larger contact angle, radians (0 when not graded).
    pub max_contact_angle: f64,
    /// Stability distance normalised by the finger width (0 when not graded).
    pub stability: f64,
}

impl GraspQuality {
    fn zero(verdict: GraspVerdict) -> Self {
        Self { grade: 0.0, verdict, max_contact_angle: 0.0, stability: 0.0 }
    }

    /// Whether the grade reaches the success threshold.
    pub fn success(&self) -> bool {
        self.grade >= SUCCESS_GRADE
    }
}

/// The open gripper's solid parts at TCP pose `tcp`: the two fingers (at ∓x) and the palm
/// behind them, as (name, pose, box), in `tcp`'s frame of reference.
pub fn gripper_parts(g: &Gripper, tcp: &Isometry3<f64>) -> [(&'static str, Isometry3<f64>, Cuboid); 3] {
    let (half_open, t, w, l) = (g.max_opening / 2.0, g.finger_thickness, g.finger_width, g.finger_length);
    let finger = Cuboid::new(Vector3::new(t / 2.0, w / 2.0, l / 2.0));
    let palm = Cuboid::new(Vector3::new(half_open + t, w / 2.0, g.palm_depth / 2.0));
    let c = g.pad_centre_z();
    [
        ("finger-left", tcp * Isometry3::translation(-(half_open + t / 2.0), 0.0, c), finger),
        ("finger-right", tcp * Isometry3::translation(half_open + t / 2.0, 0.0, c), finger),
        ("palm", tcp * Isometry3::translation(0.0, 0.0, c - (l / 2.0 + g.palm_depth / 2.0)), palm),
    ]
}

/// Evaluates the TCP pose `tcp` given in the object frame.
pub fn evaluate(obj: &GraspObject, tcp: &Isometry3<f64>) -> GraspQuality {
    let g = &obj.gripper;
    let (half_open, w, l) = (g.max_opening / 2.0, g.finger_width, g.finger_length);
    let id = Isometry3::identity();
    // 1. The open gripper must not intersect the object: two fingers and the palm.
    for (_, pose, c) in &gripper_parts(g, tcp) {
        if intersection_test(pose, c, &id, obj.shape.as_ref()).unwrap_or(true) {
            return GraspQuality::zero(GraspVerdict::Penetration);
        }
        // The lowest corner of the box, against the surface the object stands on.
        let r = pose.rotation.to_rotation_matrix();
        let reach_down: f64 = (0..3).map(|k| r[(2, k)].abs() * c.half_extents[k]).sum();
        if obj.file.on_surface && pose.translation.vector.z - reach_down < 0.0 {
            return GraspQuality::zero(GraspVerdict::Penetration);
        }
    }
    // 2. Close each pad along the closing axis: a 3 × 3 grid of rays over the pad (across its
    //    width, and along its length at both ends and on the TCP's closing line). The first
    //    hit stops the (rigid) pad; the soft pad then yields by a thin depth (0.1 w). The
    //    contact is the one the finger imposes (thesis §2.6.2, Figs 15–16): where the pad's
    //    centre meets the object, on the TCP's closing line, with the surface normal there. A
    //    pad whose centre does not reach the object within that depth touches with an edge or
    //    a corner only, and closes on nothing at its centre.
    let x = tcp.rotation * Vector3::x();
    let contact = |side: f64| -> Option<(Vector3<f64>, Vector3<f64>)> {
        let dir = -x * side;
        let mut first = f64::INFINITY;
        let mut centre = None;
        let c = g.pad_centre_z();
        for iy in [-0.8, 0.0, 0.8] {
            for (iz, z) in [(-1, c - 0.8 * l / 2.0), (0, 0.0), (1, c + 0.8 * l / 2.0)] {
                let o = tcp * Point3::new(side * half_open, iy * w / 2.0, z);
                if let Some(h) = obj.shape.cast_ray_and_get_normal(&id, &Ray::new(o, dir), 2.0 * half_open, true) {
                    if iy == 0.0 && iz == 0 {
                        centre = Some((h.time_of_impact, o.coords + dir * h.time_of_impact, h.normal));
                    }
                    first = first.min(h.time_of_impact);
                }
            }
        }
        let (toi, p, cn) = centre?;
        if toi > first + SOFT_DEPTH * w {
            return None;
        }
        Some((p, cn))
    };
    let (Some((p1, n1)), Some((p2, n2))) = (contact(-1.0), contact(1.0)) else {
        return GraspQuality::zero(GraspVerdict::Empty);
    };
    if (p2 - p1).norm() < 1e-9 {
        return GraspQuality::zero(GraspVerdict::Empty);
    }
    // 3. Force closure and stability.
    let u = (p2 - p1).normalize();
    let a1 = (-n1).dot(&u).clamp(-1.0, 1.0).acos();
    let a2 = n2.dot(&u).clamp(-1.0, 1.0).acos();
    let phi = obj.file.friction.atan();
    let fca = a1.max(a2);
    if fca >= phi {
        return GraspQuality { grade: 0.0, verdict: GraspVerdict::NoForceClosure, max_contact_angle: fca, stability: 0.0 };
    }
    let sd = (obj.com - p1).cross(&u).norm();
    let (lo, hi) = obj.aabb();
    let sd_max = w.max((hi - lo).max() / 2.0);
    let fc = (fca.cos() - phi.cos()) / (1.0 - phi.cos());
    let grade = (FC_WEIGHT * fc + (1.0 - FC_WEIGHT) * (1.0 - (sd / sd_max).min(1.0))).clamp(0.0, 1.0);
    GraspQuality { grade, verdict: GraspVerdict::Graded, max_contact_angle: fca, stability: sd / w }
}
