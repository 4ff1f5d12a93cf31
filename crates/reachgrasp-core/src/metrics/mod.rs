//! Path-quality metrics of thesis Appendix I (eqs 12–13) and chapter 4.
//!
//! PIC = line-of-sight length / path length (Euclidean, degrees) — the thesis's eq. 12
//! prints the numerator without its square root; we use the true Euclidean distance.
//! JAIC is the same ratio with city-block distances. ND_e = 1/PIC − 1 and ND_cb = 1/JAIC − 1
//! are the normalised deviations from the line of sight; IsLOS holds when ND_e ≤ 1e-9.
//!
//! Undefined cases never produce NaN or infinity: a single-point path (q_init = q_goal) has
//! PIC = JAIC = 1, ND = 0 and IsLOS; a path that returns to its start (line of sight 0, length
//! > 0) has PIC = JAIC = 0 and ND equal to its length in degrees.

use crate::planner::Path;

/// Tolerance on ND_e below which a path counts as its own line of sight.
pub const LOS_TOLERANCE: f64 = 1e-9;

/// Metrics of one path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathMetrics {
    /// Number of vertices.
    pub vertices: u64,
    /// Sum of Euclidean segment lengths, degrees.
    pub length_deg: f64,
    /// Sum of city-block segment lengths (total joint travel), degrees.
    pub length_cb_deg: f64,
    /// Euclidean distance from first to last vertex, degrees.
    pub los_deg: f64,
    /// City-block distance from first to last vertex, degrees.
    pub los_cb_deg: f64,
    /// Path's index of curvature, in [0, 1].
    pub pic: f64,
    /// Joint-angles index of curvature, in [0, 1].
    pub jaic: f64,
    /// Normalised Euclidean deviation, 1/PIC − 1, ≥ 0.
    pub nd_e: f64,
    /// Normalised city-block deviation, 1/JAIC − 1, ≥ 0.
    pub nd_cb: f64,
    /// Whether the path is its line of sight (ND_e ≤ 1e-9).
    pub is_los: bool,
}

fn ratio_and_deviation(los: f64, len: f64) -> (f64, f64) {
    const TINY: f64 = 1e-12;
    if len <= TINY {
        (1.0, 0.0)
    } else if los <= TINY {
        (0.0, len)
    } else {
        // Rounding can make los a hair longer than len for a straight path.
        let r = (los / len).min(1.0);
        (r, (len / los - 1.0).max(0.0))
    }
}

impl PathMetrics {
    /// Computes the metrics of `path`.
    pub fn of(path: &Path) -> Self {
        let v = path.vertices();
        let (mut len, mut len_cb) = (0.0, 0.0);
        for w in v.windows(2) {
            len += crate::collision::euclidean(w[0], w[1]);
            len_cb += w[0].iter().zip(w[1]).map(|(a, b)| (a - b).abs()).sum::<f64>();
        }
        let (first, last) = (v[0], v[v.len() - 1]);
        let los = crate::collision::euclidean(first, last);
        let los_cb: f64 = first.iter().zip(last).map(|(a, b)| (a - b).abs()).sum();
        let (pic, nd_e) = ratio_and_deviation(los, len);
        let (jaic, nd_cb) = ratio_and_deviation(los_cb, len_cb);
        Self {
            vertices: v.len() as u64,
            length_deg: len,
            length_cb_deg: len_cb,
            los_deg: los,
            los_cb_deg: los_cb,
            pic,
            jaic,
            nd_e,
            nd_cb,
            is_los: nd_e <= LOS_TOLERANCE,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(vs: &[&[f64]]) -> Path {
        Path::from_vertices(vs)
    }

    #[test]
    fn right_angle_path_by_hand() {
        // (0,0,0) → (30,0,0) → (30,40,0): length 70, LOS 50, city block 70 vs 70.
        let m = PathMetrics::of(&p(&[&[0.0, 0.0, 0.0], &[30.0, 0.0, 0.0], &[30.0, 40.0, 0.0]]));
        assert_eq!(m.vertices, 3);
        assert!((m.length_deg - 70.0).abs() < 1e-12);
        assert!((m.los_deg - 50.0).abs() < 1e-12);
        assert!((m.pic - 50.0 / 70.0).abs() < 1e-12);
        assert!((m.nd_e - (70.0 / 50.0 - 1.0)).abs() < 1e-12);
        assert!((m.jaic - 1.0).abs() < 1e-12, "axis-aligned moves travel no extra joint angle");
        assert!(m.nd_cb.abs() < 1e-12);
        assert!(!m.is_los);
    }

    #[test]
    fn city_block_detour_by_hand() {
        // (0,0) → (10,10) → (20,0): Euclidean length 2·√200, LOS 20; joint travel 40 vs 20.
        let m = PathMetrics::of(&p(&[&[0.0, 0.0], &[10.0, 10.0], &[20.0, 0.0]]));
        assert!((m.pic - 20.0 / (2.0 * 200f64.sqrt())).abs() < 1e-12);
        assert!((m.jaic - 0.5).abs() < 1e-12);
        assert!((m.nd_cb - 1.0).abs() < 1e-12);
    }

    #[test]
    fn straight_path_is_los_and_degenerate_cases_are_finite() {
        let m = PathMetrics::of(&p(&[&[0.0, 0.0], &[1.0, 2.0], &[2.0, 4.0]]));
        assert!(m.is_los && (m.pic - 1.0).abs() < 1e-12);
        let single = PathMetrics::of(&p(&[&[5.0, 5.0]]));
        assert_eq!((single.pic, single.jaic, single.nd_e, single.nd_cb, single.is_los), (1.0, 1.0, 0.0, 0.0, true));
        let lp = PathMetrics::of(&p(&[&[0.0, 0.0], &[3.0, 4.0], &[0.0, 0.0]]));
        assert_eq!((lp.pic, lp.nd_e), (0.0, 10.0));
        assert!(lp.nd_cb.is_finite() && !lp.is_los);
    }
}
