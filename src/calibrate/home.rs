//! The home compositions (thesis §4.3, Fig. 22) and the arm's initial configuration, searched
//! so the home study meets the thesis's *calibration targets* (§4.6): 45.5 % line-of-sight
//! paths overall with compositions #1 and #3 all line of sight, and mean ND_e and ND_cb of
//! about 0.66 over all paths. The thesis publishes neither the layouts nor q_init; it says a
//! table, wooden cubes, the mug and the pan in one pose per composition, #1 without obstacles,
//! #3 with the handle towards a cube, and "diverse reachability".
//!
//! The search (`experiments/calibration/home-difficulty.toml`, `reachgrasp calibrate home`):
//! for each of `q_init_candidates` seeded initial configurations, `candidates` seeded
//! compositions per composition slot (the objects' shared pose on the table; towers of cubes
//! around it, or the cube at the handle for #3), each planned `repetitions` times per
//! algorithm and object by the home study's own machinery on a calibration seed set; per
//! q_init the combination of one candidate per slot closest to the targets; the best q_init
//! overall. Candidates are built by rules (cubes on the table, clear of the objects and of
//! each other, the arm free at q_init), never filtered by an outcome the search does not
//! score: path success, grasp success and planning time (held-out findings F6–F8, Tables
//! 1–3) are recorded but not read. Every candidate and its scores go to
//! `results/calibration/<name>/candidates.csv`, the chosen compositions to `chosen/`, and
//! `--write` puts them into `experiments/scenes/` with a header naming the run.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::Deserialize;

use crate::base::seed::{fnv1a, splitmix64};
use crate::base::{write_bytes_atomically, Error, InputError, IoContext, Layout, Result};
use crate::collision::ValidityChecker;
use crate::grasp::object::GraspObject;
use crate::runner::experiment::Experiment;
use crate::runner::reach::ReachRow;
use crate::runner::reach::ReachStudy;
use crate::runner::scene::PlanningScene;
use crate::runner::{self, RunOptions, Study};
use crate::world::scene::{SceneFile, Shape, Target};

/// The search file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchFile {
    /// What to run.
    pub search: SearchSection,
    /// What to meet.
    pub targets: Targets,
    /// The initial configurations tried.
    pub q_init: QInitRanges,
    /// The objects' shared pose on the table.
    pub object: ObjectRanges,
    /// The wooden cubes.
    pub cubes: CubeRanges,
    /// The composition slots, in order (home-1 … home-6).
    pub compositions: Vec<Composition>,
}

/// `[search]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchSection {
    /// Name of the run (its results folder).
    pub name: String,
    /// Master seed of the candidates and of the calibration plans.
    pub seed: u64,
    /// The home study's experiment file (planner, smoothing, grasp settings, algorithms and
    /// targets), relative to this file.
    pub experiment: String,
    /// The scene the compositions are built on (robot, table, workspace, resolution, d_min,
    /// collision settings), relative to this file.
    pub base_scene: String,
    /// Initial configurations tried.
    pub q_init_candidates: usize,
    /// Candidates per composition slot with obstacles, per initial configuration.
    pub candidates: usize,
    /// Candidates per all-line-of-sight slot (#1, #3), per initial configuration.
    pub open_candidates: usize,
    /// Plans per algorithm × object for each candidate.
    pub repetitions: u32,
    /// Plans per algorithm × object when the chosen compositions are rechecked.
    pub final_repetitions: u32,
    /// Master seed of that recheck (another seed set than the search's).
    pub final_seed: u64,
    /// Whether each composition may keep the initial configuration of its own candidate (the
    /// thesis gives none, shared or not: a "problem" of Fig. 22 is a composition and a start);
    /// false: one initial configuration for all six, the best one's combination.
    #[serde(default)]
    pub q_init_per_composition: bool,
    /// A rule on the problem, not a score: every algorithm × object of a candidate must reach
    /// its grasp, i.e. of the `reachability_draws` seeded goal draws from the algorithm's source
    /// that have IK solutions within the limits, at least this share has a collision-free one
    /// (the planner's goal roots). 0: no rule.
    #[serde(default)]
    pub min_reachable: f64,
    /// Goal draws per algorithm × object for that rule.
    #[serde(default = "default_draws")]
    pub reachability_draws: u32,
    /// The rule's share is taken relative to the same objects' pose on the bare table (no
    /// cubes, same q_init): the cubes must leave at least `min_reachable` of the collision-free
    /// goal draws the table alone leaves. With the gripper in the planner's model the table
    /// itself blocks most of the uniform WGR draws around a pan, so an absolute share would
    /// refuse the compositions without cubes. Default false: the absolute share.
    #[serde(default)]
    pub reachable_relative_to_table: bool,
    /// A rule on the start: the arm carrying each target's gripper must be free at q_init
    /// with this clearance too (the hardware stage plans these compositions with the gripper
    /// in the model and d_min up to 50 mm). 0: the arm alone at the scene's d_min.
    #[serde(default)]
    pub start_clearance: f64,
}

fn default_draws() -> u32 {
    500
}

/// `[targets]`: the thesis's figures the search scores (§4.6).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Targets {
    /// Line-of-sight share of all paths.
    pub is_los: f64,
    /// Its tolerance.
    pub is_los_tolerance: f64,
    /// Mean ND_e and ND_cb over all paths.
    pub nd: f64,
    /// Their tolerance.
    pub nd_tolerance: f64,
    /// The least line-of-sight share of the slots marked `all_los`.
    pub all_los_min: f64,
}

/// `[q_init]`: degrees, uniform in [lo, hi] per joint.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QInitRanges {
    /// Lower ends.
    pub lo: Vec<f64>,
    /// Upper ends.
    pub hi: Vec<f64>,
}

/// `[object]`: where the mug and pan stand (table frame of the scene), uniform.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectRanges {
    /// x range.
    pub x: [f64; 2],
    /// y range.
    pub y: [f64; 2],
    /// Rotation about z, degrees.
    pub yaw_deg: [f64; 2],
}

