//! Criterion benches of the hot paths, one group per stage: the planar checker (map 6), the
//! point-cloud checker (orchard), motion checks one configuration at a time and in lanes
//! (orchard, home-4), nearest-neighbour search (KD-tree against the linear
//! scan), RRT-Connect on map 6, and triple smoothing of one seeded raw path.
//!
//! `make bench` runs them; results land in `target/criterion/`. Absolute numbers
//! depend on the machine: compare runs on one machine (criterion reports the change).

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use reachgrasp::collision::cloud::CloudChecker;
use reachgrasp::collision::{CountingChecker, MotionValidator, PlanarArmChecker, ValidityChecker};
use reachgrasp::planner::{plan_to, GoalBiasedRrt, KiddoNn, LinearNn, NearestNeighbors, OwnSettings, Problem, RrtConnect, RrtSettings, Status};
use reachgrasp::runner::planar::PlanarStudy;
use reachgrasp::runner::scene::PlanningScene;
use reachgrasp::runner::{self, RunOptions};
use reachgrasp::smoothing::{smooth, Smoother};
use reachgrasp::Layout;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn smoothing_study() -> PlanarStudy {
    runner::load(&root().join("experiments/smoothing-study.toml"), &RunOptions { quiet: true, ..Default::default() }).expect("the smoothing study loads")
}

fn map6_problem(study: &PlanarStudy) -> Problem {
    let m = &study.maps[&6].spec;
    Problem { start: m.q_init_deg.clone(), goal: m.q_goal_deg.clone(), bounds: study.exp.file.world.arm.bounds() }
}

/// Uniform configurations (degrees) inside `lims` (radians), seeded.
fn configs(lims: &[(f64, f64)], n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..n).map(|_| lims.iter().map(|(lo, hi)| rng.random_range(*lo..*hi).to_degrees()).collect()).collect()
}

fn checkers(c: &mut Criterion) {
    let study = smoothing_study();
    let planar: &PlanarArmChecker = &study.checkers[&6];
    let b = study.exp.file.world.arm.bounds();
    let lims: Vec<(f64, f64)> = b.lo.iter().zip(&b.hi).map(|(l, h)| (l.to_radians(), h.to_radians())).collect();
    let qs = configs(&lims, 1000, 1);
    let mut g = c.benchmark_group("cd");
    g.bench_function("planar map 6 (1000 configs)", |bch| bch.iter(|| qs.iter().filter(|q| planar.is_valid(black_box(q))).count()));
    g.bench_function("planar map 6, traversal only (1000 configs)", |bch| {
        bch.iter(|| qs.iter().filter(|q| planar.is_valid_by_traversal(black_box(q))).count())
    });
    for scene in ["orchard", "home-1"] {
        let ps = PlanningScene::load(&Layout::new(root()), &root().join(format!("experiments/scenes/{scene}.toml"))).expect("scene loads");
        let grid = ps.checker(None).expect("checker");
        let kd = CloudChecker::new(grid.arm.clone(), &ps.clouds.obstacles);
        let qs = configs(&kd.arm.chain.limits(), 1000, 2);
        g.bench_function(format!("kd-tree cloud {scene} (1000 configs)"), |bch| bch.iter(|| qs.iter().filter(|q| kd.is_valid(black_box(q))).count()));
        g.bench_function(format!("grid cloud {scene} (1000 configs)"), |bch| bch.iter(|| qs.iter().filter(|q| grid.is_valid(black_box(q))).count()));
    }
    g.finish();
}

/// Motions from configurations within 0.01° of contact (the valid ends of bisected pairs):
/// per configuration a 10° EXTEND step and a 30–120° shortcut in seeded random directions.
/// A motion's two ends, degrees.
type Motion = (Vec<f64>, Vec<f64>);

fn motions(kd: &CloudChecker, lims: &[(f64, f64)], seed: u64) -> (Vec<Motion>, Vec<Motion>) {
    let near = reachgrasp::ops::bench::near_contact(kd, &configs(lims, 4000, seed), 300);
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut towards = |a: &Vec<f64>, len: f64| {
        let dir: Vec<f64> = a.iter().map(|_| rng.random_range(-1.0..1.0)).collect();
        let n = dir.iter().map(|d| d * d).sum::<f64>().sqrt();
        a.iter().zip(&dir).map(|(x, d)| x + d / n * len).collect::<Vec<f64>>()
    };
    let valid: Vec<&Vec<f64>> = near.iter().step_by(2).collect();
    let steps = valid.iter().map(|a| ((*a).clone(), towards(a, 10.0))).collect();
    let shortcuts = valid.iter().enumerate().map(|(k, a)| ((*a).clone(), towards(a, 30.0 + (k % 10) as f64 * 10.0))).collect();
    (steps, shortcuts)
}

