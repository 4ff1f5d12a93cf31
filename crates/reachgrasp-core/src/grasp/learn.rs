//! From graspability map to grasp regions to mixtures (thesis §3.2, Appendix III), and the
//! shape-based workspace goal regions of IKBiRRT (Berenson et al. 2009; thesis §2.6.3):
//! [`super::cache`] keeps the result under results/grasp-models/.
//!
//! Map ([`MapKind`]): either a lattice (TCP positions on a grid over the object's box × approach
//! directions on a Fibonacci sphere × rolls) or the wrist poses that close on contact points
//! scanned on the object's surface (thesis §2.6.2), each graded in parallel. Regions: the
//! fit-and-split box decomposition of the successful TCP positions (splits scored on convex
//! hulls, [`mvbb`]); each region's 6D pose samples (x, y, z and roll-pitch-yaw in the region's
//! own chart, [`GraspRegion::chart`]) get a GMM chosen by BIC, bounded by the observed minimum
//! and maximum of each dimension; regions are drawn with weights ∝ the sum of their six bound
//! widths (thesis §3.2).

use nalgebra::{DVector, Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query::{Ray, RayCast};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::gmm::{self, GmmSettings};
use super::model::{chart_coords, chart_frame, chart_origin, frame_of, GraspModel, GraspRegion, MapRow, Wgr};
use super::mvbb::{self, DecompositionSettings, Obb, SplitScore};
use super::object::{GraspObject, MapKind};
use super::quality::{evaluate, GraspVerdict, SUCCESS_GRADE};

/// The poses of an object's map, laid out as its file says ([`MapKind`]).
pub fn map_poses(obj: &GraspObject) -> Vec<Isometry3<f64>> {
    match obj.file.map {
        MapKind::Lattice => lattice_poses(obj),
        MapKind::Contacts => contact_poses(obj),
    }
}

/// Contact poses: the object's surface scanned at `map_spacing` (one point per cell of that
/// size, the first seen), and for each point with outward normal n the closing axis x = n, the
/// TCP midway between the point and where the line through it along −n leaves the object on
/// the far side (the last surface the inner pad meets, within the gripper's opening), and
/// `map_rolls` approach directions z ⟂ x evenly around the axis, each at the grasp depths
/// `map_depths` (the TCP moved along z). Points whose far side lies
/// beyond the opening (the object too wide there) give no pose.
fn contact_poses(obj: &GraspObject) -> Vec<Isometry3<f64>> {
    let f = &obj.file;
    let reach = obj.gripper.max_opening - obj.gripper.finger_thickness;
    let id = Isometry3::identity();
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    for (p, n) in obj.surface_cloud(f.map_spacing) {
        let cell = (p / f.map_spacing).map(|v| v.round() as i64);
        if !seen.insert((cell.x, cell.y, cell.z)) {
            continue;
        }
        // From a point `reach` behind the contact, back along +n: the first surface met is
        // the far side the second pad closes on (toi 0: that point is inside the object).
        let q = p - n * reach;
        let Some(toi) = obj.shape.cast_ray(&id, &Ray::new(Point3::from(q), n), reach, true) else { continue };
        if toi <= 0.0 {
            continue;
        }
        let tcp = (p + q + n * toi) / 2.0;
        let helper = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        let e = n.cross(&helper).normalize();
        for k in 0..f.map_rolls {
            let a = std::f64::consts::TAU * k as f64 / f.map_rolls as f64;
            let z = e * a.cos() + n.cross(&e) * a.sin();
            let y = z.cross(&n);
            let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(&[n, y, z]));
            for d in &f.map_depths {
                out.push(Isometry3::from_parts(Translation3::from(tcp + z * *d), rot));
            }
        }
    }
    out
}

