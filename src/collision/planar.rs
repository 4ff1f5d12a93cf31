//! Validity of a planar arm on an occupancy bitmap (thesis Appendix I, §3.3.1 "discrete 2D").
//!
//! A configuration is valid when it lies inside the joint ranges, every pixel that any link
//! passes through is free and inside the map, and no two non-adjacent links cross. Links are
//! traced with an exact grid traversal (Amanatides & Woo 1987), which visits every pixel a
//! segment touches: stricter than sampling at 1 px, so a link clipping an obstacle corner
//! between two sample points is still caught.

use super::ValidityChecker;
use crate::base::JointBounds;
use crate::world::{OccupancyMap, PlanarArm};

/// Collision checker for a [`PlanarArm`] on an [`OccupancyMap`].
#[derive(Debug, Clone)]
pub struct PlanarArmChecker {
    arm: PlanarArm,
    bounds: JointBounds,
    map: OccupancyMap,
}

impl PlanarArmChecker {
    /// A checker for `arm` on `map`.
    pub fn new(arm: PlanarArm, map: OccupancyMap) -> Self {
        let bounds = arm.bounds();
        Self { arm, bounds, map }
    }

    /// The arm.
    pub fn arm(&self) -> &PlanarArm {
        &self.arm
    }

    /// The map.
    pub fn map(&self) -> &OccupancyMap {
        &self.map
    }

    /// Why `q` is invalid, or `None` when valid (for error messages and tests).
    pub fn violation(&self, q: &[f64]) -> Option<&'static str> {
        if !self.bounds.contains(q) {
            return Some("outside the joint ranges");
        }
        let pts = self.arm.forward(q);
        if pts.windows(2).any(|w| !segment_free(&self.map, w[0], w[1])) {
            return Some("a link touches an obstacle or leaves the map");
        }
        for i in 0..pts.len() - 1 {
            for j in i + 2..pts.len() - 1 {
                if segments_intersect(pts[i], pts[i + 1], pts[j], pts[j + 1]) {
                    return Some("two non-adjacent links cross");
                }
            }
        }
        None
    }
}

impl ValidityChecker for PlanarArmChecker {
    fn dim(&self) -> usize {
        self.arm.dof()
    }

    fn is_valid(&self, q: &[f64]) -> bool {
        self.violation(q).is_none()
    }
}

/// True when every pixel the segment p→q passes through is free (and inside the map).
pub fn segment_free(map: &OccupancyMap, p: [f64; 2], q: [f64; 2]) -> bool {
    let (mut x, mut y) = (p[0].floor() as i64, p[1].floor() as i64);
    let (ex, ey) = (q[0].floor() as i64, q[1].floor() as i64);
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

    #[test]
    fn segment_intersection_cases() {
        assert!(segments_intersect([0.0, 0.0], [2.0, 2.0], [0.0, 2.0], [2.0, 0.0]));
        assert!(!segments_intersect([0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]));
        assert!(segments_intersect([0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [3.0, 0.0]), "collinear overlap");
        assert!(segments_intersect([0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 5.0]), "touching end");
    }
}
