//! A distance grid of a static point cloud: for every cell of a regular grid over the
//! workspace, a lower bound on the distance from any point of the cell to the nearest cloud
//! point. One array read then clears most skeleton points; the few whose bound does not
//! clear their clearance are decided exactly by the KD-tree, so a checker using the grid
//! gives the KD-tree's (and the naive scan's) verdict on every configuration.
//!
//! The bound comes from the Euclidean distance transform of the cells that hold points
//! (Felzenszwalb & Huttenlocher 2012, "Distance transforms of sampled functions": three
//! separable passes of the lower envelope of parabolas; written here because no maintained
//! crate does 3D). If cell c's centre is `e·h` from the nearest point-holding cell's centre,
//! the centre is at least `e·h − √3·h/2` from every cloud point (a point lies within half a
//! cell diagonal of its cell's centre), and a point x of c at least that less |x − centre|. Points outside the grid are
//! projected onto it first, which only shortens distances from inside it (projection onto a
//! box is non-expansive), so the bound stays a lower bound. Near the cloud (within the
//! largest clearance a link needs), where the bound decides whether the KD-tree is asked,
//! cells store instead the exact distance from their centre (one nearest-point query per
//! such cell at build), which gives away only the query point's offset (the distance is
//! 1-Lipschitz); codes are eighths of a cell there and whole cells farther out.

use rayon::prelude::*;

/// Lower bounds on the distance to a cloud, per cell.
#[derive(Debug, Clone)]
pub struct DistanceGrid {
    lo: [f64; 3],
    inv_h: f64,
    /// The cell size, rounded up by 1e-9 relative: a query's offset from its cell's centre in
    /// cells times this is at least the offset (a product where a division stood).
    h_up: f64,
    dims: [usize; 3],
    /// Bricks of 4 × 4 × 4 cells along each axis (`dims` rounded up, divided by 4).
    bricks: [usize; 3],
    /// Lower bound per cell as a code of `levels`, rounded down (one byte a cell: the grid is
    /// read at random, so its size in cache decides the speed), stored brick by brick
    /// ([`Self::index`]): a 64-byte cache line holds a 4 × 4 × 4 block of cells, so the next
    /// points along a link and the next configurations of a motion, a few cells away in any
    /// direction, mostly read lines already in cache (in rows of x, a line held one cell of y
    /// and z).
    bound: Vec<u8>,
    /// The distance each code stands for: eighths of a cell up to 16 cells, where bounds
    /// decide verdicts, then whole cells up to 143 (farther cells keep that bound, still a
    /// lower bound), where they only decide how many sample points are skipped.
    levels: [f64; 256],
    /// One bit per cell: set where the code is the exact distance from the cell's centre,
    /// rounded down (refined cells), so that the next level bounds it from above.
    refined: Vec<u64>,
    /// Whether every cloud point lies inside the grid's box (none was projected onto it), so
    /// that an unrefined cell's code bounds the distance from above too (see
    /// [`Self::upper_bound`]).
    all_inside: bool,
    /// Half a cell diagonal.
    margin: f64,
}

/// The codes of `DistanceGrid::levels` for cell size `h`.
fn levels(h: f64) -> [f64; 256] {
    std::array::from_fn(|b| if b < 128 { b as f64 * h / 8.0 } else { 16.0 * h + (b - 128) as f64 * h })
}

/// The largest code whose level is at most `d` (a lower bound stays one).
fn encode(levels: &[f64; 256], d: f64) -> u8 {
    let d = d * (1.0 - 1e-9);
    levels.partition_point(|&l| l <= d).saturating_sub(1) as u8
}

/// Most cells whose bound [`DistanceGrid::build_refined`] computes exactly.
pub const MAX_REFINED: usize = 1 << 20;

/// Empty cells before the transform (any finite value far above a squared distance in cells).
const FAR: f64 = 1e18;

/// The squared distance transform of `f` along one line (FH's `dt1d`); `v`, `z` are scratch.
pub(super) fn dt1d(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let fq = f[q] + (q * q) as f64;
        // z[0] = −∞ ends the loop at k = 0 at the latest.
        let mut s;
        loop {
            let p = v[k];
            s = (fq - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            if s <= z[k] {
                k -= 1;
            } else {
                break;
            }
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, out) in d.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        *out = (q as f64 - p as f64).powi(2) + f[p];
    }
}

