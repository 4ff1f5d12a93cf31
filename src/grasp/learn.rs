//! From graspability map to grasp regions to mixtures (thesis §3.2, Appendix III), and the
//! shape-based workspace goal regions of IKBiRRT (Berenson et al. 2009; thesis §2.6.3):
//! `reachgrasp learn <object>` builds and caches a [`GraspModel`] under results/grasp-models/.
//!
//! Map: TCP positions on a grid over the object's box (grown by a margin) × approach
//! directions on a Fibonacci sphere × rolls in [0, π), each graded in parallel. Regions: the
//! fit-and-split box decomposition of the successful TCP positions; each region's 6D pose
//! samples (x, y, z and extrinsic roll-pitch-yaw, radians) get a GMM chosen by BIC and 6D
//! bounds; regions are drawn with weights ∝ the sum of their six bound widths (thesis §3.2).

use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::gmm::{self, Gmm, GmmSettings};
use super::mvbb::{self, DecompositionSettings, Obb};
use super::object::GraspObject;
use super::quality::{evaluate, GraspVerdict};

/// Bumped whenever grading, map or learning code changes, so cached models are rebuilt.
pub const ALGORITHM_REVISION: u32 = 7;

crate::row_schema! {
    /// One graded TCP pose of a graspability map (object frame).
    pub struct MapRow {
        /// TCP x.
        pub x: f64,
        /// TCP y.
        pub y: f64,
        /// TCP z.
        pub z: f64,
        /// Roll (about fixed x), radians.
        pub roll: f64,
        /// Pitch (about fixed y), radians.
        pub pitch: f64,
        /// Yaw (about fixed z), radians.
        pub yaw: f64,
        /// Grade in [0, 1].
        pub grade: f64,
        /// Grade ≥ 0.7.
        pub success: bool,
        /// `graded`, `penetration`, `empty`, `no_force_closure`.
        pub verdict: String,
    }
}

/// The grid of poses of an object's map.
pub fn map_poses(obj: &GraspObject) -> Vec<Isometry3<f64>> {
    let f = &obj.file;
    let (lo, hi) = obj.aabb();
    let (lo, hi) = (lo - Vector3::repeat(f.map_margin), hi + Vector3::repeat(f.map_margin));
    let n: Vec<usize> = (0..3).map(|k| ((hi[k] - lo[k]) / f.map_spacing).floor() as usize + 1).collect();
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let dirs: Vec<Vector3<f64>> = (0..f.map_directions)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / f.map_directions as f64;
            let r = (1.0 - z * z).sqrt();
            Vector3::new(r * (golden * i as f64).cos(), r * (golden * i as f64).sin(), z)
        })
        .collect();
    let mut out = Vec::new();
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                // Centre the grid in the grown box.
                let off = |a: usize, m: usize| (hi[a] - lo[a] - (m - 1) as f64 * f.map_spacing) / 2.0;
                let p = Vector3::new(lo.x + off(0, n[0]) + i as f64 * f.map_spacing, lo.y + off(1, n[1]) + j as f64 * f.map_spacing, lo.z + off(2, n[2]) + k as f64 * f.map_spacing);
                for d in &dirs {
                    let align = UnitQuaternion::rotation_between(&Vector3::z(), d).unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
                    for r in 0..f.map_rolls {
                        let roll = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI * r as f64 / f.map_rolls as f64);
                        out.push(Isometry3::from_parts(Translation3::from(p), align * roll));
                    }
                }
            }
        }
    }
    out
}

/// Grades every pose of the map in parallel (order preserved).
pub fn graspability_map(obj: &GraspObject) -> Vec<MapRow> {
    map_poses(obj)
        .par_iter()
        .map(|t| {
            let q = evaluate(obj, t);
            let (roll, pitch, yaw) = t.rotation.euler_angles();
            let p = t.translation.vector;
            let verdict = match q.verdict {
                GraspVerdict::Graded => "graded",
                GraspVerdict::Penetration => "penetration",
                GraspVerdict::Empty => "empty",
                GraspVerdict::NoForceClosure => "no_force_closure",
            };
            MapRow { x: p.x, y: p.y, z: p.z, roll, pitch, yaw, grade: q.grade, success: q.success(), verdict: verdict.into() }
        })
        .collect()
}

