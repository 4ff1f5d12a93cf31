//! The learned grasp knowledge of one object, as stored in the cache and used by the goal
//! samplers: graded map poses ([`MapRow`]), grasp regions with their mixtures and 6D bounds,
//! and the shape-based workspace goal regions (WGRs) of IKBiRRT.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::gmm::Gmm;
use super::mvbb::Obb;

/// Bumped whenever grading, map or learning code changes, so cached models are rebuilt.
pub const ALGORITHM_REVISION: u32 = 10;

/// One graded TCP pose of a graspability map (object frame). The harness stores maps as
/// Parquet (its columns are declared beside the cache, `reachgrasp::store::models`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// Where each angle's chart is centred (roll, pitch, yaw): the mixture and the bounds
    /// see `angle − origin` wrapped into [−π, π), so the chart's cut falls in the widest gap
    /// of the region's angles and no cluster of grasps straddles it.
    #[serde(default)]
    pub angle_origin: [f64; 3],
    /// The frame Q (quaternion i, j, k, w) the region's orientations are charted in: the
    /// mixture sees roll-pitch-yaw of Qᵀ·R, with Q's z the direction the region's closing axes
    /// avoid most, so the chart's gimbal lock (a closing axis along that z) lies where the
    /// region has no grasps.
    #[serde(default = "identity_chart")]
    pub chart: [f64; 4],
    /// The spread of the mixture's components at draw time (1: as fitted).
    #[serde(default = "unit_spread")]
    pub spread: f64,
}

fn unit_spread() -> f64 {
    1.0
}

fn identity_chart() -> [f64; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

/// The chart frame of a set of orientations (see [`GraspRegion::chart`]): z the eigenvector of
/// the closing axes' scatter with the smallest eigenvalue, x the one with the largest.
pub fn chart_frame(rotations: &[UnitQuaternion<f64>]) -> UnitQuaternion<f64> {
    let mut m = nalgebra::Matrix3::zeros();
    for r in rotations {
        let x = r * Vector3::x();
        m += x * x.transpose();
    }
    let e = m.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|a, b| e.eigenvalues[*a].total_cmp(&e.eigenvalues[*b]));
    let z: Vector3<f64> = e.eigenvectors.column(order[0]).into_owned();
    let x: Vector3<f64> = e.eigenvectors.column(order[2]).into_owned();
    let y = z.cross(&x);
    UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]))
}

/// The chart frame stored as quaternion coordinates (i, j, k, w).
pub fn frame_of(c: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(nalgebra::Quaternion::new(c[3], c[0], c[1], c[2]))
}

/// A map pose in a chart's 6D coordinates: position, then roll-pitch-yaw of Qᵀ·R, each angle
/// relative to its origin and wrapped into [−π, π).
pub fn chart_coords(frame: &UnitQuaternion<f64>, origin: [f64; 3], row: &MapRow) -> [f64; 6] {
    let (a, b, c) = (frame.inverse() * UnitQuaternion::from_euler_angles(row.roll, row.pitch, row.yaw)).euler_angles();
    [row.x, row.y, row.z, wrap_angle(a, origin[0]), wrap_angle(b, origin[1]), wrap_angle(c, origin[2])]
}

impl GraspRegion {
    /// A map pose in the region's 6D coordinates (what the mixture and the bounds see).
    pub fn chart_coords(&self, row: &MapRow) -> [f64; 6] {
        chart_coords(&self.chart_frame(), self.angle_origin, row)
    }

    /// Whether the TCP position `p` lies in the region's box (within `tol`).
    pub fn holds(&self, p: &Vector3<f64>, tol: f64) -> bool {
        let l = self.obb.local(p);
        (0..3).all(|k| l[k].abs() <= self.obb.half_extents[k] + tol)
    }

    /// The chart frame Q.
    pub fn chart_frame(&self) -> UnitQuaternion<f64> {
        frame_of(self.chart)
    }
}

/// `a − origin` wrapped into [−π, π).
pub fn wrap_angle(a: f64, origin: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    (a - origin + PI).rem_euclid(TAU) - PI
}

/// The centre of the chart for a set of angles: opposite the middle of the widest gap between
/// them on the circle (0 for no angles).
pub fn chart_origin(angles: &[f64]) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut a: Vec<f64> = angles.iter().map(|v| v.rem_euclid(TAU)).collect();
    a.sort_by(f64::total_cmp);
    let (Some(&first), Some(&last)) = (a.first(), a.last()) else { return 0.0 };
    // The gap that wraps from the largest angle round to the smallest, then the inner ones.
    let mut best = (first + TAU - last, last);
    for w in a.windows(2) {
        if w[1] - w[0] > best.0 {
            best = (w[1] - w[0], w[0]);
        }
    }
    let middle = best.1 + best.0 / 2.0;
    wrap_angle(middle + PI, 0.0)
}

impl GraspRegion {
    /// The number of components BIC chose, or None when its minimum lies at the largest K
    /// offered (the curve still falling there: no estimate, only a bound).
    pub fn components_estimate(&self) -> Option<usize> {
        let k = self.gmm.weights.len();
        let largest = self.bic.iter().map(|(k, _)| *k).max().unwrap_or(k);
        (self.bic.len() < 2 || k < largest).then_some(k)
    }

    /// Sum of the six bound widths: the region's weight.
    pub fn weight(&self) -> f64 {
        self.lo.iter().zip(&self.hi).map(|(l, h)| h - l).sum()
    }

    /// A TCP pose (object frame) from the region's mixture truncated to its 6D bounds.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Isometry3<f64> {
        let x = self.gmm.sample_truncated_scaled(&self.lo, &self.hi, self.spread, 200, rng);
        self.pose_of(x.as_slice())
    }

    /// The TCP pose (object frame) at chart coordinates `x`.
    pub fn pose_of(&self, x: &[f64]) -> Isometry3<f64> {
        let o = self.angle_origin;
        let local = UnitQuaternion::from_euler_angles(x[3] + o[0], x[4] + o[1], x[5] + o[2]);
        Isometry3::from_parts(Translation3::new(x[0], x[1], x[2]), self.chart_frame() * local)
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
    /// The model's graspability map indexed by region, for the sources that draw against it
    /// (GR-RRT-all, [`super::informed`]); built from the map when a study needs it, never
    /// stored.
    #[serde(skip)]
    pub index: Option<std::sync::Arc<super::map_index::MapIndex>>,
}

impl GraspModel {
    /// Draws a grasp pose (object frame): a region by weight, then its truncated mixture.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<Isometry3<f64>> {
        pick_weighted(&self.regions, GraspRegion::weight, rng).map(|r| r.sample(rng))
    }
}