/// `[cubes]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CubeRanges {
    /// Edge length range (one size per composition).
    pub edge: [f64; 2],
    /// Stack heights in cubes, inclusive.
    pub height: [u32; 2],
    /// Stack lengths in cubes side by side (1: a tower; more: a wall), inclusive.
    #[serde(default = "one_one")]
    pub length: [u32; 2],
    /// Towers stand within this distance of the objects' origin, in x and in y.
    pub offset: f64,
    /// Least gap between a tower and the objects' footprint, and between towers.
    pub clearance: f64,
    /// Gap between the handle's end and the cube of an `handle_cube` slot.
    pub handle_gap: [f64; 2],
}

/// One composition slot.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Composition {
    /// Scene name (`home-1`).
    pub name: String,
    /// The scene file's description.
    pub description: String,
    /// Towers of cubes, inclusive range.
    #[serde(default)]
    pub towers: [u32; 2],
    /// One cube at the end of the handle (thesis #3).
    #[serde(default)]
    pub handle_cube: bool,
    /// A slot whose paths the thesis reports all line of sight (#1, #3).
    #[serde(default)]
    pub all_los: bool,
}

fn one_one() -> [u32; 2] {
    [1, 1]
}

/// A stack of cubes: `length` side by side along x (or y), `height` high.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stack {
    /// Centre of its footprint (x, y).
    pub at: [f64; 2],
    /// Cubes high.
    pub height: u32,
    /// Cubes side by side.
    pub length: u32,
    /// Whether the cubes line up along x (else y).
    pub along_x: bool,
}

impl Stack {
    /// Half extents of its footprint for cube edge `edge`.
    pub fn half(&self, edge: f64) -> Vector2<f64> {
        let long = self.length as f64 * edge / 2.0;
        if self.along_x {
            Vector2::new(long, edge / 2.0)
        } else {
            Vector2::new(edge / 2.0, long)
        }
    }
}

/// A candidate composition.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// Scene name of the candidate (`q03-home-2-017`).
    pub id: String,
    /// Slot index.
    pub slot: usize,
    /// Initial configuration index.
    pub q: usize,
    /// The objects' origin on the table (x, y).
    pub at: [f64; 2],
    /// Their rotation, degrees.
    pub yaw_deg: f64,
    /// Cube edge.
    pub edge: f64,
    /// Stacks of cubes (towers and walls).
    pub towers: Vec<Stack>,
}

/// A candidate's scores (over the plans with a path, where a path is needed).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Scores {
    /// Plans.
    pub plans: usize,
    /// Share with a path (recorded, not scored: F6 is held out).
    pub success: f64,
    /// Line-of-sight share of the paths.
    pub is_los: f64,
    /// Mean ND_e of the paths.
    pub nd_e: f64,
    /// Mean ND_cb of the paths.
    pub nd_cb: f64,
    /// Median iterations.
    pub median_iterations: f64,
    /// 90th percentile of iterations.
    pub p90_iterations: f64,
    /// Median planning time, ms (recorded, not scored).
    pub median_planning_ms: f64,
}

/// The search, read and checked.
pub struct HomeSearch {
    /// The file.
    pub path: PathBuf,
    /// Its contents.
    pub file: SearchFile,
    /// The base scene.
    pub base: SceneFile,
    /// The objects' footprint in their frame (union of every target object's box): lo, hi.
    pub footprint: (Vector2<f64>, Vector2<f64>),
    /// The table: centre and half extents in x, y; its top's height.
    pub table: (Vector2<f64>, Vector2<f64>, f64),
    /// The target objects' grippers, each once (their bodies join the arm for the start rule).
    pub grippers: Vec<crate::grasp::object::Gripper>,
}

fn uniform(rng: &mut Pcg64, r: [f64; 2]) -> f64 {
    if r[1] > r[0] {
        rng.random_range(r[0]..=r[1])
    } else {
        r[0]
    }
}

/// Whether two rectangles overlap: `a` axis-aligned (centre, half extents), `b` a rectangle
/// given by its four corners (separating axes).
fn overlaps(a_center: Vector2<f64>, a_half: Vector2<f64>, b: &[Vector2<f64>; 4]) -> bool {
    let a = [
        a_center + Vector2::new(-a_half.x, -a_half.y),
        a_center + Vector2::new(a_half.x, -a_half.y),
        a_center + Vector2::new(a_half.x, a_half.y),
        a_center + Vector2::new(-a_half.x, a_half.y),
    ];
    let axes = [Vector2::x(), Vector2::y(), b[1] - b[0], b[3] - b[0]];
    axes.iter().all(|ax| {
        let n = ax.norm();
        if n == 0.0 {
            return true;
        }
        let ax = ax / n;
        let (a0, a1) = a.iter().map(|p| p.dot(&ax)).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
        let (b0, b1) = b.iter().map(|p| p.dot(&ax)).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
        a1 > b0 && b1 > a0
    })
}

