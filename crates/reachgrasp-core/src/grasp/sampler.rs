//! Where the reach-to-grasp planners' goal poses come from: a TCP pose drawn in the object
//! frame (the planner maps it to the world and to IK solutions,
//! [`crate::planner::pose_goals`]).
//!
//! * GR-RRT (thesis §3.2): a grasp region by weight, then its truncated mixture.
//! * IKBiRRT (Berenson et al. 2009): a workspace goal region by volume, then uniform.

use nalgebra::Isometry3;
use rand::RngCore;

use super::model::{pick_weighted, GraspModel, Wgr};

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
