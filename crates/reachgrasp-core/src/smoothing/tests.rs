use super::*;
use crate::collision::{CountingChecker, ValidityChecker};

/// 2D C-space with an optional axis-aligned box obstacle [x0,x1]×[y0,y1].
struct BoxWorld(Option<[f64; 4]>);
impl ValidityChecker for BoxWorld {
    fn dim(&self) -> usize {
        2
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        match self.0 {
            None => true,
            Some([x0, x1, y0, y1]) => !(q[0] >= x0 && q[0] <= x1 && q[1] >= y0 && q[1] <= y1),
        }
    }
}

/// Rejects every configuration except the listed vertices (so every non-adjacent pair fails
/// on its first interior sample, costing exactly one CD call).
struct OnlyVertices(Vec<[f64; 2]>);
impl ValidityChecker for OnlyVertices {
    fn dim(&self) -> usize {
        2
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        self.0.iter().any(|v| v[0] == q[0] && v[1] == q[1])
    }
}

fn path(vs: &[[f64; 2]]) -> Path {
    Path::from_vertices(&vs.iter().map(|v| v.as_slice()).collect::<Vec<_>>())
}

fn length(p: &Path) -> f64 {
    p.vertices().windows(2).map(|w| crate::collision::euclidean(w[0], w[1])).sum()
}

#[test]
fn zigzag_in_empty_space_becomes_the_straight_line() {
    let zz: Vec<[f64; 2]> = (0..=20).map(|i| [i as f64 * 5.0, if i % 2 == 0 { 0.0 } else { 8.0 }]).collect();
    for m in Smoother::ALL {
        let w = BoxWorld(None);
        let c = CountingChecker::new(&w);
        let mv = MotionValidator::new(&c, 1.0);
        let out = smooth(m, &path(&zz), &SmoothingSettings::default(), &mv);
        assert_eq!(out.path.len(), 2, "{m:?}");
        assert_eq!(out.path.vertex(0), &[0.0, 0.0]);
        assert_eq!(out.path.vertex(1), &[100.0, 0.0]);
        // One segment of length 100 at resolution 1: 99 interior samples, checked once.
        assert_eq!(out.cd_calls, 99, "{m:?}");
        assert_eq!(out.pair_checks, 1);
    }
}

#[test]
fn keeps_a_needed_detour_around_an_obstacle() {
    // Obstacle across the straight line from (0,0) to (100,0); the path goes over it.
    let obstacle = [40.0, 60.0, -50.0, 30.0];
    let detour: Vec<[f64; 2]> =
        vec![[0.0, 0.0], [10.0, 10.0], [20.0, 20.0], [30.0, 40.0], [50.0, 45.0], [70.0, 40.0], [80.0, 20.0], [90.0, 10.0], [100.0, 0.0]];
    for m in Smoother::ALL {
        let w = BoxWorld(Some(obstacle));
        let c = CountingChecker::new(&w);
        let mv = MotionValidator::new(&c, 0.5);
        let p = path(&detour);
        let out = smooth(m, &p, &SmoothingSettings::default(), &mv);
        assert!(out.path.len() >= 3, "{m:?} must keep a vertex above the obstacle");
        assert!(length(&out.path) < length(&p), "{m:?} shortens");
        assert_eq!(out.path.vertex(0), p.vertex(0));
        assert_eq!(out.path.vertex(out.path.len() - 1), p.vertex(p.len() - 1));
        let check = CountingChecker::new(&w);
        assert!(MotionValidator::new(&check, 0.5).check_path(&out.path.vertices()), "{m:?} stays valid");
    }
}

