//! The committed maps: regenerated bit for bit from their seed, valid endpoints, the bug
//! trap's effect, and the renderer.

use crate::common;
use std::path::Path;
use std::process::Command;

use rand::SeedableRng;
use rand_pcg::Pcg64;
use reachgrasp::collision::PlanarArmChecker;
use reachgrasp::planner::plan_to;
use reachgrasp::planner::{GoalBiasedRrt, OwnSettings, Planner, Problem, RrtConnect, RrtSettings, Status};
use reachgrasp::runner::map_generation::generate_map;
use reachgrasp::runner::planar::PlanarStudy;
use reachgrasp::runner::{self, RunOptions};
use reachgrasp::world::{MapFile, OccupancyMap};

const STUDY: &str = "experiments/smoothing-study.toml";

fn study() -> PlanarStudy {
    runner::load(Path::new(STUDY), &RunOptions { quiet: true, ..Default::default() }).unwrap()
}

#[test]
fn committed_maps_regenerate_from_seed_2015() {
    let study = study();
    let exp = &study.exp;
    for id in [1, 6, 11] {
        let g = generate_map(2015, id, &exp.file.world.arm, &exp.file.planner).unwrap();
        let committed = MapFile::read(&Path::new("experiments/maps").join(format!("map_{id:02}.toml"))).unwrap();
        assert_eq!(g.spec, committed, "map {id}");
        let img = OccupancyMap::load_png(&Path::new("experiments/maps").join(&committed.image)).unwrap();
        assert_eq!(g.grid, img, "map {id} bitmap");
    }
}

#[test]
fn twelve_maps_four_per_level_with_valid_endpoints() {
    let exp = study();
    assert_eq!(exp.maps.len(), 12);
    for (id, m) in &exp.maps {
        assert_eq!((m.grid.width(), m.grid.height()), (1000, 1000));
        assert_eq!(m.spec.level.number(), (id - 1) / 4 + 1, "map {id}");
        let c = &exp.checkers[id];
        assert!(c.violation(&m.spec.q_init_deg).is_none() && c.violation(&m.spec.q_goal_deg).is_none());
        assert_eq!(m.spec.bug_trap, *id == 6);
    }
    // Density grows with the level on average.
    let mean = |lv: i64| exp.maps.values().filter(|m| m.spec.level.number() == lv).map(|m| m.grid.density()).sum::<f64>() / 4.0;
    assert!(mean(1) < mean(2) && mean(2) < mean(3), "{} {} {}", mean(1), mean(2), mean(3));
}

#[test]
fn map_six_traps_the_goal_biased_rrt_but_not_rrt_connect() {
    let study = study();
    let m = &study.maps[&6];
    let checker: &PlanarArmChecker = &study.checkers[&6];
    let exp = &study.exp;
    let problem = Problem { start: m.spec.q_init_deg.clone(), goal: m.spec.q_goal_deg.clone(), bounds: exp.file.world.arm.bounds() };
    let median_cd = |alg: &dyn Planner| {
        let mut cds: Vec<u64> = (0..9)
            .map(|s| {
                let o = plan_to(alg, &problem, &exp.file.planner, checker, &mut Pcg64::seed_from_u64(1000 + s));
                if alg.name() == "rrt-connect" {
                    assert_eq!(o.status, Status::Solved);
                }
                o.stats.cd_calls
            })
            .collect();
        cds.sort_unstable();
        cds[cds.len() / 2]
    };
    let gbrrt = GoalBiasedRrt(RrtSettings::from_table(&exp.file.planner.own).unwrap());
    let (gb, rc) = (median_cd(&gbrrt), median_cd(&RrtConnect));
    assert!(gb >= 5 * rc, "goal-biased median {gb} CD calls vs RRT-Connect {rc}");
}

#[test]
fn render_writes_one_png_per_map() {
    let dir = common::tempdir();
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .args(["maps", "render", "experiments/maps/map_06.toml", "--experiment", STUDY, "--out", dir.path().to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(dir.path().join("map_06.png")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1000, 1000));
    // Red (goal, dashed) and black (start, solid) strokes are both present.
    let red = img.pixels().filter(|p| p.0[0] > 200 && p.0[1] < 60 && p.0[2] < 60).count();
    let black = img.pixels().filter(|p| p.0.iter().all(|c| *c < 20)).count();
    assert!(red > 500 && black > 500, "red {red}, black {black}");
}

/// The planar checker's lanes give the sequential answers: the first invalid configuration of
/// batches (at every position, and none), and the verdict and CD count of motions, on the
/// densest maps of each level.
#[test]
fn planar_lanes_give_the_sequential_verdicts_and_counts() {
    use rand::Rng;
    use reachgrasp::collision::{CountingChecker, MotionValidator, ValidityChecker};
    let study = study();
    let b = study.exp.file.world.arm.bounds();
    let mut rng = Pcg64::seed_from_u64(31);
    for id in [2, 6, 12] {
        let checker: &PlanarArmChecker = &study.checkers[&id];
        let qs: Vec<Vec<f64>> = (0..3000).map(|_| b.lo.iter().zip(&b.hi).map(|(l, h)| rng.random_range(*l..*h)).collect()).collect();
        let verdicts: Vec<bool> = qs.iter().map(|q| checker.is_valid(q)).collect();
        let (mut at, mut firsts) = (0, [0usize; 10]);
        while at + 9 < qs.len() {
            let n = rng.random_range(1..=9);
            let flat: Vec<f64> = qs[at..at + n].iter().flat_map(|q| q.iter().copied()).collect();
            let want = verdicts[at..at + n].iter().position(|v| !v);
            firsts[want.unwrap_or(9)] += 1;
            assert_eq!(checker.first_invalid(&flat), want, "map {id}: lanes at {at}+{n}");
            at += n;
        }
        assert!(firsts[..3].iter().all(|&c| c > 10) && firsts[9] > 10, "map {id}: {firsts:?}");
        let (c_one, c_lanes) = (CountingChecker::new(checker), CountingChecker::new(checker));
        let (one, lanes) = (MotionValidator::new(&c_one, 1.0), MotionValidator::new(&c_lanes, 1.0));
        let valid: Vec<&Vec<f64>> = qs.iter().zip(&verdicts).filter(|(_, v)| **v).map(|(q, _)| q).collect();
        let mut outcomes = [0usize; 2];
        for (k, w) in valid.windows(2).take(400).enumerate() {
            // Whole segments between valid configurations, and 10° steps towards the next one.
            let b: Vec<f64> = if k % 2 == 0 { w[1].clone() } else { w[0].iter().zip(w[1]).map(|(x, y)| x + (y - x) * 0.05).collect() };
            let v = one.check_motion_one_by_one(w[0], &b);
            outcomes[usize::from(v)] += 1;
            assert_eq!(lanes.check_motion(w[0], &b), v, "map {id}: motion {k}");
            assert_eq!(c_lanes.calls(), c_one.calls(), "map {id}: CD calls after motion {k}");
        }
        assert!(outcomes.iter().all(|&c| c > 20), "map {id}: {outcomes:?}");
    }
}