impl HomeSearch {
    /// Reads the search file and what it names.
    pub fn load(layout: &Layout, path: &Path) -> Result<Self> {
        let file: SearchFile = crate::base::read_toml(path, "home search file")?;
        let s = &file.search;
        let bad = |field: &str, msg: &str| -> Error { InputError::new(path, field, msg.to_string()).into() };
        if s.q_init_candidates == 0 || s.candidates == 0 || s.open_candidates == 0 || s.repetitions == 0 || s.final_repetitions == 0 {
            return Err(bad("search", "candidate counts and repetitions must be at least 1"));
        }
        if file.compositions.is_empty() {
            return Err(bad("compositions", "needs at least one composition"));
        }
        if file.q_init.lo.len() != file.q_init.hi.len() || file.q_init.lo.iter().zip(&file.q_init.hi).any(|(a, b)| !(a.is_finite() && b.is_finite() && a <= b))
        {
            return Err(bad("q_init", "lo and hi need the same length and lo <= hi"));
        }
        for (i, c) in file.compositions.iter().enumerate() {
            if c.towers[0] > c.towers[1] {
                return Err(bad(&format!("compositions[{i}].towers"), "needs lo <= hi"));
            }
        }
        if file.cubes.height[0] == 0 || file.cubes.height[0] > file.cubes.height[1] || file.cubes.edge[0] <= 0.0 {
            return Err(bad("cubes", "heights from 1 (lo <= hi) and a positive edge"));
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        let base_path = dir.join(&s.base_scene);
        let base = SceneFile::read(&base_path)?;
        if base.q_init_deg.len() != file.q_init.lo.len() {
            return Err(bad("q_init.lo", &format!("has {} joints, the base scene's arm {}", file.q_init.lo.len(), base.q_init_deg.len())));
        }
        let Some(Shape::Box { center, size, .. }) = base.obstacles.first() else {
            return Err(InputError::new(&base_path, "obstacles[0]", "the base scene's first obstacle must be the table (a box)").into());
        };
        let table = (Vector2::new(center[0], center[1]), Vector2::new(size[0] / 2.0, size[1] / 2.0), center[2] + size[2] / 2.0);
        let mut lo = Vector2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = -lo;
        let mut grippers = Vec::new();
        for t in &base.targets {
            let name = t.object.as_deref().ok_or_else(|| InputError::new(&base_path, format!("targets.{}.object", t.name), "needs an object model"))?;
            let obj = GraspObject::load(layout, name)?;
            let (a, b) = obj.aabb();
            lo = lo.inf(&a.xy());
            hi = hi.sup(&b.xy());
            if !grippers.contains(&obj.gripper) {
                grippers.push(obj.gripper.clone());
            }
        }
        if base.targets.is_empty() {
            return Err(InputError::new(&base_path, "targets", "the base scene needs the target objects").into());
        }
        Ok(Self { path: path.to_path_buf(), file, base, footprint: (lo, hi), table, grippers })
    }

    /// The folder the run writes.
    pub fn out_dir(&self, layout: &Layout) -> PathBuf {
        layout.results().join("calibration").join(&self.file.search.name)
    }

    fn rng(&self, parts: &[u64]) -> Pcg64 {
        let seed = parts.iter().fold(splitmix64(self.file.search.seed), |h, p| splitmix64(h ^ p));
        Pcg64::seed_from_u64(seed)
    }

    /// Whether `q_init` is free in the planning scene `ps`: the arm at the scene's d_min, and
    /// with `start_clearance` set, the arm carrying each target's gripper at that clearance.
    fn start_free(&self, ps: &PlanningScene, q_init: &[f64]) -> Result<bool> {
        if !ps.checker(None)?.is_valid(q_init) {
            return Ok(false);
        }
        let c = self.file.search.start_clearance;
        if c > 0.0 {
            for g in &self.grippers {
                let mut arm = ps.arm.clone();
                let adapter = arm.file.link_radius.last().copied().unwrap_or(0.0);
                arm.tool_body = g.body_segments(adapter);
                if !ps.checker_for(arm, None, c)?.is_valid(q_init) {
                    return Ok(false);
                }
            }
        }
        Ok(true)
    }

    /// Initial configuration `k`.
    pub fn q_init(&self, k: usize) -> Vec<f64> {
        let mut rng = self.rng(&[fnv1a(b"q_init"), k as u64]);
        self.file.q_init.lo.iter().zip(&self.file.q_init.hi).map(|(a, b)| uniform(&mut rng, [*a, *b])).collect()
    }

    /// The objects' footprint corners at (`at`, `yaw`), expanded by `grow`.
    fn footprint_at(&self, at: Vector2<f64>, yaw_deg: f64, grow: f64) -> [Vector2<f64>; 4] {
        let (lo, hi) = self.footprint;
        let r = nalgebra::Rotation2::new(yaw_deg.to_radians());
        [
            Vector2::new(lo.x - grow, lo.y - grow),
            Vector2::new(hi.x + grow, lo.y - grow),
            Vector2::new(hi.x + grow, hi.y + grow),
            Vector2::new(lo.x - grow, hi.y + grow),
        ]
        .map(|p| at + r * p)
    }

    fn on_table(&self, center: Vector2<f64>, half: Vector2<f64>) -> bool {
        let (tc, th, _) = self.table;
        (center.x - half.x) >= tc.x - th.x && (center.x + half.x) <= tc.x + th.x && (center.y - half.y) >= tc.y - th.y && (center.y + half.y) <= tc.y + th.y
    }

    /// Candidate `i` of slot `slot` under initial configuration `q`, built by the rules (on
    /// the table, clear of the objects and of each other); None when the rules could not be
    /// met in a bounded number of draws.
    pub fn candidate(&self, q: usize, slot: usize, i: usize) -> Option<Candidate> {
        let c = &self.file.compositions[slot];
        let cubes = &self.file.cubes;
        let mut rng = self.rng(&[fnv1a(b"composition"), q as u64, slot as u64, i as u64]);
        for _ in 0..200 {
            let at = Vector2::new(uniform(&mut rng, self.file.object.x), uniform(&mut rng, self.file.object.y));
            let yaw = uniform(&mut rng, self.file.object.yaw_deg);
            let corners = self.footprint_at(at, yaw, 0.0);
            let (mn, mx) = corners.iter().fold((Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY)), |(a, b), p| (a.inf(p), b.sup(p)));
            if !self.on_table((mn + mx) / 2.0, (mx - mn) / 2.0) {
                continue;
            }
            let edge = uniform(&mut rng, cubes.edge);
            let half = Vector2::repeat(edge / 2.0);
            let mut towers: Vec<Stack> = Vec::new();
            if c.handle_cube {
                // The handle points along the objects' +y: the cube beyond its end.
                let gap = uniform(&mut rng, cubes.handle_gap);
                let dir = nalgebra::Rotation2::new(yaw.to_radians()) * Vector2::y();
                let p = at + dir * (self.footprint.1.y + gap + edge / 2.0);
                if !self.on_table(p, half) {
                    continue;
                }
                towers.push(Stack { at: [p.x, p.y], height: 1, length: 1, along_x: true });
            }
            let n = rng.random_range(c.towers[0]..=c.towers[1]);
            let grown = self.footprint_at(at, yaw, cubes.clearance);
            let mut placed = 0;
            for _ in 0..400 {
                if placed == n {
                    break;
                }
                let p = at + Vector2::new(rng.random_range(-cubes.offset..=cubes.offset), rng.random_range(-cubes.offset..=cubes.offset));
                let st = Stack {
                    at: [p.x, p.y],
                    height: rng.random_range(cubes.height[0]..=cubes.height[1]),
                    length: rng.random_range(cubes.length[0]..=cubes.length[1]),
                    along_x: rng.random_bool(0.5),
                };
                let h = st.half(edge);
                let clear_of_others = towers.iter().all(|o| {
                    let d = (Vector2::from(o.at) - p).abs();
                    let oh = o.half(edge);
                    d.x >= h.x + oh.x + cubes.clearance || d.y >= h.y + oh.y + cubes.clearance
                });
                if self.on_table(p, h) && !overlaps(p, h, &grown) && clear_of_others {
                    towers.push(st);
                    placed += 1;
                }
            }
            if placed < n {
                continue;
            }
            let id = format!("q{q:02}-{}-{i:03}", c.name);
            return Some(Candidate { id, slot, q, at: [at.x, at.y], yaw_deg: yaw, edge, towers });
        }
        None
    }

