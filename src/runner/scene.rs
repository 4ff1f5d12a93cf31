//! A 3D scene ready for planning: its file, the arm placed at the scene's base, the sampled
//! obstacle and target clouds (targets from their object models' surfaces), and checkers
//! built from them. Studies, figures and the CD benchmark all load scenes through here.

use std::path::{Path, PathBuf};

use crate::base::{InputError, Layout};
use crate::collision::cloud::{ArmInScene, CloudChecker};
use crate::grasp::object::GraspObject;
use crate::robot::SerialChain;
use crate::world::scene::{CollisionBackend, SceneClouds, SceneFile};

/// A loaded scene.
pub struct PlanningScene {
    /// The file.
    pub file: SceneFile,
    /// Its path.
    pub path: PathBuf,
    /// The scene's arm (base placed; no tool).
    pub arm: SerialChain,
    /// Obstacle points and each target's points.
    pub clouds: SceneClouds,
}

impl PlanningScene {
    /// Reads the scene file at `path` and samples its clouds (object models under `layout`).
    pub fn load(layout: &Layout, path: &Path) -> Result<Self, InputError> {
        let file = SceneFile::read(path)?;
        let arm = SerialChain::for_scene(layout, &file, path)?;
        let clouds = file.clouds(path, |name, res| Ok(GraspObject::load(layout, name)?.surface_cloud(res).into_iter().map(|(p, _)| p).collect()))?;
        Ok(Self { file, path: path.to_path_buf(), arm, clouds })
    }

    /// A checker (the scene's `[collision]` backend) against the obstacles and, with
    /// `include_target`, that target's points too (the thesis planned against obstacles only).
    pub fn checker(&self, include_target: Option<usize>) -> Result<CloudChecker, InputError> {
        self.checker_at(include_target, self.file.d_min)
    }

    /// [`Self::checker`] with clearance `d_min` instead of the scene file's (the hardware
    /// stage's margin for parts the model lacks).
    pub fn checker_at(&self, include_target: Option<usize>, d_min: f64) -> Result<CloudChecker, InputError> {
        self.checker_for(self.arm.clone(), include_target, d_min)
    }

    /// A checker for `arm` (the scene's arm with a [`SerialChain::tool_body`], say) with
    /// clearance `d_min`.
    pub fn checker_for(&self, arm: SerialChain, include_target: Option<usize>, d_min: f64) -> Result<CloudChecker, InputError> {
        let mut pts = self.clouds.obstacles.clone();
        if let Some(i) = include_target {
            pts.extend(self.clouds.targets.get(i).ok_or_else(|| InputError::new(&self.path, "targets", format!("no target {i}")))?);
        }
        let f = &self.file;
        let arm = self.arm_in_scene(arm, d_min);
        Ok(match f.collision.backend {
            CollisionBackend::Grid => CloudChecker::with_grid(arm, &pts, f.grid_cell()),
            CollisionBackend::Kdtree => CloudChecker::new(arm, &pts),
        })
    }

    /// `arm` placed in this scene with clearance `d_min`: the part every checker of the scene
    /// shares (skeleton spacing from d_min and the sampling resolution, workspace box).
    pub fn arm_in_scene(&self, arm: SerialChain, d_min: f64) -> ArmInScene {
        let f = &self.file;
        ArmInScene::new(arm, d_min, d_min.max(f.resolution * 0.5), f.workspace_min, f.workspace_max)
    }

    /// The index of target `name`.
    pub fn target(&self, name: &str) -> Result<usize, InputError> {
        self.file.targets.iter().position(|t| t.name == name).ok_or_else(|| InputError::new(&self.path, "targets", format!("no target `{name}`")))
    }
}
