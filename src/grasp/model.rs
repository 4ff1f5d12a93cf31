//! The learned grasp knowledge of one object, as stored in the cache and used by the goal
//! samplers: graded map poses ([`MapRow`]), grasp regions with their mixtures and 6D bounds,
//! and the shape-based workspace goal regions (WGRs) of IKBiRRT.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::gmm::Gmm;
use super::mvbb::Obb;

/// Bumped whenever grading, map or learning code changes, so cached models are rebuilt.
pub const ALGORITHM_REVISION: u32 = 7;

crate::row_schema! {
    /// One graded TCP pose of a graspability map (object frame).
    pub struct MapRow {
        /// TCP x.
        pub x: f64,
        /// TCP y.
        pub y: f64,
        /// TCP z.
        pub z: f64,
        /// Roll (about fixed x), radians.
        pub roll: f64,
        /// Pitch (about fixed y), radians.
        pub pitch: f64,
        /// Yaw (about fixed z), radians.
        pub yaw: f64,
        /// Grade in [0, 1].
        pub grade: f64,
        /// Grade ≥ 0.7.
        pub success: bool,
        /// `graded`, `penetration`, `empty`, `no_force_closure`.
        pub verdict: String,
    }
}

/// A grasp region: its box of TCP positions, 6D bounds and mixture.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GraspRegion {
    /// Box around the region's successful TCP positions.
    pub obb: Obb,
    /// Lower 6D bounds (x, y, z, roll, pitch, yaw).
    pub lo: [f64; 6],
    /// Upper 6D bounds.
    pub hi: [f64; 6],
    /// Successful poses in the region.
    pub n_poses: usize,
    /// Mixture over the 6D poses (components chosen by BIC).
    pub gmm: Gmm,
    /// BIC per number of components tried.
    pub bic: Vec<(usize, f64)>,
}

impl GraspRegion {
    /// Sum of the six bound widths: the region's weight.
    pub fn weight(&self) -> f64 {
        self.lo.iter().zip(&self.hi).map(|(l, h)| h - l).sum()
    }

    /// A TCP pose (object frame) from the region's mixture truncated to its 6D bounds.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Isometry3<f64> {
        let x = self.gmm.sample_truncated(&self.lo, &self.hi, 200, rng);
        Isometry3::from_parts(Translation3::new(x[0], x[1], x[2]), UnitQuaternion::from_euler_angles(x[3], x[4], x[5]))
    }
}

/// One of `items` drawn with probability ∝ `weight` (one uniform draw); `None` when there is
/// nothing to draw or no positive total weight.
pub fn pick_weighted<'a, T, R: Rng + ?Sized>(items: &'a [T], weight: impl Fn(&T) -> f64, rng: &mut R) -> Option<&'a T> {
    let total: f64 = items.iter().map(&weight).sum();
    if items.is_empty() || total.is_nan() || total <= 0.0 {
        return None;
    }
    let mut u = rng.random::<f64>() * total;
    items
        .iter()
        .find(|x| {
            u -= weight(x);
            u <= 0.0
        })
        .or(items.last())
}

/// A workspace goal region (Berenson et al. 2009): reference frame T_w^0 (object frame here)
/// and bounds B^w on (x, y, z, roll, pitch, yaw).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Wgr {
    /// Name.
    pub name: String,
    /// Reference frame: centre and axes (columns).
    pub frame: Obb,
    /// Lower bounds in the frame.
    pub lo: [f64; 6],
    /// Upper bounds.
    pub hi: [f64; 6],
}

impl Wgr {
    /// Volume of the position bounds (WGRs are chosen with probability ∝ volume).
    pub fn volume(&self) -> f64 {
        (0..3).map(|k| self.hi[k] - self.lo[k]).product()
    }

    /// A uniform sample T_sample^w mapped to the object frame: T_w · T_sample.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Isometry3<f64> {
        let v: Vec<f64> = (0..6).map(|k| self.lo[k] + (self.hi[k] - self.lo[k]) * rng.random::<f64>()).collect();
        let ax = self.frame.axes;
        let rot = nalgebra::Rotation3::from_basis_unchecked(&[Vector3::from(ax[0]), Vector3::from(ax[1]), Vector3::from(ax[2])]);
        let tw = Isometry3::from_parts(Translation3::from(Vector3::from(self.frame.center)), UnitQuaternion::from_rotation_matrix(&rot));
        tw * Isometry3::from_parts(Translation3::new(v[0], v[1], v[2]), UnitQuaternion::from_euler_angles(v[3], v[4], v[5]))
    }
}

/// Everything learned for one object.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GraspModel {
    /// Object name.
    pub object: String,
    /// Hash of the inputs (object and gripper files, settings, crate version).
    pub input_key: String,
    /// Poses in the map.
    pub map_size: usize,
    /// Successful poses.
    pub map_successes: usize,
    /// Grasp regions.
    pub regions: Vec<GraspRegion>,
    /// Shape-based WGRs for IKBiRRT.
    pub wgrs: Vec<Wgr>,
}

impl GraspModel {
    /// Draws a grasp pose (object frame): a region by weight, then its truncated mixture.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<Isometry3<f64>> {
        pick_weighted(&self.regions, GraspRegion::weight, rng).map(|r| r.sample(rng))
    }
}
