//! Experiment files: a study's design as data (TOML). One format for every study kind: the
//! `[world]` table's `kind` (a [`WorldKind`]) says which [`Study`](super::Study) reads the
//! rest of it. Parsing is in stages: the kind, then the whole file with the kind's `[world]`
//! type ([`ExperimentFile`]), then the checks every kind shares ([`Experiment::parse`]), then
//! the kind's own resolution against its maps or scenes. Every error names the file and the
//! field to change.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::base::fs::read_input;
use crate::base::seed::trial_seed;
use crate::base::{parse_toml, InputError, Layout};
use crate::planner::{GoalKind, Planner, PlannerSettings, Registry};
use crate::smoothing::{Smoother, SmoothingSettings};

/// The `world.kind` of an experiment file: the name of a registered study kind
/// ([`super::kind::Kinds`]): `planar-arm`, `reach-to-grasp`, `hardware`, or one of one's own.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct WorldKind(pub std::borrow::Cow<'static, str>);

impl WorldKind {
    /// The planar arm among bitmap maps (thesis Appendix I, the smoothing study).
    pub const PLANAR_ARM: WorldKind = WorldKind(std::borrow::Cow::Borrowed("planar-arm"));
    /// A 6-DOF arm reaching to grasp an object in a point-cloud scene (thesis ch. 4,
    /// Appendix II).
    pub const REACH_TO_GRASP: WorldKind = WorldKind(std::borrow::Cow::Borrowed("reach-to-grasp"));
    /// Reach-to-grasp plans executed through the simulated UP6 controller (thesis ch. 5); the
    /// study kind lives in `hardware::study`.
    pub const HARDWARE: WorldKind = WorldKind(std::borrow::Cow::Borrowed("hardware"));

    /// The name used in files.
    pub fn name(&self) -> &str {
        &self.0
    }
}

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

/// How the smoothers of a study meet the raw paths.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Pairing {
    /// Each (planner, environment, smoother, repetition) plans its own raw path: every row is
    /// an independent observation, as the thesis ran its 480 (Appendix I).
    #[default]
    Independent,
    /// One raw path per (planner, environment, repetition), smoothed by every method: a
    /// paired design, which removes the planner's variance from smoother comparisons.
    Paired,
}

/// `[smoothing]`: the methods, how they meet the raw paths, and their settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmoothingSection {
    /// Smoothers, one row each.
    pub methods: Vec<String>,
    /// `independent` (default) or `paired`. With one method the two are the same design.
    #[serde(default)]
    pub pairing: Pairing,
    /// Parameters.
    #[serde(flatten)]
    pub settings: SmoothingSettings,
}

/// `[grasp]` (reach-to-grasp studies): how goals relate to grasps.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GraspSection {
    /// The grade at which a grasp counts as successful (thesis §4.4: 0.7). It decides the
    /// rows' `grasp_success` and which poses of the graspability map the grasp regions are
    /// learned from (a model learned at another threshold is cached beside the default's).
    #[serde(skip_serializing_if = "is_default_grade")]
    pub success_grade: f64,
    /// The final approach of thesis ch. 5: plan to the grasp backed off by twice the finger
    /// length along the approach axis; the grasp is then reached by a straight motion.
    pub final_approach: bool,
    /// Plan against the target's own points too (the thesis planned against obstacles only).
    pub target_as_obstacle: bool,
}

impl Default for GraspSection {
    fn default() -> Self {
        Self { success_grade: crate::grasp::quality::SUCCESS_GRADE, final_approach: false, target_as_obstacle: false }
    }
}

// The default threshold is left out of the recorded settings, so results written before the
// setting existed keep their fingerprint.
fn is_default_grade(g: &f64) -> bool {
    *g == crate::grasp::quality::SUCCESS_GRADE
}

/// A block's repetitions: any integer is read, so that a negative or huge one is told what
/// it must be rather than that it is not a `u32`.
fn repetitions<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = i64::deserialize(d)?;
    u32::try_from(v).ok().filter(|&n| n >= 1).ok_or_else(|| serde::de::Error::custom(format!("must be a whole number from 1 to {}, got {v}", u32::MAX)))
}

