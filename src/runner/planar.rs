//! The planar smoothing study (thesis Appendix I): goal-biased RRT and RRT-Connect for a
//! 3-DOF planar arm among bitmap maps, each raw path smoothed by every smoother.
//!
//! The experiment file (`world.kind = "planar-arm"`) gives the maps folder and the arm; its
//! blocks cross `algorithm` (planner names) × `map` (map numbers).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::experiment::PlannerCache;
use super::experiment::{check_no_grasp, DesignPoint, Experiment, Factor, FactorValues, Trial, WorldKind};
use super::view::{self, TrialView};
use super::{progress_rows, record_trial, Identity, RunOptions, Study, TrialOutput};
use crate::base::{InputError, Result};
use crate::collision::PlanarArmChecker;
use crate::planner::tree::TreeSnapshot;
use crate::planner::{self, GoalKind, Planner, Problem};
use crate::store::Row;
use crate::world::map_file::LoadedMap;
use crate::world::{MapFile, PlanarArm};

crate::row_schema! {
    /// The planar smoothing study's own columns: none beyond the core (thesis Appendix I).
    pub struct PlanarColumns {}
}

/// A row of the planar smoothing study.
pub type RunRow = Row<PlanarColumns>;

/// `[world]` of a planar study.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanarWorld {
    /// `planar-arm`.
    pub kind: WorldKind,
    /// Folder of map files, relative to the experiment file.
    pub maps_dir: String,
    /// The arm.
    pub arm: PlanarArm,
}

/// A planar trial's levels.
#[derive(Clone)]
pub struct PlanarLevels {
    /// Planner.
    pub algorithm: Arc<dyn Planner>,
    /// Map number.
    pub map: i64,
}

/// A resolved planar study: the experiment, loaded maps and their checkers, the trials.
pub struct PlanarStudy {
    /// The experiment.
    pub exp: Experiment<PlanarWorld>,
    /// Loaded maps by number.
    pub maps: BTreeMap<i64, Arc<LoadedMap>>,
    /// A collision checker per map.
    pub checkers: BTreeMap<i64, Arc<PlanarArmChecker>>,
    /// Trials in design order.
    pub trials: Vec<Trial<PlanarLevels>>,
}

/// Validates an arm: matching lengths, positive links, ordered ranges.
pub fn validate_arm(path: &Path, arm: &PlanarArm) -> Result<(), InputError> {
    let bad = |field: String, msg: String| Err(InputError::new(path, field, msg));
    if arm.link_lengths.is_empty() {
        return bad("world.arm.link_lengths".into(), "needs at least one link".into());
    }
    if arm.link_lengths.len() != arm.joint_ranges_deg.len() {
        return bad("world.arm.joint_ranges_deg".into(), format!("has {} ranges for {} links", arm.joint_ranges_deg.len(), arm.link_lengths.len()));
    }
    if !(arm.base[0].is_finite() && arm.base[1].is_finite()) {
        return bad("world.arm.base".into(), format!("must be finite, got {:?}", arm.base));
    }
    for (i, l) in arm.link_lengths.iter().enumerate() {
        if !(l.is_finite() && *l > 0.0) {
            return bad(format!("world.arm.link_lengths[{i}]"), format!("must be positive, got {l}"));
        }
    }
    for (i, r) in arm.joint_ranges_deg.iter().enumerate() {
        if !(r[0].is_finite() && r[1].is_finite() && r[0] < r[1]) {
            return bad(format!("world.arm.joint_ranges_deg[{i}]"), format!("must be [lo, hi] with lo < hi, got [{}, {}]", r[0], r[1]));
        }
    }
    Ok(())
}

/// Checks a map's start and goal against the arm: dimension, joint ranges, collisions.
pub fn validate_endpoints(map: &LoadedMap, checker: &PlanarArmChecker) -> Result<(), InputError> {
    let dof = checker.arm().dof();
    for (field, q) in [("q_init_deg", &map.spec.q_init_deg), ("q_goal_deg", &map.spec.q_goal_deg)] {
        if q.len() != dof {
            return Err(InputError::new(&map.path, field, format!("has {} joint values, the arm has {dof} joints", q.len())));
        }
        if let Some(why) = checker.violation(q) {
            let what = if field == "q_init_deg" { "start" } else { "goal" };
            return Err(InputError::new(&map.path, field, format!("{what} configuration {q:?} is invalid: {why}")));
        }
    }
    Ok(())
}

/// Loads the map file at `path` with its bitmap and a checker for `arm`, and checks the
/// map's start and goal against the arm.
pub fn load_map(path: &Path, arm: &PlanarArm) -> Result<(LoadedMap, PlanarArmChecker), InputError> {
    let map = MapFile::load(path)?;
    let checker = PlanarArmChecker::new(arm.clone(), map.grid.clone());
    validate_endpoints(&map, &checker)?;
    Ok((map, checker))
}

/// Path of map `id`'s TOML inside `dir` (`map_06.toml`).
pub fn map_path(dir: &Path, id: i64) -> PathBuf {
    dir.join(format!("map_{id:02}.toml"))
}

/// The maps folder of a planar experiment.
pub fn maps_dir(exp_path: &Path, world: &PlanarWorld) -> PathBuf {
    exp_path.parent().unwrap_or(Path::new(".")).join(&world.maps_dir)
}