#[test]
fn memory_matrix_prevents_repeated_pair_checks() {
    let vs: Vec<[f64; 2]> = (0..12).map(|i| [i as f64, if i % 2 == 0 { 0.0 } else { 1.0 }]).collect();
    for m in Smoother::ALL {
        let w = OnlyVertices(vs.clone());
        let c = CountingChecker::new(&w);
        let mv = MotionValidator::new(&c, 0.5);
        let p = path(&vs);
        let verts = p.vertices();
        let mut memo = MemoryMatrix::new(verts.len());
        let mut ctx = Ctx {
            verts: &verts,
            memo: &mut memo,
            motion: &mv,
            k: 16,
            reading: TripleReading::default(),
            memoise: true,
            unmemoised: 0,
            shifted_tried: 0,
            shifted_won: 0,
        };
        let idx: Vec<u32> = (0..12).collect();
        let s = match m {
            Smoother::Classical => {
                let mut s = Vec::new();
                ctx.classical(&idx, 0, 11, &mut s);
                ctx.classical(&s.clone(), 0, s.len() - 1, &mut Vec::new());
                s
            }
            Smoother::Triple => {
                let s = ctx.triple(&idx, 0, 11);
                ctx.triple(&s, 0, s.len() - 1);
                s
            }
        };
        assert_eq!(s, idx, "{m:?}: nothing can be removed");
        // Every validated pair cost exactly one CD call; repeats were answered from memory.
        assert_eq!(c.calls(), memo.misses(), "{m:?}");
        assert!(memo.hits() > 0, "{m:?}: the second pass must hit the memory");
        assert!(memo.misses() <= 12 * 11 / 2);
    }
    // Through the public API the second pass costs nothing new.
    let w = OnlyVertices(vs.clone());
    let c = CountingChecker::new(&w);
    let mv = MotionValidator::new(&c, 0.5);
    let out = smooth(Smoother::Triple, &path(&vs), &SmoothingSettings::default(), &mv);
    assert_eq!(out.cd_calls, out.pair_checks);
    assert_eq!(out.passes, 1);
}

#[test]
fn triple_never_keeps_more_vertices_than_classical_on_this_case() {
    // A path whose middle split is unlucky: classical keeps an extra vertex.
    let obstacle = [45.0, 55.0, -100.0, 18.0];
    let vs: Vec<[f64; 2]> = vec![[0.0, 0.0], [20.0, 5.0], [40.0, 20.0], [50.0, 25.0], [60.0, 20.0], [80.0, 5.0], [100.0, 0.0]];
    let w = BoxWorld(Some(obstacle));
    let run = |m| {
        let c = CountingChecker::new(&w);
        let mv = MotionValidator::new(&c, 0.5);
        smooth(m, &path(&vs), &SmoothingSettings::default(), &mv).path.len()
    };
    assert!(run(Smoother::Triple) <= run(Smoother::Classical));
}

#[test]
fn memory_matrix_indexing_is_a_bijection() {
    let n = 9;
    let mut m = MemoryMatrix::new(n);
    let mut seen = std::collections::HashSet::new();
    for i in 0..n as u32 {
        for j in i + 1..n as u32 {
            assert!(seen.insert(m.index(i, j)));
            assert_eq!(m.index(i, j), m.index(j, i));
        }
    }
    assert_eq!(seen.len(), n * (n - 1) / 2);
    assert!(m.get_or_check(2, 5, || true));
    assert!(m.get_or_check(5, 2, || panic!("must not re-check")));
}

#[test]
fn classical_revalidates_pairs_unless_the_memory_matrix_is_asked_for() {
    // An arc over an obstacle: the first pass drops vertices, the second re-examines pairs
    // the first already judged (the end-to-end segment first of all).
    let vs: Vec<[f64; 2]> = (0..=10).map(|i| [10.0 * i as f64, 25.0 - 0.25 * (10.0 * i as f64 - 50.0).powi(2) / 25.0]).collect();
    let run = |memory_matrix: bool| {
        let w = BoxWorld(Some([45.0, 55.0, -100.0, 18.0]));
        let c = CountingChecker::new(&w);
        let mv = MotionValidator::new(&c, 0.5);
        let out = smooth(Smoother::Classical, &path(&vs), &SmoothingSettings { memory_matrix, ..Default::default() }, &mv);
        (out.path.len(), out.pair_checks, out.cd_calls)
    };
    let (plain, memo) = (run(false), run(true));
    assert_eq!(plain.0, memo.0, "the same path either way");
    assert!(plain.1 > memo.1 && plain.2 > memo.2, "without the matrix pairs are checked again: {plain:?} vs {memo:?}");
}

#[test]
fn triple_switches_turn_off_its_memory_matrix_and_cap_its_passes() {
    // The arc of the test above: several passes, and pairs the first pass judged come back.
    let vs: Vec<[f64; 2]> = (0..=10).map(|i| [10.0 * i as f64, 25.0 - 0.25 * (10.0 * i as f64 - 50.0).powi(2) / 25.0]).collect();
    let run = |s: SmoothingSettings| {
        let w = BoxWorld(Some([45.0, 55.0, -100.0, 18.0]));
        let c = CountingChecker::new(&w);
        let mv = MotionValidator::new(&c, 0.5);
        let out = smooth(Smoother::Triple, &path(&vs), &s, &mv);
        (out.path.len(), out.pair_checks, out.cd_calls, out.passes)
    };
    let full = run(SmoothingSettings::default());
    let bare = run(SmoothingSettings { triple_memory_matrix: false, ..Default::default() });
    assert_eq!(full.0, bare.0, "the same path either way");
    assert!(bare.1 > full.1 && bare.2 > full.2, "without the matrix pairs are checked again: {bare:?} vs {full:?}");
    assert!(full.3 >= 2, "the arc needs more than one pass: {full:?}");
    // With the matrix the second pass costs nothing (every pair is remembered), so the cap
    // shows in the calls without it.
    let once = run(SmoothingSettings { triple_max_passes: Some(1), triple_memory_matrix: false, ..Default::default() });
    assert_eq!(once.3, 1);
    assert!(once.0 >= bare.0 && once.2 < bare.2, "one pass keeps at least as many vertices for fewer calls: {once:?} vs {bare:?}");
}

