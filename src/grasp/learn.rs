//! From graspability map to grasp regions to mixtures (thesis §3.2, Appendix III), and the
//! shape-based workspace goal regions of IKBiRRT (Berenson et al. 2009; thesis §2.6.3):
//! [`super::cache`] keeps the result under results/grasp-models/.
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

use super::gmm::{self, GmmSettings};
use super::model::{GraspModel, GraspRegion, MapRow, Wgr};
use super::mvbb::{self, DecompositionSettings, Obb};
use super::object::GraspObject;
use super::quality::{evaluate, GraspVerdict};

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
                let p = Vector3::new(
                    lo.x + off(0, n[0]) + i as f64 * f.map_spacing,
                    lo.y + off(1, n[1]) + j as f64 * f.map_spacing,
                    lo.z + off(2, n[2]) + k as f64 * f.map_spacing,
                );
                for d in &dirs {
                    let align = UnitQuaternion::rotation_between(&Vector3::z(), d)
                        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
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
