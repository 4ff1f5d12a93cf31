//! Validity of a serial arm in a point-cloud scene (thesis §3.3.1): inside joint limits and
//! the workspace, every skeleton point farther than d_min + its link radius from the nearest
//! obstacle point (kiddo KD-tree, built once per scene), and no two non-adjacent links closer
//! than the sum of their radii. [`NaiveCloudChecker`] answers the same question with an
//! O(n_p) scan; tests require identical verdicts.

use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;
use nalgebra::Vector3;

use super::grid::DistanceGrid;
use super::ValidityChecker;
pub use crate::base::segment_distance;
use crate::robot::{segment_point, segment_steps, SerialChain};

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
    /// The chain's [`SerialChain::dh_constants`], computed once.
    dh_constants: Vec<nalgebra::Isometry3<f64>>,
}

impl ArmInScene {
    /// Builds the shared part of both checkers.
    pub fn new(chain: SerialChain, d_min: f64, spacing: f64, lo: [f64; 3], hi: [f64; 3]) -> Self {
        let limits = chain.limits();
        let dh_constants = chain.dh_constants();
        Self { chain, limits, d_min, spacing, lo, hi, dh_constants }
    }

    /// Whether `q_deg` is inside the joint limits, free of self-collision, and every skeleton
    /// point lies inside the workspace and is clear of the cloud by `clear(point, link
    /// radius)`: a negative value means blocked, a value s ≥ 0 that the point is clear and so
    /// is every point within s of it (the later sample points of the segment within s are
    /// not asked about). The verdict is the same as asking about every point. Stops at the
    /// first failure; the cheap tests (limits, workspace, self-collision) come first.
    /// Allocation-free after a thread's first call (its scratch is reused).
    pub fn for_each_point(&self, q_deg: &[f64], mut clear: impl FnMut(&Vector3<f64>, f64) -> f64) -> bool {
        SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            let Scratch { q, frames, segs, mids } = &mut *s;
            q.clear();
            q.extend(q_deg.iter().map(|v| v.to_radians()));
            if !self.limits.iter().zip(q.iter()).all(|((lo, hi), v)| *v >= lo - 1e-9 && *v <= hi + 1e-9) {
                return false;
            }
            self.chain.frames_with(&self.dh_constants, q, frames);
            self.chain.link_segments_into(frames, segs);
            segs.retain(|(a, b, _)| (b - a).norm() > 1e-9);
            // The points of `crate::robot::sample_segments` must all lie inside the workspace
            // (checked first: no query is spent on a configuration that leaves it). The box is
            // convex, so a segment's points are inside when its ends are.
            let inside = |p: &Vector3<f64>| (0..3).all(|k| p[k] >= self.lo[k] - 1e-9 && p[k] <= self.hi[k] + 1e-9);
            if !segs.iter().all(|(a, b, _)| inside(a) && inside(b)) {
                return false;
            }
            // Consecutive segments share a joint and the next pair shares a short offset link;
            // pairs three or more apart must keep their radii apart. The distance of the
            // midpoints less the half lengths bounds the segments' distance from below.
            mids.clear();
            mids.extend(segs.iter().map(|(a, b, r)| ((a + b) * 0.5, (b - a).norm() * 0.5 + r)));
            for i in 0..segs.len() {
                let (ai, bi, ri) = segs[i];
                let (mi, ei) = mids[i];
                for (j, &(mj, ej)) in mids.iter().enumerate().skip(i + 3) {
                    let reach = ei + ej;
                    if (mj - mi).norm_squared() > reach * reach {
                        continue;
                    }
                    let (aj, bj, rj) = segs[j];
                    if segment_distance(ai, bi, aj, bj) <= ri + rj {
                        return false;
                    }
                }
            }
            for (a, b, r) in segs.iter() {
                let n = segment_steps((b - a).norm(), self.spacing);
                // Steps per unit length, shrunk by 1e-12 so that the skip below never passes a
                // point at or beyond `slack` for a rounding of the product.
                let per_unit = n as f64 / (b - a).norm() * (1.0 - 1e-12);
                let mut k = 0;
                while k <= n {
                    let slack = clear(&segment_point(a, b, k, n), *r);
                    if slack < 0.0 {
                        return false;
                    }
                    // Sample points strictly closer than `slack` are clear too: the next m
                    // with m·step < slack, i.e. ⌈slack/step⌉ − 1 (a product, not a division,
                    // per point).
                    k += if slack > 0.0 { segment_steps(slack * per_unit, 1.0) } else { 1 };
                }
            }
            true
        })
    }
}

