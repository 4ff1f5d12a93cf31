//! Validity of a planar arm on an occupancy bitmap (thesis Appendix I, §3.3.1 "discrete 2D").
//!
//! A configuration is valid when it lies inside the joint ranges, every pixel that any link
//! passes through is free and inside the map, and no two non-adjacent links cross. Links are
//! traced with an exact grid traversal (Amanatides & Woo 1987), which visits every pixel a
//! segment touches: stricter than sampling at 1 px, so a link clipping an obstacle corner
//! between two sample points is still caught.
//!
//! Most links pass far from every obstacle, so the checker first walks each link by the
//! clearance of the pixels it is in (sphere tracing on a precomputed clearance field, a
//! Euclidean distance transform of the obstacles and the map's outside): from a point of
//! pixel c, every point nearer than c's clearance is at least 0.01 px from any obstacle
//! pixel, so a link covered by such discs touches no obstacle pixel and the traversal,
//! which only visits pixels containing a point of the link, would call it free. Where a link
//! comes within 2 px of an obstacle, the next 2 px of it are decided by the pixels they touch
//! (free when no pixel within 1e-6 px is occupied, blocked when an occupied pixel's inside is
//! crossed more than 1e-6 px from its edges) and the walk goes on; only a touch within
//! 1e-6 px of an occupied pixel's edge, where the traversal's own tie-breaking decides, hands
//! the whole link to the exact traversal. The verdict is the traversal's on every
//! configuration, only faster (test `clearance_walk_gives_the_traversal_verdict`).

use super::grid::dt1d;
use super::lanes;
use super::ValidityChecker;
use crate::base::JointBounds;
use crate::world::{OccupancyMap, PlanarArm};

/// Clearance below which the walk decides the link by the pixels it touches, pixels.
const MIN_STEP: f64 = 2.0;

/// Length of link decided at a time by [`span`] where the clearance is below [`MIN_STEP`],
/// pixels.
const SPAN: f64 = 2.0;

/// How near an occupied pixel's edge a link may pass before [`span`] leaves the verdict to
/// the traversal itself, pixels: far above the traversal's rounding (its crossing parameters
/// are sums of at most a few thousand steps, errors below 1e-11 px on these maps), far below
/// anything a configuration can be aimed at.
const TIE: f64 = 1e-6;

/// Collision checker for a [`PlanarArm`] on an [`OccupancyMap`].
#[derive(Debug, Clone)]
pub struct PlanarArmChecker {
    arm: PlanarArm,
    bounds: JointBounds,
    map: OccupancyMap,
    /// Per pixel (row-major from y = 0), a lower bound on the distance from any point of the
    /// pixel to any obstacle pixel or the outside of the map, less a 0.01 px margin.
    clearance: Vec<f32>,
}

/// The clearance field of `map`: the squared distances between pixel centres to the nearest
/// obstacle (the map padded by one ring of obstacle pixels, its outside), by two separable
/// passes of the 1D transform; a centre e px from an obstacle pixel's centre is at least
/// e − √2 from any of its points (two half diagonals), the margin (0.01 px, far above the f32
/// rounding of distances below 1,500 px) keeps the bound strict.
pub fn clearance_field(map: &OccupancyMap) -> Vec<f32> {
    const FAR: f64 = 1e18;
    let (w, h) = (map.width() as usize, map.height() as usize);
    let (pw, ph) = (w + 2, h + 2);
    let mut f: Vec<f64> = (0..pw * ph)
        .map(|i| {
            let (x, y) = ((i % pw) as i64 - 1, (i / pw) as i64 - 1);
            if map.is_occupied(x, y) {
                0.0
            } else {
                FAR
            }
        })
        .collect();
    let n = pw.max(ph);
    let (mut line, mut out, mut v, mut z) = (vec![0.0; n], vec![0.0; n], vec![0usize; n], vec![0.0; n + 1]);
    for y in 0..ph {
        line[..pw].copy_from_slice(&f[y * pw..(y + 1) * pw]);
        dt1d(&line[..pw], &mut out[..pw], &mut v, &mut z);
        f[y * pw..(y + 1) * pw].copy_from_slice(&out[..pw]);
    }
    for x in 0..pw {
        for y in 0..ph {
            line[y] = f[y * pw + x];
        }
        dt1d(&line[..ph], &mut out[..ph], &mut v, &mut z);
        for y in 0..ph {
            f[y * pw + x] = out[y];
        }
    }
    let mut c = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let e = f[(y + 1) * pw + x + 1].sqrt();
            c.push((e - std::f64::consts::SQRT_2 - 0.01).max(0.0) as f32);
        }
    }
    c
}

