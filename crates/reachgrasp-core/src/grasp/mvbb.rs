//! Minimum-volume bounding boxes and their hierarchical fit-and-split decomposition
//! (Huebner, Ruthotto & Kragic 2008; Geidenstam et al. 2009; thesis §2.8.1, eq. 7).
//!
//! Box fitting: candidate first axes are the PCA axes, the coordinate axes and a Fibonacci
//! hemisphere of directions, refined by a shrinking pattern search; for each axis the points
//! are projected on the orthogonal plane and the minimum-area rectangle of their 2D convex
//! hull (rotating calipers: such a rectangle has a side on a hull edge, Freeman & Shapira
//! 1975) gives the other two axes. Decomposition: the best planar split of a box is searched
//! on its three face projections (prefix/suffix extents of sorted coordinates, minimising the
//! summed rectangle areas); it is accepted while eq. 7's total-volume ratio θ stays below the
//! threshold (a ratio: smaller is stricter) and both parts keep `min_points`.

use nalgebra::{Matrix3, SymmetricEigen, Vector2, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// An oriented box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Obb {
    /// Centre.
    pub center: [f64; 3],
    /// Unit axes (columns of the rotation).
    pub axes: [[f64; 3]; 3],
    /// Half edge lengths along the axes.
    pub half_extents: [f64; 3],
}

impl Obb {
    /// Volume.
    pub fn volume(&self) -> f64 {
        8.0 * self.half_extents.iter().product::<f64>()
    }

    /// Coordinates of `p` in the box frame.
    pub fn local(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let d = p - Vector3::from(self.center);
        Vector3::new(d.dot(&Vector3::from(self.axes[0])), d.dot(&Vector3::from(self.axes[1])), d.dot(&Vector3::from(self.axes[2])))
    }
}