    /// The scene file of a candidate, named `name`, starting at `q_init`.
    pub fn scene(&self, c: &Candidate, name: &str, q_init: &[f64]) -> SceneFile {
        let mut s = self.base.clone();
        s.name = name.to_string();
        s.description = self.file.compositions[c.slot].description.clone();
        s.q_init_deg = q_init.to_vec();
        s.obstacles.truncate(1);
        let top = self.table.2;
        for st in &c.towers {
            let step = if st.along_x { Vector2::x() } else { Vector2::y() } * c.edge;
            let first = Vector2::from(st.at) - step * ((st.length as f64 - 1.0) / 2.0);
            for k in 0..st.height {
                for i in 0..st.length {
                    let p = first + step * i as f64;
                    s.obstacles.push(Shape::Box { center: [p.x, p.y, top + c.edge * (k as f64 + 0.5)], size: [c.edge; 3], yaw_deg: 0.0 });
                }
            }
        }
        s.targets = self.base.targets.iter().map(|t| Target { position: Some([c.at[0], c.at[1], top]), yaw_deg: c.yaw_deg, ..t.clone() }).collect();
        s
    }
}

/// Scores of a group of rows.
pub fn scores(rows: &[&ReachRow]) -> Scores {
    let paths: Vec<&&ReachRow> = rows.iter().filter(|r| r.core.success).collect();
    let mean = |f: &dyn Fn(&ReachRow) -> Option<f64>| {
        let v: Vec<f64> = paths.iter().filter_map(|r| f(r)).collect();
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let quantile = |mut v: Vec<f64>, q: f64| {
        if v.is_empty() {
            return f64::NAN;
        }
        v.sort_by(f64::total_cmp);
        v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)]
    };
    let iters: Vec<f64> = rows.iter().map(|r| r.core.iterations as f64).collect();
    Scores {
        plans: rows.len(),
        success: paths.len() as f64 / rows.len().max(1) as f64,
        is_los: mean(&|r| r.core.smoothed.is_los.map(|b| b as u8 as f64)),
        nd_e: mean(&|r| r.core.smoothed.nd_e),
        nd_cb: mean(&|r| r.core.smoothed.nd_cb),
        median_iterations: quantile(iters.clone(), 0.5),
        p90_iterations: quantile(iters, 0.9),
        median_planning_ms: quantile(rows.iter().map(|r| 1e3 * r.core.planning_time_s).collect(), 0.5),
    }
}

/// The distance of overall figures from the targets: the sum of squared z-scores (each
/// within its tolerance when |z| ≤ 1).
pub fn objective(t: &Targets, is_los: f64, nd_e: f64, nd_cb: f64) -> f64 {
    let z = |v: f64, target: f64, tol: f64| ((v - target) / tol).powi(2);
    let j = z(is_los, t.is_los, t.is_los_tolerance) + z(nd_e, t.nd, t.nd_tolerance) + z(nd_cb, t.nd, t.nd_tolerance);
    if j.is_finite() {
        j
    } else {
        f64::INFINITY
    }
}

/// The combination of one candidate per slot whose means come closest to the targets: every
/// all-line-of-sight slot takes its candidate with the most line-of-sight paths (it must
/// reach `all_los_min`), the others are searched exhaustively. Returns the chosen index per
/// slot and the objective, or None when an all-line-of-sight slot cannot reach its minimum.
pub fn choose(t: &Targets, slots: &[Composition], scored: &[Vec<Scores>]) -> Option<(Vec<usize>, f64)> {
    let mut pick = vec![usize::MAX; slots.len()];
    let mut free = Vec::new();
    for (s, c) in slots.iter().enumerate() {
        if scored[s].is_empty() {
            return None;
        }
        if c.all_los {
            let best = (0..scored[s].len()).filter(|&i| scored[s][i].is_los.is_finite()).max_by(|&a, &b| {
                let (x, y) = (&scored[s][a], &scored[s][b]);
                x.is_los.total_cmp(&y.is_los).then(y.nd_e.total_cmp(&x.nd_e))
            })?;
            if scored[s][best].is_los < t.all_los_min {
                return None;
            }
            pick[s] = best;
        } else {
            free.push(s);
        }
    }
    let n = slots.len() as f64;
    let fixed = |f: &dyn Fn(&Scores) -> f64| slots.iter().enumerate().filter(|(_, c)| c.all_los).map(|(s, _)| f(&scored[s][pick[s]])).sum::<f64>();
    let (los0, e0, cb0) = (fixed(&|x| x.is_los), fixed(&|x| x.nd_e), fixed(&|x| x.nd_cb));
    let mut idx = vec![0usize; free.len()];
    let mut best: Option<(Vec<usize>, f64)> = None;
    loop {
        let (mut los, mut e, mut cb) = (los0, e0, cb0);
        for (k, &s) in free.iter().enumerate() {
            let x = &scored[s][idx[k]];
            los += x.is_los;
            e += x.nd_e;
            cb += x.nd_cb;
        }
        let j = objective(t, los / n, e / n, cb / n);
        if best.as_ref().is_none_or(|b| j < b.1) {
            best = Some((idx.clone(), j));
        }
        // Next combination (odometer).
        let mut k = 0;
        loop {
            if k == free.len() {
                let (chosen, j) = best?;
                for (k, &s) in free.iter().enumerate() {
                    pick[s] = chosen[k];
                }
                return Some((pick, j));
            }
            idx[k] += 1;
            if idx[k] < scored[free[k]].len() {
                break;
            }
            idx[k] = 0;
            k += 1;
        }
    }
}