impl PlanarArmChecker {
    /// A checker for `arm` on `map` (builds the map's clearance field).
    pub fn new(arm: PlanarArm, map: OccupancyMap) -> Self {
        let bounds = arm.bounds();
        let clearance = clearance_field(&map);
        Self { arm, bounds, map, clearance }
    }

    /// The arm.
    pub fn arm(&self) -> &PlanarArm {
        &self.arm
    }

    /// The map.
    pub fn map(&self) -> &OccupancyMap {
        &self.map
    }

    /// The clearance of the pixel holding (x, y), or `None` outside the map.
    #[inline]
    fn clearance_at(&self, x: f64, y: f64) -> Option<f64> {
        // Truncation is the floor for the non-negative coordinates inside the map.
        if !(x >= 0.0 && y >= 0.0) {
            return None;
        }
        let (cx, cy) = (x as usize, y as usize);
        let (w, h) = (self.map.width() as usize, self.map.height() as usize);
        (cx < w && cy < h).then(|| self.clearance[cy * w + cx] as f64)
    }

    /// [`segment_free`]'s verdict. The link is walked by clearance from both ends at once
    /// (two independent lookups per step) while it keeps at least [`MIN_STEP`] from
    /// obstacles; where it comes nearer, the next [`SPAN`] px are decided by the pixels they
    /// touch ([`span`]) and the walk goes on; only a touch within [`TIE`] of an occupied
    /// pixel's edge hands the whole link to the exact traversal.
    fn link_free(&self, p: [f64; 2], q: [f64; 2]) -> bool {
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if len == 0.0 {
            return segment_free(&self.map, p, q);
        }
        let (ux, uy) = (dx / len, dy / len);
        let at = |t: f64| if t == len { q } else { [p[0] + ux * t, p[1] + uy * t] };
        let (mut lo, mut hi) = (0.0, len);
        // [lo, hi], closed: the part of the link (by distance from p) not yet known to be
        // clear. A disc clears an open interval (its end stays in), a span a closed one.
        loop {
            let (a, b) = (at(lo), at(hi));
            // Both lookups first: they are independent, so their latencies overlap.
            let (ga, gb) = (self.clearance_at(a[0], a[1]), self.clearance_at(b[0], b[1]));
            // From p's side, then from q's.
            for (end, g, from_p) in [(a, ga, true), (b, gb, false)] {
                let (near, far) = if from_p { (lo, hi) } else { (hi, lo) };
                let next = match g {
                    // Every point nearer than g to the end is clear.
                    Some(g) if g >= MIN_STEP => {
                        if from_p {
                            near + g
                        } else {
                            near - g
                        }
                    }
                    _ => {
                        let t = if hi - lo <= SPAN {
                            far
                        } else if from_p {
                            near + SPAN
                        } else {
                            near - SPAN
                        };
                        match span(&self.map, end, at(t)) {
                            Touch::Free if t == far => return true,
                            Touch::Free => t,
                            Touch::Blocked => return false,
                            Touch::Tie => return segment_free(&self.map, p, q),
                        }
                    }
                };
                if from_p {
                    lo = next;
                } else {
                    hi = next;
                }
                if lo > hi {
                    return true;
                }
            }
        }
    }

    /// Why `q` is invalid, or `None` when valid (for error messages and tests).
    pub fn violation(&self, q: &[f64]) -> Option<&'static str> {
        if !self.bounds.contains(q) {
            return Some("outside the joint ranges");
        }
        // On the stack for arms of up to 7 links: no allocation per CD call (and a buffer
        // small enough to be zeroed inline, not by a call to memset).
        let mut stack = [[0.0f64; 2]; 8];
        let mut heap = Vec::new();
        let buf: &mut [[f64; 2]] = if self.arm.dof() < stack.len() {
            &mut stack
        } else {
            heap.resize(self.arm.dof() + 1, [0.0; 2]);
            &mut heap
        };
        let pts = self.arm.forward_into(q, buf);
        if pts.windows(2).any(|w| !self.link_free(w[0], w[1])) {
            return Some("a link touches an obstacle or leaves the map");
        }
        if links_cross(pts) {
            return Some("two non-adjacent links cross");
        }
        None
    }
}

