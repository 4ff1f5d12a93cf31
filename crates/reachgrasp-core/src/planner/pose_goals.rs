//! Goal samplers of the reach-to-grasp planners: a TCP pose drawn in the object frame
//! ([`PoseSource`]), mapped to the world (thesis eq. 4, T_sample^0 = T_w^0 · T_sample^w ·
//! T_e^w, where T_e^w is the chain's flange → TCP tool transform used by the IK), then to
//! every IK solution.
//!
//! With the final approach of thesis chapter 5 the IK target is the grasp pose backed off
//! along its approach axis by `approach_offset` (twice the finger length); the grasp itself is
//! still the drawn pose, reached by a straight final motion ([`straight_approach`]). In the
//! object-aware reach (beyond the thesis) the sampler checks that motion itself
//! ([`ApproachCheck`]) and refuses a goal whose approach is blocked, so the planner only
//! ever ends at a goal it can finish from.
//!
//! The registry entries of GR-RRT and IKBiRRT live here: the engine
//! ([`GoalRegionPlanner`]) plus a registered pose source.

use nalgebra::{Isometry3, Translation3};
use rand::{Rng, RngCore};

use crate::collision::{CountingChecker, MotionValidator, ValidityChecker};

use super::entry::{OwnSettings, PlannerEntry, SettingError};
use super::goal_regions::{GoalRegionPlanner, GoalRegionSettings};
use super::{GoalKind, GoalSampler, Planner};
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
    /// The planner's own check of each goal's straight approach (`None`: not checked).
    pub approach_check: Option<ApproachCheck<'a>>,
    /// The object whose grade a goal configuration's grasp gets, for a planner whose cost
    /// counts it ([`GoalSampler::grade`]; `None`: ungraded).
    pub grader: Option<&'a crate::grasp::object::GraspObject>,
}

/// How a [`PoseGoalSampler`] checks a goal's straight approach over `approach_offset`: in
/// steps of at most `step` (scene units) through `checker`, the motions between the steps at
/// `resolution_deg`. Its CD calls are the planner's (the caller adds them to the plan's).
pub struct ApproachCheck<'a> {
    /// Counts every check of the approaches.
    pub checker: CountingChecker<'a, dyn ValidityChecker + 'a>,
    /// Spacing of the approach's waypoints along the approach axis.
    pub step: f64,
    /// Resolution of the motion checks between waypoints, degrees.
    pub resolution_deg: f64,
    /// Goal configurations refused because their approach was blocked.
    pub refused: u64,
}

impl<'a> ApproachCheck<'a> {
    /// A check through `checker` with no call counted and nothing refused yet.
    pub fn new(checker: &'a (dyn ValidityChecker + 'a), step: f64, resolution_deg: f64) -> Self {
        Self { checker: CountingChecker::new(checker), step, resolution_deg, refused: 0 }
    }
}

/// The straight approach from configuration `from_deg` (degrees): the TCP of `ik`'s chain
/// moved `distance` along its approach (z) axis in steps of at most `step`, each solved by IK
/// nearest the previous configuration (a redundant arm's free joint held) and checked, with
/// the motion between, by `mv`. `None` when a step has no solution within 15° of the previous
/// one on every joint (another IK branch is not a straight approach) or collides.
pub fn straight_approach<V: ValidityChecker + ?Sized>(
    ik: &IkSolver,
    from_deg: &[f64],
    distance: f64,
    step: f64,
    mv: &MotionValidator<'_, '_, V>,
) -> Option<Vec<Vec<f64>>> {
    let start = ik.chain().tcp(&from_deg.iter().map(|v| v.to_radians()).collect::<Vec<_>>());
    let n = (distance / step).ceil().max(1.0) as usize;
    let mut prev = from_deg.to_vec();
    let mut out = Vec::with_capacity(n);
    for k in 1..=n {
        let pose = start * Translation3::new(0.0, 0.0, distance * k as f64 / n as f64);
        // A redundant arm keeps its free joint: the approach moves the other joints.
        let solutions = match ik.redundancy() {
            Some(f) => ik.solve_free(&pose, prev[f.joint].to_radians()),
            None => ik.solve(&pose),
        };
        let best = solutions
            .into_iter()
            .map(|q| q.iter().map(|v| v.to_degrees()).collect::<Vec<f64>>())
            .map(|q| (q.iter().zip(&prev).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max), q))
            .min_by(|a, b| a.0.total_cmp(&b.0))?;
        if best.0 > 15.0 || !mv.check_step(&prev, &best.1) {
            return None;
        }
        prev = best.1.clone();
        out.push(best.1);
    }
    Some(out)
}

impl PoseGoalSampler<'_> {
    /// The world TCP pose the planner must reach for the object-frame grasp `grasp`.
    pub fn ik_target(&self, grasp: &Isometry3<f64>) -> Isometry3<f64> {
        self.object_pose * grasp * Translation3::new(0.0, 0.0, -self.approach_offset)
    }

    /// The object-frame grasp a configuration (degrees) reaches: its TCP moved forward by the
    /// approach offset, the inverse of [`Self::ik_target`]. The reach study grades a plan's
    /// last configuration by it, and [`GoalSampler::grade`] a goal's.
    pub fn grasp_at(&self, q_deg: &[f64]) -> Isometry3<f64> {
        let q: Vec<f64> = q_deg.iter().map(|v| v.to_radians()).collect();
        self.object_pose.inverse() * self.ik.chain().tcp(&q) * Translation3::new(0.0, 0.0, self.approach_offset)
    }
}

impl GoalSampler for PoseGoalSampler<'_> {
    fn sample_goals(&mut self, rng: &mut dyn RngCore, out: &mut Vec<Vec<f64>>) {
        let Some(g) = self.source.draw(rng) else { return };
        let target = self.ik_target(&g);
        // A redundant arm's free joint is drawn too, uniformly over its range, so one goal
        // pose still gives a finite set of goal configurations (beyond the thesis, its ch. 6).
        let solutions = match self.ik.redundancy() {
            Some(f) => self.ik.solve_free(&target, rng.random_range(f.lo..f.hi)),
            None => self.ik.solve(&target),
        };
        out.extend(solutions.into_iter().map(|q| q.into_iter().map(f64::to_degrees).collect()));
    }

    fn accept(&mut self, q_deg: &[f64]) -> bool {
        let Some(a) = &mut self.approach_check else { return true };
        let mv = MotionValidator::new(&a.checker, a.resolution_deg);
        let open = straight_approach(self.ik, q_deg, self.approach_offset, a.step, &mv).is_some();
        a.refused += u64::from(!open);
        open
    }

    fn grade(&mut self, q_deg: &[f64]) -> Option<f64> {
        let obj = self.grader?;
        Some(crate::grasp::quality::evaluate(obj, &self.grasp_at(q_deg)).grade)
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
    fn build(&self, name: &str, own: &toml::Table) -> Option<Result<Box<dyn Planner>, SettingError>> {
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
    fn check(&self, own: &toml::Table) -> Result<(), SettingError> {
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