/// The pick of one initial configuration: the chosen candidate per slot (indices into
/// `SearchRun::candidates`) and the objective; None where an all-line-of-sight slot missed its
/// minimum.
pub type Pick = Option<(Vec<usize>, f64)>;

/// One run of the search: what was tried and what was chosen.
pub struct SearchRun {
    /// Every candidate that met the rules, with its scores.
    pub candidates: Vec<(Candidate, Scores)>,
    /// Per initial configuration: its angles and its pick.
    pub per_q: Vec<(Vec<f64>, Pick)>,
    /// The best initial configuration (its combination is the chosen one unless each
    /// composition keeps its own).
    pub best_q: Option<usize>,
    /// The chosen candidate per slot (indices into `candidates`) and the objective.
    pub chosen: Pick,
    /// The chosen compositions rechecked on the final seed set: scores per slot and overall.
    pub recheck: Option<(Vec<Scores>, Scores)>,
    /// Where the chosen scene files were written.
    pub chosen_dir: PathBuf,
}

/// Plans every scene of `scenes_dir` named in `names` with the home study's experiment
/// (its algorithms and targets), `reps` times each, master seed `seed`; rows by scene.
fn plan_scenes(search: &HomeSearch, names: &[String], scenes_dir: &Path, reps: u32, seed: u64, opts: &RunOptions) -> Result<BTreeMap<String, Vec<ReachRow>>> {
    let study = home_study(search, names, scenes_dir, reps, seed, opts)?;
    let sweep = runner::sweep(&study, opts)?;
    let mut by: BTreeMap<String, Vec<ReachRow>> = BTreeMap::new();
    for r in sweep.rows {
        by.entry(r.core.environment.clone()).or_default().push(r);
    }
    Ok(by)
}

/// Per scene of `names`: the least share, over its algorithms × objects, of the `draws` seeded
/// goal draws with an IK solution within the joint limits that also have a collision-free one
/// (what the planner would take as goal roots): how much of the reachable grasping the cubes
/// leave. Nothing is planned.
fn reachability(
    search: &HomeSearch,
    names: &[String],
    scenes_dir: &Path,
    draws: u32,
    seed: u64,
    opts: &RunOptions,
) -> Result<BTreeMap<String, BTreeMap<String, f64>>> {
    let study = home_study(search, names, scenes_dir, 1, seed, opts)?;
    let res = &study.res;
    let mut shares: BTreeMap<String, BTreeMap<String, f64>> = BTreeMap::new();
    for trial in &study.trials {
        let t = &trial.levels;
        let learned = &res.models[&t.object];
        let approach = if res.grasp.final_approach { learned.object.gripper.approach_offset() } else { 0.0 };
        let object_pose = res.scenes[&t.scene.0].scene.file.targets[t.target].object_pose();
        let mut sampler = crate::planner::pose_goals::PoseGoalSampler {
            source: t.pose_source(&learned.model),
            object_pose,
            ik: res.solver(t),
            approach_offset: approach,
            approach_check: None,
            grader: None,
        };
        let checker = res.checker(t);
        let mut rng = Pcg64::seed_from_u64(trial.seed);
        let mut out = Vec::new();
        let (mut hit, mut solvable) = (0u32, 0u32);
        for _ in 0..draws {
            out.clear();
            crate::planner::goal_regions::GoalSampler::sample_goals(&mut sampler, &mut rng, &mut out);
            if !out.is_empty() {
                solvable += 1;
                if out.iter().any(|q| checker.is_valid(q)) {
                    hit += 1;
                }
            }
        }
        let share = if solvable == 0 { 0.0 } else { hit as f64 / solvable as f64 };
        shares.entry(t.scene.0.clone()).or_default().insert(format!("{} x {}", t.algorithm.name(), t.object), share);
    }
    Ok(shares)
}

/// The least over a scene's algorithms × objects of its share, or of its share relative to
/// `bare`'s (the same pose without cubes; a pair the bare table already blocks entirely
/// counts as kept).
fn least_share(scene: Option<&BTreeMap<String, f64>>, bare: Option<&BTreeMap<String, f64>>) -> f64 {
    let Some(scene) = scene else { return 0.0 };
    scene
        .iter()
        .map(|(k, &v)| match bare {
            None => v,
            Some(b) => match b.get(k).copied() {
                Some(r) if r > 0.0 => v / r,
                Some(_) => 1.0,
                None => 0.0,
            },
        })
        .fold(1.0, f64::min)
}

/// The home study's experiment over the scenes `names` of `scenes_dir`, one block of `reps`.
fn home_study(search: &HomeSearch, names: &[String], scenes_dir: &Path, reps: u32, seed: u64, opts: &RunOptions) -> Result<ReachStudy> {
    let exp_path = search.path.parent().unwrap_or(Path::new(".")).join(&search.file.search.experiment);
    let mut doc: toml::Table = crate::base::read_toml(&exp_path, "experiment file")?;
    let first = doc.get("blocks").and_then(|b| b.as_array()).and_then(|b| b.first()).and_then(|b| b.get("factors")).cloned();
    let factors = first.and_then(|f| f.as_table().cloned()).ok_or_else(|| InputError::new(&exp_path, "blocks[0].factors", "the home study needs a block"))?;
    let mut block = toml::Table::new();
    block.insert("name".into(), "calibration".into());
    block.insert("repetitions".into(), (reps as i64).into());
    let mut f = toml::Table::new();
    f.insert("algorithm".into(), factors.get("algorithm").cloned().unwrap_or(toml::Value::Array(Vec::new())));
    f.insert("scene".into(), toml::Value::Array(names.iter().map(|n| n.clone().into()).collect()));
    f.insert("target".into(), factors.get("target").cloned().unwrap_or(toml::Value::Array(Vec::new())));
    block.insert("factors".into(), f.into());
    doc.insert("blocks".into(), toml::Value::Array(vec![block.into()]));
    if let Some(st) = doc.get_mut("study").and_then(|s| s.as_table_mut()) {
        st.insert("master_seed".into(), ((seed >> 1) as i64).into());
        st.insert("name".into(), format!("{}-calibration", search.file.search.name).into());
    }
    let abs = std::fs::canonicalize(scenes_dir).at(scenes_dir)?;
    if let Some(w) = doc.get_mut("world").and_then(|s| s.as_table_mut()) {
        w.insert("scenes_dir".into(), abs.display().to_string().into());
    }
    let text = toml::to_string(&doc).map_err(|e| InputError::new(&exp_path, "file", e.to_string()))?;
    runner::resolve(Experiment::parse(&exp_path, text, ReachStudy::FACTORS)?, opts)
}

