//! Validity of a serial arm in a point-cloud scene (thesis §3.3.1): inside joint limits and
//! the workspace, every skeleton point farther than d_min + its link radius from the nearest
//! obstacle point (kiddo KD-tree, built once per scene), and no two non-adjacent links closer
//! than the sum of their radii. [`NaiveCloudChecker`] answers the same question with an
//! O(n_p) scan; tests require identical verdicts.

use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;
use nalgebra::Vector3;

use super::grid::DistanceGrid;
use super::lanes::{self, Segment};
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
            if !self.segments_pass(segs, mids) {
                return false;
            }
            self.points_clear(segs, &mut clear)
        })
    }

    /// The workspace and self-collision tests of [`Self::for_each_point`] on a configuration's
    /// link segments (those longer than 1e-9): true when they pass.
    fn segments_pass(&self, segs: &[Segment], mids: &mut Vec<(Vector3<f64>, f64)>) -> bool {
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
        true
    }

    /// The skeleton points of `segs` against the cloud, as in [`Self::for_each_point`].
    #[inline]
    fn points_clear(&self, segs: &[Segment], clear: &mut impl FnMut(&Vector3<f64>, f64) -> f64) -> bool {
        for (a, b, r) in segs.iter() {
            let (n, per_unit) = sample_steps(a, b, self.spacing);
            let mut k = 0;
            while k <= n {
                let slack = clear(&segment_point(a, b, k, n), *r);
                if slack < 0.0 {
                    return false;
                }
                k += steps_past(slack, per_unit);
            }
        }
        true
    }

    /// The index of the first configuration of `qs` (degrees, [`SerialChain::dof`] values
    /// each) that [`Self::for_each_point`] would reject, deciding them [`lanes::WIDTH`] at a
    /// time: their forward kinematics side by side ([`lanes::segments`], the same segments bit
    /// for bit), the joint limits, workspace and self-collision per lane, then
    /// `points(segs, passed, deferred)` for the skeleton points of the group's lanes: given
    /// each lane's segments and whether it passed those tests, it returns the first lane that
    /// is invalid (`deferred` is per-lane scratch).
    pub fn first_invalid_with(&self, qs: &[f64], mut points: impl FnMut(&[Vec<Segment>], &[bool], &mut Deferred) -> Option<usize>) -> Option<usize> {
        let dof = self.chain.dof();
        LANE_SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            let LaneScratch { segs, mids, deferred } = &mut *s;
            if dof == 0 || dof > lanes::MAX_JOINTS {
                return qs.chunks_exact(dof.max(1)).position(|q| {
                    segs[0] = self.segments_of(q);
                    points(&segs[..1], &[self.for_each_point(q, |_, _| f64::INFINITY)], deferred).is_some()
                });
            }
            for (g, group) in qs.chunks(lanes::WIDTH * dof).enumerate() {
                let m = group.len() / dof;
                let mut q_rad = [[0.0; lanes::WIDTH]; lanes::MAX_JOINTS];
                let mut passed = [true; lanes::WIDTH];
                for l in 0..m {
                    for j in 0..dof {
                        let v = group[l * dof + j].to_radians();
                        q_rad[j][l] = v;
                        let (lo, hi) = self.limits[j];
                        passed[l] &= v >= lo - 1e-9 && v <= hi + 1e-9;
                    }
                }
                lanes::segments(&self.chain, &self.dh_constants, &q_rad[..dof], m, segs);
                for l in 0..m {
                    if !passed[l] || !self.segments_pass(&segs[l], mids) {
                        // Lanes after an invalid one do not decide anything.
                        passed[l] = false;
                        if let Some(i) = points(&segs[..l], &passed[..l], deferred) {
                            return Some(g * lanes::WIDTH + i);
                        }
                        return Some(g * lanes::WIDTH + l);
                    }
                }
                if let Some(i) = points(&segs[..m], &passed[..m], deferred) {
                    return Some(g * lanes::WIDTH + i);
                }
            }
            None
        })
    }

    /// A configuration's link segments longer than 1e-9 (the slow path of long chains).
    fn segments_of(&self, q_deg: &[f64]) -> Vec<Segment> {
        let q: Vec<f64> = q_deg.iter().map(|v| v.to_radians()).collect();
        let mut frames = Vec::new();
        self.chain.frames_with(&self.dh_constants, &q, &mut frames);
        let mut segs = self.chain.link_segments(&frames);
        segs.retain(|(a, b, _)| (b - a).norm() > 1e-9);
        segs
    }
}

/// A segment's sample steps at spacing ≤ `spacing` (points at k/n for k in 0..=n) and the
/// steps per unit length, shrunk by 1e-12 so that [`steps_past`] never passes a point at or
/// beyond the slack for a rounding of its product.
#[inline]
fn sample_steps(a: &Vector3<f64>, b: &Vector3<f64>, spacing: f64) -> (usize, f64) {
    let len = (b - a).norm();
    let n = segment_steps(len, spacing);
    (n, n as f64 / len * (1.0 - 1e-12))
}