/// The lattice of poses: TCP positions on a grid over the object's box (grown by
/// `map_margin`) × approach directions on a Fibonacci sphere × rolls in [0, π).
fn lattice_poses(obj: &GraspObject) -> Vec<Isometry3<f64>> {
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
    /// Numbers of components tried per region (BIC picks one; at most one per
    /// `points_per_component` poses). The thesis's mixtures had 2–99 components.
    pub components: Vec<usize>,
    /// Poses per region used for fitting (a seeded subsample above this).
    pub max_fit_points: usize,
    /// Seed of subsampling and EM.
    pub seed: u64,
    /// Poses per mixture component at least (the largest K tried is n / this).
    pub points_per_component: usize,
    /// Spread of the mixtures' components at draw time, relative to the fitted one
    /// ([`GraspRegion::spread`]): below 1 the goals keep nearer the components' centres, the
    /// "ultimate grasps" of thesis §3.2 (a choice; docs/RECONSTRUCTION.md).
    pub draw_spread: f64,
    /// The grade from which a map pose counts as a successful grasp the regions learn from
    /// (thesis §4.4: 0.7; a study's `[grasp] success_grade`).
    #[serde(skip_serializing_if = "is_default_grade")]
    pub success_grade: f64,
}

// The default threshold is left out of the cache key, so models learned before the setting
// existed stay valid.
fn is_default_grade(g: &f64) -> bool {
    *g == SUCCESS_GRADE
}

impl Default for LearnSettings {
    fn default() -> Self {
        Self {
            regions: DecompositionSettings { theta_max: 0.999, min_points: 100, max_boxes: 60, cell: 0.0, score: SplitScore::Hull },
            // The WGRs approximate the object's shell (IKBiRRT's shape-based regions): its
            // projections are convex, so hulls would split it into two boxes where rectangles
            // give the thesis's handful.
            wgr: DecompositionSettings { theta_max: 0.995, min_points: 30, max_boxes: 12, cell: 0.0, score: SplitScore::Rectangle },
            gmm: GmmSettings { n_init: 2, ..GmmSettings::default() },
            components: vec![1, 2, 4, 8, 12, 16, 24, 32, 48, 64, 96],
            max_fit_points: 6000,
            seed: 2015,
            points_per_component: 15,
            draw_spread: 0.8,
            success_grade: SUCCESS_GRADE,
        }
    }
}

