//! A planar serial arm of revolute joints (thesis Appendix I: 3 links, 3 DOF).
//!
//! Joint angles are in degrees; each is relative to the previous link, the first to the
//! world x axis. Forward kinematics gives the base and every joint/tip position in pixels.

use serde::{Deserialize, Serialize};

use crate::base::JointBounds;

/// A planar arm: base position, link lengths and joint ranges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanarArm {
    /// Base (first joint) position in map pixels, `[x, y]`.
    pub base: [f64; 2],
    /// Link lengths, pixels; one per joint.
    pub link_lengths: Vec<f64>,
    /// Joint ranges `[lo, hi]` in degrees, one per joint.
    pub joint_ranges_deg: Vec<[f64; 2]>,
}

impl PlanarArm {
    /// Number of joints (= links).
    pub fn dof(&self) -> usize {
        self.link_lengths.len()
    }

    /// The joint limits as a [`JointBounds`].
    pub fn bounds(&self) -> JointBounds {
        JointBounds { lo: self.joint_ranges_deg.iter().map(|r| r[0]).collect(), hi: self.joint_ranges_deg.iter().map(|r| r[1]).collect() }
    }

    /// Positions of the base, each joint and the tip (dof + 1 points), pixels.
    pub fn forward(&self, q_deg: &[f64]) -> Vec<[f64; 2]> {
        let mut pts = vec![[0.0; 2]; self.dof() + 1];
        let n = self.forward_into(q_deg, &mut pts).len();
        pts.truncate(n);
        pts
    }

    /// As [`Self::forward`] into `out` (at least dof + 1 long: a stack buffer in the hot loop);
    /// returns the filled prefix.
    pub fn forward_into<'a>(&self, q_deg: &[f64], out: &'a mut [[f64; 2]]) -> &'a [[f64; 2]] {
        let mut p = self.base;
        let mut theta = 0.0f64;
        out[0] = p;
        let mut n = 1;
        for (len, q) in self.link_lengths.iter().zip(q_deg) {
            theta += q.to_radians();
            p = [p[0] + len * theta.cos(), p[1] + len * theta.sin()];
            out[n] = p;
            n += 1;
        }
        &out[..n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_kinematics_by_hand() {
        let arm = PlanarArm { base: [10.0, 20.0], link_lengths: vec![100.0, 50.0, 20.0], joint_ranges_deg: vec![[-180.0, 180.0]; 3] };
        let p = arm.forward(&[90.0, -90.0, 180.0]);
        let expect = [[10.0, 20.0], [10.0, 120.0], [60.0, 120.0], [40.0, 120.0]];
        for (a, b) in p.iter().zip(expect.iter()) {
            assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9, "{a:?} vs {b:?}");
        }
        assert!(arm.bounds().contains(&[0.0, 180.0, -180.0]));
        assert!(!arm.bounds().contains(&[0.0, 180.1, 0.0]));
    }
}