/// `[[blocks]]`: one full-factorial design block.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockSection {
    /// Block name, recorded in every row.
    pub name: String,
    /// Repetitions of every factor combination (a whole number, at least 1).
    #[serde(deserialize_with = "repetitions")]
    pub repetitions: u32,
    /// Factors and their levels; which factors a kind takes is its [`Factor`] list.
    pub factors: BTreeMap<String, toml::Value>,
}

/// A parsed experiment file; `W` is the kind's `[world]` table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile<W> {
    /// Study identity.
    pub study: StudySection,
    /// The world.
    pub world: W,
    /// Planner settings (defaults apply to missing keys).
    #[serde(default)]
    pub planner: PlannerSettings,
    /// Smoothing.
    pub smoothing: SmoothingSection,
    /// Goals and grasps (reach-to-grasp studies only).
    #[serde(default)]
    pub grasp: Option<GraspSection>,
    /// Design blocks.
    pub blocks: Vec<BlockSection>,
}

/// What values a factor takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FactorValues {
    /// Names (strings): planners, scenes, targets.
    Names,
    /// Numbers (integers): map numbers.
    Numbers,
}

/// One factor a study kind crosses, in the order its trials nest.
#[derive(Debug, Clone, Copy)]
pub struct Factor {
    /// The key under `factors`.
    pub name: &'static str,
    /// Its values.
    pub values: FactorValues,
}

/// One cell of the design: a block's combination of factor levels and a repetition, with
/// the stable key and the seed derived from it.
#[derive(Debug, Clone)]
pub struct DesignPoint {
    /// Position in design order, from 0.
    pub index: u64,
    /// Index of the block in the file.
    pub block: usize,
    /// Each factor's level, in the kind's factor order: the value as written in the key and
    /// its position in the block's list.
    pub levels: Vec<(String, usize)>,
    /// Repetition, from 1.
    pub repetition: u32,
    /// The one smoother of an independent design's trial (`None`: every method, paired).
    pub smoother: Option<Smoother>,
    /// Stable key, e.g. `block=main;algorithm=rrt-connect;map=3;rep=1`.
    pub key: String,
    /// Seed derived from the master seed and the key.
    pub seed: u64,
}

/// One trial of a study: the design point's identity and the kind's resolved levels.
#[derive(Debug, Clone)]
pub struct Trial<L> {
    /// Position in design order.
    pub index: u64,
    /// Block name.
    pub block: String,
    /// Repetition, from 1.
    pub repetition: u32,
    /// The trial's one smoother in an independent design; `None`: every method (paired).
    pub smoother: Option<Smoother>,
    /// Stable key.
    pub key: String,
    /// Seed derived from the master seed and the key.
    pub seed: u64,
    /// The kind's factor levels (planner, map or scene and target, …).
    pub levels: L,
}

/// An experiment after the checks every kind shares.
#[derive(Debug, Clone)]
pub struct Experiment<W> {
    /// The experiment file's path.
    pub path: PathBuf,
    /// The experiment file's text (stored in result metadata).
    pub source: String,
    /// The parsed file.
    pub file: ExperimentFile<W>,
    /// Smoothers, in file order.
    pub smoothers: Vec<Smoother>,
    /// The kind's factors, in nesting order.
    pub factors: &'static [Factor],
    /// Each block's levels, factor by factor (as written in the keys), checked non-empty.
    pub levels: Vec<Vec<Vec<String>>>,
    /// The tree the file belongs to (objects, robots, caches).
    pub layout: Layout,
}

fn check(cond: bool, path: &Path, field: &str, msg: impl FnOnce() -> String) -> Result<(), InputError> {
    if cond {
        Ok(())
    } else {
        Err(InputError::new(path, field, msg()))
    }
}

/// Reads an experiment file and its `world.kind`.
pub fn read_kind(path: &Path) -> Result<(String, WorldKind), InputError> {
    let source = read_input(path, "experiment file")?;
    let kind = kind_of_text(path, &source)?;
    Ok((source, kind))
}

