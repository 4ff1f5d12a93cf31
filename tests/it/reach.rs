//! IKBiRRT / GR-RRT: the shared goal-tree engine, and reach-to-grasp studies end to end
//! (rows, grades evaluated on the final pose, determinism at any thread count, bad input).

use crate::common;
use std::path::{Path, PathBuf};
use std::process::Command;

use rand::{Rng, RngCore, SeedableRng};
use rand_pcg::Pcg64;
use reachgrasp::base::JointBounds;
use reachgrasp::collision::ValidityChecker;
use reachgrasp::planner::goal_regions::{GoalRegionPlanner, GoalRegionSettings};
use reachgrasp::planner::GoalSampler;
use reachgrasp::planner::{Goal, Planned, PlannerSettings, Request, Status};
use reachgrasp::runner::reach::ReachStudy;
use reachgrasp::runner::{self, RunOptions};
use reachgrasp::Layout;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A 2D point robot in [0, 100]² with a wall x ∈ [45, 55] for y < 80.
struct Wall;

impl ValidityChecker for Wall {
    fn dim(&self) -> usize {
        2
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        !(q[0] >= 45.0 && q[0] <= 55.0 && q[1] < 80.0)
    }
}

/// Goals on the right of the wall: a random point of x ∈ [70, 90], y ∈ [10, 30] and, as a
/// second "IK solution", a point inside the wall that the engine must reject.
struct RightSide;

impl GoalSampler for RightSide {
    fn sample_goals(&mut self, rng: &mut dyn RngCore, out: &mut Vec<Vec<f64>>) {
        out.push(vec![70.0 + 20.0 * rng.random::<f64>(), 10.0 + 20.0 * rng.random::<f64>()]);
        out.push(vec![50.0, 50.0]);
    }
}

fn bounds() -> JointBounds {
    JointBounds { lo: vec![0.0, 0.0], hi: vec![100.0, 100.0] }
}

/// The goal-region engine from (10, 10) to `sampler`'s goals, through the one `plan` wrapper
/// (the KD-tree of dimension 2).
fn engine(settings: &PlannerSettings, p_sample: f64, sampler: &mut dyn GoalSampler, seed: u64) -> Planned {
    let planner = GoalRegionPlanner { name: "engine".into(), settings: GoalRegionSettings { p_sample }, poses: None };
    let b = bounds();
    let request = Request { start: &[10.0, 10.0], bounds: &b, goal: Goal::Region(sampler) };
    reachgrasp::planner::plan(&planner, request, settings, &Wall, &mut Pcg64::seed_from_u64(seed))
}

#[test]
fn goal_tree_gains_collision_free_roots_and_the_path_ends_at_one() {
    let settings = PlannerSettings { epsilon_deg: 5.0, resolution_deg: Some(1.0), max_iterations: 20_000, ..PlannerSettings::default() };
    let out = engine(&settings, 0.1, &mut RightSide, 3);
    assert_eq!(out.outcome.status, Status::Solved);
    let p = out.outcome.path.unwrap();
    let end = p.vertex(p.len() - 1);
    assert!((70.0..=90.0).contains(&end[0]) && (10.0..=30.0).contains(&end[1]), "ends at a sampled goal root: {end:?}");
    assert_eq!(p.vertex(0), &[10.0, 10.0]);
    // Every draw returns two solutions; only the one outside the wall becomes a root.
    assert_eq!(out.goals.ik_solutions, 2 * out.goals.samples);
    assert_eq!(out.goals.roots, out.goals.samples);
    assert!(out.goals.samples >= 1);
    // The path goes over the wall (y ≥ 80 somewhere) and every vertex is valid.
    assert!(p.vertices().iter().any(|v| v[1] >= 80.0));
    assert!(p.vertices().iter().all(|v| Wall.is_valid(v)));
    // Same seed, same path.
    let again = engine(&settings, 0.1, &mut RightSide, 3);
    assert_eq!(again.outcome.path.unwrap(), p);
    assert_eq!(again.outcome.stats.cd_calls, out.outcome.stats.cd_calls);
}

/// A sampler whose poses are never reachable.
struct Nowhere;

impl GoalSampler for Nowhere {
    fn sample_goals(&mut self, _: &mut dyn RngCore, _: &mut Vec<Vec<f64>>) {}
}