/// Valid at the listed vertices and on the straight segment between two of them.
struct VerticesAndOneSegment(Vec<[f64; 2]>, [f64; 2], [f64; 2]);
impl ValidityChecker for VerticesAndOneSegment {
    fn dim(&self) -> usize {
        2
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        let ([ax, ay], [bx, by]) = (self.1, self.2);
        let cross = (bx - ax) * (q[1] - ay) - (by - ay) * (q[0] - ax);
        let within = (q[0] - ax) * (q[0] - bx) <= 0.0 && (q[1] - ay) * (q[1] - by) <= 0.0;
        self.0.iter().any(|v| v[0] == q[0] && v[1] == q[1]) || (cross.abs() < 1e-9 && within)
    }
}

#[test]
fn the_three_readings_of_when_shifted_splits_run() {
    // Four vertices, no shortcut: at [0, 3] the middle split is 1 and the only shifted split
    // strictly inside is 2.
    let vs: Vec<[f64; 2]> = vec![[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0]];
    let run = |reading: TripleReading, k: usize| {
        let w = OnlyVertices(vs.clone());
        let c = CountingChecker::new(&w);
        let mv = MotionValidator::new(&c, 0.1);
        let out = smooth(Smoother::Triple, &path(&vs), &SmoothingSettings { triple_k: k, triple_reading: reading, ..Default::default() }, &mv);
        assert_eq!(out.path.len(), 4, "nothing can be removed");
        (out.shifted_tried, out.shifted_won)
    };
    // Fewer than k vertices in the sub-path: at k = 4 the 4-vertex path is not below k, and the
    // 3-vertex sub-paths have no shifted split strictly inside, so none ever runs.
    assert_eq!(run(TripleReading::SubPathBelowK, 4), (0, 0));
    assert_eq!(run(TripleReading::SubPathBelowK, 5), (1, 0));
    // Up to k vertices (the prose): the 4-vertex sub-path is tried at k = 4.
    assert_eq!(run(TripleReading::SubPathUpToK, 4), (1, 0));
    assert_eq!(run(TripleReading::SubPathUpToK, 3), (0, 0));
    // |V| < k over the whole path (the pseudo-code taken literally).
    assert_eq!(run(TripleReading::PathBelowK, 4), (0, 0));
    assert_eq!(run(TripleReading::PathBelowK, 5), (1, 0));
    assert!(TripleReading::SubPathUpToK.tries_shifted(3, 10, 12, 100) && !TripleReading::SubPathBelowK.tries_shifted(3, 10, 12, 100));
    assert!(TripleReading::PathBelowK.tries_shifted(3, 10, 90, 2) && !TripleReading::PathBelowK.tries_shifted(3, 0, 1, 3));
}

#[test]
fn a_shifted_split_that_finds_a_shortcut_wins_and_is_counted() {
    // Only 0-3 is a free shortcut: the middle split (2) cannot use it, the shifted split 3 does.
    let vs: Vec<[f64; 2]> = vec![[0.0, 0.0], [1.0, 5.0], [2.0, -5.0], [3.0, 0.0], [4.0, 5.0]];
    let w = VerticesAndOneSegment(vs.clone(), vs[0], vs[3]);
    let c = CountingChecker::new(&w);
    let mv = MotionValidator::new(&c, 0.1);
    let classical = smooth(Smoother::Classical, &path(&vs), &SmoothingSettings::default(), &mv);
    assert_eq!(classical.path.len(), 5, "the middle split alone finds no shortcut");
    assert_eq!((classical.shifted_tried, classical.shifted_won), (0, 0));
    let triple = smooth(Smoother::Triple, &path(&vs), &SmoothingSettings::default(), &mv);
    assert_eq!(triple.path.vertices(), vec![&vs[0][..], &vs[3][..], &vs[4][..]]);
    assert!(triple.shifted_tried >= 2 && triple.shifted_won >= 1, "{} tried, {} won", triple.shifted_tried, triple.shifted_won);
}
