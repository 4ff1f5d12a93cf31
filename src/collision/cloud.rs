//! Validity of a serial arm in a point-cloud scene (thesis §3.3.1): inside joint limits and
//! the workspace, every skeleton point farther than d_min + its link radius from the nearest
//! obstacle point (kiddo KD-tree, built once per scene), and no two non-adjacent links closer
//! than the sum of their radii. [`NaiveCloudChecker`] answers the same question with an
//! O(n_p) scan; tests require identical verdicts.

use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;
use nalgebra::Vector3;

use super::ValidityChecker;
pub use crate::base::segment_distance;
use crate::robot::SerialChain;

/// What both checkers share: the arm, clearance and workspace.
#[derive(Debug, Clone)]
pub struct ArmInScene {
    /// The arm (base placed in the scene).
    pub chain: SerialChain,
    /// Joint limits in radians (cached: the hot loop checks them on every call).
    limits: Vec<(f64, f64)>,
    /// d_min.
    pub d_min: f64,
    /// Skeleton spacing (derived from d_min).
    pub spacing: f64,
    /// Workspace min corner.
    pub lo: [f64; 3],
    /// Workspace max corner.
    pub hi: [f64; 3],
}

impl ArmInScene {
    /// Builds the shared part of both checkers.
    pub fn new(chain: SerialChain, d_min: f64, spacing: f64, lo: [f64; 3], hi: [f64; 3]) -> Self {
        let limits = chain.limits();
        Self { chain, limits, d_min, spacing, lo, hi }
    }

    /// Skeleton points (with radii) for `q_deg`, or `None` when the configuration violates the
    /// joint limits, the workspace or self-collision. Frames are computed once per call.
    fn skeleton_if_plausible(&self, q_deg: &[f64]) -> Option<Vec<(Vector3<f64>, f64)>> {
        let q: Vec<f64> = q_deg.iter().map(|v| v.to_radians()).collect();
        if !self.limits.iter().zip(&q).all(|((lo, hi), v)| *v >= lo - 1e-9 && *v <= hi + 1e-9) {
            return None;
        }
        let segs: Vec<(Vector3<f64>, Vector3<f64>, f64)> =
            self.chain.link_segments(&self.chain.frames(&q)).into_iter().filter(|(a, b, _)| (b - a).norm() > 1e-9).collect();
        // Consecutive segments share a joint and the next pair shares a short offset link;
        // pairs three or more apart must keep their radii apart.
        for i in 0..segs.len() {
            for j in i + 3..segs.len() {
                if segment_distance(segs[i].0, segs[i].1, segs[j].0, segs[j].1) <= segs[i].2 + segs[j].2 {
                    return None;
                }
            }
        }
        let pts = crate::robot::sample_segments(&segs, self.spacing);
        let inside = |p: &Vector3<f64>| (0..3).all(|k| p[k] >= self.lo[k] - 1e-9 && p[k] <= self.hi[k] + 1e-9);
        pts.iter().all(|(p, _)| inside(p)).then_some(pts)
    }
}

/// The KD-tree checker used by the planners.
pub struct CloudChecker {
    /// Arm and limits.
    pub arm: ArmInScene,
    tree: ImmutableKdTree<f64, u64, 3, 32>,
    n_points: usize,
}

impl CloudChecker {
    /// Builds the KD-tree over `points` once.
    pub fn new(arm: ArmInScene, points: &[[f64; 3]]) -> Self {
        Self { arm, tree: ImmutableKdTree::new_from_slice(points), n_points: points.len() }
    }

    /// Points in the cloud.
    pub fn len(&self) -> usize {
        self.n_points
    }

    /// Whether the cloud is empty.
    pub fn is_empty(&self) -> bool {
        self.n_points == 0
    }
}

impl ValidityChecker for CloudChecker {
    fn dim(&self) -> usize {
        self.arm.chain.dof()
    }

    fn is_valid(&self, q: &[f64]) -> bool {
        let Some(pts) = self.arm.skeleton_if_plausible(q) else { return false };
        if self.n_points == 0 {
            return true;
        }
        // A bounded search ("any point within d_min + r?") prunes far more than a full
        // nearest-neighbour query: about 8x faster on the orchard cloud.
        let one = std::num::NonZero::new(1).expect("1 is not zero");
        pts.iter().all(|(p, r)| {
            let lim = self.arm.d_min + r;
            self.tree.nearest_n_within::<SquaredEuclidean>(&[p.x, p.y, p.z], lim * lim, one, false).is_empty()
        })
    }
}

/// The O(n_p) reference checker.
pub struct NaiveCloudChecker {
    /// Arm and limits.
    pub arm: ArmInScene,
    points: Vec<[f64; 3]>,
}

impl NaiveCloudChecker {
    /// Keeps a copy of the cloud.
    pub fn new(arm: ArmInScene, points: &[[f64; 3]]) -> Self {
        Self { arm, points: points.to_vec() }
    }
}

impl ValidityChecker for NaiveCloudChecker {
    fn dim(&self) -> usize {
        self.arm.chain.dof()
    }

    fn is_valid(&self, q: &[f64]) -> bool {
        let Some(pts) = self.arm.skeleton_if_plausible(q) else { return false };
        pts.iter().all(|(p, r)| {
            let lim = self.arm.d_min + r;
            self.points.iter().all(|o| (o[0] - p.x).powi(2) + (o[1] - p.y).powi(2) + (o[2] - p.z).powi(2) > lim * lim)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distance_cases() {
        let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        assert!((segment_distance(v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 1.0), v(1.0, 1.0, 1.0)) - 2f64.sqrt()).abs() < 1e-12);
        assert!(segment_distance(v(0.0, 0.0, 0.0), v(2.0, 2.0, 0.0), v(0.0, 2.0, 0.0), v(2.0, 0.0, 0.0)) < 1e-12);
        assert!((segment_distance(v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(3.0, 0.0, 0.0), v(4.0, 0.0, 0.0)) - 2.0).abs() < 1e-12);
        assert!((segment_distance(v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0), v(-1.0, 1.0, 0.0), v(1.0, 1.0, 0.0)) - 1.0).abs() < 1e-12);
    }
}
