//! Nearest-neighbour structures over a tree's nodes: a KD-tree from kiddo for the planners,
//! and a linear scan kept as the reference the tests compare it against.

use kiddo::SquaredEuclidean;

/// A growing set of configurations that answers nearest-neighbour queries (Euclidean).
pub trait NearestNeighbors {
    /// An empty structure for configurations of `dim` joints.
    fn with_dim(dim: usize) -> Self;
    /// Adds `q` under `index`.
    fn add(&mut self, q: &[f64], index: u32);
    /// Index of the configuration nearest `q`, or `None` when empty.
    fn nearest(&self, q: &[f64]) -> Option<u32>;
    /// The indices of the `k` configurations nearest `q` (all when fewer), nearest first, into
    /// `out` (cleared first): RRT*'s neighbourhood.
    fn nearest_k(&self, q: &[f64], k: usize, out: &mut Vec<u32>);
    /// Number of stored configurations.
    fn len(&self) -> usize;
    /// Whether nothing is stored.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Work generic over the nearest-neighbour structure (a planning run), so that
/// [`with_nn_for_dim`] can pick the KD-tree matching a dimension known only at run time.
pub trait WithNn {
    /// What the work returns.
    type Output;
    /// Runs the work with structure `N`.
    fn run<N: NearestNeighbors>(self) -> Self::Output;
}

/// Runs `work` with the kiddo KD-tree of dimension `dim` (kiddo needs it at compile time:
/// 2, 3, 6 and 7 joints), or the linear scan for any other dimension.
pub fn with_nn_for_dim<W: WithNn>(dim: usize, work: W) -> W::Output {
    match dim {
        2 => work.run::<KiddoNn<2>>(),
        3 => work.run::<KiddoNn<3>>(),
        6 => work.run::<KiddoNn<6>>(),
        7 => work.run::<KiddoNn<7>>(),
        _ => work.run::<LinearNn>(),
    }
}

/// A kiddo KD-tree for `K`-dimensional configurations.
pub struct KiddoNn<const K: usize> {
    tree: kiddo::KdTree<f64, K>,
}

impl<const K: usize> NearestNeighbors for KiddoNn<K> {
    fn with_dim(dim: usize) -> Self {
        assert_eq!(dim, K, "KiddoNn<{K}> built for a {dim}-dimensional space");
        Self { tree: kiddo::KdTree::new() }
    }

    #[inline]
    fn add(&mut self, q: &[f64], index: u32) {
        self.tree.add(&to_array::<K>(q), index as u64);
    }

    #[inline]
    fn nearest(&self, q: &[f64]) -> Option<u32> {
        if self.tree.size() == 0 {
            return None;
        }
        Some(self.tree.nearest_one::<SquaredEuclidean>(&to_array::<K>(q)).item as u32)
    }

    fn nearest_k(&self, q: &[f64], k: usize, out: &mut Vec<u32>) {
        out.clear();
        if k == 0 || self.tree.size() == 0 {
            return;
        }
        out.extend(self.tree.nearest_n::<SquaredEuclidean>(&to_array::<K>(q), k).into_iter().map(|n| n.item as u32));
    }

    fn len(&self) -> usize {
        self.tree.size() as usize
    }
}

#[inline]
fn to_array<const K: usize>(q: &[f64]) -> [f64; K] {
    let mut a = [0.0; K];
    a.copy_from_slice(q);
    a
}

/// Brute-force nearest neighbour: the reference implementation, O(n) per query.
pub struct LinearNn {
    dim: usize,
    points: Vec<f64>,
    ids: Vec<u32>,
}

impl NearestNeighbors for LinearNn {
    fn with_dim(dim: usize) -> Self {
        Self { dim, points: Vec::new(), ids: Vec::new() }
    }

    fn add(&mut self, q: &[f64], index: u32) {
        self.points.extend_from_slice(q);
        self.ids.push(index);
    }

    fn nearest(&self, q: &[f64]) -> Option<u32> {
        let mut best = (f64::INFINITY, None);
        for (p, id) in self.points.chunks_exact(self.dim).zip(&self.ids) {
            let d: f64 = p.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum();
            if d < best.0 {
                best = (d, Some(*id));
            }
        }
        best.1
    }

    fn nearest_k(&self, q: &[f64], k: usize, out: &mut Vec<u32>) {
        let mut all: Vec<(f64, u32)> =
            self.points.chunks_exact(self.dim).zip(&self.ids).map(|(p, id)| (p.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum(), *id)).collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        out.clear();
        out.extend(all.into_iter().take(k).map(|(_, id)| id));
    }

    fn len(&self) -> usize {
        self.ids.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn kdtree_matches_linear_scan() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let mut kd = KiddoNn::<3>::with_dim(3);
        let mut lin = LinearNn::with_dim(3);
        let mut pts = Vec::new();
        for i in 0..2000u32 {
            let q: Vec<f64> = (0..3).map(|_| rng.random_range(-180.0..180.0)).collect();
            kd.add(&q, i);
            lin.add(&q, i);
            pts.push(q);
        }
        for _ in 0..500 {
            let q: Vec<f64> = (0..3).map(|_| rng.random_range(-200.0..200.0)).collect();
            let (a, b) = (kd.nearest(&q).unwrap(), lin.nearest(&q).unwrap());
            let d = |i: u32| crate::collision::euclidean(&pts[i as usize], &q);
            assert!((d(a) - d(b)).abs() < 1e-12, "kd {a} vs linear {b}");
        }
        assert_eq!(kd.len(), 2000);
        assert!(KiddoNn::<3>::with_dim(3).nearest(&[0.0; 3]).is_none());
    }
}
