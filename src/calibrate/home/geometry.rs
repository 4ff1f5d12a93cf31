//! Candidate compositions built by the rules: the objects' shared pose on the table, towers of
//! cubes on the table clear of the objects and of each other (or the cube at the handle), the
//! arm free at its initial configuration; each candidate and initial configuration a seeded
//! draw, so a candidate is rebuilt from its id. [`HomeSearch`] reads and checks the search
//! file and holds the base scene these are built on.

use std::path::{Path, PathBuf};

use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use super::schema::SearchFile;
use crate::base::seed::{fnv1a, splitmix64};
use crate::base::{Error, InputError, Layout, Result};
use crate::collision::ValidityChecker;
use crate::grasp::object::GraspObject;
use crate::runner::scene::PlanningScene;
use crate::world::scene::{SceneFile, Shape, Target};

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
    pub(super) fn start_free(&self, ps: &PlanningScene, q_init: &[f64]) -> Result<bool> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
