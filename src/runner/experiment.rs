//! Experiment files: the study's design as data (TOML), parsed in two stages — syntax
//! (`ExperimentFile`) then resolution and validation against the maps and arm
//! (`Experiment`), with errors that name the file and field to change.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::collision::PlanarArmChecker;
use crate::error::InputError;
use crate::planner::{Algorithm, PlannerSettings};
use crate::smoothing::{Smoother, SmoothingSettings};
use crate::world::map_file::{parse_toml, LoadedMap};
use crate::world::{MapFile, PlanarArm};

/// `[study]`: name, description and master seed.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySection {
    /// Study name; results go to `results/<name>/` by default.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Master seed every trial's seed is derived from.
    pub master_seed: u64,
}

/// `[world]`: the planar-arm world (the only kind so far).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSection {
    /// World kind: `planar-arm`.
    pub kind: String,
    /// Folder of map files, relative to the experiment file.
    pub maps_dir: String,
    /// The arm.
    pub arm: PlanarArm,
}

/// `[smoothing]`: methods applied to every raw path (paired design) and their settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmoothingSection {
    /// Smoothers applied to each raw path, one row each.
    pub methods: Vec<String>,
    /// Parameters.
    #[serde(flatten)]
    pub settings: SmoothingSettings,
}

/// `[[blocks]]`: one full-factorial design block.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockSection {
    /// Block name, recorded in every row.
    pub name: String,
    /// Repetitions of every factor combination.
    pub repetitions: u32,
    /// Factors and their levels: `algorithm` (planner names) and `map` (map numbers).
    pub factors: BTreeMap<String, toml::Value>,
}

/// The parsed experiment file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile {
    /// Study identity.
    pub study: StudySection,
    /// The world.
    pub world: WorldSection,
    /// Planner settings (defaults apply to missing keys).
    #[serde(default)]
    pub planner: PlannerSettings,
    /// Smoothing.
    pub smoothing: SmoothingSection,
    /// Design blocks.
    pub blocks: Vec<BlockSection>,
}

/// One resolved design block.
#[derive(Debug, Clone)]
pub struct Block {
    /// Block name.
    pub name: String,
    /// Repetitions.
    pub repetitions: u32,
    /// Planners.
    pub algorithms: Vec<Algorithm>,
    /// Map numbers.
    pub maps: Vec<i64>,
}

/// A resolved, validated experiment: settings, loaded maps and checkers.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// The experiment file's path.
    pub path: PathBuf,
    /// The experiment file's text (stored in result metadata).
    pub source: String,
    /// The parsed file.
    pub file: ExperimentFile,
    /// Smoothers, in file order.
    pub smoothers: Vec<Smoother>,
    /// Blocks.
    pub blocks: Vec<Block>,
    /// Loaded maps by number.
    pub maps: BTreeMap<i64, Arc<LoadedMap>>,
    /// A collision checker per map.
    pub checkers: BTreeMap<i64, Arc<PlanarArmChecker>>,
}

impl ExperimentFile {
    /// Parses TOML text (syntax and types only).
    pub fn parse(path: &Path, text: &str) -> Result<Self, InputError> {
        parse_toml(path, text)
    }
}

fn check(cond: bool, path: &Path, field: &str, msg: impl FnOnce() -> String) -> Result<(), InputError> {
    if cond {
        Ok(())
    } else {
        Err(InputError::new(path, field, msg()))
    }
}

/// Validates planner settings: every step, limit and probability in range.
pub fn validate_planner(path: &Path, p: &PlannerSettings) -> Result<(), InputError> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    check(pos(p.epsilon_deg), path, "planner.epsilon_deg", || format!("must be a positive number of degrees, got {}", p.epsilon_deg))?;
    if let Some(r) = p.resolution_deg {
        check(pos(r), path, "planner.resolution_deg", || format!("must be a positive number of degrees, got {r}"))?;
    }
    check((0.0..=1.0).contains(&p.goal_bias), path, "planner.goal_bias", || format!("must lie in [0, 1], got {}", p.goal_bias))?;
    check(p.p_sample > 0.0 && p.p_sample <= 1.0, path, "planner.p_sample", || format!("must lie in (0, 1], got {}", p.p_sample))?;
    check(p.max_iterations > 0, path, "planner.max_iterations", || "must be at least 1".into())?;
    check(pos(p.time_limit_s), path, "planner.time_limit_s", || format!("must be a positive number of seconds, got {}", p.time_limit_s))
}

/// Validates an arm: matching lengths, positive links, ordered ranges.
pub fn validate_arm(path: &Path, arm: &PlanarArm) -> Result<(), InputError> {
    check(!arm.link_lengths.is_empty(), path, "world.arm.link_lengths", || "needs at least one link".into())?;
    check(arm.link_lengths.len() == arm.joint_ranges_deg.len(), path, "world.arm.joint_ranges_deg", || {
        format!("has {} ranges for {} links", arm.joint_ranges_deg.len(), arm.link_lengths.len())
    })?;
    for (i, l) in arm.link_lengths.iter().enumerate() {
        check(l.is_finite() && *l > 0.0, path, &format!("world.arm.link_lengths[{i}]"), || format!("must be positive, got {l}"))?;
    }
    for (i, r) in arm.joint_ranges_deg.iter().enumerate() {
        check(r[0].is_finite() && r[1].is_finite() && r[0] < r[1], path, &format!("world.arm.joint_ranges_deg[{i}]"), || {
            format!("must be [lo, hi] with lo < hi, got [{}, {}]", r[0], r[1])
        })?;
    }
    Ok(())
}

