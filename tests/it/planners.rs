//! Planner behaviour on small worlds: success on an empty map and through a gap in a wall,
//! verified paths, and bit-for-bit determinism per seed.

use crate::common;
use rand::SeedableRng;
use rand_pcg::Pcg64;
use reachgrasp::collision::{CountingChecker, MotionValidator, PlanarArmChecker, ValidityChecker};
use reachgrasp::planner::{GoalBiasedRrt, Planner, PlannerSettings, Problem, RrtConnect, Status};
use reachgrasp::world::{OccupancyMap, PlanarArm};

fn arm() -> PlanarArm {
    PlanarArm { base: [100.0, 100.0], link_lengths: vec![40.0, 30.0, 20.0], joint_ranges_deg: vec![[-180.0, 180.0], [-170.0, 170.0], [-170.0, 170.0]] }
}

fn settings() -> PlannerSettings {
    PlannerSettings { max_iterations: 20_000, time_limit_s: 60.0, resolution_deg: Some(2.0), ..Default::default() }
}

fn problem() -> Problem {
    Problem { start: vec![180.0, 0.0, 0.0], goal: vec![0.0, 0.0, 0.0], bounds: arm().bounds() }
}

/// Goal-biased RRT and RRT-Connect, with their default settings.
fn all() -> [Box<dyn Planner>; 2] {
    [Box::new(GoalBiasedRrt::default()), Box::new(RrtConnect)]
}

/// Counts the checks `plan` makes through it, independently of the planner's own counter.
struct Counted<'a>(&'a PlanarArmChecker, std::sync::atomic::AtomicU64);

impl ValidityChecker for Counted<'_> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        self.1.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.0.is_valid(q)
    }
}

fn plan(alg: &dyn Planner, problem: &Problem, settings: &PlannerSettings, checker: &dyn ValidityChecker, rng: &mut Pcg64) -> reachgrasp::planner::PlanOutcome {
    reachgrasp::planner::plan_to(alg, problem, settings, checker, rng)
}

fn success_rate(map: &OccupancyMap, alg: &dyn Planner, seeds: u64) -> (u64, Vec<u64>) {
    let checker = PlanarArmChecker::new(arm(), map.clone());
    let mut cds = Vec::new();
    let mut ok = 0;
    for s in 0..seeds {
        let c = Counted(&checker, Default::default());
        let o = plan(alg, &problem(), &settings(), &c, &mut Pcg64::seed_from_u64(s));
        if o.status == Status::Solved {
            ok += 1;
            let p = o.path.unwrap();
            assert_eq!(p.vertex(0), problem().start.as_slice());
            assert_eq!(p.vertex(p.len() - 1), problem().goal.as_slice());
            // Independent re-check at a finer resolution than the planner used.
            let rc = CountingChecker::new(&checker);
            assert!(MotionValidator::new(&rc, 2.0).check_path(&p.vertices()));
            // Every edge is at most ε long (EXTEND steps), except a goal connection ≤ ε.
            for w in p.vertices().windows(2) {
                assert!(reachgrasp::collision::euclidean(w[0], w[1]) <= 10.0 + 1e-9);
            }
        }
        assert_eq!(o.stats.cd_calls, c.1.into_inner(), "all CD calls go through the one counter");
        cds.push(o.stats.cd_calls);
    }
    (ok, cds)
}

#[test]
fn both_planners_succeed_on_an_empty_map() {
    let m = OccupancyMap::empty(200, 200);
    for alg in all() {
        let (ok, _) = success_rate(&m, alg.as_ref(), 10);
        assert_eq!(ok, 10, "{}", alg.name());
    }
}

#[test]
fn both_planners_pass_through_a_gap_in_a_wall() {
    let m = common::wall_with_gap(70, 130);
    // The straight C-space line is blocked: the problem is not trivial.
    let checker = PlanarArmChecker::new(arm(), m.clone());
    let c = CountingChecker::new(&checker);
    assert!(!MotionValidator::new(&c, 1.0).check_motion(&problem().start, &problem().goal));
    assert!(checker.is_valid(&problem().start) && checker.is_valid(&problem().goal));
    for alg in all() {
        let (ok, _) = success_rate(&m, alg.as_ref(), 10);
        assert_eq!(ok, 10, "{}", alg.name());
    }
}

#[test]
fn rrt_connect_needs_fewer_cd_calls_than_goal_biased_through_the_gap() {
    let m = common::wall_with_gap(70, 130);
    let (_, gb) = success_rate(&m, &GoalBiasedRrt::default(), 10);
    let (_, rc) = success_rate(&m, &RrtConnect, 10);
    let (sg, sr): (u64, u64) = (gb.iter().sum(), rc.iter().sum());
    assert!(sr < sg, "RRT-Connect {sr} vs goal-biased {sg} CD calls over 10 seeds");
}

#[test]
fn same_seed_same_path_bit_for_bit() {
    let m = common::wall_with_gap(70, 130);
    let checker = PlanarArmChecker::new(arm(), m);
    for alg in all() {
        let run = || {
            let o = plan(alg.as_ref(), &problem(), &settings(), &checker, &mut Pcg64::seed_from_u64(99));
            (o.path.unwrap(), o.stats.iterations, o.stats.cd_calls)
        };
        let (a, b) = (run(), run());
        assert_eq!(a.1, b.1);
        assert_eq!(a.2, b.2);
        let bits = |p: &reachgrasp::planner::Path| p.as_flat().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.0), bits(&b.0), "{}", alg.name());
    }
}