/// Whether two non-adjacent links of the chain `pts` (base, joints, tip) cross.
fn links_cross(pts: &[[f64; 2]]) -> bool {
    (0..pts.len() - 1).any(|i| (i + 2..pts.len() - 1).any(|j| segments_intersect(pts[i], pts[i + 1], pts[j], pts[j + 1])))
}

impl PlanarArmChecker {
    /// The verdict by the exact traversal of every link alone, without the clearance walk:
    /// the definition [`ValidityChecker::is_valid`] keeps, as a reference for tests and
    /// benchmarks.
    pub fn is_valid_by_traversal(&self, q: &[f64]) -> bool {
        if !self.bounds.contains(q) {
            return false;
        }
        let pts = self.arm.forward(q);
        pts.windows(2).all(|w| segment_free(&self.map, w[0], w[1])) && !links_cross(&pts)
    }
}

impl ValidityChecker for PlanarArmChecker {
    fn dim(&self) -> usize {
        self.arm.dof()
    }

    fn is_valid(&self, q: &[f64]) -> bool {
        self.violation(q).is_none()
    }

    /// [`Self::violation`]'s verdicts in lanes of [`lanes::WIDTH`] configurations: their joint
    /// positions side by side (the same sums, products and `sin`/`cos` as
    /// [`PlanarArm::forward_into`], lane by lane, so the same points bit for bit), then per
    /// lane, in order, the clearance walk of every link and the crossing test.
    fn first_invalid(&self, qs: &[f64]) -> Option<usize> {
        const W: usize = lanes::WIDTH;
        let dof = self.arm.dof();
        if dof == 0 || dof >= 8 {
            return qs.chunks_exact(dof.max(1)).position(|q| !self.is_valid(q));
        }
        for (g, group) in qs.chunks(W * dof).enumerate() {
            let m = group.len() / dof;
            // pts[i][l]: point i (base, joints, tip) of lane l.
            let mut pts = [[[0.0f64; 2]; W]; 8];
            let mut theta = [0.0f64; W];
            pts[0] = [self.arm.base; W];
            for (i, len) in self.arm.link_lengths.iter().enumerate() {
                for l in 0..m {
                    theta[l] += group[l * dof + i].to_radians();
                    let (s, c) = (theta[l].sin(), theta[l].cos());
                    let p = pts[i][l];
                    pts[i + 1][l] = [p[0] + len * c, p[1] + len * s];
                }
            }
            for l in 0..m {
                let q = &group[l * dof..(l + 1) * dof];
                let mut chain = [[0.0f64; 2]; 8];
                for (i, c) in chain.iter_mut().enumerate().take(dof + 1) {
                    *c = pts[i][l];
                }
                let chain = &chain[..dof + 1];
                if !self.bounds.contains(q) || chain.windows(2).any(|w| !self.link_free(w[0], w[1])) || links_cross(chain) {
                    return Some(g * W + l);
                }
            }
        }
        None
    }
}

/// `v.floor() as i64` without the libm call that plain x86-64 makes of `floor` (no SSE4.1
/// rounding instruction): truncate, then step down for negative non-integers. The same value
/// for every f64, NaN and infinities included.
#[inline]
fn floor(v: f64) -> i64 {
    let i = v as i64;
    if (i as f64) > v {
        i.saturating_sub(1)
    } else {
        i
    }
}

/// [`span`]'s answer for a piece of a link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Touch {
    /// No pixel within [`TIE`] of the piece is occupied (or outside the map).
    Free,
    /// The piece crosses the inside of an occupied pixel by more than [`TIE`] from its edges.
    Blocked,
    /// Neither: an occupied pixel is touched only within [`TIE`] of its edges.
    Tie,
}

