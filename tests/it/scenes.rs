//! 3D scenes: point clouds, the KD-tree checker against the naive scan, the orchard's six
//! apple locations and the home compositions.

use crate::common;
use std::path::Path;
use std::process::Command;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use reachgrasp::collision::cloud::{CloudChecker, NaiveCloudChecker};
use reachgrasp::collision::{CountingChecker, MotionValidator, ValidityChecker};
use reachgrasp::robot::ik::IkSolver;
use reachgrasp::runner::scene::PlanningScene;
use reachgrasp::world::scene::SceneFile;
use reachgrasp::Layout;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn loaded(p: &Path) -> PlanningScene {
    PlanningScene::load(&Layout::new(root()), p).unwrap()
}

fn scene(name: &str) -> (SceneFile, std::path::PathBuf) {
    let p = root().join("experiments/scenes").join(format!("{name}.toml"));
    (SceneFile::read(&p).unwrap(), p)
}

#[test]
fn kdtree_checker_agrees_with_the_naive_scan() {
    for (name, stride) in [("orchard", 15), ("home-3", 4)] {
        let (s, p) = scene(name);
        let _ = &s;
        let ps = loaded(&p);
        let (full, clouds) = (ps.checker(None).unwrap(), &ps.clouds);
        // A thinned cloud keeps the O(n_p) scan fast enough for thousands of configurations.
        let pts: Vec<[f64; 3]> = clouds.obstacles.iter().step_by(stride).copied().collect();
        let kd = CloudChecker::new(full.arm.clone(), &pts);
        let naive = NaiveCloudChecker::new(full.arm.clone(), &pts);
        let lims = kd.arm.chain.limits();
        let mut rng = Pcg64::seed_from_u64(11);
        let (mut valid, n) = (0, 3000);
        for _ in 0..n {
            let q: Vec<f64> = lims.iter().map(|(lo, hi)| rng.random_range(*lo..*hi).to_degrees()).collect();
            let (a, b) = (kd.is_valid(&q), naive.is_valid(&q));
            assert_eq!(a, b, "{name}: verdicts differ at {q:?}");
            valid += a as usize;
        }
        assert!(valid > n / 10 && valid < n * 9 / 10, "{name}: a mix of verdicts ({valid}/{n} valid)");
    }
}

/// The grid checker on the full clouds gives the KD-tree's verdict on random configurations
/// and on configurations within 0.01° of contact (bisected between a valid and an invalid
/// one), where a conservative bound is most likely to be wrong; the naive scan confirms a
/// share of them.
#[test]
fn grid_checker_gives_the_kdtree_verdict_at_random_and_near_contact() {
    for name in ["orchard", "home-4"] {
        let (_, p) = scene(name);
        let ps = loaded(&p);
        let grid = ps.checker(None).unwrap();
        assert!(grid.grid().is_some(), "{name}: the scenes' default backend is the grid");
        let kd = CloudChecker::new(grid.arm.clone(), &ps.clouds.obstacles);
        let naive = NaiveCloudChecker::new(grid.arm.clone(), &ps.clouds.obstacles);
        let lims = kd.arm.chain.limits();
        let mut rng = Pcg64::seed_from_u64(12);
        let qs: Vec<Vec<f64>> = (0..4000).map(|_| lims.iter().map(|(lo, hi)| rng.random_range(*lo..*hi).to_degrees()).collect()).collect();
        let verdicts: Vec<bool> = qs.iter().map(|q| kd.is_valid(q)).collect();
        for (q, v) in qs.iter().zip(&verdicts) {
            assert_eq!(grid.is_valid(q), *v, "{name}: grid and KD-tree differ at {q:?}");
        }
        let near = reachgrasp::ops::bench::near_contact(&kd, &qs, 300);
        assert_eq!(near.len(), 600, "{name}: 300 pairs bisected");
        for (k, q) in near.iter().enumerate() {
            let v = kd.is_valid(q);
            assert_eq!(v, k % 2 == 0, "{name}: the valid end first, then the invalid one");
            assert_eq!(grid.is_valid(q), v, "{name}: grid and KD-tree differ near contact at {q:?}");
            if k % 20 < 2 {
                assert_eq!(naive.is_valid(q), v, "{name}: naive and KD-tree differ near contact at {q:?}");
            }
        }
    }
}