fn write_scene(path: &Path, header: &str, s: &SceneFile) -> Result<()> {
    let body = toml::to_string(s).map_err(|e| Error::Failed(format!("cannot write scene {}: {e}", s.name)))?;
    Ok(write_bytes_atomically(path, format!("{header}{body}").as_bytes())?)
}

/// Runs the search at `path`; with `write`, puts the chosen compositions into
/// `experiments/scenes/`.
pub fn run(layout: &Layout, path: &Path, write: bool, opts: &RunOptions) -> Result<(SearchRun, String)> {
    let search = HomeSearch::load(layout, path)?;
    let s = &search.file.search;
    let out = search.out_dir(layout);
    let work = out.join("candidates");
    if work.exists() {
        std::fs::remove_dir_all(&work).at(&work)?;
    }
    std::fs::create_dir_all(&work).at(&work)?;
    let quiet = RunOptions { quiet: true, ..opts.clone() };
    let started = std::time::Instant::now();
    let mut candidates: Vec<(Candidate, Scores)> = Vec::new();
    let mut per_q = Vec::new();
    let base_scene = {
        let file = work.join("base.toml");
        write_scene(&file, "", &search.base)?;
        PlanningScene::load(layout, &file)?
    };
    for q in 0..s.q_init_candidates {
        let q_init = search.q_init(q);
        if !search.start_free(&base_scene, &q_init)? {
            if !opts.quiet {
                eprintln!(
                    "{}: q_init {}/{} [{}]: the arm collides with the table or leaves its limits; skipped",
                    s.name,
                    q + 1,
                    s.q_init_candidates,
                    fmt_q(&q_init)
                );
            }
            per_q.push((q_init, None));
            continue;
        }
        // Candidates by the rules, with the arm free at q_init in each.
        let mut mine: Vec<Vec<Candidate>> = vec![Vec::new(); search.file.compositions.len()];
        let dir = work.join(format!("q{q:02}"));
        std::fs::create_dir_all(&dir).at(&dir)?;
        for (slot, c) in search.file.compositions.iter().enumerate() {
            let n = if c.all_los { s.open_candidates } else { s.candidates };
            for i in 0..n {
                let Some(cand) = search.candidate(q, slot, i) else { continue };
                let scene = search.scene(&cand, &cand.id, &q_init);
                let file = dir.join(format!("{}.toml", cand.id));
                write_scene(&file, "", &scene)?;
                let ps = PlanningScene::load(layout, &file)?;
                if search.start_free(&ps, &q_init)? {
                    mine[slot].push(cand);
                }
            }
        }
        let mut unreachable = 0;
        if s.min_reachable > 0.0 {
            let all: Vec<String> = mine.iter().flatten().map(|c| c.id.clone()).collect();
            if !all.is_empty() {
                let seed = splitmix64(s.seed ^ fnv1a(b"reach") ^ q as u64);
                let mut share = reachability(&search, &all, &dir, s.reachability_draws, seed, &quiet)?;
                if s.reachable_relative_to_table {
                    // The pose on the bare table beside each candidate that misses the absolute
                    // share (one that meets it meets the relative one: the bare share is ≤ 1).
                    let mut bare_names = Vec::new();
                    for c in mine.iter().flatten().filter(|c| least_share(share.get(&c.id), None) < s.min_reachable) {
                        let bare = Candidate { towers: Vec::new(), ..c.clone() };
                        let name = format!("{}-bare", c.id);
                        write_scene(&dir.join(format!("{name}.toml")), "", &search.scene(&bare, &name, &q_init))?;
                        bare_names.push(name);
                    }
                    if !bare_names.is_empty() {
                        share.extend(reachability(&search, &bare_names, &dir, s.reachability_draws, seed, &quiet)?);
                    }
                }
                for slot in mine.iter_mut() {
                    let before = slot.len();
                    slot.retain(|c| {
                        let bare = s.reachable_relative_to_table.then(|| share.get(&format!("{}-bare", c.id))).flatten();
                        least_share(share.get(&c.id), bare) >= s.min_reachable
                    });
                    unreachable += before - slot.len();
                }
            }
        }
        let names: Vec<String> = mine.iter().flatten().map(|c| c.id.clone()).collect();
        if let Some(empty) = mine.iter().position(Vec::is_empty) {
            if !opts.quiet {
                eprintln!(
                    "{}: q_init {}/{}: no candidate of {} meets the rules (the arm free at q_init, the cubes placeable)",
                    s.name,
                    q + 1,
                    s.q_init_candidates,
                    search.file.compositions[empty].name
                );
            }
            per_q.push((q_init, None));
            continue;
        }
        let rows = plan_scenes(&search, &names, &dir, s.repetitions, splitmix64(s.seed ^ (q as u64 + 1)), &quiet)?;
        let mut scored: Vec<Vec<Scores>> = Vec::new();
        let base = candidates.len();
        let mut offsets = Vec::new();
        for slot_cands in &mine {
            offsets.push(candidates.len());
            let mut v = Vec::new();
            for c in slot_cands {
                let r: Vec<&ReachRow> = rows.get(&c.id).map(|v| v.iter().collect::<Vec<_>>()).unwrap_or_default();
                let sc = scores(&r);
                v.push(sc);
                candidates.push((c.clone(), sc));
            }
            scored.push(v);
        }
        let _ = base;
        let choice = choose(&search.file.targets, &search.file.compositions, &scored)
            .map(|(pick, j)| (pick.iter().enumerate().map(|(s, i)| offsets[s] + i).collect(), j));
        if !opts.quiet {
            let j = choice.as_ref().map_or("no all-line-of-sight candidate".to_string(), |(_, j): &(Vec<usize>, f64)| format!("objective {j:.3}"));
            eprintln!(
                "{}: q_init {}/{} [{}]: {} candidates ({unreachable} more left out: the cubes block more than {:.0} % of an algorithm's reachable goal draws), {j} ({:.0} s)",
                s.name,
                q + 1,
                s.q_init_candidates,
                fmt_q(&q_init),
                names.len(),
                100.0 * (1.0 - s.min_reachable),
                started.elapsed().as_secs_f64()
            );
        }
        per_q.push((q_init, choice));
    }
    let best_q = (0..per_q.len())
        .filter(|&q| per_q[q].1.is_some())
        .min_by(|&a, &b| per_q[a].1.as_ref().map(|c| c.1).unwrap_or(f64::INFINITY).total_cmp(&per_q[b].1.as_ref().map(|c| c.1).unwrap_or(f64::INFINITY)));
    let chosen: Pick = if s.q_init_per_composition {
        // One candidate per slot from every initial configuration's candidates.
        let slots = search.file.compositions.len();
        let by_slot: Vec<Vec<usize>> = (0..slots).map(|slot| (0..candidates.len()).filter(|&i| candidates[i].0.slot == slot).collect()).collect();
        let scored: Vec<Vec<Scores>> = by_slot.iter().map(|v| v.iter().map(|&i| candidates[i].1).collect()).collect();
        choose(&search.file.targets, &search.file.compositions, &scored)
            .map(|(pick, j)| (pick.iter().enumerate().map(|(slot, &i)| by_slot[slot][i]).collect(), j))
    } else {
        best_q.and_then(|bq| per_q[bq].1.clone())
    };
    let chosen_dir = out.join("chosen");
    let mut recheck = None;
    if let Some((picks, _)) = &chosen {
        std::fs::create_dir_all(&chosen_dir).at(&chosen_dir)?;
        let mut names = Vec::new();
        for (slot, &ci) in picks.iter().enumerate() {
            let c = &candidates[ci].0;
            let header = format!(
                "# Built by the calibration search {} (seed {}, initial configuration {}, commit {}): reachgrasp calibrate home.\n# Candidates and scores: results/calibration/{}/candidates.csv. docs/RECONSTRUCTION.md.\n",
                path.display(),
                s.seed,
                c.q,
                crate::runner::checkpoint::COMMIT,
                s.name
            );
            let name = search.file.compositions[slot].name.clone();
            let origin = format!("# Composition {}: candidate {} of the search.\n", name, c.id);
            write_scene(&chosen_dir.join(format!("{name}.toml")), &format!("{header}{origin}"), &search.scene(c, &name, &search.q_init(c.q)))?;
            names.push(name);
        }
        let rows = plan_scenes(&search, &names, &chosen_dir, s.final_repetitions, s.final_seed, &quiet)?;
        let per: Vec<Scores> = names.iter().map(|n| scores(&rows.get(n).map(|v| v.iter().collect::<Vec<_>>()).unwrap_or_default())).collect();
        let all: Vec<&ReachRow> = rows.values().flatten().collect();
        recheck = Some((per, scores(&all)));
        if write {
            for n in &names {
                let from = chosen_dir.join(format!("{n}.toml"));
                let to = layout.experiments().join("scenes").join(format!("{n}.toml"));
                let text = std::fs::read_to_string(&from).at(&from)?;
                write_bytes_atomically(&to, text.as_bytes())?;
            }
        }
    }
    let run = SearchRun { candidates, per_q, best_q, chosen, recheck, chosen_dir };
    let report = render(&search, &run, write, started.elapsed().as_secs_f64());
    write_bytes_atomically(&out.join("candidates.csv"), candidates_csv(&search, &run).as_bytes())?;
    write_bytes_atomically(&out.join("report.md"), report.as_bytes())?;
    Ok((run, report))
}

