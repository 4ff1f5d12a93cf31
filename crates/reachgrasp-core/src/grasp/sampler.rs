//! Where the reach-to-grasp planners' goal poses come from: a TCP pose drawn in the object
//! frame (the planner maps it to the world and to IK solutions,
//! [`crate::planner::pose_goals`]).
//!
//! A [`PoseSourceKind`] is what an experiment file names (through its planner): it checks an
//! object's grasp model and gives that model's [`PoseSource`]. The two of the thesis:
//!
//! * [`GraspRegions`], GR-RRT's (thesis §3.2): a grasp region by weight, then its truncated
//!   mixture.
//! * [`Wgrs`], IKBiRRT's (Berenson et al. 2009): a workspace goal region by volume (every
//!   shape WGR, or one named), then uniform inside it.
//!
//! A source of one's own is one file with a `PoseSourceKind` and one line in
//! [`POSE_SOURCES`] (docs/EXTENDING.md).

use nalgebra::Isometry3;
use rand::RngCore;

use super::model::{pick_weighted, GraspModel, Wgr};

/// Draws goal poses of one object.
pub trait PoseSource {
    /// One TCP pose in the object frame, or `None` when there is nothing to sample. Every
    /// random draw comes from `rng`.
    fn draw(&self, rng: &mut dyn RngCore) -> Option<Isometry3<f64>>;
}

/// A kind of pose source, as a planner names it: checks a grasp model and makes its source.
pub trait PoseSourceKind: Send + Sync + std::fmt::Debug {
    /// The source's name (`grasp-regions`, `wgrs`, `wgr:bounding`).
    fn name(&self) -> String;
    /// Why `model` cannot serve this source (a named WGR it lacks), if it cannot.
    fn check(&self, _model: &GraspModel) -> Result<(), String> {
        Ok(())
    }
    /// The source over `model`.
    fn source<'m>(&self, model: &'m GraspModel) -> Box<dyn PoseSource + 'm>;
}

/// The registered pose sources: a name and how to make the kind, given the part of a planner's
/// name after its family (`ikbirrt-bounded` → `Some("bounded")`).
pub type PoseSourceEntry = (&'static str, fn(Option<&str>) -> Box<dyn PoseSourceKind>);

/// Every pose source experiment files can reach, by name.
pub const POSE_SOURCES: &[PoseSourceEntry] =
    &[("grasp-regions", |_| Box::new(GraspRegions)), ("wgrs", |only| Box::new(Wgrs { only: only.map(str::to_string) }))];

/// The pose source registered as `name`, made with `arg`.
pub fn pose_source(name: &str, arg: Option<&str>) -> Option<Box<dyn PoseSourceKind>> {
    POSE_SOURCES.iter().find(|(n, _)| *n == name).map(|(_, make)| make(arg))
}

/// GR-RRT's source: the learned grasp regions.
#[derive(Debug, Clone, Copy)]
pub struct GraspRegions;

impl PoseSource for GraspModel {
    fn draw(&self, rng: &mut dyn RngCore) -> Option<Isometry3<f64>> {
        self.sample(rng)
    }
}

impl PoseSourceKind for GraspRegions {
    fn name(&self) -> String {
        "grasp-regions".into()
    }
    fn source<'m>(&self, model: &'m GraspModel) -> Box<dyn PoseSource + 'm> {
        Box::new(model)
    }
}

impl<T: PoseSource + ?Sized> PoseSource for &T {
    fn draw(&self, rng: &mut dyn RngCore) -> Option<Isometry3<f64>> {
        (**self).draw(rng)
    }
}

/// IKBiRRT's source: WGRs chosen with probability ∝ volume, then uniform inside.
#[derive(Debug, Clone, Copy)]
pub struct WgrDraws<'m>(pub &'m [Wgr]);

impl PoseSource for WgrDraws<'_> {
    fn draw(&self, rng: &mut dyn RngCore) -> Option<Isometry3<f64>> {
        pick_weighted(self.0, Wgr::volume, rng).map(|g| g.sample(rng))
    }
}

/// IKBiRRT's source kind: every shape WGR of the model (`only = None`) or the named one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Wgrs {
    /// The one WGR to draw from, by name.
    pub only: Option<String>,
}

impl PoseSourceKind for Wgrs {
    fn name(&self) -> String {
        self.only.as_ref().map_or("wgrs".into(), |w| format!("wgr:{w}"))
    }
    fn check(&self, model: &GraspModel) -> Result<(), String> {
        match &self.only {
            Some(w) if !model.wgrs.iter().any(|g| &g.name == w) => {
                let names: Vec<&str> = model.wgrs.iter().map(|g| g.name.as_str()).collect();
                Err(format!("has no WGR `{w}` (has: {})", names.join(", ")))
            }
            _ => Ok(()),
        }
    }
    fn source<'m>(&self, model: &'m GraspModel) -> Box<dyn PoseSource + 'm> {
        let wgrs = &model.wgrs;
        Box::new(WgrDraws(match &self.only {
            Some(w) => wgrs.iter().position(|g| &g.name == w).map_or(&[], |i| &wgrs[i..=i]),
            None => wgrs,
        }))
    }
}