/// A grasp region: its box of TCP positions, 6D bounds and mixture.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GraspRegion {
    /// Box around the region's successful TCP positions.
    pub obb: Obb,
    /// Lower 6D bounds (x, y, z, roll, pitch, yaw).
    pub lo: [f64; 6],
    /// Upper 6D bounds.
    pub hi: [f64; 6],
    /// Successful poses in the region.
    pub n_poses: usize,
    /// Mixture over the 6D poses (components chosen by BIC).
    pub gmm: Gmm,
    /// BIC per number of components tried.
    pub bic: Vec<(usize, f64)>,
}

impl GraspRegion {
    /// Sum of the six bound widths: the region's weight.
    pub fn weight(&self) -> f64 {
        self.lo.iter().zip(&self.hi).map(|(l, h)| h - l).sum()
    }

    /// A TCP pose (object frame) from the region's mixture truncated to its 6D bounds.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Isometry3<f64> {
        let x = self.gmm.sample_truncated(&self.lo, &self.hi, 200, rng);
        Isometry3::from_parts(Translation3::new(x[0], x[1], x[2]), UnitQuaternion::from_euler_angles(x[3], x[4], x[5]))
    }
}

/// One of `items` drawn with probability ∝ `weight` (one uniform draw); `None` when there is
/// nothing to draw or no positive total weight.
pub fn pick_weighted<'a, T, R: Rng + ?Sized>(items: &'a [T], weight: impl Fn(&T) -> f64, rng: &mut R) -> Option<&'a T> {
    let total: f64 = items.iter().map(&weight).sum();
    if items.is_empty() || total.is_nan() || total <= 0.0 {
        return None;
    }
    let mut u = rng.random::<f64>() * total;
    items.iter().find(|x| {
        u -= weight(x);
        u <= 0.0
    }).or(items.last())
}

/// A workspace goal region (Berenson et al. 2009): reference frame T_w^0 (object frame here)
/// and bounds B^w on (x, y, z, roll, pitch, yaw).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Wgr {
    /// Name.
    pub name: String,
    /// Reference frame: centre and axes (columns).
    pub frame: Obb,
    /// Lower bounds in the frame.
    pub lo: [f64; 6],
    /// Upper bounds.
    pub hi: [f64; 6],
}

impl Wgr {
    /// Volume of the position bounds (WGRs are chosen with probability ∝ volume).
    pub fn volume(&self) -> f64 {
        (0..3).map(|k| self.hi[k] - self.lo[k]).product()
    }

    /// A uniform sample T_sample^w mapped to the object frame: T_w · T_sample.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Isometry3<f64> {
        let v: Vec<f64> = (0..6).map(|k| self.lo[k] + (self.hi[k] - self.lo[k]) * rng.random::<f64>()).collect();
        let ax = self.frame.axes;
        let rot = nalgebra::Rotation3::from_basis_unchecked(&[Vector3::from(ax[0]), Vector3::from(ax[1]), Vector3::from(ax[2])]);
        let tw = Isometry3::from_parts(Translation3::from(Vector3::from(self.frame.center)), UnitQuaternion::from_rotation_matrix(&rot));
        tw * Isometry3::from_parts(Translation3::new(v[0], v[1], v[2]), UnitQuaternion::from_euler_angles(v[3], v[4], v[5]))
    }
}

/// Everything learned for one object.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GraspModel {
    /// Object name.
    pub object: String,
    /// Hash of the inputs (object and gripper files, settings, crate version).
    pub input_key: String,
    /// Poses in the map.
    pub map_size: usize,
    /// Successful poses.
    pub map_successes: usize,
    /// Grasp regions.
    pub regions: Vec<GraspRegion>,
    /// Shape-based WGRs for IKBiRRT.
    pub wgrs: Vec<Wgr>,
}

impl GraspModel {
    /// Draws a grasp pose (object frame): a region by weight, then its truncated mixture.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<Isometry3<f64>> {
        pick_weighted(&self.regions, GraspRegion::weight, rng).map(|r| r.sample(rng))
    }
}

/// Learning settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LearnSettings {
    /// Box decomposition of successful TCP positions.
    pub regions: DecompositionSettings,
    /// Box decomposition of the object's cloud (WGRs).
    pub wgr: DecompositionSettings,
    /// EM settings.
    pub gmm: GmmSettings,
    /// Numbers of components tried per region (BIC picks one; at most one per 30 poses).
    pub components: Vec<usize>,
    /// Poses per region used for fitting (a seeded subsample above this).
    pub max_fit_points: usize,
    /// Seed of subsampling and EM.
    pub seed: u64,
}