fn fmt_q(q: &[f64]) -> String {
    q.iter().map(|v| format!("{v:.1}")).collect::<Vec<_>>().join(", ")
}

fn candidates_csv(search: &HomeSearch, run: &SearchRun) -> String {
    let mut s = String::from("q_init_index,q_init_deg,composition,candidate,object_x,object_y,object_yaw_deg,cube_edge,towers,plans,success,is_los,nd_e,nd_cb,median_iterations,p90_iterations,median_planning_ms,chosen\n");
    let chosen: std::collections::BTreeSet<usize> = run.chosen.iter().flat_map(|(p, _)| p.iter().copied()).collect();
    for (i, (c, sc)) in run.candidates.iter().enumerate() {
        let towers: Vec<String> =
            c.towers.iter().map(|t| format!("{:.0}:{:.0}:{}x{}{}", t.at[0], t.at[1], t.length, t.height, if t.along_x { "x" } else { "y" })).collect();
        let _ = writeln!(
            s,
            "{},{},{},{},{:.1},{:.1},{:.1},{:.1},{},{},{:.4},{:.4},{:.4},{:.4},{},{},{:.3},{}",
            c.q,
            fmt_q(&run.per_q[c.q].0).replace(", ", " "),
            search.file.compositions[c.slot].name,
            c.id,
            c.at[0],
            c.at[1],
            c.yaw_deg,
            c.edge,
            towers.join(" "),
            sc.plans,
            sc.success,
            sc.is_los,
            sc.nd_e,
            sc.nd_cb,
            sc.median_iterations,
            sc.p90_iterations,
            sc.median_planning_ms,
            chosen.contains(&i)
        );
    }
    s
}