/// Lanes ([`ValidityChecker::first_invalid`], the motion validator's batches) give the
/// sequential answer and the sequential CD count: on batches of random and near-contact
/// configurations (the first invalid one at every position), and on short (ε-step) and long
/// (shortcut) motions from near-contact configurations, with the grid and with the KD-tree
/// alone, on the UP6's orchard and home scenes and on the Panda's (seven joints).
#[test]
fn lanes_give_the_sequential_verdicts_and_counts() {
    let panda = root().join("experiments/scenes/panda/panda-home-4.toml");
    for (name, p) in [("orchard", scene("orchard").1), ("home-4", scene("home-4").1), ("panda-home-4", panda)] {
        let ps = loaded(&p);
        let grid = ps.checker(None).unwrap();
        let kd = CloudChecker::new(grid.arm.clone(), &ps.clouds.obstacles);
        let lims = kd.arm.chain.limits();
        let mut rng = Pcg64::seed_from_u64(21);
        let random: Vec<Vec<f64>> = (0..1500).map(|_| lims.iter().map(|(lo, hi)| rng.random_range(*lo..*hi).to_degrees()).collect()).collect();
        let near = reachgrasp::ops::bench::near_contact(&kd, &random, 150);
        assert_eq!(near.len(), 300, "{name}: 150 pairs bisected");
        let all: Vec<&Vec<f64>> = random.iter().chain(&near).collect();
        let (valid, invalid): (Vec<&Vec<f64>>, Vec<&Vec<f64>>) = all.iter().partition(|q| kd.is_valid(q));
        let mut firsts = [0usize; 10];
        for batch in 0..600 {
            // Each configuration valid with probability 0.8, so the first invalid one falls at
            // every position.
            let n = 1 + batch % 9;
            let picks: Vec<(&Vec<f64>, bool)> =
                (0..n)
                    .map(|_| {
                        if rng.random_bool(0.8) {
                            (valid[rng.random_range(0..valid.len())], true)
                        } else {
                            (invalid[rng.random_range(0..invalid.len())], false)
                        }
                    })
                    .collect();
            let flat: Vec<f64> = picks.iter().flat_map(|(q, _)| q.iter().copied()).collect();
            let want = picks.iter().position(|(_, v)| !v);
            firsts[want.unwrap_or(9)] += 1;
            assert_eq!(grid.first_invalid(&flat), want, "{name}: grid lanes, batch {batch}");
            assert_eq!(kd.first_invalid(&flat), want, "{name}: KD-tree lanes, batch {batch}");
        }
        assert!(firsts[..5].iter().all(|&c| c > 10) && firsts[9] > 10, "{name}: first invalid at each lane position and none: {firsts:?}");
        // Motions from the near-contact configurations: ε steps (10°) and shortcuts (30–120°).
        let (c_one, c_lanes) = (CountingChecker::new(&grid), CountingChecker::new(&grid));
        let (one, lanes) = (MotionValidator::new(&c_one, 5.0), MotionValidator::new(&c_lanes, 5.0));
        let mut outcomes = [0usize; 2];
        for (k, a) in near.iter().enumerate() {
            let len = if k % 2 == 0 { 10.0 } else { rng.random_range(30.0..120.0) };
            let dir: Vec<f64> = a.iter().map(|_| rng.random_range(-1.0..1.0)).collect();
            let norm = dir.iter().map(|d| d * d).sum::<f64>().sqrt();
            let b: Vec<f64> = a.iter().zip(&dir).map(|(x, d)| x + d / norm * len).collect();
            let v = one.check_motion_one_by_one(a, &b);
            outcomes[usize::from(v)] += 1;
            assert_eq!(lanes.check_motion(a, &b), v, "{name}: motion {k}");
            assert_eq!(c_lanes.calls(), c_one.calls(), "{name}: CD calls after motion {k}");
            let step = c_one.check(&b) && one.check_motion_one_by_one(a, &b);
            assert_eq!(lanes.check_step(a, &b), step, "{name}: step {k}");
            assert_eq!(c_lanes.calls(), c_one.calls(), "{name}: CD calls after step {k}");
        }
        assert!(outcomes.iter().all(|&c| c > 20), "{name}: valid and invalid motions both tested: {outcomes:?}");
    }
}