/// The `world.kind` of the experiment text `source` (of `path`).
pub fn kind_of_text(path: &Path, source: &str) -> Result<WorldKind, InputError> {
    #[derive(Deserialize)]
    struct Head {
        world: KindOnly,
    }
    #[derive(Deserialize)]
    struct KindOnly {
        kind: WorldKind,
    }
    Ok(parse_toml::<Head>(path, source)?.world.kind)
}

/// Reads the experiment file at `path` as study kind `kind` with `[world]` type `W`: the
/// kind must match, then the checks every kind shares ([`Experiment::parse`]).
pub fn read_as<W: DeserializeOwned>(path: &Path, kind: &WorldKind, factors: &'static [Factor]) -> Result<Experiment<W>, InputError> {
    let (source, found) = read_kind(path)?;
    if &found != kind {
        return Err(InputError::new(path, "world.kind", format!("expected `{}`, got `{}`", kind.name(), found.name())));
    }
    Experiment::parse(path, source, factors)
}

/// Validates the shared planner settings (steps and limits; each planner checks its own keys
/// when a study resolves it, [`Experiment::planner`]).
pub fn validate_planner(path: &Path, p: &PlannerSettings) -> Result<(), InputError> {
    p.validate(path)
}

fn factor_levels(path: &Path, field: &str, f: Factor, v: &toml::Value) -> Result<Vec<String>, InputError> {
    let arr = v.as_array().ok_or_else(|| InputError::new(path, field, "must be a list"))?;
    arr.iter()
        .map(|x| match f.values {
            FactorValues::Names => x.as_str().map(str::to_string).ok_or_else(|| InputError::new(path, field, format!("expected names (strings), got {x}"))),
            FactorValues::Numbers => {
                x.as_integer().map(|i| i.to_string()).ok_or_else(|| InputError::new(path, field, format!("expected {} numbers (integers), got {x}", f.name)))
            }
        })
        .collect()
}

