//! Goal samplers of the reach-to-grasp planners: a TCP pose drawn in the object frame
//! ([`PoseSource`]), mapped to the world (thesis eq. 4, T_sample^0 = T_w^0 · T_sample^w ·
//! T_e^w, where T_e^w is the chain's flange → TCP tool transform used by the IK), then to
//! every IK solution.
//!
//! With the final approach of thesis chapter 5 the IK target is the grasp pose backed off
//! along its approach axis by `approach_offset` (twice the finger length); the grasp itself is
//! still the drawn pose, reached by a straight final motion.
//!
//! The registry entries of GR-RRT and IKBiRRT live here: the engine
//! ([`GoalRegionPlanner`]) plus a registered pose source.

use nalgebra::{Isometry3, Translation3};
use rand::RngCore;

use super::entry::{OwnSettings, PlannerEntry};
use super::goal_regions::{GoalRegionPlanner, GoalRegionSettings, GoalSampler};
use super::{GoalKind, Planner};
use crate::grasp::sampler::{pose_source, PoseSource};
use crate::robot::ik::IkSolver;

/// A [`GoalSampler`] for one object placed in a scene.
pub struct PoseGoalSampler<'a> {
    /// Pose source (object frame).
    pub source: Box<dyn PoseSource + 'a>,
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

/// A family of goal-region planners: the engine with the pose source `source`, answering to
/// `family` and, with `suffix`, to `family-<name>` (the source made with that name).
struct EngineEntry {
    family: &'static str,
    source: &'static str,
    suffix: bool,
}

impl PlannerEntry for EngineEntry {
    fn names(&self) -> Vec<String> {
        let mut v = vec![self.family.to_string()];
        if self.suffix {
            v.push(format!("{}-<wgr name>", self.family));
        }
        v
    }
    fn goal_kind(&self) -> GoalKind {
        GoalKind::Region
    }
    fn keys(&self) -> Vec<String> {
        GoalRegionSettings::keys()
    }
    fn build(&self, name: &str, own: &toml::Table) -> Option<Result<Box<dyn Planner>, (String, String)>> {
        let arg = if name == self.family {
            None
        } else if self.suffix {
            Some(name.strip_prefix(self.family)?.strip_prefix('-').filter(|w| !w.is_empty())?)
        } else {
            return None;
        };
        let poses = pose_source(self.source, arg)?;
        Some(
            GoalRegionSettings::from_table(own)
                .map(|settings| Box::new(GoalRegionPlanner { name: name.to_string(), settings, poses: Some(poses) }) as Box<dyn Planner>),
        )
    }
    fn check(&self, own: &toml::Table) -> Result<(), (String, String)> {
        GoalRegionSettings::from_table(own).map(drop)
    }
}

/// GR-RRT (thesis §3.2): the engine with the learned grasp regions.
pub fn gr_rrt_entry() -> Box<dyn PlannerEntry> {
    Box::new(EngineEntry { family: "gr-rrt", source: "grasp-regions", suffix: false })
}

/// GR-RRT-all (beyond the thesis): the engine with the grasp regions' draws accepted by their
/// estimated probability of success, learned from the map's failures as well.
pub fn gr_rrt_all_entry() -> Box<dyn PlannerEntry> {
    Box::new(EngineEntry { family: "gr-rrt-all", source: "grasp-regions-all", suffix: false })
}

/// IKBiRRT (Berenson et al. 2009): the engine with every shape WGR by volume (`ikbirrt`), or
/// one named WGR (`ikbirrt-bounding`, `ikbirrt-bounded`).
pub fn ikbirrt_entry() -> Box<dyn PlannerEntry> {
    Box::new(EngineEntry { family: "ikbirrt", source: "wgrs", suffix: true })
}