impl Default for LearnSettings {
    fn default() -> Self {
        Self {
            regions: DecompositionSettings { theta_max: 0.999, min_points: 100, max_boxes: 60, cell: 0.0 },
            wgr: DecompositionSettings { theta_max: 0.995, min_points: 30, max_boxes: 12, cell: 0.0 },
            gmm: GmmSettings { n_init: 2, ..GmmSettings::default() },
            components: vec![1, 2, 3, 4, 6, 8, 12, 16, 24, 32],
            max_fit_points: 3000,
            seed: 2015,
        }
    }
}

/// Builds the grasp model of `obj` from its map.
pub fn learn(obj: &GraspObject, map: &[MapRow], s: &LearnSettings, input_key: String) -> GraspModel {
    let ok: Vec<&MapRow> = map.iter().filter(|r| r.success).collect();
    let pos: Vec<Vector3<f64>> = ok.iter().map(|r| Vector3::new(r.x, r.y, r.z)).collect();
    let mut rng = Pcg64::seed_from_u64(s.seed);
    // Each TCP position stands for a cell of the map's grid.
    let boxes = mvbb::decompose(&pos, &DecompositionSettings { cell: obj.file.map_spacing, ..s.regions.clone() });
    let regions = boxes
        .into_iter()
        .filter_map(|(obb, mut idx)| {
            // Map order, so subsampling and EM start from the same sequence whatever the split order.
            idx.sort_unstable();
            let members: Vec<DVector<f64>> = idx.iter().map(|&i| ok[i]).map(|r| DVector::from_vec(vec![r.x, r.y, r.z, r.roll, r.pitch, r.yaw])).collect();
            if members.len() < 7 {
                return None;
            }
            let mut lo = [f64::INFINITY; 6];
            let mut hi = [f64::NEG_INFINITY; 6];
            for m in &members {
                for k in 0..6 {
                    lo[k] = lo[k].min(m[k]);
                    hi[k] = hi[k].max(m[k]);
                }
            }
            // Each map pose stands for a cell of the grid: half a position step and half an
            // angular step around it. Without this a region one grid layer thick would have a
            // zero-width bound that no mixture draw can meet.
            let angle_step = (4.0 * std::f64::consts::PI / obj.file.map_directions.max(1) as f64).sqrt();
            for k in 0..6 {
                let h = if k < 3 { obj.file.map_spacing / 2.0 } else { angle_step / 2.0 };
                lo[k] -= h;
                hi[k] += h;
            }
            let fit: Vec<DVector<f64>> = if members.len() > s.max_fit_points {
                (0..s.max_fit_points).map(|_| members[rng.random_range(0..members.len())].clone()).collect()
            } else {
                members.clone()
            };
            let kmax = (fit.len() / 30).max(1);
            let ks: Vec<usize> = s.components.iter().copied().filter(|&k| k <= kmax).collect();
            let (g, bic) = gmm::select_by_bic_over(&fit, &ks, &s.gmm, &mut rng).ok()?;
            Some(GraspRegion { obb, lo, hi, n_poses: members.len(), gmm: g, bic })
        })
        .collect();
    GraspModel { object: obj.file.name.clone(), input_key, map_size: map.len(), map_successes: ok.len(), regions, wgrs: shape_wgrs(obj, s) }
}

/// IKBiRRT's shape-based WGRs, orientations free over [0, 2π]: for a sphere, the Bounding WGR
/// (its box) and the Bounded WGR (the largest box inside it, edge 2r/√3); otherwise the box
/// decomposition of the object's surface cloud.
pub fn shape_wgrs(obj: &GraspObject, s: &LearnSettings) -> Vec<Wgr> {
    let free = |h: [f64; 3]| ([-h[0], -h[1], -h[2], 0.0, 0.0, 0.0], [h[0], h[1], h[2], std::f64::consts::TAU, std::f64::consts::TAU, std::f64::consts::TAU]);
    if let [super::object::Part::Sphere { center, radius }] = obj.file.parts.as_slice() {
        let frame = |h: f64| Obb { center: *center, axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], half_extents: [h; 3] };
        let (blo, bhi) = free([*radius; 3]);
        let inner = radius / 3f64.sqrt();
        let (ilo, ihi) = free([inner; 3]);
        return vec![
            Wgr { name: "bounding".into(), frame: frame(*radius), lo: blo, hi: bhi },
            Wgr { name: "bounded".into(), frame: frame(inner), lo: ilo, hi: ihi },
        ];
    }
    let (lo, hi) = obj.aabb();
    let res = (hi - lo).max() / 40.0;
    let cloud: Vec<Vector3<f64>> = obj.surface_cloud(res).into_iter().map(|(p, _)| p).collect();
    mvbb::decompose(&cloud, &DecompositionSettings { cell: res, ..s.wgr.clone() })
        .into_iter()
        .enumerate()
        .map(|(i, (b, _))| {
            let (l, h) = free(b.half_extents);
            Wgr { name: format!("box-{}", i + 1), frame: b, lo: l, hi: h }
        })
        .collect()
}