/// Builds the grasp model of `obj` from its map.
pub fn learn(obj: &GraspObject, map: &[MapRow], s: &LearnSettings, input_key: String) -> GraspModel {
    let ok: Vec<&MapRow> = map.iter().filter(|r| r.grade >= s.success_grade).collect();
    // A lattice's poses stand for cells: its cell variance as a floor under every component.
    let mut s = s.clone();
    if obj.file.map_dequantise && obj.file.map == super::object::MapKind::Lattice {
        let dir_step2 = 4.0 * std::f64::consts::PI / obj.file.map_directions.max(1) as f64;
        let pos2 = obj.file.map_spacing * obj.file.map_spacing;
        s.gmm.variance_floor = vec![pos2 / 12.0, pos2 / 12.0, pos2 / 12.0, dir_step2 / 12.0, dir_step2 / 12.0, dir_step2 / 12.0];
    }
    if let Some([lo, hi]) = obj.file.gmm_components {
        s.components = (lo.max(1)..=hi).collect();
    }
    if obj.file.gmm_patience.is_some() {
        s.gmm.bic_patience = obj.file.gmm_patience;
    }
    let s = &s;
    let pos: Vec<Vector3<f64>> = ok.iter().map(|r| Vector3::new(r.x, r.y, r.z)).collect();
    let mut rng = Pcg64::seed_from_u64(s.seed);
    // Each TCP position stands for a cell of the map's grid.
    let boxes = mvbb::decompose(&pos, &DecompositionSettings { cell: obj.file.map_spacing, ..s.regions.clone() });
    let regions = boxes
        .into_iter()
        .filter_map(|(obb, mut idx)| {
            // Map order, so subsampling and EM start from the same sequence whatever the split order.
            idx.sort_unstable();
            let rows: Vec<&MapRow> = idx.iter().map(|&i| ok[i]).collect();
            if rows.len() < 7 {
                return None;
            }
            // Orientations in the region's own chart (`GraspRegion::chart_coords`): roll-pitch-yaw
            // of Qᵀ·R, each angle cut in its widest gap.
            let rots: Vec<UnitQuaternion<f64>> = rows.iter().map(|r| UnitQuaternion::from_euler_angles(r.roll, r.pitch, r.yaw)).collect();
            let q = chart_frame(&rots);
            let local: Vec<(f64, f64, f64)> = rots.iter().map(|r| (q.inverse() * r).euler_angles()).collect();
            let angle_origin = [
                chart_origin(&local.iter().map(|a| a.0).collect::<Vec<_>>()),
                chart_origin(&local.iter().map(|a| a.1).collect::<Vec<_>>()),
                chart_origin(&local.iter().map(|a| a.2).collect::<Vec<_>>()),
            ];
            let chart = [q.i, q.j, q.k, q.w];
            let frame = frame_of(chart);
            let members: Vec<DVector<f64>> = rows.iter().map(|r| DVector::from_row_slice(&chart_coords(&frame, angle_origin, r))).collect();
            // The thesis bounds each region by the observed minimum and maximum, widened here
            // by the mixture's noise floor so that a dimension in which every pose agrees (TCPs
            // on a mug's axis) is not a zero-width bound that no draw can meet.
            let mut lo = [f64::INFINITY; 6];
            let mut hi = [f64::NEG_INFINITY; 6];
            for m in &members {
                for k in 0..6 {
                    lo[k] = lo[k].min(m[k]);
                    hi[k] = hi[k].max(m[k]);
                }
            }
            for k in 0..6 {
                let pad = 3.0 * (s.gmm.reg_covar + s.gmm.variance_floor.get(k).copied().unwrap_or(0.0)).sqrt();
                lo[k] -= pad;
                hi[k] += pad;
            }
            let fit: Vec<DVector<f64>> = if members.len() > s.max_fit_points {
                (0..s.max_fit_points).map(|_| members[rng.random_range(0..members.len())].clone()).collect()
            } else {
                members.clone()
            };
            let kmax = (fit.len() / s.points_per_component.max(1)).max(1);
            let ks: Vec<usize> = s.components.iter().copied().filter(|&k| k <= kmax).collect();
            let (g, bic) = gmm::select_by_bic_over(&fit, &ks, &s.gmm, &mut rng).ok()?;
            Some(GraspRegion { obb, lo, hi, n_poses: rows.len(), gmm: g, bic, angle_origin, chart, spread: s.draw_spread })
        })
        .collect();
    GraspModel { object: obj.file.name.clone(), input_key, map_size: map.len(), map_successes: ok.len(), regions, wgrs: shape_wgrs(obj, s), index: None }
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
    let src = super::sampler::WgrDraws(&model.wgrs);
    let wgrs = (0..n).filter_map(|_| super::sampler::PoseSource::draw(&src, &mut rng)).filter(|p| evaluate(obj, p).success()).count();
    (regions as f64 / n as f64, wgrs as f64 / n as f64)
}

/// How good a pose sampler's goals are: the share the evaluator grades successful and how
/// widely they spread (so that a sampler that always returns a few poses does not win).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawQuality {
    /// Share of the draws graded successful.
    pub success: f64,
    /// Spread of the draws' TCP positions: √(trace of their covariance), object units.
    pub position_spread: f64,
    /// Spread of their closing axes: 1 − |mean of the unit axes| (0: all one axis).
    pub axis_spread: f64,
}

/// [`DrawQuality`] of `n` draws of `draw`, seeded with `seed` (graded in parallel).
pub fn draw_quality(obj: &GraspObject, n: usize, seed: u64, mut draw: impl FnMut(&mut Pcg64) -> Option<Isometry3<f64>>) -> DrawQuality {
    let mut rng = Pcg64::seed_from_u64(seed);
    let poses: Vec<Isometry3<f64>> = (0..n).filter_map(|_| draw(&mut rng)).collect();
    let ok = poses.par_iter().filter(|p| evaluate(obj, p).success()).count();
    let m = poses.len().max(1) as f64;
    let mean: Vector3<f64> = poses.iter().map(|p| p.translation.vector).sum::<Vector3<f64>>() / m;
    let var: f64 = poses.iter().map(|p| (p.translation.vector - mean).norm_squared()).sum::<f64>() / m;
    let axis: Vector3<f64> = poses.iter().map(|p| p.rotation * Vector3::x()).sum::<Vector3<f64>>() / m;
    DrawQuality { success: ok as f64 / n.max(1) as f64, position_spread: var.sqrt(), axis_spread: 1.0 - axis.norm() }
}