#[test]
fn clouds_are_deterministic_and_targets_kept_apart() {
    let (s, p) = scene("orchard");
    let (a, b) = (loaded(&p).clouds, loaded(&p).clouds);
    assert_eq!(a.obstacles, b.obstacles);
    assert!(a.obstacles.len() > 20_000, "four trees make a dense cloud ({})", a.obstacles.len());
    assert_eq!(a.targets.len(), 6);
    for (t, pts) in s.targets.iter().zip(&a.targets) {
        let c = t.center();
        assert!(pts.iter().all(|q| ((Vector3::from(*q) - c).norm() - 4.0).abs() < 1e-9), "apple points lie on r = 4");
        assert!(a.obstacles.iter().all(|q| (Vector3::from(*q) - c).norm() > t.clearance), "no foliage inside the pocket");
    }
    // Planning against the target too: the apple's own points become obstacles.
    let ps = loaded(&p);
    let (with, without) = (ps.checker(Some(0)).unwrap(), ps.checker(None).unwrap());
    assert_eq!(with.len(), without.len() + a.targets[0].len());
    // Workspace 300 × 300 × 200 and trees of 88 × 108 × 180.
    assert_eq!((s.workspace_max, s.workspace_min), ([300.0, 300.0, 200.0], [0.0; 3]));
    for o in &s.obstacles {
        match o {
            reachgrasp::world::scene::Shape::Tree { size, .. } => assert_eq!(*size, [88.0, 108.0, 180.0]),
            other => panic!("unexpected obstacle {other:?}"),
        }
    }
}

/// Collision-free IK solutions for TCP poses at the target's centre, approaching along
/// `dirs` Fibonacci directions with `rolls` rolls each. With `gripper` the arm carries the
/// target's gripper (open, as the planners model it; the target itself is no obstacle) and
/// the TCP is placed there; without it the flange is (a home object's centre lies too close
/// to the table for the pads, which reach below the TCP).
fn valid_grasps(s: &SceneFile, p: &Path, target: usize, dirs: usize, rolls: usize, gripper: bool) -> usize {
    let ps = loaded(p);
    let mut arm = ps.arm.clone();
    if gripper {
        let object = s.targets[target].object.as_deref().expect("the target names its object");
        let g = reachgrasp::grasp::object::GraspObject::load(&Layout::new(root()), object).unwrap().gripper;
        arm.tool = g.tool_transform();
        arm.tool_body = g.body_segments(arm.file.link_radius.last().copied().unwrap_or(0.0));
    }
    let chk = ps.checker_for(arm, None, s.d_min).unwrap();
    let ik = IkSolver::new(&chk.arm.chain).unwrap();
    let c = s.targets[target].center();
    let mut ok = 0;
    for i in 0..dirs {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / dirs as f64;
        let r = (1.0 - z * z).sqrt();
        let th = 2.399_963_229_728_653 * i as f64;
        let dir = Vector3::new(r * th.cos(), r * th.sin(), z);
        for k in 0..rolls {
            let rot = UnitQuaternion::rotation_between(&Vector3::z(), &dir).unwrap_or_else(UnitQuaternion::identity)
                * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), k as f64 * std::f64::consts::PI / rolls as f64);
            for sol in ik.solve(&Isometry3::from_parts(Translation3::from(c), rot)) {
                let deg: Vec<f64> = sol.iter().map(|v| v.to_degrees()).collect();
                ok += chk.is_valid(&deg) as usize;
            }
        }
    }
    ok
}

#[test]
fn every_apple_location_admits_collision_free_grasps_and_difficult_ones_are_deep() {
    // With the open gripper in the model, as apple-harvest plans: the gaps in the foliage are
    // sized for it (docs/RECONSTRUCTION.md, Apple locations).
    let (s, p) = scene("orchard");
    let clouds = loaded(&p).clouds;
    let depth = |i: usize| clouds.obstacles.iter().filter(|q| (Vector3::from(**q) - s.targets[i].center()).norm() < 25.0).count();
    let levels: Vec<&str> = s.targets.iter().map(|t| t.level.name()).collect();
    assert_eq!(levels, ["simple", "simple", "moderate", "moderate", "difficult", "difficult"]);
    for i in 0..6 {
        let n = valid_grasps(&s, &p, i, 150, 2, true);
        assert!(n > 0, "location {} has no collision-free grasp", i + 1);
    }
    let simple = depth(0).max(depth(1));
    for i in [4, 5] {
        assert!(depth(i) > 3 * simple, "location {} is deep in foliage ({} vs {simple} points within 25)", i + 1, depth(i));
    }
    let chk = loaded(&p).checker(None).unwrap();
    assert!(chk.is_valid(&s.q_init_deg), "the initial configuration is collision-free");
}