/// A grasp model with its map, from the cache or freshly learned.
pub struct Learned {
    /// The object.
    pub object: GraspObject,
    /// The model.
    pub model: GraspModel,
    /// Its graspability map.
    pub map: Vec<MapRow>,
    /// Whether the cache was used.
    pub cached: bool,
}

/// The cache key of an object's model: object and gripper files, settings, crate version and
/// [`ALGORITHM_REVISION`].
pub fn input_key(obj: &GraspObject, settings: &LearnSettings) -> Result<String, serde_json::Error> {
    let text = format!("{}\n{}\n{}\n{}", obj.source, serde_json::to_string(settings)?, env!("CARGO_PKG_VERSION"), ALGORITHM_REVISION);
    Ok(format!("{:016x}", crate::runner::seed::fnv1a(text.as_bytes())))
}

/// Loads `results/grasp-models/<name>.json` (and, with `need_map`, its map) under `root` when
/// its inputs are unchanged, else builds map and model and saves both (temp file + rename).
/// Without `need_map` a cached model comes back with an empty map (the planners need none).
pub fn load_or_learn(root: &std::path::Path, name: &str, force: bool, need_map: bool) -> anyhow::Result<Learned> {
    let object = GraspObject::load(root, name)?;
    let settings = LearnSettings::default();
    let key = input_key(&object, &settings)?;
    let model_path = root.join("results/grasp-models").join(format!("{name}.json"));
    let map_path = root.join("results/grasp-maps").join(format!("{name}.parquet"));
    let cached: Option<GraspModel> = std::fs::read_to_string(&model_path).ok().and_then(|t| serde_json::from_str(&t).ok());
    if let Some(m) = cached.filter(|m| m.input_key == key && !force && map_path.exists()) {
        if !need_map {
            return Ok(Learned { object, model: m, map: Vec::new(), cached: true });
        }
        if let Ok(map) = crate::store::read_parquet(&map_path).and_then(|df| Ok(MapRow::from_dataframe(&df)?)) {
            return Ok(Learned { object, model: m, map, cached: true });
        }
    }
    let map = graspability_map(&object);
    let meta = std::collections::BTreeMap::from([("reachgrasp.version".to_string(), env!("CARGO_PKG_VERSION").to_string()), ("reachgrasp.object".to_string(), object.source.clone())]);
    crate::store::write_parquet(&map_path, &mut MapRow::to_dataframe(&map)?, &meta)?;
    let model = learn(&object, &map, &settings, key);
    let json = serde_json::to_string_pretty(&model)?;
    crate::store::write_atomically(&model_path, |w| Ok(std::io::Write::write_all(w, json.as_bytes())?))?;
    Ok(Learned { object, model, map, cached: false })
}

/// Share of `n` seeded draws from each grasp region's truncated mixture that the evaluator
/// grades successful.
pub fn region_success(obj: &GraspObject, model: &GraspModel, n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Pcg64::seed_from_u64(seed);
    model
        .regions
        .iter()
        .map(|r| {
            let ok = (0..n).filter(|_| evaluate(obj, &r.sample(&mut rng)).success()).count();
            ok as f64 / n as f64
        })
        .collect()
}

/// Share of `n` seeded draws from the grasp regions (GR-RRT) and from the WGRs (IKBiRRT, all
/// by volume) that the evaluator grades successful: how good each sampler's goals are before
/// reachability and collisions thin them.
pub fn sampler_success(obj: &GraspObject, model: &GraspModel, n: usize, seed: u64) -> (f64, f64) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let regions = (0..n).filter_map(|_| model.sample(&mut rng)).filter(|p| evaluate(obj, p).success()).count();
    let src = super::sampler::GoalSource::Wgrs(&model.wgrs);
    let wgrs = (0..n).filter_map(|_| src.draw(&mut rng)).filter(|p| evaluate(obj, p).success()).count();
    (regions as f64 / n as f64, wgrs as f64 / n as f64)
}