/// Per-thread buffers of [`ArmInScene::for_each_point`].
#[derive(Default)]
struct Scratch {
    q: Vec<f64>,
    frames: Vec<nalgebra::Isometry3<f64>>,
    segs: Vec<(Vector3<f64>, Vector3<f64>, f64)>,
    /// Per segment: midpoint, and half length plus radius.
    mids: Vec<(Vector3<f64>, f64)>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// The checker used by the planners: a KD-tree over the cloud, and optionally a
/// [`DistanceGrid`] in front of it that clears most skeleton points with one array read (the
/// verdicts are the KD-tree's either way: points the grid cannot clear go to the tree).
pub struct CloudChecker {
    /// Arm and limits.
    pub arm: ArmInScene,
    tree: ImmutableKdTree<f64, u64, 3, 32>,
    n_points: usize,
    grid: Option<DistanceGrid>,
}

/// Largest distance grid built for a scene (16 Mi cells of one byte); a finer cell would be
/// coarsened to fit.
pub const MAX_GRID_CELLS: usize = 1 << 24;

impl CloudChecker {
    /// Builds the KD-tree over `points` once (the reference backend, no grid).
    pub fn new(arm: ArmInScene, points: &[[f64; 3]]) -> Self {
        Self { arm, tree: ImmutableKdTree::new_from_slice(points), n_points: points.len(), grid: None }
    }

    /// The KD-tree and a distance grid with cells of `cell` units over the workspace.
    pub fn with_grid(arm: ArmInScene, points: &[[f64; 3]], cell: f64) -> Self {
        let kd = Self::new(arm, points);
        // Near the cloud, between the smallest and the largest clearance a link needs, the
        // cells' bounds are the exact distances from their centres (the KD-tree's nearest point).
        // (Which cells are refined only decides speed: every bound stays a lower bound.)
        let chain = &kd.arm.chain;
        let radii = || chain.file.link_radius.iter().chain(chain.tool_body.iter().map(|t| &t.2)).copied();
        let band = (kd.arm.d_min + radii().fold(f64::INFINITY, f64::min), kd.arm.d_min + radii().fold(0.0, f64::max));
        let exact = |c: &[f64; 3]| kd.tree.nearest_one::<SquaredEuclidean>(c).distance.sqrt();
        let grid = (!points.is_empty()).then(|| DistanceGrid::build_refined(points, kd.arm.lo, kd.arm.hi, cell, MAX_GRID_CELLS, band, &exact));
        Self { grid, ..kd }
    }

    /// The distance grid, if the checker has one.
    pub fn grid(&self) -> Option<&DistanceGrid> {
        self.grid.as_ref()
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
        if self.n_points == 0 {
            return self.arm.for_each_point(q, |_, _| f64::INFINITY);
        }
        let one = std::num::NonZero::<usize>::MIN;
        let d_min = self.arm.d_min;
        self.arm.for_each_point(q, |p, r| {
            let lim = d_min + r;
            let at = [p.x, p.y, p.z];
            if let Some(g) = &self.grid {
                let slack = g.lower_bound(&at) - lim;
                if slack > 0.0 {
                    return slack;
                }
            }
            // A bounded search ("any point within d_min + r?") prunes far more than a full
            // nearest-neighbour query: about 8x faster on the orchard cloud. It allocates
            // only when it finds a point, and then the configuration is invalid.
            if self.tree.nearest_n_within::<SquaredEuclidean>(&at, lim * lim, one, false).is_empty() {
                0.0
            } else {
                -1.0
            }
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
        self.arm.for_each_point(q, |p, r| {
            let lim = self.arm.d_min + r;
            if self.points.iter().all(|o| (o[0] - p.x).powi(2) + (o[1] - p.y).powi(2) + (o[2] - p.z).powi(2) > lim * lim) {
                0.0
            } else {
                -1.0
            }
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
