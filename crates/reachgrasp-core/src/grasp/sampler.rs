//! Where the reach-to-grasp planners' goal poses come from: a TCP pose drawn in the object
//! frame (the planner maps it to the world and to IK solutions,
//! [`crate::planner::pose_goals`]).
//!
//! A [`PoseSourceKind`] is what an experiment file names (through its planner): it checks an
//! object's grasp model and gives that model's [`PoseSource`]. The two of the thesis:
//!
//! * [`GraspRegions`], GR-RRT's (thesis §3.2): a grasp region by weight, then its truncated
//!   mixture.
//! * [`GraspRegionsAll`], GR-RRT-all's (beyond the thesis,
//!   its chapter 6): the same draws, each kept with its probability of success estimated from
//!   the map's successes and failures both ([`super::informed`]).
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
    /// Whether the source draws against the object's graspability map: the harness then
    /// loads the map with the model and sets [`GraspModel::index`].
    fn needs_map(&self) -> bool {
        false
    }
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
pub const POSE_SOURCES: &[PoseSourceEntry] = &[
    ("grasp-regions", |_| Box::new(GraspRegions)),
    ("grasp-regions-all", |_| Box::new(GraspRegionsAll)),
    ("wgrs", |only| Box::new(Wgrs { only: only.map(str::to_string) })),
];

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

/// GR-RRT-all's source ([`super::informed`]): GR-RRT's draws kept by their probability of
/// success estimated from the whole map; needs the model's map index ([`GraspModel::index`]).
#[derive(Debug, Clone, Copy)]
pub struct GraspRegionsAll;

/// The draws of [`GraspRegionsAll`] over one model and its index.
#[derive(Debug, Clone, Copy)]
pub struct InformedDraws<'m> {
    /// The model.
    pub model: &'m GraspModel,
    /// Its map index.
    pub index: &'m super::map_index::MapIndex,
}

impl PoseSource for InformedDraws<'_> {
    fn draw(&self, rng: &mut dyn RngCore) -> Option<Isometry3<f64>> {
        super::informed::sample(self.index, self.model, rng)
    }
}

impl PoseSourceKind for GraspRegionsAll {
    fn name(&self) -> String {
        "grasp-regions-all".into()
    }
    fn needs_map(&self) -> bool {
        true
    }
    fn check(&self, model: &GraspModel) -> Result<(), String> {
        match model.index {
            Some(_) => Ok(()),
            None => Err("has no map index (GR-RRT-all draws against the graspability map; load the model with its map)".into()),
        }
    }
    fn source<'m>(&self, model: &'m GraspModel) -> Box<dyn PoseSource + 'm> {
        match &model.index {
            Some(index) => Box::new(InformedDraws { model, index }),
            // `check` refuses such a model first; without an index the draws are GR-RRT's.
            None => Box::new(model),
        }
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