/// How far the walk along a segment moves on from a point with clearance `slack` (negative:
/// blocked, never asked): sample points strictly closer than `slack` are clear too, so the
/// next one to ask about is the first m with m·step ≥ slack, ⌈slack/step⌉ (a product, not a
/// division, per point); at zero slack, the next point.
#[inline]
fn steps_past(slack: f64, per_unit: f64) -> usize {
    if slack > 0.0 {
        segment_steps(slack * per_unit, 1.0)
    } else {
        1
    }
}

/// Per lane, the skeleton points (and their clearances) that a lane's point pass left to an
/// exact query.
pub type Deferred = [Vec<([f64; 3], f64)>; lanes::WIDTH];

/// Per-thread buffers of [`ArmInScene::first_invalid_with`].
#[derive(Default)]
struct LaneScratch {
    segs: [Vec<Segment>; lanes::WIDTH],
    mids: Vec<(Vector3<f64>, f64)>,
    deferred: Deferred,
}

thread_local! {
    static LANE_SCRATCH: std::cell::RefCell<LaneScratch> = std::cell::RefCell::new(LaneScratch::default());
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

    /// [`Self::is_valid`]'s verdicts on the configurations of `qs` in lanes
    /// ([`ArmInScene::first_invalid_with`]). The lanes' skeleton points are walked in lockstep,
    /// one point of every lane per round, so the grid reads of different lanes (cache misses,
    /// most of a check's time near obstacles) overlap instead of waiting on each other. Each
    /// point is decided by the grid where it can: cleared (lower bound above its clearance,
    /// and the next points within the slack with it, as in [`Self::is_valid`]) or, in the
    /// cells near the cloud whose code is the exact distance from their centre, proven
    /// blocked ([`DistanceGrid::upper_bound`] below the clearance); the KD-tree decides the
    /// rest afterwards, lane by lane in order, while no earlier lane is invalid. A point left
    /// to the KD-tree is not skipped past, as a clear one found by the KD-tree is not, so the
    /// points visited are those [`Self::is_valid`] visits and every verdict is the KD-tree's.
    fn first_invalid(&self, qs: &[f64]) -> Option<usize> {
        let Some(grid) = self.grid.as_ref().filter(|_| self.n_points > 0) else {
            return qs.chunks_exact(self.dim().max(1)).position(|q| !self.is_valid(q));
        };
        let one = std::num::NonZero::<usize>::MIN;
        let (d_min, spacing) = (self.arm.d_min, self.arm.spacing);
        self.arm.first_invalid_with(qs, |segs, passed, deferred| {
            /// Where a lane's walk stands: segment, its step count and steps per unit, next point.
            #[derive(Clone, Copy, Default)]
            struct Walk {
                seg: usize,
                n: usize,
                per_unit: f64,
                k: usize,
                active: bool,
                blocked: bool,
            }
            let m = segs.len();
            let mut walks = [Walk::default(); lanes::WIDTH];
            let start = |segs: &[Segment], seg: usize, w: &mut Walk| {
                let (a, b, _) = &segs[seg];
                (w.n, w.per_unit) = sample_steps(a, b, spacing);
                w.seg = seg;
                w.k = 0;
            };
            for l in 0..m {
                deferred[l].clear();
                walks[l].active = passed[l] && !segs[l].is_empty();
                if walks[l].active {
                    start(&segs[l], 0, &mut walks[l]);
                }
            }
            while walks[..m].iter().any(|w| w.active) {
                for l in 0..m {
                    let w = &mut walks[l];
                    if !w.active {
                        continue;
                    }
                    let (a, b, r) = &segs[l][w.seg];
                    let p = segment_point(a, b, w.k, w.n);
                    let lim = d_min + r;
                    let at = [p.x, p.y, p.z];
                    let slack = grid.lower_bound(&at) - lim;
                    w.k += if slack > 0.0 {
                        steps_past(slack, w.per_unit)
                    } else if grid.upper_bound(&at) < lim {
                        w.blocked = true;
                        // Lanes after a blocked one decide nothing.
                        walks[l..m].iter_mut().for_each(|w| w.active = false);
                        break;
                    } else if l == 0 {
                        // The group's first lane is decided first in any case: its undecided
                        // points go to the KD-tree at once, and a blocked one ends the group.
                        if self.tree.nearest_n_within::<SquaredEuclidean>(&at, lim * lim, one, false).is_empty() {
                            1
                        } else {
                            w.blocked = true;
                            walks[..m].iter_mut().for_each(|w| w.active = false);
                            break;
                        }
                    } else {
                        deferred[l].push((at, lim));
                        1
                    };
                    if w.k > w.n {
                        if w.seg + 1 == segs[l].len() {
                            w.active = false;
                        } else {
                            start(&segs[l], w.seg + 1, w);
                        }
                    }
                }
            }
            (0..m).find(|&l| {
                !passed[l]
                    || walks[l].blocked
                    || deferred[l].iter().any(|(at, lim)| !self.tree.nearest_n_within::<SquaredEuclidean>(at, lim * lim, one, false).is_empty())
            })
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
