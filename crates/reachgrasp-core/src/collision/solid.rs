//! One known solid beside another checker: the target object a reach-to-grasp planner is told
//! about, as its exact shape rather than as cloud points (beyond the thesis, its ch. 6: "the
//! planning algorithm must account for gripper-object collisions").
//!
//! A configuration is valid when the base checker says so *and* the arm's links (capsules of
//! their radius) and the tool's solid parts (boxes in the TCP frame: the open gripper's
//! fingers and palm) keep `clearance` from the solid. The space between the open pads is not
//! a part of the tool, so the object may fill it: that is the volume the pads close on.
//!
//! The clearance inflates each part (a capsule's radius, a box's half extents) and the test is
//! parry's exact intersection of the inflated part with the solid: a box's inflation is a
//! slightly larger box, never smaller than the rounded one it stands for.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::query::intersection_test;
use parry3d_f64::shape::{Capsule, Cuboid, SharedShape};

use super::ValidityChecker;
use crate::robot::SerialChain;

/// A checker that adds one known solid to another checker's verdict.
pub struct WithSolid<C> {
    base: C,
    chain: SerialChain,
    /// The tool's solid parts in the TCP frame, already inflated by the clearance.
    parts: Vec<(Isometry3<f64>, Cuboid)>,
    solid_pose: Isometry3<f64>,
    solid: SharedShape,
    clearance: f64,
}

impl<C> WithSolid<C> {
    /// `base`'s verdict and clearance `clearance` between `solid` (placed at `solid_pose` in
    /// the world) and both the links of `chain` (its tool transform is flange → TCP) and the
    /// tool's boxes `parts` (poses in the TCP frame).
    pub fn new(base: C, chain: SerialChain, parts: &[(Isometry3<f64>, Cuboid)], solid_pose: Isometry3<f64>, solid: SharedShape, clearance: f64) -> Self {
        let grow = Vector3::repeat(clearance.max(0.0));
        let parts = parts.iter().map(|(p, c)| (*p, Cuboid::new(c.half_extents + grow))).collect();
        Self { base, chain, parts, solid_pose, solid, clearance: clearance.max(0.0) }
    }

    /// The checker underneath.
    pub fn base(&self) -> &C {
        &self.base
    }

    /// Whether the links and the tool's parts at `q_deg` keep the clearance from the solid
    /// (the base checker is not asked). Allocation-free after a thread's first call: it runs
    /// once per collision check.
    pub fn clear_of_solid(&self, q_deg: &[f64]) -> bool {
        SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            let Scratch { q, frames, segs } = &mut *s;
            q.clear();
            q.extend(q_deg.iter().map(|v| v.to_radians()));
            self.chain.frames_into(q, frames);
            self.chain.link_segments_into(frames, segs);
            let hits = |pose: &Isometry3<f64>, shape: &dyn parry3d_f64::shape::Shape| {
                // An unsupported pair counts as a contact: the checker never says "free" by default.
                intersection_test(pose, shape, &self.solid_pose, self.solid.as_ref()).unwrap_or(true)
            };
            let id = Isometry3::identity();
            for (a, b, r) in segs.iter() {
                if (b - a).norm() < 1e-9 || *r <= 0.0 {
                    continue;
                }
                if hits(&id, &Capsule::new(Point3::from(*a), Point3::from(*b), r + self.clearance)) {
                    return false;
                }
            }
            let tcp = frames.last().copied().unwrap_or(self.chain.base) * self.chain.tool;
            !self.parts.iter().any(|(p, c)| hits(&(tcp * p), c))
        })
    }
}

/// Per-thread buffers of [`WithSolid::clear_of_solid`].
#[derive(Default)]
struct Scratch {
    q: Vec<f64>,
    frames: Vec<Isometry3<f64>>,
    segs: Vec<(Vector3<f64>, Vector3<f64>, f64)>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

impl<C: ValidityChecker> ValidityChecker for WithSolid<C> {
    fn dim(&self) -> usize {
        self.base.dim()
    }

    /// The base checker first (it rejects most invalid configurations, and cheaply).
    fn is_valid(&self, q: &[f64]) -> bool {
        self.base.is_valid(q) && self.clear_of_solid(q)
    }

    /// The base checker's lanes, then the solid for the configurations before its first
    /// invalid one, in order.
    fn first_invalid(&self, qs: &[f64]) -> Option<usize> {
        let base = self.base.first_invalid(qs);
        let dim = self.dim().max(1);
        let before = base.map_or(qs.len() / dim, |i| i);
        qs.chunks_exact(dim).take(before).position(|q| !self.clear_of_solid(q)).or(base)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d_f64::shape::Ball;

    /// Valid everywhere.
    struct Free;
    impl ValidityChecker for Free {
        fn dim(&self) -> usize {
            6
        }
        fn is_valid(&self, _: &[f64]) -> bool {
            true
        }
    }

    fn up6() -> SerialChain {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let layout = crate::base::Layout::new(&root);
        SerialChain::by_name(&layout, "up6").expect("the UP6 robot file")
    }

    #[test]
    fn a_ball_at_the_tcp_blocks_the_tool_box_and_clearance_reaches_it() {
        let mut chain = up6();
        chain.tool = Isometry3::translation(0.0, 0.0, 150.0);
        let q = [0.0, 0.0, 0.0, 0.0, -90.0, 0.0];
        let qr: Vec<f64> = q.iter().map(|v: &f64| v.to_radians()).collect();
        let tcp = chain.tcp(&qr);
        // One 10 mm box centred on the TCP; a 5 mm ball 30 mm ahead of it along the TCP z axis.
        let parts = [(Isometry3::identity(), Cuboid::new(Vector3::repeat(10.0)))];
        let ball_at = |d: f64| tcp * Isometry3::translation(0.0, 0.0, d);
        let ball = SharedShape::new(Ball::new(5.0));
        let free = WithSolid::new(Free, chain.clone(), &parts, ball_at(30.0), ball.clone(), 0.0);
        assert!(free.is_valid(&q), "15 mm between the box's face and the ball's surface");
        let near = WithSolid::new(Free, chain.clone(), &parts, ball_at(30.0), ball.clone(), 16.0);
        assert!(!near.is_valid(&q), "a 16 mm clearance reaches the ball 15 mm away");
        let inside = WithSolid::new(Free, chain, &parts, ball_at(12.0), ball, 0.0);
        assert!(!inside.is_valid(&q), "the ball overlaps the box");
    }
}