/// Motion checks at the studies' 5° resolution, the same motions one configuration at a time
/// (the validator before lanes) and in lanes: the ε steps of EXTEND (end, then interior) and
/// smoothing shortcuts, on the orchard and on the calibrated home-4.
fn motion_checks(c: &mut Criterion) {
    let mut g = c.benchmark_group("motion");
    for scene in ["orchard", "home-4"] {
        let ps = PlanningScene::load(&Layout::new(root()), &root().join(format!("experiments/scenes/{scene}.toml"))).expect("scene loads");
        let grid = ps.checker(None).expect("checker");
        let kd = CloudChecker::new(grid.arm.clone(), &ps.clouds.obstacles);
        let (steps, shortcuts) = motions(&kd, &kd.arm.chain.limits(), 3);
        let run = |ms: &[Motion], step: bool, lanes: bool| {
            let counting = CountingChecker::new(&grid);
            let mv = MotionValidator::new(&counting, 5.0);
            let ok = ms
                .iter()
                .filter(|(a, b)| match (step, lanes) {
                    (true, true) => mv.check_step(a, b),
                    (true, false) => counting.check(b) && mv.check_motion_one_by_one(a, b),
                    (false, true) => mv.check_motion(a, b),
                    (false, false) => mv.check_motion_one_by_one(a, b),
                })
                .count();
            (ok, counting.calls())
        };
        assert_eq!(run(&steps, true, true), run(&steps, true, false), "{scene}: the same verdicts and CD calls");
        assert_eq!(run(&shortcuts, false, true), run(&shortcuts, false, false), "{scene}: the same verdicts and CD calls");
        for (what, ms, step) in [("300 steps", &steps, true), ("300 shortcuts", &shortcuts, false)] {
            g.bench_function(format!("{scene} {what}, one by one"), |bch| bch.iter(|| run(black_box(ms), step, false)));
            g.bench_function(format!("{scene} {what}, lanes"), |bch| bch.iter(|| run(black_box(ms), step, true)));
        }
    }
    // The planar arm on map 6: segments between consecutive valid random configurations, at
    // the smoothing study's resolution.
    let study = smoothing_study();
    let planar: &PlanarArmChecker = &study.checkers[&6];
    let b = study.exp.file.world.arm.bounds();
    let lims: Vec<(f64, f64)> = b.lo.iter().zip(&b.hi).map(|(l, h)| (l.to_radians(), h.to_radians())).collect();
    let valid: Vec<Vec<f64>> = configs(&lims, 3000, 4).into_iter().filter(|q| planar.is_valid(q)).take(301).collect();
    let res = study.exp.file.planner.resolution();
    let run = |lanes: bool| {
        let counting = CountingChecker::new(planar);
        let mv = MotionValidator::new(&counting, res);
        let ok = valid.windows(2).filter(|w| if lanes { mv.check_motion(&w[0], &w[1]) } else { mv.check_motion_one_by_one(&w[0], &w[1]) }).count();
        (ok, counting.calls())
    };
    assert_eq!(run(true), run(false), "map 6: the same verdicts and CD calls");
    g.bench_function("planar map 6, 300 segments, one by one", |bch| bch.iter(|| run(black_box(false))));
    g.bench_function("planar map 6, 300 segments, lanes", |bch| bch.iter(|| run(black_box(true))));
    g.finish();
}

fn nearest<N: NearestNeighbors>(pts: &[Vec<f64>], queries: &[Vec<f64>]) -> u64 {
    let mut nn = N::with_dim(pts[0].len());
    for (i, p) in pts.iter().enumerate() {
        nn.add(p, i as u32);
    }
    queries.iter().map(|q| nn.nearest(q).unwrap_or(0) as u64).sum()
}

fn nearest_neighbours(c: &mut Criterion) {
    let mut g = c.benchmark_group("nearest neighbour (build + 1000 queries, 6 joints)");
    let lims = vec![(-3.0, 3.0); 6];
    let queries = configs(&lims, 1000, 3);
    for n in [500usize, 5000] {
        let pts = configs(&lims, n, 4);
        g.bench_with_input(BenchmarkId::new("kiddo", n), &pts, |bch, pts| bch.iter(|| nearest::<KiddoNn<6>>(pts, &queries)));
        g.bench_with_input(BenchmarkId::new("linear", n), &pts, |bch, pts| bch.iter(|| nearest::<LinearNn>(pts, &queries)));
    }
    g.finish();
}

fn planning_and_smoothing(c: &mut Criterion) {
    let study = smoothing_study();
    let checker: &PlanarArmChecker = &study.checkers[&6];
    let problem = map6_problem(&study);
    let settings = &study.exp.file.planner;
    let mut g = c.benchmark_group("planar");
    g.bench_function("rrt-connect plan, map 6 (seed 1)", |bch| {
        bch.iter(|| plan_to(&RrtConnect, black_box(&problem), settings, checker, &mut Pcg64::seed_from_u64(1)).stats.cd_calls)
    });
    // Map 7 (goal-biased RRT on map 6, the bug trap, takes thousands of iterations).
    let m7 = &study.maps[&7].spec;
    let p7 = Problem { start: m7.q_init_deg.clone(), goal: m7.q_goal_deg.clone(), bounds: study.exp.file.world.arm.bounds() };
    let c7: &PlanarArmChecker = &study.checkers[&7];
    let gbrrt = GoalBiasedRrt(RrtSettings::from_table(&settings.own).expect("the study's goal bias"));
    g.bench_function("goal-biased rrt plan, map 7 (seed 1)", |bch| {
        bch.iter(|| plan_to(&gbrrt, black_box(&p7), settings, c7, &mut Pcg64::seed_from_u64(1)).stats.cd_calls)
    });
    let raw = plan_to(&RrtConnect, &problem, settings, checker, &mut Pcg64::seed_from_u64(1));
    assert_eq!(raw.status, Status::Solved, "RRT-Connect solves map 6 from seed 1");
    let path = raw.path.expect("a solved plan has a path");
    for (name, smoother) in [("triple smoothing of the map-6 path", Smoother::Triple), ("classical smoothing of the map-6 path", Smoother::Classical)] {
        g.bench_function(name, |bch| {
            bch.iter(|| {
                let counting = CountingChecker::new(checker);
                let mv = MotionValidator::new(&counting, settings.resolution());
                smooth(smoother, black_box(&path), &study.exp.file.smoothing.settings, &mv).cd_calls
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = checkers, motion_checks, nearest_neighbours, planning_and_smoothing
}
criterion_main!(benches);