/// Parses a planar experiment file for the commands that need only its arm and settings
/// (map generation and drawing): the shared checks and the arm's.
pub fn read_planar(path: &Path) -> Result<Experiment<PlanarWorld>, InputError> {
    let exp = super::experiment::read_as::<PlanarWorld>(path, &WorldKind::PLANAR_ARM, PlanarStudy::FACTORS)?;
    validate_arm(path, &exp.file.world.arm)?;
    Ok(exp)
}

impl PlanarStudy {
    /// One trial's rows and paths; with `record`, the planner's trees too (for the viewer).
    fn trial_output(&self, trial: &Trial<PlanarLevels>, record: bool) -> (TrialOutput<PlanarColumns>, Vec<TreeSnapshot>) {
        let PlanarLevels { algorithm, map: id } = &trial.levels;
        let id = *id;
        let map = &self.maps[&id];
        let checker: &PlanarArmChecker = &self.checkers[&id];
        let problem = Problem { start: map.spec.q_init_deg.clone(), goal: map.spec.q_goal_deg.clone(), bounds: self.exp.file.world.arm.bounds() };
        let mut rng = Pcg64::seed_from_u64(trial.seed);
        let planned = planner::plan_recording(algorithm.as_ref(), problem.request(), &self.exp.file.planner, checker, &mut rng, record);
        let outcome = planned.outcome;
        let level = map.spec.level;
        let identity = Identity {
            algorithm: algorithm.name(),
            environment: format!("map-{id:02}"),
            environment_id: id,
            level: level.number(),
            level_name: level.name().to_string(),
        };
        let mut out = record_trial(&self.exp, trial, &identity, &outcome, checker, PlanarColumns {});
        out.progress = progress_rows(trial.index, &planned.progress);
        (out, planned.trees)
    }
}

impl Study for PlanarStudy {
    type World = PlanarWorld;
    type Levels = PlanarLevels;
    type Columns = PlanarColumns;
    const KIND: WorldKind = WorldKind::PLANAR_ARM;
    const FACTORS: &'static [Factor] = &[Factor { name: "algorithm", values: FactorValues::Names }, Factor { name: "map", values: FactorValues::Numbers }];

    fn resolve(exp: Experiment<PlanarWorld>, design: Vec<DesignPoint>, opts: &RunOptions) -> Result<Self> {
        let path = exp.path.clone();
        check_no_grasp(&exp)?;
        validate_arm(&path, &exp.file.world.arm)?;
        let dir = maps_dir(&path, &exp.file.world);
        if !dir.is_dir() {
            let why = format!("`{}` is not a folder ({}; relative to the experiment file's folder)", exp.file.world.maps_dir, dir.display());
            return Err(InputError::new(&path, "world.maps_dir", why).into());
        }
        let (mut maps, mut checkers) = (BTreeMap::new(), BTreeMap::new());
        let mut trials = Vec::with_capacity(design.len());
        let mut planners = PlannerCache::new(&exp, &opts.planners, GoalKind::Config)?;
        for p in &design {
            let algorithm = planners.get(&exp, &opts.planners, p)?;
            let map: i64 = p.levels[1].0.parse().map_err(|_| InputError::new(&path, format!("blocks[{}].factors.map", p.block), "expected map numbers"))?;
            if let std::collections::btree_map::Entry::Vacant(slot) = maps.entry(map) {
                let mp = map_path(&dir, map);
                if !mp.exists() {
                    return Err(InputError::new(&mp, "file", format!("map {map} named in {} does not exist", path.display())).into());
                }
                let (loaded, checker) = load_map(&mp, &exp.file.world.arm)?;
                slot.insert(Arc::new(loaded));
                checkers.insert(map, Arc::new(checker));
            }
            trials.push(exp.trial(p, PlanarLevels { algorithm, map }));
        }
        Ok(Self { exp, maps, checkers, trials })
    }

    fn experiment(&self) -> &Experiment<PlanarWorld> {
        &self.exp
    }

    fn trials(&self) -> &[Trial<PlanarLevels>] {
        &self.trials
    }

    fn run_trial(&self, trial: &Trial<PlanarLevels>) -> TrialOutput<PlanarColumns> {
        self.trial_output(trial, false).0
    }

    fn view(&self, trial: &Trial<PlanarLevels>) -> Option<(TrialView, Vec<RunRow>)> {
        let (out, trees) = self.trial_output(trial, true);
        let map = &self.maps[&trial.levels.map];
        let arm = view::PlanarDrawn(&self.exp.file.world.arm);
        let core = &out.rows.first()?.core;
        let mut v = view::planned_view(core, &arm, &out.paths, &trees, Some(&map.spec.q_goal_deg), &|_| None);
        v.planar = true;
        v.unit = "px".into();
        v.facts.insert(0, ["map".into(), format!("{} ({}, density {:.1} %)", map.spec.id, map.spec.level.name(), 100.0 * map.grid.density())]);
        use base64::Engine as _;
        v.scene.map = Some(view::MapImage {
            png: base64::engine::general_purpose::STANDARD.encode(map.grid.to_png_bytes()),
            width: map.grid.width(),
            height: map.grid.height(),
        });
        v.frame_bounds();
        Some((v, out.rows))
    }

    fn dof(&self) -> usize {
        self.exp.file.world.arm.dof()
    }

    fn summary(rows: &[RunRow]) -> String {
        super::summary::render(rows)
    }
}
