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