#[test]
fn no_reachable_goal_is_an_iteration_limit_result() {
    let settings = PlannerSettings { max_iterations: 500, ..PlannerSettings::default() };
    let out = engine(&settings, 0.1, &mut Nowhere, 1);
    assert_eq!(out.outcome.status, Status::IterationLimit);
    assert!(out.outcome.path.is_none());
    assert_eq!((out.goals.samples, out.goals.roots), (500, 0));
    assert_eq!(out.outcome.stats.nodes_goal_tree, 0);
}

fn mini_study(dir: &Path, algorithms: &str, targets: &str, reps: u32) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let text = format!(
        r#"
[study]
name = "mini"
master_seed = 7

[world]
kind = "reach-to-grasp"
scenes_dir = "{scenes}"

[planner]
epsilon_deg = 10.0
resolution_deg = 5.0
max_iterations = 20000

[smoothing]
methods = ["triple", "classical"]
pairing = "paired"

[[blocks]]
name = "main"
repetitions = {reps}
factors = {{ algorithm = [{algorithms}], scene = ["orchard"], target = [{targets}] }}
"#,
        scenes = root().join("experiments/scenes").display()
    );
    let p = dir.join("mini.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
#[ignore = "full suite (make test-full, CI): learns the apple's grasp model, about 100 s of CPU"]
fn apple_rows_grade_the_final_pose_and_do_not_depend_on_threads() {
    let dir = common::tempdir();
    std::env::set_current_dir(root()).unwrap();
    let p = mini_study(dir.path(), r#""gr-rrt", "ikbirrt-bounded", "ikbirrt-bounding""#, r#""location-1", "location-4""#, 3);
    let exp: ReachStudy = runner::load(&p, &RunOptions { quiet: true, ..Default::default() }).unwrap();
    assert_eq!(exp.trials.len(), 3 * 2 * 3);
    let one = runner::sweep(&exp, &RunOptions { threads: Some(1), repetitions: None, quiet: true, ..Default::default() }).unwrap();
    let two = runner::sweep(&exp, &RunOptions { threads: Some(2), repetitions: None, quiet: true, ..Default::default() }).unwrap();
    assert_eq!(one.rows.len(), 2 * exp.trials.len(), "a row per trial and smoother");
    let strip = |r: &reachgrasp::runner::reach::ReachRow| {
        let mut r = r.clone();
        r.core.planning_time_s = 0.0;
        r.core.smoothing_time_s = None;
        r.core.total_time_s = None;
        r
    };
    assert!(one.rows.iter().zip(&two.rows).all(|(a, b)| strip(a) == strip(b)), "same rows at 1 and 2 threads");
    assert_eq!(one.paths, two.paths);
    let apple = reachgrasp::grasp::object::GraspObject::load(&Layout::new(root()), "apple").unwrap();
    let orchard = reachgrasp::world::scene::SceneFile::read(&root().join("experiments/scenes/orchard.toml")).unwrap();
    for r in &one.rows {
        assert!(r.success, "{}: path success", r.trial_key);
        assert!(r.kind.goal_roots >= 1 && r.kind.goal_roots <= r.kind.ik_solutions && r.kind.ik_solutions <= 8 * r.kind.goal_samples);
        // The grade is the evaluator's on the last vertex's TCP in the object frame.
        let last: Vec<f64> = one.paths.iter().rfind(|v| v.trial == r.trial && v.path == "raw").unwrap().q_deg.iter().map(|v| v.to_radians()).collect();
        let target = orchard.targets.iter().find(|t| t.name == r.kind.target).unwrap();
        let tcp = target.object_pose().inverse() * exp.res.arm_for(&exp.trials[r.trial as usize].levels).tcp(&last);
        let q = reachgrasp::grasp::quality::evaluate(&apple, &tcp);
        assert!((q.grade - r.kind.grade).abs() < 1e-12, "{}: grade {} vs {}", r.trial_key, q.grade, r.kind.grade);
        assert_eq!(r.kind.grasp_success, q.grade >= 0.7);
        assert!((tcp.translation.x - r.kind.tcp_x.unwrap()).abs() < 1e-9);
        // IKBiRRT|Bounded goals lie in the Bounded box (edge 2r/√3).
        if r.algorithm == "ikbirrt-bounded" {
            let h = 4.0 / 3f64.sqrt() + 1e-6;
            assert!([r.kind.tcp_x, r.kind.tcp_y, r.kind.tcp_z].iter().all(|c| c.unwrap().abs() <= h), "{:?}", (r.kind.tcp_x, r.kind.tcp_y, r.kind.tcp_z));
        }
        // Both smoothers keep the endpoints: smoothed paths end where the raw one does.
        let ends: Vec<&Vec<f64>> =
            ["raw", "triple", "classical"].iter().map(|k| &one.paths.iter().rfind(|v| v.trial == r.trial && v.path == *k).unwrap().q_deg).collect();
        assert!(ends.windows(2).all(|w| w[0] == w[1]));
    }
}

#[test]
fn bad_reach_files_name_file_and_field() {
    let dir = common::tempdir();
    let bin = env!("CARGO_BIN_EXE_reachgrasp");
    // Every level is checked before a grasp model is learned: the first two fail at once
    // (the apple's model is not needed); a WGR name is checked against the model, the mug's.
    for (algs, targets, field) in [
        (r#""gr-rrt", "rrt-star""#, r#""location-1""#, "blocks[0].factors.algorithm"),
        (r#""gr-rrt""#, r#""location-9""#, "blocks[0].factors.target"),
        (r#""ikbirrt-cone""#, r#""mug""#, "factors.algorithm"),
    ] {
        let p = mini_study(dir.path(), algs, targets, 1);
        if targets.contains("mug") {
            let text = std::fs::read_to_string(&p).unwrap().replace(r#"scene = ["orchard"]"#, r#"scene = ["home-3"]"#);
            std::fs::write(&p, text).unwrap();
        }
        let out = dir.path().join("out");
        let o = Command::new(bin).current_dir(root()).args(["run", p.to_str().unwrap(), "--quiet", "--out", out.to_str().unwrap()]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains("mini.toml") && err.contains(field), "{err}");
        assert!(!out.exists());
    }
}

#[test]
#[ignore = "full suite (make test-full, CI): learns the apple's grasp model, about 100 s of CPU"]
fn apple_grasp_success_distribution_guard() {
    // A regression guard on the study's headline metric: with the committed grasp models and
    // seeds, GR-RRT's final grasps succeed far more often than IKBiRRT|Bounding's at an easy
    // and a difficult location, and every plan finds a path (thesis Table 17: 89 % vs 1.5 %).
    let dir = common::tempdir();
    std::env::set_current_dir(root()).unwrap();
    let p = mini_study(dir.path(), r#""gr-rrt", "ikbirrt-bounding""#, r#""location-1", "location-6""#, 15);
    let exp: ReachStudy = runner::load(&p, &RunOptions { quiet: true, ..Default::default() }).unwrap();
    let s = runner::sweep(&exp, &RunOptions { threads: None, repetitions: None, quiet: true, ..Default::default() }).unwrap();
    let rate = |alg: &str| {
        let rows: Vec<_> = s.rows.iter().filter(|r| r.algorithm == alg && r.smoother == "triple").collect();
        assert_eq!(rows.len(), 30);
        assert!(rows.iter().all(|r| r.success), "{alg}: path success 100 %");
        rows.iter().filter(|r| r.kind.grasp_success).count() as f64 / rows.len() as f64
    };
    let (gr, ik) = (rate("gr-rrt"), rate("ikbirrt-bounding"));
    assert!(gr >= 0.6 && ik <= 0.35 && gr - ik >= 0.4, "GR-RRT {gr}, IKBiRRT|Bounding {ik}");
}

#[test]
#[ignore = "full suite (make test-full, CI): learns the apple's grasp model, about 100 s of CPU"]
fn final_approach_plans_to_the_backed_off_pose_and_grades_the_grasp() {
    // Thesis ch. 5: the goal is the grasp backed off by twice the finger length along the
    // approach axis; the row's grasp (and grade) is the pose the straight final motion reaches.
    let dir = common::tempdir();
    std::env::set_current_dir(root()).unwrap();
    let p = mini_study(dir.path(), r#""gr-rrt""#, r#""location-1""#, 4);
    let text = std::fs::read_to_string(&p).unwrap().replace("[[blocks]]", "[grasp]\nfinal_approach = true\n\n[[blocks]]");
    std::fs::write(&p, text).unwrap();
    let exp: ReachStudy = runner::load(&p, &RunOptions { quiet: true, ..Default::default() }).unwrap();
    let s = runner::sweep(&exp, &RunOptions { threads: Some(1), repetitions: None, quiet: true, ..Default::default() }).unwrap();
    let apple = reachgrasp::grasp::object::GraspObject::load(&Layout::new(root()), "apple").unwrap();
    let back = 2.0 * apple.gripper.finger_length;
    let orchard = reachgrasp::world::scene::SceneFile::read(&root().join("experiments/scenes/orchard.toml")).unwrap();
    let target = orchard.targets.iter().find(|t| t.name == "location-1").unwrap();
    for r in s.rows.iter().filter(|r| r.success) {
        let last: Vec<f64> = s.paths.iter().rfind(|v| v.trial == r.trial && v.path == "raw").unwrap().q_deg.iter().map(|v| v.to_radians()).collect();
        let tcp = exp.res.arm_for(&exp.trials[r.trial as usize].levels).tcp(&last);
        let grasp = target.object_pose().inverse() * tcp * nalgebra::Translation3::new(0.0, 0.0, back);
        let recorded = nalgebra::Vector3::new(r.kind.tcp_x.unwrap(), r.kind.tcp_y.unwrap(), r.kind.tcp_z.unwrap());
        assert!((grasp.translation.vector - recorded).norm() < 1e-9);
        // The planned end pose itself stands 2 finger lengths off the grasp.
        let planned = target.object_pose().inverse() * tcp;
        assert!(((planned.translation.vector - recorded).norm() - back).abs() < 1e-9);
        assert!((reachgrasp::grasp::quality::evaluate(&apple, &grasp).grade - r.kind.grade).abs() < 1e-12);
    }
    assert!(s.rows.iter().any(|r| r.success));
}

#[test]
#[ignore = "full suite (make test-full, CI): learns the apple's grasp model, about 100 s of CPU"]
fn gr_rrt_all_weighs_goals_against_the_map_and_grasps_better() {
    // Beyond the thesis: GR-RRT-all's goals, kept by their probability of success
    // estimated from the map's successes and failures, grasp the apple more often than
    // GR-RRT's on the same locations; the map index is built once per object and the rows do
    // not depend on the thread count.
    let dir = common::tempdir();
    std::env::set_current_dir(root()).unwrap();
    let p = mini_study(dir.path(), r#""gr-rrt", "gr-rrt-all""#, r#""location-1", "location-6""#, 20);
    let exp: ReachStudy = runner::load(&p, &RunOptions { quiet: true, ..Default::default() }).unwrap();
    let index = exp.res.models["apple"].model.index.as_ref().expect("GR-RRT-all's object has its map index");
    // The apple's one region holds every map pose: 7,308 successes and 25,942 failures.
    assert_eq!(index.counts(), vec![(7308, 25942)]);
    let one = runner::sweep(&exp, &RunOptions { threads: Some(1), repetitions: None, quiet: true, ..Default::default() }).unwrap();
    let two = runner::sweep(&exp, &RunOptions { threads: Some(2), repetitions: None, quiet: true, ..Default::default() }).unwrap();
    let key = |r: &reachgrasp::runner::reach::ReachRow| (r.trial_key.clone(), r.cd_calls_planning, r.kind.goal_samples, r.kind.grade.to_bits());
    assert_eq!(one.rows.iter().map(key).collect::<Vec<_>>(), two.rows.iter().map(key).collect::<Vec<_>>());
    let rate = |alg: &str| {
        let rows: Vec<_> = one.rows.iter().filter(|r| r.algorithm == alg && r.smoother == "triple").collect();
        assert_eq!(rows.len(), 40);
        assert!(rows.iter().all(|r| r.success), "{alg}: path success 100 %");
        rows.iter().filter(|r| r.kind.grasp_success).count()
    };
    let (gr, all) = (rate("gr-rrt"), rate("gr-rrt-all"));
    assert!(all > gr && all >= 36, "GR-RRT {gr} of 40, GR-RRT-all {all} of 40");
}

#[test]
#[ignore = "full suite (make test-full, CI): learns the apple's grasp model, about 100 s of CPU"]
fn the_report_judges_gr_rrt_all_region_draws_against_the_goals_set_for_it() {
    // The report's "Beyond the thesis" goals, on the committed apple model and its map: 4,000
    // seeded draws of each sampler, GR-RRT-all's successful share and its kept TCP spread.
    std::env::set_current_dir(root()).unwrap();
    let md = reachgrasp::report::draws::beyond_draws_table(&Layout::new(root()), &["apple"]).unwrap();
    assert!(md.contains("| apple | 88.1 % | 94.9 % | not met | 93 % | met |"), "{md}");
}

/// A tree of its own for the Panda (beyond the thesis: a redundant 7-DOF arm): the robot file
/// and the Franka Hand, a can the hand's 80 mm stroke closes on, a table in front of the arm,
/// and a reach-to-grasp study of it.
fn panda_tree(dir: &Path, reps: u32) -> PathBuf {
    let e = dir.join("experiments");
    for sub in ["robots", "grippers", "objects", "scenes"] {
        std::fs::create_dir_all(e.join(sub)).unwrap();
    }
    std::fs::copy(root().join("experiments/robots/panda.toml"), e.join("robots/panda.toml")).unwrap();
    std::fs::copy(root().join("experiments/grippers/franka-hand.toml"), e.join("grippers/franka-hand.toml")).unwrap();
    let can = r#"name = "can"
unit = "mm"
gripper = "franka-hand"
friction = 0.5
on_surface = true
parts = [{ kind = "cylinder", center = [0.0, 0.0, 40.0], radius = 28.0, half_height = 40.0 }]
map = "contacts"
map_spacing = 10.0
map_rolls = 12
map_depths = [-5.0, 0.0, 5.0]
"#;
    std::fs::write(e.join("objects/can.toml"), can).unwrap();
    // The Panda's ready pose (0, −45°, 0, −135°, 0, 90°, 45°) above a table whose top is 200 mm
    // up, 400–800 mm in front of the base; the can stands 520 mm out, 120 mm to the side.
    let scene = r#"name = "panda-bench"
unit = "mm"
workspace_min = [-900.0, -900.0, 0.0]
workspace_max = [1000.0, 900.0, 1300.0]
resolution = 15.0
d_min = 10.0
robot = "panda"
robot_base = [0.0, 0.0, 0.0]
q_init_deg = [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0]

[[obstacles]]
kind = "box"
center = [600.0, 0.0, 100.0]
size = [400.0, 800.0, 200.0]
yaw_deg = 0.0

[[targets]]
name = "can"
level = "object"
object = "can"
position = [520.0, 120.0, 200.0]
yaw_deg = 0.0

[collision]
backend = "grid"
grid_cell = 20.0
"#;
    std::fs::write(e.join("scenes/panda-bench.toml"), scene).unwrap();
    let study = format!(
        r#"[study]
name = "panda-mini"
master_seed = 29
[world]
kind = "reach-to-grasp"
scenes_dir = "scenes"
[planner]
epsilon_deg = 10.0
resolution_deg = 5.0
max_iterations = 20000
[smoothing]
methods = ["triple"]
[[blocks]]
name = "main"
repetitions = {reps}
factors = {{ algorithm = ["gr-rrt", "ikbirrt"], scene = ["panda-bench"], target = ["can"] }}
"#
    );
    let p = e.join("panda-mini.toml");
    std::fs::write(&p, study).unwrap();
    p
}

#[test]
fn gr_rrt_and_ikbirrt_plan_for_the_redundant_panda_drawing_q7() {
    // GR-RRT and IKBiRRT on a 7-joint arm: each goal pose's q7 is drawn from the trial's own
    // stream, so the goal configurations are a finite set per draw; paths have 7 joints,
    // reach the drawn grasps and do not depend on the thread count.
    let dir = common::tempdir();
    let p = panda_tree(dir.path(), 6);
    let exp: ReachStudy = runner::load(&p, &RunOptions { quiet: true, ..Default::default() }).unwrap();
    assert_eq!(runner::Study::dof(&exp), 7);
    let one = runner::sweep(&exp, &RunOptions { threads: Some(1), repetitions: None, quiet: true, ..Default::default() }).unwrap();
    let two = runner::sweep(&exp, &RunOptions { threads: Some(2), repetitions: None, quiet: true, ..Default::default() }).unwrap();
    let key = |r: &reachgrasp::runner::reach::ReachRow| (r.trial_key.clone(), r.cd_calls_planning, r.kind.goal_samples, r.kind.grade.to_bits());
    assert_eq!(one.rows.iter().map(key).collect::<Vec<_>>(), two.rows.iter().map(key).collect::<Vec<_>>());
    assert_eq!(one.rows.len(), 12);
    for r in &one.rows {
        assert!(r.success, "{}: a path", r.trial_key);
        assert!(r.kind.ik_solutions > 0 && r.kind.goal_roots > 0, "{}", r.trial_key);
    }
    assert!(one.paths.iter().all(|v| v.q_deg.len() == 7));
    // The paths end at different q7: it is drawn, not fixed.
    let mut last_q7: Vec<f64> = one.rows.iter().filter_map(|r| one.paths.iter().rfind(|v| v.trial == r.trial && v.path == "raw").map(|v| v.q_deg[6])).collect();
    last_q7.sort_by(f64::total_cmp);
    last_q7.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    assert!(last_q7.len() >= 6, "distinct final q7: {last_q7:?}");
    // GR-RRT's learned grasps succeed at least as often as IKBiRRT's shape-based ones.
    let grasps = |alg: &str| one.rows.iter().filter(|r| r.algorithm == alg && r.kind.grasp_success).count();
    assert!(grasps("gr-rrt") >= grasps("ikbirrt") && grasps("gr-rrt") >= 4, "GR-RRT {} of 6, IKBiRRT {} of 6", grasps("gr-rrt"), grasps("ikbirrt"));
}

#[test]
fn grasp_aware_anytime_planner_records_its_progress_and_ends_at_its_best_cost() {
    // gr-rrt-star with an iteration budget (rows bit for bit at any thread count): GR-RRT's
    // first path, then RRT* on length + λ·(1 − grade). The row's raw path and grade are the
    // last progress sample's.
    let dir = common::tempdir();
    std::env::set_current_dir(root()).unwrap();
    // On the home scene with the mug and the pan (the apple's model takes the full suite's
    // minutes to learn).
    let p = mini_study(dir.path(), r#""gr-rrt", "gr-rrt-star""#, r#""mug", "pan""#, 2);
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace(r#"scene = ["orchard"]"#, r#"scene = ["home-3"]"#)
        .replace("max_iterations = 20000", "max_iterations = 1500\np_sample = 0.1\nanytime_lambda_deg = 100.0");
    std::fs::write(&p, text).unwrap();
    let exp: ReachStudy = runner::load(&p, &RunOptions { quiet: true, ..Default::default() }).unwrap();
    let one = runner::sweep(&exp, &RunOptions { threads: Some(1), repetitions: None, quiet: true, ..Default::default() }).unwrap();
    let two = runner::sweep(&exp, &RunOptions { threads: Some(2), repetitions: None, quiet: true, ..Default::default() }).unwrap();
    let untimed = |v: &[reachgrasp::store::ProgressRow]| v.iter().map(|r| reachgrasp::store::ProgressRow { time_s: 0.0, ..r.clone() }).collect::<Vec<_>>();
    assert_eq!(untimed(&one.progress), untimed(&two.progress), "the samples, their times aside, do not depend on the thread count");
    let star: Vec<_> = one.rows.iter().filter(|r| r.algorithm == "gr-rrt-star" && r.smoother == "triple").collect();
    assert_eq!(star.len(), 4);
    for r in &star {
        let samples: Vec<_> = one.progress.iter().filter(|g| g.trial == r.trial).collect();
        assert!(!samples.is_empty() && samples.iter().enumerate().all(|(i, g)| g.sample == i as u64), "{}", r.trial_key);
        assert!(samples.windows(2).all(|w| w[1].best_cost < w[0].best_cost), "{}: the best cost only falls", r.trial_key);
        let last = samples.last().unwrap();
        assert_eq!(r.iterations, 1500, "{}: the whole budget", r.trial_key);
        assert!((last.best_length_deg - r.core.raw.length_deg.unwrap()).abs() < 1e-6, "{}", r.trial_key);
        assert!((last.best_grade.unwrap() - r.kind.grade).abs() < 1e-6, "{}: {:?} vs {}", r.trial_key, last.best_grade, r.kind.grade);
        assert!((last.best_cost - (last.best_length_deg + 100.0 * (1.0 - last.best_grade.unwrap()))).abs() < 1e-9);
    }
    // GR-RRT records no progress.
    let gr_trials: Vec<u64> = one.rows.iter().filter(|r| r.algorithm == "gr-rrt").map(|r| r.trial).collect();
    assert!(one.progress.iter().all(|g| !gr_trials.contains(&g.trial)));
}