/// The pixels the segment a→b touches, decided against the exact traversal's: the traversal
/// of a link visits only pixels within rounding (≪ [`TIE`]) of the link, so when no pixel
/// within `TIE` of a piece is occupied, the traversal finds none there; and it visits every
/// pixel whose inside the link crosses more than `TIE` from the edges, so such an occupied
/// pixel makes it fail. Scans the pixels column by column along the piece's major axis
/// (rows for a steep piece).
fn span(map: &OccupancyMap, a: [f64; 2], b: [f64; 2]) -> Touch {
    let steep = (b[1] - a[1]).abs() > (b[0] - a[0]).abs();
    // (u, v): u the major axis; occupancy asked as (x, y).
    let (a, b) = if steep { ([a[1], a[0]], [b[1], b[0]]) } else { (a, b) };
    let occupied = |u: i64, v: i64| if steep { map.is_occupied(v, u) } else { map.is_occupied(u, v) };
    let (a, b) = if a[0] <= b[0] { (a, b) } else { (b, a) };
    let du = b[0] - a[0];
    let slope = if du > 0.0 { (b[1] - a[1]) / du } else { 0.0 };
    // The piece's v over u in [lo, hi] ∩ [a.u, b.u], as (min, max).
    let v_range = |lo: f64, hi: f64| -> Option<(f64, f64)> {
        let (lo, hi) = (lo.max(a[0]), hi.min(b[0]));
        if lo > hi {
            return None;
        }
        let (v0, v1) = (a[1] + (lo - a[0]) * slope, a[1] + (hi - a[0]) * slope);
        Some((v0.min(v1), v0.max(v1)))
    };
    let mut tie = false;
    for u in floor(a[0] - TIE)..=floor(b[0] + TIE) {
        let Some((v_lo, v_hi)) = v_range(u as f64 - TIE, (u + 1) as f64 + TIE) else { continue };
        for v in floor(v_lo - TIE)..=floor(v_hi + TIE) {
            if !occupied(u, v) {
                continue;
            }
            // Inside the pixel shrunk by TIE on every side?
            match v_range(u as f64 + TIE, (u + 1) as f64 - TIE) {
                Some((lo, hi)) if hi > v as f64 + TIE && lo < (v + 1) as f64 - TIE => return Touch::Blocked,
                _ => tie = true,
            }
        }
    }
    if tie {
        Touch::Tie
    } else {
        Touch::Free
    }
}

/// True when every pixel the segment p→q passes through is free (and inside the map).
pub fn segment_free(map: &OccupancyMap, p: [f64; 2], q: [f64; 2]) -> bool {
    let (mut x, mut y) = (floor(p[0]), floor(p[1]));
    let (ex, ey) = (floor(q[0]), floor(q[1]));
    let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
    let axis = |d: f64, start: f64, cell: i64| -> (i64, f64, f64) {
        if d > 0.0 {
            (1, ((cell + 1) as f64 - start) / d, 1.0 / d)
        } else if d < 0.0 {
            (-1, (start - cell as f64) / -d, -1.0 / d)
        } else {
            (0, f64::INFINITY, f64::INFINITY)
        }
    };
    let (sx, mut tx, ddx) = axis(dx, p[0], x);
    let (sy, mut ty, ddy) = axis(dy, p[1], y);
    let max_steps = (ex - x).abs() + (ey - y).abs() + 2;
    for _ in 0..=max_steps {
        if map.is_occupied(x, y) {
            return false;
        }
        if x == ex && y == ey {
            return true;
        }
        if tx < ty {
            x += sx;
            tx += ddx;
        } else {
            y += sy;
            ty += ddy;
        }
    }
    true
}

fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn on_segment(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> bool {
    c[0] >= a[0].min(b[0]) && c[0] <= a[0].max(b[0]) && c[1] >= a[1].min(b[1]) && c[1] <= a[1].max(b[1])
}

/// Whether closed segments a–b and c–d share a point (touching counts).
pub fn segments_intersect(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    (d1 == 0.0 && on_segment(c, d, a)) || (d2 == 0.0 && on_segment(c, d, b)) || (d3 == 0.0 && on_segment(a, b, c)) || (d4 == 0.0 && on_segment(a, b, d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::bitmap::Rect;

    fn arm() -> PlanarArm {
        PlanarArm { base: [50.0, 50.0], link_lengths: vec![20.0, 15.0, 10.0], joint_ranges_deg: vec![[-180.0, 180.0]; 3] }
    }

    #[test]
    fn corner_clip_between_samples_is_caught() {
        // One obstacle pixel [10,11)×[10,11). The segment lies on x + y = 21.9, so it cuts only
        // the pixel's top-right corner (x, y > 10.9): about 0.14 px of its length.
        let mut m = OccupancyMap::empty(40, 40);
        m.fill_rect(Rect { x0: 10, y0: 10, x1: 11, y1: 11 });
        let (p, q): ([f64; 2], [f64; 2]) = ([5.0, 16.9], [16.9, 5.0]);
        // Samples at spacing <= 1 px along the segment all miss the pixel ...
        let len = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
        let n = len.ceil() as usize;
        let hits = (0..=n)
            .map(|i| {
                let t = i as f64 / n as f64;
                [p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t]
            })
            .filter(|s| m.is_occupied(s[0].floor() as i64, s[1].floor() as i64))
            .count();
        assert_eq!(hits, 0, "the test segment must slip between 1-px samples");
        // ... but the traversal catches it.
        assert!(!segment_free(&m, p, q));
        // The parallel line x + y = 22.1 passes outside the pixel and is free.
        assert!(segment_free(&m, [5.2, 16.9], [16.9, 5.2]));
    }

    #[test]
    fn arm_validity_rules() {
        let mut m = OccupancyMap::empty(100, 100);
        let c = PlanarArmChecker::new(arm(), m.clone());
        assert!(c.is_valid(&[0.0, 0.0, 0.0]));
        // Folding back so link 3 crosses link 1.
        assert_eq!(c.violation(&[0.0, 170.0, 120.0]), Some("two non-adjacent links cross"));
        assert_eq!(c.violation(&[0.0, 0.0, 181.0]), Some("outside the joint ranges"));
        // Reaching out of the map: base at x = 50, reach 50.1 → tip at x = 100.1.
        let wide = PlanarArmChecker::new(PlanarArm { link_lengths: vec![20.0, 15.0, 15.1], ..arm() }, m.clone());
        assert!(wide.violation(&[0.0, 0.0, 0.0]).is_some());
        m.fill_rect(Rect { x0: 70, y0: 45, x1: 75, y1: 55 });
        let c = PlanarArmChecker::new(arm(), m);
        assert!(!c.is_valid(&[0.0, 0.0, 0.0]));
        assert!(c.is_valid(&[90.0, 0.0, 0.0]));
    }

    fn traversal_violation(c: &PlanarArmChecker, q: &[f64]) -> bool {
        !c.is_valid_by_traversal(q)
    }

    fn random_map(rng: &mut rand_pcg::Pcg64, n: usize) -> OccupancyMap {
        use rand::Rng;
        let mut m = OccupancyMap::empty(300, 240);
        for _ in 0..n {
            let (x0, y0) = (rng.random_range(0..300u32), rng.random_range(0..240u32));
            m.fill_rect(Rect { x0, y0, x1: x0 + rng.random_range(1..40u32), y1: y0 + rng.random_range(1..40u32) });
        }
        m
    }

    #[test]
    fn clearance_is_a_strict_lower_bound_on_the_distance_to_obstacle_pixels() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let m = random_map(&mut rng, 12);
        let c = clearance_field(&m);
        let occ: Vec<(f64, f64)> =
            (-1..301i64).flat_map(|x| (-1..241i64).map(move |y| (x, y))).filter(|&(x, y)| m.is_occupied(x, y)).map(|(x, y)| (x as f64, y as f64)).collect();
        let mut tight = 0.0f64;
        for _ in 0..400 {
            let (x, y) = (rng.random_range(0.0..300.0f64), rng.random_range(0.0..240.0f64));
            let g = c[y.floor() as usize * 300 + x.floor() as usize] as f64;
            // Distance from (x, y) to the nearest obstacle square [ox, ox+1] × [oy, oy+1].
            let d = occ.iter().map(|&(ox, oy)| ((ox - x).max(x - ox - 1.0).max(0.0)).hypot((oy - y).max(y - oy - 1.0).max(0.0))).fold(f64::INFINITY, f64::min);
            assert!(g <= d - 0.009 || g == 0.0 && d >= 0.0, "clearance {g} at ({x}, {y}) but an obstacle at {d}");
            tight = tight.max(g - d);
        }
        // Not vacuous: the bound is within √2 + 0.01 of the truth somewhere.
        assert!(tight > -1.43, "{tight}");
    }

    #[test]
    fn clearance_walk_gives_the_traversal_verdict() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
        let arm =
            PlanarArm { base: [150.0, 120.0], link_lengths: vec![70.0, 55.0, 40.0], joint_ranges_deg: vec![[-180.0, 180.0], [-170.0, 170.0], [-170.0, 170.0]] };
        let (mut valid, mut checked) = (0, 0);
        for obstacles in [0, 6, 20, 60] {
            let c = PlanarArmChecker::new(arm.clone(), random_map(&mut rng, obstacles));
            for _ in 0..3000 {
                let q: Vec<f64> = (0..3).map(|_| rng.random_range(-180.0..180.0f64)).collect();
                let fast = c.is_valid(&q);
                assert_eq!(fast, !traversal_violation(&c, &q), "{q:?} on a map with {obstacles} rectangles");
                valid += fast as usize;
                checked += 1;
            }
            // Near contact: bisect between a valid and an invalid configuration to 1e-9°.
            let qs: Vec<Vec<f64>> = (0..400).map(|_| (0..3).map(|_| rng.random_range(-170.0..170.0f64)).collect()).collect();
            let (ok, bad): (Vec<&Vec<f64>>, Vec<&Vec<f64>>) = qs.iter().partition(|q| c.is_valid(q));
            for (a, b) in ok.iter().zip(&bad).take(60) {
                let (mut lo, mut hi) = ((*a).clone(), (*b).clone());
                for _ in 0..60 {
                    let mid: Vec<f64> = lo.iter().zip(&hi).map(|(x, y)| 0.5 * (x + y)).collect();
                    if traversal_violation(&c, &mid) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                assert!(c.is_valid(&lo) && !c.is_valid(&hi), "near contact {lo:?} / {hi:?}");
            }
        }
        assert!(valid > 1000 && valid < checked - 1000, "{valid} of {checked} valid: both verdicts exercised");
    }

    #[test]
    fn span_tells_free_blocked_and_ties() {
        let mut m = OccupancyMap::empty(40, 40);
        m.fill_rect(Rect { x0: 10, y0: 10, x1: 11, y1: 11 });
        assert_eq!(span(&m, [5.0, 11.5], [15.0, 11.5]), Touch::Free);
        assert_eq!(span(&m, [5.0, 10.5], [15.0, 10.5]), Touch::Blocked);
        assert_eq!(span(&m, [15.0, 10.5], [5.0, 10.5]), Touch::Blocked, "either direction");
        assert_eq!(span(&m, [10.5, 5.0], [10.5, 15.0]), Touch::Blocked, "steep");
        // Along the pixel's top and right edges: the traversal's tie-breaking decides.
        assert_eq!(span(&m, [5.0, 11.0], [15.0, 11.0]), Touch::Tie);
        assert_eq!(span(&m, [11.0, 5.0], [11.0, 15.0]), Touch::Tie);
        assert_eq!(span(&m, [10.0, 12.0], [12.0, 10.0]), Touch::Tie, "through the top-right corner");
        assert_eq!(span(&m, [9.0, 12.0], [12.0, 9.0]), Touch::Blocked, "along the diagonal");
        // A piece ending short of the pixel, and one ending inside it.
        assert_eq!(span(&m, [5.0, 10.5], [9.9, 10.5]), Touch::Free);
        assert_eq!(span(&m, [5.0, 10.5], [10.2, 10.5]), Touch::Blocked);
        // Outside the map counts as occupied.
        assert_eq!(span(&m, [38.5, 20.5], [40.5, 20.5]), Touch::Blocked);
    }

    #[test]
    fn links_along_pixel_edges_get_the_traversal_verdict() {
        // A link exactly on the row boundary y = 20 (sin 0 = 0): the traversal visits the row
        // above (floor 20.0 = 20), so an obstacle row below is not touched and one above is.
        let arm = PlanarArm { base: [5.0, 20.0], link_lengths: vec![20.0], joint_ranges_deg: vec![[-180.0, 180.0]] };
        for (rows, valid) in [((19, 20), true), ((20, 21), false)] {
            let mut m = OccupancyMap::empty(40, 40);
            m.fill_rect(Rect { x0: 12, y0: rows.0, x1: 16, y1: rows.1 });
            let c = PlanarArmChecker::new(arm.clone(), m);
            assert_eq!(c.is_valid_by_traversal(&[0.0]), valid, "rows {rows:?}");
            assert_eq!(c.is_valid(&[0.0]), valid, "rows {rows:?}");
        }
    }

    #[test]
    fn floor_is_floor_as_i64() {
        for v in [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999,
            -2.999,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -1e-300,
            4503599627370497.0,
            -4503599627370497.0,
        ] {
            assert_eq!(floor(v), v.floor() as i64, "{v}");
        }
    }

    #[test]
    fn segment_intersection_cases() {
        assert!(segments_intersect([0.0, 0.0], [2.0, 2.0], [0.0, 2.0], [2.0, 0.0]));
        assert!(!segments_intersect([0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]));
        assert!(segments_intersect([0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [3.0, 0.0]), "collinear overlap");
        assert!(segments_intersect([0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 5.0]), "touching end");
    }
}