/// Checks a map's start and goal against the arm: dimension, joint ranges, collisions.
pub fn validate_endpoints(map: &LoadedMap, checker: &PlanarArmChecker) -> Result<(), InputError> {
    let dof = checker.arm().dof();
    for (field, q) in [("q_init_deg", &map.spec.q_init_deg), ("q_goal_deg", &map.spec.q_goal_deg)] {
        check(q.len() == dof, &map.path, field, || format!("has {} joint values, the arm has {dof} joints", q.len()))?;
        if let Some(why) = checker.violation(q) {
            let what = if field == "q_init_deg" { "start" } else { "goal" };
            return Err(InputError::new(&map.path, field, format!("{what} configuration {q:?} is invalid: {why}")));
        }
    }
    Ok(())
}

fn factor_strings(path: &Path, field: &str, v: &toml::Value) -> Result<Vec<String>, InputError> {
    let arr = v.as_array().ok_or_else(|| InputError::new(path, field, "must be a list"))?;
    arr.iter().map(|x| x.as_str().map(str::to_string).ok_or_else(|| InputError::new(path, field, format!("expected names (strings), got {x}")))).collect()
}

fn factor_ints(path: &Path, field: &str, v: &toml::Value) -> Result<Vec<i64>, InputError> {
    let arr = v.as_array().ok_or_else(|| InputError::new(path, field, "must be a list"))?;
    arr.iter().map(|x| x.as_integer().ok_or_else(|| InputError::new(path, field, format!("expected map numbers (integers), got {x}")))).collect()
}

impl Experiment {
    /// Reads, parses and resolves an experiment file, loading every map it names.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let source = std::fs::read_to_string(path).map_err(|e| InputError::new(path, "file", format!("cannot read experiment file: {e}")))?;
        let file = ExperimentFile::parse(path, &source)?;
        Self::resolve(path, source, file)
    }

    /// Stage two: validates values and loads the maps.
    pub fn resolve(path: &Path, source: String, file: ExperimentFile) -> Result<Self, InputError> {
        check(!file.study.name.trim().is_empty(), path, "study.name", || "must not be empty".into())?;
        check(
            file.study.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_'),
            path,
            "study.name",
            || format!("`{}` must use only letters, digits, '-' and '_' (it names the results folder)", file.study.name),
        )?;
        check(file.world.kind == "planar-arm", path, "world.kind", || format!("unknown world kind `{}` (known: planar-arm)", file.world.kind))?;
        validate_arm(path, &file.world.arm)?;
        validate_planner(path, &file.planner)?;
        check(file.smoothing.settings.triple_k >= 3, path, "smoothing.triple_k", || "must be at least 3".into())?;
        check(!file.smoothing.methods.is_empty(), path, "smoothing.methods", || "needs at least one method".into())?;
        let smoothers = file
            .smoothing
            .methods
            .iter()
            .map(|m| {
                Smoother::from_name(m).ok_or_else(|| InputError::new(path, "smoothing.methods", format!("unknown smoother `{m}` (known: classical, triple)")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        check(!file.blocks.is_empty(), path, "blocks", || "needs at least one [[blocks]] table".into())?;
        let mut blocks = Vec::new();
        for (b, sec) in file.blocks.iter().enumerate() {
            let f = |k: &str| format!("blocks[{b}].{k}");
            check(sec.repetitions > 0, path, &f("repetitions"), || "must be at least 1".into())?;
            for k in sec.factors.keys() {
                check(k == "algorithm" || k == "map", path, &f(&format!("factors.{k}")), || format!("unknown factor `{k}` (known: algorithm, map)"))?;
            }
            let alg_v = sec.factors.get("algorithm").ok_or_else(|| InputError::new(path, f("factors.algorithm"), "is required"))?;
            let algorithms = factor_strings(path, &f("factors.algorithm"), alg_v)?
                .iter()
                .map(|a| {
                    Algorithm::from_name(a).ok_or_else(|| {
                        InputError::new(path, f("factors.algorithm"), format!("unknown algorithm `{a}` (known: goal-biased-rrt, rrt-connect)"))
                    })
                })
                .collect::<Result<Vec<_>, _>>()?;
            let map_v = sec.factors.get("map").ok_or_else(|| InputError::new(path, f("factors.map"), "is required"))?;
            let maps = factor_ints(path, &f("factors.map"), map_v)?;
            check(!algorithms.is_empty() && !maps.is_empty(), path, &f("factors"), || "every factor needs at least one level".into())?;
            blocks.push(Block { name: sec.name.clone(), repetitions: sec.repetitions, algorithms, maps });
        }
        let maps_dir = path.parent().unwrap_or(Path::new(".")).join(&file.world.maps_dir);
        let (mut maps, mut checkers) = (BTreeMap::new(), BTreeMap::new());
        for id in blocks.iter().flat_map(|b| b.maps.iter().copied()) {
            if maps.contains_key(&id) {
                continue;
            }
            let mp = map_path(&maps_dir, id);
            if !mp.exists() {
                return Err(InputError::new(&mp, "file", format!("map {id} named in {} does not exist", path.display())));
            }
            let loaded = MapFile::load(&mp)?;
            let checker = PlanarArmChecker::new(file.world.arm.clone(), loaded.grid.clone());
            validate_endpoints(&loaded, &checker)?;
            maps.insert(id, Arc::new(loaded));
            checkers.insert(id, Arc::new(checker));
        }
        Ok(Self { path: path.to_path_buf(), source, file, smoothers, blocks, maps, checkers })
    }
}

/// Path of map `id`'s TOML inside `dir` (`map_06.toml`).
pub fn map_path(dir: &Path, id: i64) -> PathBuf {
    dir.join(format!("map_{id:02}.toml"))
}