#[test]
fn six_home_compositions_with_mug_and_pan_at_one_pose() {
    for k in 1..=6 {
        let (s, p) = scene(&format!("home-{k}"));
        assert_eq!(s.robot, "up6");
        let names: Vec<&str> = s.targets.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names, ["mug", "pan"]);
        let objects: Vec<Option<&str>> = s.targets.iter().map(|t| t.object.as_deref()).collect();
        assert_eq!(objects, [Some("mug"), Some("pan")], "home-{k}: targets are the object models");
        let (m, pan) = (s.targets[0].center(), s.targets[1].center());
        assert!((m.xy() - pan.xy()).norm() < 1e-9, "home-{k}: mug and pan share the pose");
        if k == 1 {
            assert_eq!(s.obstacles.len(), 1, "composition 1 has only the table");
        } else {
            assert!(s.obstacles.len() > 1, "home-{k} has cubes");
        }
        let chk = loaded(&p).checker(None).unwrap();
        assert!(chk.is_valid(&s.q_init_deg), "home-{k}: q_init valid");
        for t in 0..2 {
            assert!(valid_grasps(&s, &p, t, 60, 2, false) > 0, "home-{k}: target {t} reachable");
        }
    }
}

#[test]
fn six_panda_compositions_are_the_homes_scaled_for_its_reach() {
    // experiments/scenes/panda/ (its generate.py): every x, y and height above the 720 mm table
    // top scaled by 0.6, the objects the Franka-held mug and pan, the arm in Franka's ready pose
    // on the table top's level, and each target reachable without collision.
    for k in 1..=6 {
        let (home, _) = scene(&format!("home-{k}"));
        let (s, p) = scene(&format!("panda/panda-home-{k}"));
        assert_eq!((s.robot.as_str(), s.robot_base), ("panda", [0.0, 0.0, 720.0]));
        assert_eq!(s.q_init_deg, [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0]);
        assert_eq!(s.obstacles.len(), home.obstacles.len());
        let objects: Vec<Option<&str>> = s.targets.iter().map(|t| t.object.as_deref()).collect();
        assert_eq!(objects, [Some("mug-franka"), Some("pan-franka")]);
        for (t, h) in s.targets.iter().zip(&home.targets) {
            let (a, b) = (t.center(), h.center());
            let want = Vector3::new(0.6 * b.x, 0.6 * b.y, 720.0 + 0.6 * (b.z - 720.0));
            assert!((a - want).norm() < 1e-6, "panda-home-{k} {}: {a:?} against {want:?}", t.name);
        }
        let chk = loaded(&p).checker(None).unwrap();
        assert!(chk.is_valid(&s.q_init_deg), "panda-home-{k}: the ready pose is collision-free");
        for t in 0..2 {
            assert!(valid_grasps(&s, &p, t, 40, 2, false) > 0, "panda-home-{k}: target {t} reachable");
        }
    }
}