fn cross2(o: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// 2D convex hull (Andrew's monotone chain), counter-clockwise.
fn hull2(mut pts: Vec<Vector2<f64>>) -> Vec<Vector2<f64>> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut lower: Vec<Vector2<f64>> = Vec::new();
    for p in &pts {
        while lower.len() >= 2 && cross2(lower[lower.len() - 2], lower[lower.len() - 1], *p) <= 0.0 {
            lower.pop();
        }
        lower.push(*p);
    }
    let mut upper: Vec<Vector2<f64>> = Vec::new();
    for p in pts.iter().rev() {
        while upper.len() >= 2 && cross2(upper[upper.len() - 2], upper[upper.len() - 1], *p) <= 0.0 {
            upper.pop();
        }
        upper.push(*p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// Minimum-area rectangle of 2D points: (unit direction of the first side, min, max in the
/// rotated frame).
fn min_rect(pts: &[Vector2<f64>]) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
    let h = hull2(pts.to_vec());
    let mut best = (f64::INFINITY, Vector2::x(), Vector2::zeros(), Vector2::zeros());
    let n = h.len();
    let edges: Vec<Vector2<f64>> =
        if n < 2 { vec![Vector2::x()] } else { (0..n).map(|i| h[(i + 1) % n] - h[i]).filter(|e| e.norm() > 1e-15).map(|e| e.normalize()).collect() };
    for e in edges {
        let f = Vector2::new(-e.y, e.x);
        let (mut lo, mut hi) = (Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY));
        for p in &h {
            let q = Vector2::new(p.dot(&e), p.dot(&f));
            lo = lo.inf(&q);
            hi = hi.sup(&q);
        }
        let area = (hi.x - lo.x) * (hi.y - lo.y);
        if area < best.0 {
            best = (area, e, lo, hi);
        }
    }
    (best.1, best.2, best.3)
}

fn orthonormal(a: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if a.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let u = a.cross(&helper).normalize();
    (u, a.cross(&u))
}

/// The box with first axis `a` of least volume around `pts`.
fn box_for_axis(pts: &[Vector3<f64>], a: Vector3<f64>) -> Obb {
    let a = a.normalize();
    let (u, v) = orthonormal(a);
    let proj: Vec<Vector2<f64>> = pts.iter().map(|p| Vector2::new(p.dot(&u), p.dot(&v))).collect();
    let (e, lo, hi) = min_rect(&proj);
    let b1 = u * e.x + v * e.y;
    let b2 = a.cross(&b1);
    let (mut zlo, mut zhi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in pts {
        zlo = zlo.min(p.dot(&a));
        zhi = zhi.max(p.dot(&a));
    }
    // Rectangle coordinates are along b1 and the 2D perpendicular, which is a × b1 = b2.
    let c2 = (lo + hi) / 2.0;
    let center = b1 * c2.x + b2 * c2.y + a * ((zlo + zhi) / 2.0);
    Obb { center: center.into(), axes: [b1.into(), b2.into(), a.into()], half_extents: [(hi.x - lo.x) / 2.0, (hi.y - lo.y) / 2.0, (zhi - zlo) / 2.0] }
}

/// A near-minimum-volume box around `pts` (non-empty).
pub fn fit_box(pts: &[Vector3<f64>]) -> Obb {
    let n = pts.len() as f64;
    let mean = pts.iter().fold(Vector3::zeros(), |a, p| a + p) / n;
    let cov = pts.iter().fold(Matrix3::zeros(), |a, p| a + (p - mean) * (p - mean).transpose()) / n;
    let eig = SymmetricEigen::new(cov);
    let mut cands: Vec<Vector3<f64>> = (0..3).map(|i| eig.eigenvectors.column(i).into_owned()).collect();
    cands.extend([Vector3::x(), Vector3::y(), Vector3::z()]);
    let m = 120;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for i in 0..m {
        let z = (i as f64 + 0.5) / m as f64;
        let r = (1.0 - z * z).sqrt();
        let t = golden * i as f64;
        cands.push(Vector3::new(r * t.cos(), r * t.sin(), z));
    }
    // The world axes are among the candidates, so there is always a box to start from.
    // Candidates in parallel, the best taken in candidate order.
    let boxes: Vec<Obb> = cands.par_iter().filter(|c| c.norm() > 1e-12).map(|c| box_for_axis(pts, *c)).collect();
    let mut best = boxes
        .into_iter()
        .fold(None, |b: Option<Obb>, c| match b {
            Some(b) if b.volume().total_cmp(&c.volume()).is_le() => Some(b),
            _ => Some(c),
        })
        .unwrap_or_else(|| box_for_axis(pts, Vector3::z()));
    // Pattern search around the best first axis.
    let mut step = 0.1;
    while step > 1e-5 {
        let a = Vector3::from(best.axes[2]);
        let (u, v) = orthonormal(a);
        let mut improved = false;
        // The four probes in parallel, judged in order as one after the other.
        let probes: Vec<Obb> = [u, -u, v, -v].par_iter().map(|d| box_for_axis(pts, a + d * step)).collect();
        for b in probes {
            if b.volume() < best.volume() * (1.0 - 1e-12) {
                best = b;
                improved = true;
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    best
}

/// Decomposition settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DecompositionSettings {
    /// Accept a split while eq. 7's ratio θ is below this (0.9: the split must save 10 % of
    /// the hierarchy's volume).
    pub theta_max: f64,
    /// Minimum points per box.
    pub min_points: usize,
    /// Maximum number of boxes.
    pub max_boxes: usize,
    /// Size of the cell each point stands for (a grid's spacing): volumes are computed with
    /// every half extent grown by cell / 2, so a flat slice of grid points is not a
    /// zero-volume box that any split would "save".
    #[serde(default)]
    pub cell: f64,
    /// How a candidate split of a projection is scored.
    #[serde(default)]
    pub score: SplitScore,
}

/// The area a split's two parts are scored by, on a face projection of the parent box.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SplitScore {
    /// The parts' convex hulls (Huebner et al. 2008): splits follow curved and non-convex
    /// sets such as a pan's rim.
    #[default]
    Hull,
    /// The parts' bounding rectangles: coarser, fewer splits of a hollow shell.
    Rectangle,
}

impl Default for DecompositionSettings {
    fn default() -> Self {
        Self { theta_max: 0.9, min_points: 8, max_boxes: 200, cell: 0.0, score: SplitScore::Hull }
    }
}

/// Areas of the bounding rectangles (sides along x and y) of every prefix of `pts` (sorted by
/// x), each side grown by 2r.
fn prefix_rect_areas(pts: &[(f64, f64)], r: f64) -> Vec<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let x0 = pts.first().map_or(0.0, |p| p.0);
    pts.iter()
        .map(|p| {
            lo = lo.min(p.1);
            hi = hi.max(p.1);
            ((p.0 - x0).abs() + 2.0 * r) * (hi - lo + 2.0 * r)
        })
        .collect()
}

/// Areas of the convex hulls of every prefix of `pts` (2D, sorted by x then y), each hull
/// grown by a disc of radius `r` (area + perimeter·r + πr², so collinear points still have an
/// area): Andrew's monotone chains kept incrementally, with the shoelace sum and the length of
/// each chain updated as points are pushed and popped.
fn prefix_hull_areas(pts: &[(f64, f64)], r: f64) -> Vec<f64> {
    fn cross(o: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    }
    fn shoelace(a: (f64, f64), b: (f64, f64)) -> f64 {
        a.0 * b.1 - a.1 * b.0
    }
    fn len(a: (f64, f64), b: (f64, f64)) -> f64 {
        (b.0 - a.0).hypot(b.1 - a.1)
    }
    /// One monotone chain: its vertices, shoelace sum and length.
    #[derive(Default)]
    struct Chain(Vec<(f64, f64)>, f64, f64);
    // The lower chain turns left, the upper right.
    let mut chains = [Chain::default(), Chain::default()];
    pts.iter()
        .map(|&p| {
            for (c, turn) in chains.iter_mut().zip([1.0, -1.0]) {
                while let [.., a, b] = c.0[..] {
                    if turn * cross(a, b, p) > 0.0 {
                        break;
                    }
                    c.0.pop();
                    c.1 -= shoelace(a, b);
                    c.2 -= len(a, b);
                }
                if let Some(&a) = c.0.last() {
                    c.1 += shoelace(a, p);
                    c.2 += len(a, p);
                }
                c.0.push(p);
            }
            // Counter-clockwise: the lower chain left to right, the upper one back.
            let area = ((chains[0].1 - chains[1].1) / 2.0).abs();
            area + (chains[0].2 + chains[1].2) * r + std::f64::consts::PI * r * r
        })
        .collect()
}

/// Best split of `pts` inside `b`: the partition minimising the summed areas of the two
/// parts (convex hulls or rectangles, `score`), relative to the whole projection's, on one of
/// the box's face projections (Huebner et al. 2008; thesis §2.8). `members` indexes `pts`; the two parts
/// come back as index lists. Each point stands for a disc of diameter `cell`.
fn best_split(pts: &[Vector3<f64>], members: &[usize], b: &Obb, min_points: usize, cell: f64, score: SplitScore) -> Option<(Vec<usize>, Vec<usize>)> {
    let local: Vec<Vector3<f64>> = members.iter().map(|&i| b.local(&pts[i])).collect();
    let n = local.len();
    if n < 2 * min_points {
        return None;
    }
    // The six (dropped axis, sort axis) planes in parallel; each keeps its first cheapest
    // cut, and the planes are judged in order, so the split is the one a single sweep over
    // planes and cuts would keep.
    let planes: Vec<(usize, usize)> = (0..3).flat_map(|drop| (0..3).filter(move |k| *k != drop).map(move |axis| (drop, axis))).collect();
    let candidates: Vec<Option<(f64, usize, Vec<usize>)>> = planes
        .par_iter()
        .map(|&(drop, axis)| {
            let other = (0..3).find(|k| *k != drop && *k != axis).unwrap_or(axis);
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|i, j| local[*i][axis].total_cmp(&local[*j][axis]).then(local[*i][other].total_cmp(&local[*j][other])));
            let fwd: Vec<(f64, f64)> = order.iter().map(|&i| (local[i][axis], local[i][other])).collect();
            let back: Vec<(f64, f64)> = fwd.iter().rev().map(|p| (-p.0, -p.1)).collect();
            let areas = match score {
                SplitScore::Hull => prefix_hull_areas,
                SplitScore::Rectangle => prefix_rect_areas,
            };
            let (pre, suf) = (areas(&fwd, cell / 2.0), areas(&back, cell / 2.0));
            // Costs are relative to the whole projection's area, so planes compare fairly.
            let whole = pre[n - 1].max(1e-300);
            let mut best: Option<(f64, usize)> = None;
            for cut in min_points..=n - min_points {
                // Points [0, cut) go left; skip cuts between equal coordinates.
                if local[order[cut - 1]][axis] == local[order[cut]][axis] {
                    continue;
                }
                let cost = (pre[cut - 1] + suf[n - cut - 1]) / whole;
                if best.is_none_or(|b| cost < b.0) {
                    best = Some((cost, cut));
                }
            }
            best.map(|(cost, cut)| (cost, cut, order))
        })
        .collect();
    let mut best: Option<(f64, usize, Vec<usize>)> = None;
    for c in candidates.into_iter().flatten() {
        if best.as_ref().is_none_or(|b| c.0 < b.0) {
            best = Some(c);
        }
    }
    let (_, cut, order) = best?;
    Some((order[..cut].iter().map(|&i| members[i]).collect(), order[cut..].iter().map(|&i| members[i]).collect()))
}

/// Fit-and-split decomposition of `pts` into boxes, each with the indices of the points it
/// covers (every point in exactly one box).
pub fn decompose(pts: &[Vector3<f64>], s: &DecompositionSettings) -> Vec<(Obb, Vec<usize>)> {
    if pts.is_empty() {
        return Vec::new();
    }
    let fit = |idx: &[usize]| fit_box(&idx.iter().map(|&i| pts[i]).collect::<Vec<_>>());
    let vol = |b: &Obb| b.half_extents.iter().map(|h| 2.0 * (h + s.cell / 2.0)).product::<f64>();
    let all: Vec<usize> = (0..pts.len()).collect();
    // (box, members, may still split)
    let mut boxes: Vec<(Obb, Vec<usize>, bool)> = vec![(fit(&all), all, true)];
    while let Some(i) = boxes.iter().position(|b| b.2) {
        if boxes.len() >= s.max_boxes {
            break;
        }
        let total: f64 = boxes.iter().map(|b| vol(&b.0)).sum();
        let (parent, members) = (&boxes[i].0, &boxes[i].1);
        let accepted = best_split(pts, members, parent, s.min_points, s.cell, s.score).and_then(|(l, r)| {
            let (bl, br) = rayon::join(|| fit(&l), || fit(&r));
            let rest = total - vol(parent);
            let theta = (vol(&bl) + vol(&br) + rest) / (vol(parent) + rest);
            (theta < s.theta_max).then_some(((bl, l), (br, r)))
        });
        match accepted {
            Some(((bl, l), (br, r))) => {
                boxes.remove(i);
                boxes.push((bl, l, true));
                boxes.push((br, r, true));
            }
            None => boxes[i].2 = false,
        }
    }
    boxes.into_iter().map(|(b, p, _)| (b, p)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};
    use rand::{Rng, SeedableRng};

    fn box_surface(center: Vector3<f64>, half: Vector3<f64>, rot: &Rotation3<f64>, n: usize, rng: &mut rand_pcg::Pcg64) -> Vec<Vector3<f64>> {
        (0..n)
            .map(|i| {
                let mut p = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                let k = i % 3;
                p[k] = if i % 2 == 0 { 1.0 } else { -1.0 };
                center + rot * p.component_mul(&half)
            })
            .collect()
    }

    #[test]
    fn prefix_hulls_have_the_areas_of_their_polygons() {
        let square = [(0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (1.0, 1.0)];
        let a = prefix_hull_areas(&square, 0.0);
        assert_eq!(a, vec![0.0, 0.0, 0.5, 1.0]);
        // A point inside the hull so far changes nothing; one outside pops the chains.
        let pts = [(0.0, 0.0), (1.0, -1.0), (1.0, 1.0), (1.5, 0.0), (3.0, 0.0)];
        let a = prefix_hull_areas(&pts, 0.0);
        assert!((a[2] - 1.0).abs() < 1e-12 && (a[3] - 1.5).abs() < 1e-12 && (a[4] - 3.0).abs() < 1e-12, "{a:?}");
        // Collinear points grown by a disc: a stadium.
        let line = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)];
        let a = prefix_hull_areas(&line, 0.5);
        let stadium = 2.0 * 2.0 * 0.5 + std::f64::consts::PI * 0.25;
        assert!((a[2] - stadium).abs() < 1e-12, "{a:?} vs {stadium}");
    }

    #[test]
    fn mvbb_recovers_a_rotated_box() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let rot = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8)), 0.9);
        let half = Vector3::new(3.0, 1.5, 0.7);
        let pts = box_surface(Vector3::new(1.0, 2.0, 3.0), half, &rot, 3000, &mut rng);
        let b = fit_box(&pts);
        let true_v = 8.0 * half.product();
        assert!((b.volume() - true_v).abs() / true_v < 1e-3, "volume {} vs {true_v}", b.volume());
        assert!((Vector3::from(b.center) - Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-3);
        let mut ext = b.half_extents;
        ext.sort_by(f64::total_cmp);
        assert!((ext[0] - 0.7).abs() < 2e-3 && (ext[1] - 1.5).abs() < 2e-3 && (ext[2] - 3.0).abs() < 2e-3, "{ext:?}");
        // Every axis is parallel to one of the true axes.
        for a in b.axes {
            let a = Vector3::from(a);
            let best = (0..3).map(|k| (rot * Vector3::ith(k, 1.0)).dot(&a).abs()).fold(0.0, f64::max);
            assert!(best > 1.0 - 1e-5, "axis {a:?}");
        }
    }

    #[test]
    fn decomposition_splits_an_l_shape_into_two_boxes() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
        let id = Rotation3::identity();
        let mut pts = box_surface(Vector3::new(0.0, 0.0, 0.0), Vector3::new(5.0, 1.0, 1.0), &id, 2000, &mut rng);
        pts.extend(box_surface(Vector3::new(4.0, 5.0, 0.0), Vector3::new(1.0, 4.0, 1.0), &id, 2000, &mut rng));
        let parts = decompose(&pts, &DecompositionSettings::default());
        assert!(parts.len() >= 2 && parts.len() <= 4, "{} boxes", parts.len());
        let total: f64 = parts.iter().map(|p| p.0.volume()).sum();
        assert!(total < 0.6 * fit_box(&pts).volume(), "the split saves volume");
        assert_eq!(parts.iter().map(|p| p.1.len()).sum::<usize>(), pts.len(), "every point in exactly one box");
        // A single box stays whole.
        let one = box_surface(Vector3::zeros(), Vector3::new(2.0, 1.0, 1.0), &id, 1500, &mut rng);
        assert_eq!(decompose(&one, &DecompositionSettings::default()).len(), 1);
    }
}
