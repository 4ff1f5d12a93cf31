//! The graspability map of a model indexed by grasp region, for nearest-neighbour estimates
//! of the probability of success at a pose ([`MapIndex::success_probability`]): one kiddo
//! KD-tree per region over its map poses' chart coordinates, each coordinate standardised by
//! the spread of the region's poses. [`super::informed`] builds it from a model and its map
//! and draws GR-RRT-all's goals with it.

use std::num::NonZero;

use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;

/// Neighbours of a pose that estimate its probability of success: two per dimension.
pub const NEIGHBOURS: usize = 12;

/// One region's map poses, standardised, in a KD-tree, with which of them succeeded.
pub struct RegionIndex {
    tree: Option<ImmutableKdTree<f64, u64, 6, 32>>,
    success: Vec<bool>,
    mean: [f64; 6],
    scale: [f64; 6],
}

impl RegionIndex {
    /// The index of a region's map poses: chart coordinates and success of each.
    pub fn new(members: &[([f64; 6], bool)]) -> Self {
        let n = members.len().max(1) as f64;
        let mean: [f64; 6] = std::array::from_fn(|k| members.iter().map(|m| m.0[k]).sum::<f64>() / n);
        let scale: [f64; 6] = std::array::from_fn(|k| {
            let sd = (members.iter().map(|m| (m.0[k] - mean[k]).powi(2)).sum::<f64>() / n).sqrt();
            if sd > 1e-12 {
                sd
            } else {
                1.0
            }
        });
        let points: Vec<[f64; 6]> = members.iter().map(|m| std::array::from_fn(|k| (m.0[k] - mean[k]) / scale[k])).collect();
        let tree = (!points.is_empty()).then(|| ImmutableKdTree::new_from_slice(&points));
        Self { tree, success: members.iter().map(|m| m.1).collect(), mean, scale }
    }

    /// Map poses held (successes, failures).
    pub fn counts(&self) -> (usize, usize) {
        let ok = self.success.iter().filter(|s| **s).count();
        (ok, self.success.len() - ok)
    }
}

/// The map poses of every grasp region of a model, in region order.
pub struct MapIndex {
    regions: Vec<RegionIndex>,
}

impl std::fmt::Debug for MapIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MapIndex").field("counts", &self.counts()).finish()
    }
}

impl MapIndex {
    /// The index of regions' map poses, in region order.
    pub fn new(regions: Vec<RegionIndex>) -> Self {
        Self { regions }
    }

    /// Map poses per region (successes, failures).
    pub fn counts(&self) -> Vec<(usize, usize)> {
        self.regions.iter().map(RegionIndex::counts).collect()
    }

    /// The share of successes among the [`NEIGHBOURS`] map poses nearest chart coordinates `x`
    /// in region `region`; 1 for a region without map poses (no estimate: nothing is refused).
    pub fn success_probability(&self, region: usize, x: &[f64]) -> f64 {
        let Some(r) = self.regions.get(region) else { return 1.0 };
        let Some(tree) = &r.tree else { return 1.0 };
        let q: [f64; 6] = std::array::from_fn(|k| (x[k] - r.mean[k]) / r.scale[k]);
        let k = NonZero::new(NEIGHBOURS.min(r.success.len())).unwrap_or(NonZero::<usize>::MIN);
        let near = tree.nearest_n::<SquaredEuclidean>(&q, k);
        near.iter().filter(|n| r.success[n.item as usize]).count() as f64 / near.len().max(1) as f64
    }
}