#[test]
fn robot_cli_prints_fk_and_every_ik_solution() {
    let bin = env!("CARGO_BIN_EXE_reachgrasp");
    let o = Command::new(bin).current_dir(root()).args(["robot", "fk", "up6", "0", "0", "0", "0", "0", "0"]).output().unwrap();
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    let first: Vec<f64> = out.lines().next().unwrap().split_whitespace().map(|v| v.parse().unwrap()).collect();
    assert!((first[0] - 1035.0).abs() < 1e-6 && first[1].abs() < 1e-6 && (first[2] - 1150.0).abs() < 1e-6, "flange 885 + 150 mm tool: {out}");
    assert_eq!(out.lines().count(), 4);
    // A reachable pose: FK of a known configuration, given as x y z and roll-pitch-yaw.
    let chain = reachgrasp::robot::SerialChain::by_name(&Layout::new(root()), "orchard-arm").unwrap();
    let target = chain.tcp(&[0.3, -0.6, 0.4, 0.2, 0.9, -0.5]);
    let (rx, ry, rz) = target.rotation.euler_angles();
    let p = target.translation.vector;
    let args: Vec<String> = [p.x, p.y, p.z, rx.to_degrees(), ry.to_degrees(), rz.to_degrees()].iter().map(|v| format!("{v:.9}")).collect();
    let o = Command::new(bin).current_dir(root()).args(["robot", "ik", "orchard-arm"]).args(&args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let lines: Vec<String> = String::from_utf8_lossy(&o.stdout).lines().map(str::to_string).collect();
    assert_eq!(lines.len(), 8, "a generic pose of the orchard arm has 8 solutions: {lines:?}");
    for l in lines {
        let q: Vec<f64> = l.split_whitespace().map(|v| v.parse::<f64>().unwrap().to_radians()).collect();
        let t = chain.tcp(&q);
        assert!((t.translation.vector - target.translation.vector).norm() < 1e-3 && t.rotation.angle_to(&target.rotation) < 1e-5, "{l}");
    }
    let o = Command::new(bin).current_dir(root()).args(["robot", "fk", "nosuch", "0"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn scene_render_writes_a_four_view_png() {
    let dir = common::tempdir();
    let out = dir.path().join("o.png");
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .current_dir(root())
        .args(["scene", "render", "orchard", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&out).unwrap().to_rgb8();
    let green = img.pixels().filter(|p| p.0[1] > p.0[0] + 30 && p.0[1] > p.0[2] + 30).count();
    let blue = img.pixels().filter(|p| p.0[2] > 200 && p.0[0] < 60 && p.0[1] < 60).count();
    assert!(green > 5000 && blue > 200, "foliage {green}, arm {blue}");
}

#[test]
fn scene_values_are_checked_when_read() {
    let dir = common::tempdir();
    let (_, p) = scene("orchard");
    let text = std::fs::read_to_string(&p).unwrap();
    let bad = |from: &str, to: &str| {
        assert!(text.contains(from), "orchard.toml contains {from}");
        let q = dir.path().join("orchard.toml");
        std::fs::write(&q, text.replacen(from, to, 1)).unwrap();
        SceneFile::read(&q).unwrap_err()
    };
    // An unknown reachability level is an error, not level 0.
    let e = bad("level = \"simple\"", "level = \"trivial\"");
    assert!(e.field.contains("level") && e.message.contains("trivial"), "{e}");
    let e = bad("resolution = ", "resolution = -");
    assert_eq!(e.field, "resolution", "{e}");
    let e = bad("d_min = ", "d_min = nan #");
    assert_eq!(e.field, "d_min", "{e}");
}

#[test]
fn the_hardest_home_set_is_the_committed_searchs_hardest_candidates() {
    // experiments/calibration/home-hard/ (the high end of `composition difficulty`) is what
    // `calibrate home --hardest-from` writes from the committed search output: it goes stale
    // when the search is rerun and the set is not rewritten.
    let layout = Layout::new(root());
    let search = reachgrasp::calibrate::home::HomeSearch::load(&layout, &root().join("experiments/calibration/home-difficulty.toml")).unwrap();
    let dir = common::tempdir();
    let csv = root().join("docs/calibration/home-difficulty/candidates.csv");
    let report = reachgrasp::calibrate::home::hardest::write(&layout, &search, &csv, dir.path()).unwrap();
    assert_eq!(report.lines().filter(|l| l.contains("as chosen")).count(), 2, "#1 and #3 as chosen: {report}");
    let body = |p: &Path| -> String { std::fs::read_to_string(p).unwrap().lines().skip_while(|l| l.starts_with('#')).collect::<Vec<_>>().join("\n") };
    for k in 1..=6 {
        let name = format!("home-{k}.toml");
        let committed = body(&root().join("experiments/calibration/home-hard").join(&name));
        assert_eq!(body(&dir.path().join(&name)), committed, "home-hard/{name}");
        assert!(committed.contains("[[targets]]"), "home-hard/{name} is a scene");
    }
}