fn render(search: &HomeSearch, run: &SearchRun, wrote: bool, seconds: f64) -> String {
    let t = &search.file.targets;
    let s = &search.file.search;
    let mut o = format!(
        "# Calibration search `{}`\n\n{} initial configurations × ({} candidates per composition with obstacles, {} per open one), {} plans per algorithm × object each; seed {}; {:.0} s.\n\nTargets (thesis §4.6): IsLOS {:.1} ± {:.1} %, {} at ≥ {:.0} %; mean ND_e and ND_cb {:.2} ± {:.2}.\n\n",
        s.name,
        s.q_init_candidates,
        s.candidates,
        s.open_candidates,
        s.repetitions,
        s.seed,
        seconds,
        100.0 * t.is_los,
        100.0 * t.is_los_tolerance,
        search.file.compositions.iter().filter(|c| c.all_los).map(|c| c.name.as_str()).collect::<Vec<_>>().join(" and "),
        100.0 * t.all_los_min,
        t.nd,
        t.nd_tolerance
    );
    o += "| q_init | angles (deg) | objective |\n| --- | --- | --- |\n";
    for (q, (angles, c)) in run.per_q.iter().enumerate() {
        let j = c.as_ref().map_or("— (no candidate for a composition, or an open one below its minimum)".to_string(), |c| format!("{:.3}", c.1));
        let mark = if run.best_q == Some(q) {
            if s.q_init_per_composition {
                " (best alone)"
            } else {
                " (chosen)"
            }
        } else {
            ""
        };
        let _ = writeln!(o, "| {q}{mark} | {} | {j} |", fmt_q(angles));
    }
    if let (Some((picks, j)), Some((per, all))) = (&run.chosen, &run.recheck) {
        let how = if s.q_init_per_composition {
            "each composition with the initial configuration of its candidate".to_string()
        } else {
            format!("q_init {}", run.best_q.unwrap_or_default())
        };
        let _ = write!(
            o,
            "\nChosen ({how}; objective {j:.3} on the search's plans), rechecked with {} plans per algorithm × object on seed {}:\n\n| composition | candidate | plans | IsLOS | mean ND_e | mean ND_cb | iterations median / p90 | planning time median (ms) | path success |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
            s.final_repetitions, s.final_seed
        );
        for (k, sc) in per.iter().enumerate() {
            let c = &run.candidates[picks[k]].0;
            let _ = writeln!(o, "| {} | {} | {} | {} |", search.file.compositions[k].name, c.id, sc.plans, score_cells(sc));
        }
        let _ = writeln!(o, "| all | | {} | {} |", all.plans, score_cells(all));
        let ok = (all.is_los - t.is_los).abs() <= t.is_los_tolerance
            && (all.nd_e - t.nd).abs() <= t.nd_tolerance
            && (all.nd_cb - t.nd).abs() <= t.nd_tolerance
            && search.file.compositions.iter().zip(per).all(|(c, sc)| !c.all_los || sc.is_los >= t.all_los_min);
        let _ = writeln!(o, "\nTargets {} on the recheck. Path success is recorded, not scored (finding F6 is held out).", if ok { "met" } else { "NOT met" });
        let _ =
            writeln!(o, "{}", if wrote { "Written to experiments/scenes/." } else { "Not written (run with --write to put them into experiments/scenes/)." });
    } else {
        o += "\nNo initial configuration had every open composition at its line-of-sight minimum: nothing chosen.\n";
    }
    o
}

fn score_cells(s: &Scores) -> String {
    format!(
        "{:.1} % | {:.3} | {:.3} | {:.0} / {:.0} | {:.2} | {:.1} %",
        100.0 * s.is_los,
        s.nd_e,
        s.nd_cb,
        s.median_iterations,
        s.p90_iterations,
        s.median_planning_ms,
        100.0 * s.success
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn comp(name: &str, all_los: bool) -> Composition {
        Composition { name: name.into(), description: String::new(), towers: [0, 0], handle_cube: false, all_los }
    }

    fn sc(is_los: f64, nd: f64) -> Scores {
        Scores { plans: 10, success: 1.0, is_los, nd_e: nd, nd_cb: nd, ..Default::default() }
    }

    #[test]
    fn the_combination_closest_to_the_targets_is_chosen() {
        let t = Targets { is_los: 0.455, is_los_tolerance: 0.05, nd: 0.66, nd_tolerance: 0.15, all_los_min: 0.95 };
        let slots = [comp("a", true), comp("b", false), comp("c", false)];
        // a: all line of sight. b and c: means over the three slots should reach 0.455 / 0.66.
        let scored = vec![vec![sc(0.9, 0.0), sc(1.0, 0.0)], vec![sc(0.0, 0.3), sc(0.2, 1.0), sc(0.5, 0.1)], vec![sc(0.1, 1.0), sc(0.9, 0.9)]];
        let (pick, j) = choose(&t, &slots, &scored).unwrap();
        // Overall: (1.0 + 0.2 + 0.1) / 3 = 0.433, ND (0 + 1.0 + 1.0) / 3 = 0.667.
        assert_eq!(pick, [1, 1, 0]);
        assert!(j < 0.3, "{j}");
        // An open slot below its minimum: nothing can be chosen.
        let scored = vec![vec![sc(0.9, 0.0)], vec![sc(0.0, 0.3)], vec![sc(0.1, 1.0)]];
        assert!(choose(&t, &slots, &scored).is_none());
        assert_eq!(objective(&t, 0.455, 0.66, 0.66), 0.0);
        assert!((objective(&t, 0.505, 0.66, 0.81) - 2.0).abs() < 1e-9);
    }

    #[test]
    fn rectangles_overlap_by_separating_axes() {
        let r = nalgebra::Rotation2::new(std::f64::consts::FRAC_PI_4);
        let diamond = [Vector2::new(-1.0, -1.0), Vector2::new(1.0, -1.0), Vector2::new(1.0, 1.0), Vector2::new(-1.0, 1.0)].map(|p| r * p);
        assert!(overlaps(Vector2::new(0.0, 0.0), Vector2::new(0.1, 0.1), &diamond));
        // Beyond the diamond's tip (√2) in x, and off its edge along the diagonal.
        assert!(!overlaps(Vector2::new(1.6, 0.0), Vector2::new(0.1, 0.1), &diamond));
        assert!(!overlaps(Vector2::new(1.2, 1.2), Vector2::new(0.2, 0.2), &diamond));
        assert!(overlaps(Vector2::new(1.4, 0.0), Vector2::new(0.1, 0.1), &diamond));
    }
}