impl<W: DeserializeOwned> Experiment<W> {
    /// Parses `source` (the text of `path`) with the kind's `[world]` type `W` and applies
    /// the checks every kind shares: study name, planner settings, smoothing, blocks and
    /// their factors (`factors` lists the kind's, in nesting order).
    pub fn parse(path: &Path, source: String, factors: &'static [Factor]) -> Result<Self, InputError> {
        let file: ExperimentFile<W> = parse_toml(path, &source)?;
        check(!file.study.name.trim().is_empty(), path, "study.name", || "must not be empty".into())?;
        check(file.study.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_'), path, "study.name", || {
            format!("`{}` must use only letters, digits, '-' and '_' (it names the results folder)", file.study.name)
        })?;
        validate_planner(path, &file.planner)?;
        check(file.smoothing.settings.triple_k >= 3, path, "smoothing.triple_k", || "must be at least 3".into())?;
        check(file.smoothing.settings.max_passes >= 1, path, "smoothing.max_passes", || "must be at least 1".into())?;
        check(file.smoothing.settings.triple_max_passes != Some(0), path, "smoothing.triple_max_passes", || "must be at least 1".into())?;
        if let Some(g) = &file.grasp {
            check(g.success_grade > 0.0 && g.success_grade <= 1.0, path, "grasp.success_grade", || format!("must lie in (0, 1], got {}", g.success_grade))?;
        }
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
        let known: Vec<&str> = factors.iter().map(|f| f.name).collect();
        let mut levels = Vec::with_capacity(file.blocks.len());
        for (b, sec) in file.blocks.iter().enumerate() {
            let f = |k: &str| format!("blocks[{b}].{k}");
            check(sec.repetitions > 0, path, &f("repetitions"), || "must be at least 1".into())?;
            for k in sec.factors.keys() {
                check(known.contains(&k.as_str()), path, &f(&format!("factors.{k}")), || format!("unknown factor `{k}` (known: {})", known.join(", ")))?;
            }
            let mut block = Vec::with_capacity(factors.len());
            for fac in factors {
                let field = f(&format!("factors.{}", fac.name));
                let v = sec.factors.get(fac.name).ok_or_else(|| InputError::new(path, &field, "is required"))?;
                let list = factor_levels(path, &field, *fac, v)?;
                check(!list.is_empty(), path, &f("factors"), || "every factor needs at least one level".into())?;
                block.push(list);
            }
            levels.push(block);
        }
        Ok(Self { path: path.to_path_buf(), source, layout: Layout::of_experiment(path), file, smoothers, factors, levels })
    }

    /// Whether the smoother is a factor of the design: an independent design with more than
    /// one method (with one, independent and paired are the same design and keep one key).
    pub fn smoother_is_factor(&self) -> bool {
        self.file.smoothing.pairing == Pairing::Independent && self.smoothers.len() > 1
    }

    /// The full-factorial expansion: for each block in file order, every combination of the
    /// factors' levels (the first factor outermost; the smoother innermost when it is a
    /// factor) × repetition, with keys `block=<name>;<factor>=<level>;…;rep=<n>` and seeds
    /// derived from them. `repetitions` overrides every block's count.
    pub fn design(&self, repetitions: Option<u32>) -> Vec<DesignPoint> {
        let mut out = Vec::new();
        let mut names: Vec<&str> = self.factors.iter().map(|f| f.name).collect();
        if self.smoother_is_factor() {
            names.push("smoother");
        }
        for (b, (sec, block)) in self.file.blocks.iter().zip(&self.levels).enumerate() {
            let mut lists = block.clone();
            if self.smoother_is_factor() {
                lists.push(self.smoothers.iter().map(|s| s.name().to_string()).collect());
            }
            // Every list is non-empty (checked by `parse`), so the odometer below terminates.
            let mut combo = vec![0usize; lists.len()];
            loop {
                for rep in 1..=repetitions.unwrap_or(sec.repetitions) {
                    let mut key = format!("block={};", sec.name);
                    for (name, (list, &i)) in names.iter().zip(lists.iter().zip(&combo)) {
                        key += &format!("{name}={};", list[i]);
                    }
                    key += &format!("rep={rep}");
                    let seed = trial_seed(self.file.study.master_seed, &key);
                    let mut levels: Vec<(String, usize)> = lists.iter().zip(&combo).map(|(l, &i)| (l[i].clone(), i)).collect();
                    let smoother = self.smoother_is_factor().then(|| levels.pop().map(|(_, i)| self.smoothers[i])).flatten();
                    out.push(DesignPoint { index: out.len() as u64, block: b, levels, repetition: rep, smoother, key, seed });
                }
                // Odometer over the factors, the last one fastest.
                let mut k = combo.len();
                loop {
                    if k == 0 {
                        break;
                    }
                    k -= 1;
                    combo[k] += 1;
                    if combo[k] < lists[k].len() {
                        break;
                    }
                    combo[k] = 0;
                }
                if combo.iter().all(|&i| i == 0) {
                    break;
                }
            }
        }
        out
    }

    /// A design point as a trial carrying the kind's resolved `levels`.
    pub fn trial<L>(&self, p: &DesignPoint, levels: L) -> Trial<L> {
        Trial {
            index: p.index,
            block: self.file.blocks[p.block].name.clone(),
            repetition: p.repetition,
            smoother: p.smoother,
            key: p.key.clone(),
            seed: p.seed,
            levels,
        }
    }
}

/// A `[grasp]` table in a study whose kind has no grasps is an error, not ignored.
pub fn check_no_grasp<W>(exp: &Experiment<W>) -> Result<(), InputError> {
    check(exp.file.grasp.is_none(), &exp.path, "grasp", || "applies to reach-to-grasp studies only".into())
}

/// The planners of a study, resolved once per name through a registry.
pub struct PlannerCache {
    kind: GoalKind,
    by_name: BTreeMap<String, std::sync::Arc<dyn Planner>>,
}

impl PlannerCache {
    /// Checks `exp`'s `[planner]` keys against `registry` (each key read by a registered
    /// planner, each value valid) for a study that offers `kind` goals.
    pub fn new<W>(exp: &Experiment<W>, registry: &Registry, kind: GoalKind) -> Result<Self, InputError> {
        registry.check_settings(&exp.file.planner.own).map_err(|e| InputError::new(&exp.path, format!("planner.{}", e.key), e.message))?;
        Ok(Self { kind, by_name: BTreeMap::new() })
    }