impl DistanceGrid {
    /// Builds the grid over the box `[lo, hi]` with cells of size `h` (grown until the grid
    /// has at most `max_cells` cells).
    pub fn build(points: &[[f64; 3]], lo: [f64; 3], hi: [f64; 3], h: f64, max_cells: usize) -> Self {
        Self::build_refined(points, lo, hi, h, max_cells, (0.0, 0.0), &|_| 0.0)
    }

    /// [`Self::build`], with the bound of the cells whose bound decides whether a point
    /// needing a clearance in `band` = (smallest, largest) is clear (those a point of which
    /// could be farther than the smallest clearance, and nearer to the cloud than the largest
    /// plus two half diagonals) replaced by `exact(centre)`, the true distance from the cell's
    /// centre to the cloud: the half diagonal the transform's bound gives away is then given
    /// away only by cells where it decides nothing. Skipped when the half diagonal is under a
    /// fifth of the smallest clearance (little to gain for a long build: home scenes at 10 mm
    /// cells checked 9 % faster for 1 s more per grid) or more than [`MAX_REFINED`] cells are
    /// in the band (the build would take longer than it saves).
    pub fn build_refined(
        points: &[[f64; 3]],
        lo: [f64; 3],
        hi: [f64; 3],
        h: f64,
        max_cells: usize,
        band: (f64, f64),
        exact: &(dyn Fn(&[f64; 3]) -> f64 + Sync),
    ) -> Self {
        let mut h = h.max(1e-9);
        let dims_for = |h: f64| -> [usize; 3] { std::array::from_fn(|k| (((hi[k] - lo[k]) / h).ceil() as usize).max(1)) };
        let mut dims = dims_for(h);
        while dims.iter().product::<usize>() > max_cells.max(1) {
            h *= 1.25;
            dims = dims_for(h);
        }
        let [nx, ny, nz] = dims;
        let idx = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
        let mut g = vec![FAR; nx * ny * nz];
        for p in points {
            let c: [usize; 3] = std::array::from_fn(|k| (((p[k].clamp(lo[k], hi[k]) - lo[k]) / h).floor().max(0.0) as usize).min(dims[k] - 1));
            g[idx(c[0], c[1], c[2])] = 0.0;
        }
        let n_max = nx.max(ny).max(nz);
        let (mut f, mut d, mut v, mut z) = (vec![0.0; n_max], vec![0.0; n_max], vec![0usize; n_max], vec![0.0; n_max + 1]);
        // Pass along x, then y, then z: each replaces the values by the line's transform.
        for (axis, &n) in dims.iter().enumerate() {
            let (a, b) = match axis {
                0 => (ny, nz),
                1 => (nx, nz),
                _ => (nx, ny),
            };
            for u in 0..a {
                for w in 0..b {
                    let at = |t: usize| match axis {
                        0 => idx(t, u, w),
                        1 => idx(u, t, w),
                        _ => idx(u, w, t),
                    };
                    for t in 0..n {
                        f[t] = g[at(t)];
                    }
                    dt1d(&f[..n], &mut d[..n], &mut v[..n], &mut z[..n + 1]);
                    for t in 0..n {
                        g[at(t)] = d[t].min(FAR);
                    }
                }
            }
        }
        // The cloud point lies within half a cell diagonal of its cell's centre; the query
        // point's own offset from its cell's centre is subtracted at lookup.
        let margin = 3f64.sqrt() * h / 2.0;
        let table = levels(h);
        let in_band = |e: f64| e + margin > band.0 && e < band.1 + 2.0 * margin;
        let refine = band.1 > 0.0 && margin >= 0.2 * band.0 && g.iter().filter(|&&e2| in_band(e2.sqrt() * h)).count() <= MAX_REFINED;
        let quantise = |d: f64| encode(&table, d.max(0.0));
        let bound = g
            .par_iter()
            .enumerate()
            .map(|(i, &e2)| {
                let e = e2.sqrt() * h;
                if refine && in_band(e) {
                    let c = [i % nx, (i / nx) % ny, i / (nx * ny)];
                    quantise(exact(&std::array::from_fn(|k| lo[k] + (c[k] as f64 + 0.5) * h)))
                } else {
                    quantise(e - margin)
                }
            })
            .collect::<Vec<u8>>();
        let bricks = dims.map(|d| d.div_ceil(4));
        let all_inside = points.iter().all(|p| (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k]));
        let mut grid = Self {
            lo,
            inv_h: 1.0 / h,
            h_up: h * (1.0 + 1e-9),
            dims,
            bricks,
            bound: vec![0; bricks.iter().product::<usize>() * 64],
            levels: table,
            refined: Vec::new(),
            all_inside,
            margin,
        };
        if refine {
            grid.refined = vec![0u64; grid.bound.len().div_ceil(64)];
        }
        for (i, (&code, &e2)) in bound.iter().zip(&g).enumerate() {
            let at = grid.index([i % nx, (i / nx) % ny, i / (nx * ny)]);
            grid.bound[at] = code;
            if refine && in_band(e2.sqrt() * h) {
                grid.refined[at / 64] |= 1 << (at % 64);
            }
        }
        grid
    }

    /// Where cell `c` is stored: its brick, then its place in the brick (x, then y, then z).
    #[inline]
    fn index(&self, c: [usize; 3]) -> usize {
        let brick = (c[0] >> 2) + self.bricks[0] * ((c[1] >> 2) + self.bricks[1] * (c[2] >> 2));
        (brick << 6) | (c[0] & 3) | ((c[1] & 3) << 2) | ((c[2] & 3) << 4)
    }

    /// The storage index of `p`'s cell and `p`'s distance from the cell's centre (rounded up a
    /// little against rounding), or `None` outside the grid.
    #[inline]
    fn locate(&self, p: &[f64; 3]) -> Option<(usize, f64)> {
        let mut c = [0usize; 3];
        let mut off2 = 0.0;
        for k in 0..3 {
            let t = (p[k] - self.lo[k]) * self.inv_h;
            if !(t >= 0.0 && t < self.dims[k] as f64) {
                return None;
            }
            c[k] = t as usize;
            let o = t - c[k] as f64 - 0.5;
            off2 += o * o;
        }
        // (The offset in cells, scaled back.)
        Some((self.index(c), off2.sqrt() * self.h_up))
    }

    /// A lower bound on the distance from `p` to the cloud (0 outside the grid).
    #[inline]
    pub fn lower_bound(&self, p: &[f64; 3]) -> f64 {
        match self.locate(p) {
            Some((i, off)) => (self.levels[self.bound[i] as usize] - off).max(0.0),
            None => 0.0,
        }
    }

    /// An upper bound on the distance from `p` to the cloud, or infinity. Where `p`'s cell is
    /// a refined one, its code is the exact distance e from its centre rounded down, so e is
    /// below the next level, and the distance from `p` below that plus `p`'s offset from the
    /// centre. Elsewhere, when no cloud point lay outside the box, the code is the transform's
    /// e·h − m (m half a cell diagonal) rounded down: the nearest point-holding cell's centre
    /// is e·h away and holds a point within m of it, so the centre is within e·h + m of the
    /// cloud, below the next level plus 2m. Rounded up by 1e-9 relative, far above the
    /// rounding of either.
    #[inline]
    pub fn upper_bound(&self, p: &[f64; 3]) -> f64 {
        let Some((i, off)) = self.locate(p) else { return f64::INFINITY };
        let code = self.bound[i] as usize;
        let refined = self.refined.get(i / 64).is_some_and(|w| w & (1 << (i % 64)) != 0);
        if code == 255 || !(refined || self.all_inside) {
            return f64::INFINITY;
        }
        let centre = self.levels[code + 1] / (1.0 - 1e-9) + if refined { 0.0 } else { 2.0 * self.margin };
        (centre + off) * (1.0 + 1e-9)
    }

    /// Cell size.
    pub fn cell(&self) -> f64 {
        1.0 / self.inv_h
    }

    /// Cells.
    pub fn cells(&self) -> usize {
        self.dims.iter().product()
    }

    /// Memory of the bounds, bytes.
    pub fn bytes(&self) -> usize {
        self.bound.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    #[test]
    fn one_dimensional_transform_is_the_squared_distance_to_the_nearest_seed() {
        let f = [FAR, 0.0, FAR, FAR, FAR, 0.0, FAR];
        let mut d = [0.0; 7];
        dt1d(&f, &mut d, &mut [0; 7], &mut [0.0; 8]);
        assert_eq!(d, [1.0, 0.0, 1.0, 4.0, 1.0, 0.0, 1.0]);
    }

    #[test]
    fn codes_round_distances_down() {
        let t = levels(2.0);
        assert_eq!((t[1], t[127], t[128], t[255]), (0.25, 31.75, 32.0, 286.0));
        for d in [0.0, 0.2, 0.25, 1.0, 31.9, 32.0, 33.9, 285.9, 286.0, 1e9] {
            let b = encode(&t, d) as usize;
            assert!(t[b] <= d && (b == 255 || t[b + 1] > d * (1.0 - 1e-9)), "{d} -> {b}");
        }
    }

    #[test]
    fn bounds_never_exceed_true_distances() {
        let mut rng = Pcg64::seed_from_u64(3);
        let nearest = |pts: &[[f64; 3]], q: &[f64; 3]| {
            pts.iter().map(|p| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()).fold(f64::INFINITY, f64::min)
        };
        // Some points outside the grid (x beyond [0, 100]): projected, they keep it a bound.
        let outside: Vec<[f64; 3]> = (0..300).map(|_| [rng.random_range(-20.0..120.0), rng.random_range(0.0..100.0), rng.random_range(0.0..50.0)]).collect();
        let inside: Vec<[f64; 3]> = (0..300).map(|_| [rng.random_range(0.0..100.0), rng.random_range(0.0..100.0), rng.random_range(0.0..50.0)]).collect();
        let (h, diag) = (2.0, 2.0 * 3f64.sqrt());
        let (go, gi) = (
            DistanceGrid::build(&outside, [0.0; 3], [100.0, 100.0, 50.0], h, 1 << 20),
            DistanceGrid::build(&inside, [0.0; 3], [100.0, 100.0, 50.0], h, 1 << 20),
        );
        assert_eq!((go.cell(), go.cells()), (2.0, 50 * 50 * 25));
        for _ in 0..20_000 {
            let q = [rng.random_range(0.0..100.0), rng.random_range(0.0..100.0), rng.random_range(0.0..50.0)];
            let (to, lo) = (nearest(&outside, &q), go.lower_bound(&q));
            assert!(lo <= to, "bound {lo} above the distance {to} at {q:?}");
            let (ti, li) = (nearest(&inside, &q), gi.lower_bound(&q));
            assert!(li <= ti && ti - li <= 2.0 * diag, "bound {li}, distance {ti} at {q:?}: within two cell diagonals");
        }
        assert_eq!(go.lower_bound(&[-1.0, 0.0, 0.0]), 0.0);
        // Refined near the cloud with the exact distances: still bounds, and tighter there.
        let exact = |c: &[f64; 3]| nearest(&inside, c);
        let gr = DistanceGrid::build_refined(&inside, [0.0; 3], [100.0, 100.0, 50.0], h, 1 << 20, (0.0, 6.0), &exact);
        let (mut gap_plain, mut gap_refined, mut near, mut uppers) = (0.0, 0.0, 0, 0);
        assert!(go.upper_bound(&[50.0, 50.0, 25.0]).is_infinite(), "no upper bound where points were projected");
        for _ in 0..5000 {
            let q = [rng.random_range(0.0..100.0), rng.random_range(0.0..100.0), rng.random_range(0.0..50.0)];
            let (t, u) = (nearest(&inside, &q), gi.upper_bound(&q));
            assert!(u >= t && u - t <= 3.0 * diag, "unrefined upper bound {u} vs the distance {t} at {q:?}");
        }
        for _ in 0..20_000 {
            let q = [rng.random_range(0.0..100.0), rng.random_range(0.0..100.0), rng.random_range(0.0..50.0)];
            let (t, lr, ur) = (nearest(&inside, &q), gr.lower_bound(&q), gr.upper_bound(&q));
            assert!(lr <= t, "refined bound {lr} above the distance {t} at {q:?}");
            assert!(ur >= t, "refined upper bound {ur} below the distance {t} at {q:?}");
            if ur.is_finite() {
                uppers += 1;
                assert!(ur - t <= 2.0 * diag, "upper bound {ur} within two cell diagonals of {t}");
            }
            if t < 6.0 {
                near += 1;
                gap_plain += t - gi.lower_bound(&q);
                gap_refined += t - lr;
            }
        }
        assert!(uppers > 1000, "refined cells bound from above: {uppers}");
        assert!(
            near > 1000 && gap_refined < 0.6 * gap_plain,
            "{near} points near the cloud: mean gaps {} vs {}",
            gap_refined / near as f64,
            gap_plain / near as f64
        );
    }
}
