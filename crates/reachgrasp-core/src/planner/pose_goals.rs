//! Goal samplers of the reach-to-grasp planners: a TCP pose drawn in the object frame
//! ([`GoalSource`]), mapped to the world (thesis eq. 4, T_sample^0 = T_w^0 · T_sample^w ·
//! T_e^w, where T_e^w is the chain's flange → TCP tool transform used by the IK), then to
//! every IK solution.
//!
//! With the final approach of thesis chapter 5 the IK target is the grasp pose backed off
//! along its approach axis by `approach_offset` (twice the finger length); the grasp itself is
//! still the drawn pose, reached by a straight final motion.

use nalgebra::{Isometry3, Translation3};
use rand::RngCore;

use super::goal_regions::GoalSampler;
use crate::grasp::model::GraspModel;
use crate::grasp::sampler::GoalSource;
use crate::robot::ik::IkSolver;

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

/// A reach-to-grasp planner: the goal-region engine with one of two goal sources.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReachAlgorithm {
    /// Grasp regions (thesis §3.2).
    GrRrt,
    /// IKBiRRT over every shape WGR (`None`) or the named one.
    IkBiRrt(Option<String>),
}

impl ReachAlgorithm {
    /// The names an experiment file may use.
    pub const KNOWN: &'static str = "gr-rrt, ikbirrt, ikbirrt-<wgr name>";

    /// The experiment-file (and result-row) name.
    pub fn name(&self) -> String {
        match self {
            Self::GrRrt => "gr-rrt".into(),
            Self::IkBiRrt(None) => "ikbirrt".into(),
            Self::IkBiRrt(Some(w)) => format!("ikbirrt-{w}"),
        }
    }

    /// Parses an experiment-file name.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "gr-rrt" => Some(Self::GrRrt),
            "ikbirrt" => Some(Self::IkBiRrt(None)),
            _ => s.strip_prefix("ikbirrt-").filter(|w| !w.is_empty()).map(|w| Self::IkBiRrt(Some(w.to_string()))),
        }
    }

    /// The WGR this planner is restricted to, if any.
    pub fn wgr(&self) -> Option<&str> {
        match self {
            Self::IkBiRrt(Some(w)) => Some(w),
            _ => None,
        }
    }

    /// Where this planner's goal poses come from in `model`. A named WGR the model lacks
    /// gives an empty source (experiments check the name when loading).
    pub fn goal_source<'m>(&self, model: &'m GraspModel) -> GoalSource<'m> {
        let wgrs = &model.wgrs;
        match self {
            Self::GrRrt => GoalSource::GraspRegions(model),
            Self::IkBiRrt(Some(w)) => GoalSource::Wgrs(wgrs.iter().position(|g| &g.name == w).map_or(&[], |i| &wgrs[i..=i])),
            Self::IkBiRrt(None) => GoalSource::Wgrs(wgrs),
        }
    }
}