    /// The planner design point `p` names at its `algorithm` level (the kind's first factor).
    pub fn get<W>(&mut self, exp: &Experiment<W>, registry: &Registry, p: &DesignPoint) -> Result<std::sync::Arc<dyn Planner>, InputError> {
        let name = &p.levels[0].0;
        if let Some(found) = self.by_name.get(name) {
            return Ok(found.clone());
        }
        let planner: std::sync::Arc<dyn Planner> = registry
            .resolve(name, self.kind, &exp.file.planner.own)
            .map_err(|e| InputError::new(&exp.path, format!("blocks[{}].factors.algorithm", p.block), registry.describe(&e, self.kind)))?
            .into();
        self.by_name.insert(name.clone(), planner.clone());
        Ok(planner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, serde::Deserialize)]
    struct AnyWorld {
        #[allow(dead_code)]
        kind: WorldKind,
    }

    const FACTORS: &[Factor] = &[Factor { name: "algorithm", values: FactorValues::Names }, Factor { name: "map", values: FactorValues::Numbers }];

    fn exp(blocks: &str) -> Result<Experiment<AnyWorld>, InputError> {
        let text = format!("[study]\nname = \"t\"\nmaster_seed = 5\n[world]\nkind = \"planar-arm\"\n[smoothing]\nmethods = [\"triple\"]\n{blocks}");
        Experiment::parse(Path::new("t.toml"), text, FACTORS)
    }

    #[test]
    fn design_nests_factors_in_order_with_repetitions_innermost() {
        let e = exp("[[blocks]]\nname = \"a\"\nrepetitions = 2\nfactors = { algorithm = [\"x\", \"y\"], map = [3, 1] }\n[[blocks]]\nname = \"b\"\nrepetitions = 1\nfactors = { algorithm = [\"y\"], map = [6] }\n").unwrap();
        let d = e.design(None);
        let keys: Vec<&str> = d.iter().map(|p| p.key.as_str()).collect();
        assert_eq!(
            keys,
            [
                "block=a;algorithm=x;map=3;rep=1",
                "block=a;algorithm=x;map=3;rep=2",
                "block=a;algorithm=x;map=1;rep=1",
                "block=a;algorithm=x;map=1;rep=2",
                "block=a;algorithm=y;map=3;rep=1",
                "block=a;algorithm=y;map=3;rep=2",
                "block=a;algorithm=y;map=1;rep=1",
                "block=a;algorithm=y;map=1;rep=2",
                "block=b;algorithm=y;map=6;rep=1",
            ]
        );
        assert!(d.iter().enumerate().all(|(i, p)| p.index == i as u64 && p.seed == trial_seed(5, &p.key)));
        assert_eq!(d[2].levels, [("x".to_string(), 0), ("1".to_string(), 1)]);
        assert_eq!(e.design(Some(1)).len(), 5, "the override applies to every block");
    }

    #[test]
    fn shared_checks_name_the_field() {
        let e = exp("[[blocks]]\nname = \"a\"\nrepetitions = 1\nfactors = { algorithm = [\"x\"], map = [\"three\"] }\n").unwrap_err();
        assert_eq!(e.field, "blocks[0].factors.map");
        let e = exp("[[blocks]]\nname = \"a\"\nrepetitions = 1\nfactors = { algorithm = [\"x\"] }\n").unwrap_err();
        assert_eq!((e.field.as_str(), e.message.as_str()), ("blocks[0].factors.map", "is required"));
        let e = exp("[[blocks]]\nname = \"a\"\nrepetitions = 0\nfactors = { algorithm = [\"x\"], map = [1] }\n").unwrap_err();
        assert_eq!(e.field, "blocks[0].repetitions");
        // A negative count is told what it must be, not that it is no u32.
        let e = exp("[[blocks]]\nname = \"a\"\nrepetitions = -5\nfactors = { algorithm = [\"x\"], map = [1] }\n").unwrap_err();
        assert_eq!(e.field, "blocks[0].repetitions");
        assert!(e.message.starts_with("must be a whole number from 1 to 4294967295, got -5"), "{}", e.message);
        let e = exp("").unwrap_err();
        assert_eq!(e.field, "blocks");
    }
}
