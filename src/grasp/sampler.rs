//! Goal samplers of the reach-to-grasp planners: a TCP pose drawn in the object frame, mapped
//! to the world (thesis eq. 4, T_sample^0 = T_w^0 · T_sample^w · T_e^w, where T_e^w is the
//! chain's flange → TCP tool transform used by the IK), then to every IK solution.
//!
//! * GR-RRT (thesis §3.2): a grasp region by weight, then its truncated mixture.
//! * IKBiRRT (Berenson et al. 2009): a workspace goal region by volume, then uniform.
//!
//! With the final approach of thesis chapter 5 the IK target is the grasp pose backed off
//! along its approach axis by `approach_offset` (twice the finger length); the grasp itself is
//! still the drawn pose, reached by a straight final motion.

use nalgebra::{Isometry3, Translation3};
use rand::RngCore;

use super::learn::{pick_weighted, GraspModel, Wgr};
use crate::planner::goal_regions::GoalSampler;
use crate::robot::ik::IkSolver;

/// Where goal poses come from.
#[derive(Debug, Clone, Copy)]
pub enum GoalSource<'a> {
    /// GR-RRT: the learned grasp regions.
    GraspRegions(&'a GraspModel),
    /// IKBiRRT: these WGRs, chosen with probability ∝ volume.
    Wgrs(&'a [Wgr]),
}

impl GoalSource<'_> {
    /// One TCP pose in the object frame, or `None` when there is nothing to sample.
    pub fn draw(&self, rng: &mut dyn RngCore) -> Option<Isometry3<f64>> {
        match self {
            Self::GraspRegions(m) => m.sample(rng),
            Self::Wgrs(w) => pick_weighted(w, Wgr::volume, rng).map(|g| g.sample(rng)),
        }
    }
}

/// A [`GoalSampler`] for one object placed in a scene.
pub struct PoseGoalSampler<'a> {
    /// Pose source.
    pub source: GoalSource<'a>,
    /// The object frame in the world.
    pub object_pose: Isometry3<f64>,
    /// IK of the scene's arm (its tool transform is T_e^w).
    pub ik: &'a IkSolver,
    /// Back-off of the IK target along the approach axis (0 = plan to the grasp itself).
    pub approach_offset: f64,
}

impl PoseGoalSampler<'_> {
    /// The world TCP pose the planner must reach for the object-frame grasp `grasp`.
    pub fn ik_target(&self, grasp: &Isometry3<f64>) -> Isometry3<f64> {
        self.object_pose * grasp * Translation3::new(0.0, 0.0, -self.approach_offset)
    }
}

impl GoalSampler for PoseGoalSampler<'_> {
    fn sample_goals(&mut self, rng: &mut dyn RngCore, out: &mut Vec<Vec<f64>>) {
        let Some(g) = self.source.draw(rng) else { return };
        let target = self.ik_target(&g);
        out.extend(self.ik.solve(&target).into_iter().map(|q| q.into_iter().map(f64::to_degrees).collect()));
    }
}