#[test]
fn invalid_endpoints_and_trivial_problems_are_statuses() {
    let mut m = OccupancyMap::empty(200, 200);
    m.fill_rect(reachgrasp::world::bitmap::Rect { x0: 150, y0: 90, x1: 160, y1: 110 });
    let checker = PlanarArmChecker::new(arm(), m);
    let c = &checker;
    let o = plan(&RrtConnect, &problem(), &settings(), c, &mut Pcg64::seed_from_u64(1));
    assert_eq!(o.status, Status::InvalidGoal);
    assert!(o.path.is_none());
    let same = Problem { goal: problem().start.clone(), ..problem() };
    let o = plan(&GoalBiasedRrt::default(), &same, &settings(), c, &mut Pcg64::seed_from_u64(1));
    assert_eq!(o.status, Status::Solved);
    assert_eq!(o.path.unwrap().len(), 1);
    // A goal in another C-space component (the arm stands in a corridor it cannot leave)
    // ends at the iteration limit, as a result and not an error.
    let mut corridor = OccupancyMap::empty(200, 200);
    corridor.fill_rect(reachgrasp::world::bitmap::Rect { x0: 90, y0: 110, x1: 95, y1: 200 });
    corridor.fill_rect(reachgrasp::world::bitmap::Rect { x0: 105, y0: 110, x1: 110, y1: 200 });
    let checker = PlanarArmChecker::new(arm(), corridor);
    let trapped = Problem { goal: vec![90.0, 0.0, 0.0], ..problem() };
    assert!(checker.is_valid(&trapped.goal) && checker.is_valid(&trapped.start));
    for alg in all() {
        let s = PlannerSettings { max_iterations: 300, ..settings() };
        let o = plan(alg.as_ref(), &trapped, &s, &checker, &mut Pcg64::seed_from_u64(1));
        assert_eq!(o.status, Status::IterationLimit, "{}", alg.name());
        assert_eq!(o.stats.iterations, 300);
        assert!(o.path.is_none());
    }
}

#[test]
fn rrt_star_starts_from_rrt_connects_path_and_only_shortens_it() {
    use reachgrasp::planner::anytime::{AnytimePlanner, AnytimeSettings};
    use reachgrasp::planner::goal_regions::GoalRegionSettings;
    let m = common::wall_with_gap(70, 130);
    let checker = PlanarArmChecker::new(arm(), m);
    let star =
        AnytimePlanner { name: "rrt-star".into(), settings: AnytimeSettings::default(), engine: GoalRegionSettings::default(), budget_s: None, poses: None };
    // An iteration budget: the rows do not depend on the machine's speed.
    let budget = PlannerSettings { max_iterations: 3_000, ..settings() };
    let length = |p: &reachgrasp::planner::Path| reachgrasp::metrics::PathMetrics::of(p).length_deg;
    let mut gains = Vec::new();
    for seed in 0..5 {
        let run = || reachgrasp::planner::plan(&star, problem().request(), &budget, &checker, &mut Pcg64::seed_from_u64(seed));
        let (a, b) = (run(), run());
        assert_eq!(a.outcome.status, Status::Solved, "seed {seed}");
        let p = a.outcome.path.clone().unwrap();
        assert_eq!(p.vertices(), b.outcome.path.unwrap().vertices(), "seed {seed}: same seed, same path");
        assert_eq!((p.vertex(0), p.vertex(p.len() - 1)), (problem().start.as_slice(), problem().goal.as_slice()));
        assert!(MotionValidator::new(&CountingChecker::new(&checker), 2.0).check_path(&p.vertices()));
        assert_eq!(a.outcome.stats.iterations, 3_000, "it spends the whole budget");
        // Its first path is RRT-Connect's with the same stream; each sample improves on the last.
        let first = plan(&RrtConnect, &problem(), &settings(), &checker, &mut Pcg64::seed_from_u64(seed)).path.unwrap();
        let g = &a.progress;
        assert!((g[0].best_length_deg - length(&first)).abs() < 1e-9, "seed {seed}: {} vs {}", g[0].best_length_deg, length(&first));
        assert!(g.windows(2).all(|w| w[1].best_cost < w[0].best_cost && w[1].iterations > w[0].iterations), "seed {seed}: {g:?}");
        assert!(g.iter().all(|s| s.best_grade.is_none() && s.best_cost == s.best_length_deg), "a goal configuration has no grade");
        let last = g.last().unwrap();
        assert!((last.best_length_deg - length(&p)).abs() < 1e-9);
        gains.push(length(&first) / length(&p));
    }
    // In 3,000 iterations RRT* shortens RRT-Connect's raw path to about 3/4 (ratio 1.35 over
    // five seeds), each by at least a sixth.
    let mean = gains.iter().sum::<f64>() / gains.len() as f64;
    assert!(mean > 1.3 && gains.iter().all(|g| *g > 1.2), "length ratios first / final: {gains:?}");
}
