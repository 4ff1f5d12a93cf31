//! GR-RRT-all's goal poses: GR-RRT's region draws weighed against *all* of the graspability
//! map, the failed poses too (the thesis's future work, ch. 6: "using all graspability data
//! for inference, including unsuccessful grasps data, which is currently filtered out").
//!
//! The grasp regions and their mixtures are GR-RRT's, learned from the successes only. What
//! the failures add is a discriminative estimate of the probability of success at a drawn
//! pose: the share of successes among its `k` nearest map poses (successes and failures)
//! inside the same region, in the region's chart coordinates, each coordinate standardised by
//! the spread of the region's map poses. A draw is kept with that probability (after
//! [`INFORMED_TRIES`] draws the last is kept), so the goals follow the success mixture
//! reweighted by p̂: where failures crowd the successes, fewer goals. Nothing is tuned to the
//! evaluator's verdict on the draws: `k` is fixed ([`NEIGHBOURS`], two per dimension) and the
//! acceptance is the estimate itself, with no threshold. docs/RECONSTRUCTION.md ("Beyond the
//! thesis") says why this method and what it measured.

use nalgebra::{Isometry3, Vector3};
use rand::Rng;
use rayon::prelude::*;

pub use super::map_index::{MapIndex, RegionIndex, NEIGHBOURS};
use super::model::{pick_weighted, GraspModel, GraspRegion, MapRow};

/// Draws made at most for one goal pose before the last is kept.
pub const INFORMED_TRIES: usize = 50;

/// Indexes `map` (the model's own graspability map) by the regions of `model`: a pose belongs
/// to a region when its TCP lies in the region's box (within the map's `spacing`) and its
/// chart coordinates in the region's 6D bounds.
pub fn index_map(model: &GraspModel, map: &[MapRow], spacing: f64) -> MapIndex {
    MapIndex::new(model.regions.par_iter().map(|r| region_index(r, map, spacing)).collect())
}

fn region_index(r: &GraspRegion, map: &[MapRow], spacing: f64) -> RegionIndex {
    let members: Vec<([f64; 6], bool)> = map
        .iter()
        .filter(|m| r.holds(&Vector3::new(m.x, m.y, m.z), spacing))
        .map(|m| (r.chart_coords(m), m.success))
        .filter(|(c, _)| c.iter().zip(r.lo.iter().zip(&r.hi)).all(|(v, (l, h))| v >= l && v <= h))
        .collect();
    RegionIndex::new(&members)
}

/// GR-RRT-all's draw from `model` with its map index: a region by weight, then the region's
/// mixture's draws until one is kept with its probability of success (after
/// [`INFORMED_TRIES`] the last).
pub fn sample<R: Rng + ?Sized>(index: &MapIndex, model: &GraspModel, rng: &mut R) -> Option<Isometry3<f64>> {
    let r = pick_weighted(&model.regions, GraspRegion::weight, rng)?;
    let i = model.regions.iter().position(|x| std::ptr::eq(x, r))?;
    let mut x = r.gmm.sample_truncated_scaled(&r.lo, &r.hi, r.spread, 200, rng);
    for _ in 1..INFORMED_TRIES {
        if rng.random::<f64>() < index.success_probability(i, x.as_slice()) {
            break;
        }
        x = r.gmm.sample_truncated_scaled(&r.lo, &r.hi, r.spread, 200, rng);
    }
    Some(r.pose_of(x.as_slice()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::gmm::Gmm;
    use crate::grasp::mvbb::Obb;
    use crate::grasp::sampler::{GraspRegionsAll, PoseSourceKind};
    use rand::SeedableRng;
    use rand_pcg::Pcg64;

    /// One region, the box [−1, 1]³ with orientations free, a mixture centred in it; its map a
    /// lattice on which every pose with x < 0 succeeds and every other fails.
    fn model_and_map() -> (GraspModel, Vec<MapRow>) {
        let pi = std::f64::consts::PI;
        let mut cov = vec![0.0; 36];
        for k in 0..6 {
            cov[k * 7] = if k < 3 { 0.25 } else { 1.0 };
        }
        let region = GraspRegion {
            obb: Obb { center: [0.0; 3], axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], half_extents: [1.0; 3] },
            lo: [-1.0, -1.0, -1.0, -pi, -pi, -pi],
            hi: [1.0, 1.0, 1.0, pi, pi, pi],
            n_poses: 0,
            gmm: Gmm { weights: vec![1.0], means: vec![vec![0.0; 6]], covariances: vec![cov], dim: 6 },
            bic: vec![],
            angle_origin: [0.0; 3],
            chart: [0.0, 0.0, 0.0, 1.0],
            spread: 1.0,
        };
        let mut map = Vec::new();
        let steps: Vec<f64> = (0..9).map(|i| -1.0 + 0.25 * i as f64).collect();
        for &x in &steps {
            for &y in &steps {
                for &z in &steps {
                    for yaw in [-2.0, 0.0, 2.0] {
                        map.push(MapRow { x, y, z, roll: 0.0, pitch: 0.0, yaw, grade: 0.0, success: x < 0.0, verdict: "graded".into() });
                    }
                }
            }
        }
        let model = GraspModel {
            object: "toy".into(),
            input_key: String::new(),
            map_size: map.len(),
            map_successes: 0,
            regions: vec![region],
            wgrs: vec![],
            index: None,
        };
        (model, map)
    }

    #[test]
    fn the_estimate_is_the_share_of_successes_among_the_nearest_map_poses() {
        let (model, map) = model_and_map();
        let index = index_map(&model, &map, 0.25);
        // 9 × 9 × 9 × 3 poses, the four columns x < 0 successful.
        assert_eq!(index.counts(), vec![(4 * 81 * 3, 5 * 81 * 3)]);
        assert_eq!(index.success_probability(0, &[-0.75, 0.0, 0.0, 0.0, 0.0, 0.0]), 1.0);
        assert_eq!(index.success_probability(0, &[0.75, 0.0, 0.0, 0.0, 0.0, 0.0]), 0.0);
        let edge = index.success_probability(0, &[-0.125, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(edge > 0.0 && edge < 1.0, "{edge}");
        // A region the index does not know: no estimate, so every draw is kept.
        assert_eq!(index.success_probability(3, &[0.75, 0.0, 0.0, 0.0, 0.0, 0.0]), 1.0);
    }

    #[test]
    fn draws_avoid_where_the_map_failed_and_are_seeded() {
        let (model, map) = model_and_map();
        let index = index_map(&model, &map, 0.25);
        let mut rng = Pcg64::seed_from_u64(3);
        let informed: Vec<Isometry3<f64>> = (0..2000).map(|_| sample(&index, &model, &mut rng).unwrap()).collect();
        let plain: Vec<Isometry3<f64>> = (0..2000).map(|_| model.sample(&mut rng).unwrap()).collect();
        let left = |v: &[Isometry3<f64>]| v.iter().filter(|p| p.translation.x < 0.0).count() as f64 / v.len() as f64;
        // The mixture is centred on the boundary: half its draws fall where the map failed.
        assert!((left(&plain) - 0.5).abs() < 0.05, "{}", left(&plain));
        assert!(left(&informed) > 0.95, "{}", left(&informed));
        // Every draw stays in the region's bounds, and the same seed gives the same draws.
        assert!(informed.iter().all(|p| p.translation.vector.iter().all(|v| v.abs() <= 1.0)));
        let again: Vec<Isometry3<f64>> = {
            let mut rng = Pcg64::seed_from_u64(3);
            (0..2000).map(|_| sample(&index, &model, &mut rng).unwrap()).collect()
        };
        assert_eq!(informed, again);
    }

    #[test]
    fn the_source_needs_the_index() {
        let (mut model, map) = model_and_map();
        let kind = GraspRegionsAll;
        assert!(kind.needs_map());
        assert!(kind.check(&model).unwrap_err().contains("map index"));
        model.index = Some(std::sync::Arc::new(index_map(&model, &map, 0.25)));
        assert_eq!(kind.check(&model), Ok(()));
        let mut rng = Pcg64::seed_from_u64(1);
        assert!(kind.source(&model).draw(&mut rng).is_some());
    }
}
