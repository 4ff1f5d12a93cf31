//! Bad input: one line on stderr naming the file and field, exit code 2, no output left.

use crate::common;
use std::path::Path;
use std::process::Command;

fn run(args: &[&str]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp")).args(args).output().unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// Runs `reachgrasp run` on `study` and asserts a clean exit 2 naming `file_part` and `field`.
fn assert_bad(study: &Path, file_part: &str, field: &str) {
    let out = study.parent().unwrap().join("results-out");
    let (code, err) = run(&["run", study.to_str().unwrap(), "--quiet", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2, "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(file_part), "names the file {file_part}: {err}");
    assert!(err.contains(field), "names the field {field}: {err}");
    assert!(!err.contains("panicked"));
    assert!(!out.exists(), "no output left behind");
}

fn edit(dir: &Path, from: &str, to: &str) -> std::path::PathBuf {
    let p = common::small_study(dir, 1);
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains(from), "fixture contains {from}");
    std::fs::write(&p, text.replace(from, to)).unwrap();
    p
}

#[test]
fn missing_experiment_file() {
    let dir = common::tempdir();
    assert_bad(&dir.path().join("nope.toml"), "nope.toml", "file");
}

#[test]
fn malformed_experiment_file() {
    let dir = common::tempdir();
    let p = edit(dir.path(), "[planner]", "[planner");
    assert_bad(&p, "study.toml", "syntax");
    let p = edit(dir.path(), "master_seed = 42", "master_seed = \"x\"");
    assert_bad(&p, "study.toml", "master_seed");
    let p = edit(dir.path(), "epsilon_deg = 10.0", "epsilon_deg = 10.0\nwobble = 1");
    assert_bad(&p, "study.toml", "wobble");
}

#[test]
fn unknown_algorithm_and_smoother() {
    let dir = common::tempdir();
    let p = edit(dir.path(), "\"rrt-connect\"]", "\"prm\"]");
    assert_bad(&p, "study.toml", "blocks[0].factors.algorithm");
    let p = edit(dir.path(), "methods = [\"classical\", \"triple\"]", "methods = [\"classical\", \"quadruple\"]");
    assert_bad(&p, "study.toml", "smoothing.methods");
    // Triple smoothing's readings of Fig. 34 are named; another is refused, listing them.
    let p = edit(dir.path(), "triple_k = 16", "triple_k = 16\ntriple_reading = \"sideways\"");
    assert_bad(&p, "study.toml", "unknown variant `sideways`, expected one of `sub-path-below-k`, `sub-path-up-to-k`, `path-below-k`");
}

#[test]
fn non_finite_numbers_unknown_kinds_and_tables_of_another_kind() {
    let dir = common::tempdir();
    let p = edit(dir.path(), "goal_bias = 0.1", "goal_bias = nan");
    assert_bad(&p, "study.toml", "planner.goal_bias");
    let p = edit(dir.path(), "link_lengths = [40.0, 30.0, 20.0]", "link_lengths = [40.0, inf, 20.0]");
    assert_bad(&p, "study.toml", "world.arm.link_lengths[1]");
    let p = edit(dir.path(), "kind = \"planar-arm\"", "kind = \"underwater\"");
    assert_bad(&p, "study.toml", "world.kind");
    let p = edit(dir.path(), "[[blocks]]", "[grasp]\nfinal_approach = true\n\n[[blocks]]");
    assert_bad(&p, "study.toml", "grasp");
    let p = edit(dir.path(), "factors.map = [1, 2]", "factors.map = [1, 2]\nfactors.scene = [\"x\"]");
    assert_bad(&p, "study.toml", "blocks[0].factors.scene");
}

#[test]
fn a_map_whose_rectangles_contradict_its_image() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 1);
    let m2 = dir.path().join("maps/map_02.toml");
    let t = std::fs::read_to_string(&m2).unwrap();
    // The wall of map 2 is x 172..178 with a gap at y 70..130; list only its lower half.
    let listed = t.replace("obstacles = []", "[[obstacles]]\nx0 = 172\ny0 = 0\nx1 = 178\ny1 = 70");
    assert_ne!(listed, t, "the fixture lists no obstacles");
    std::fs::write(&m2, &listed).unwrap();
    assert_bad(&study, "map_02.toml", "obstacles");
    // Both halves: the list draws the image, so the study runs.
    std::fs::write(&m2, format!("{listed}\n[[obstacles]]\nx0 = 172\ny0 = 130\nx1 = 178\ny1 = 200\n")).unwrap();
    let (code, err) = run(&["run", study.to_str().unwrap(), "--quiet", "--out", dir.path().join("ok").to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    // A stated density the image does not have.
    let wrong: String = t.lines().map(|l| if l.starts_with("density = ") { "density = 0.5".to_string() } else { l.to_string() } + "\n").collect();
    assert_ne!(wrong, t);
    std::fs::write(&m2, wrong).unwrap();
    assert_bad(&study, "map_02.toml", "density");
}

#[test]
fn non_positive_epsilon_and_resolution() {
    let dir = common::tempdir();
    let p = edit(dir.path(), "epsilon_deg = 10.0", "epsilon_deg = 0.0");
    assert_bad(&p, "study.toml", "planner.epsilon_deg");
    let p = edit(dir.path(), "resolution_deg = 2.0", "resolution_deg = -1.0");
    assert_bad(&p, "study.toml", "planner.resolution_deg");
}

#[test]
fn start_in_collision_or_outside_ranges() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 1);
    let maps = dir.path().join("maps");
    // Map 2: wall at x = 172..178, gap y = 70..130; a straight arm at 30° meets it at y = 141.
    let m2 = maps.join("map_02.toml");
    let t = std::fs::read_to_string(&m2).unwrap();
    std::fs::write(&m2, t.replace("q_init_deg = [180.0, 0.0, 0.0]", "q_init_deg = [30.0, 0.0, 0.0]")).unwrap();
    assert_bad(&study, "map_02.toml", "q_init_deg");
    std::fs::write(&m2, t.replace("q_goal_deg = [0.0, 0.0, 0.0]", "q_goal_deg = [0.0, 175.0, 0.0]")).unwrap();
    assert_bad(&study, "map_02.toml", "q_goal_deg");
}

#[test]
fn missing_or_malformed_map_file() {
    let dir = common::tempdir();
    let p = edit(dir.path(), "factors.map = [1, 2]", "factors.map = [1, 2, 7]");
    assert_bad(&p, "map_07.toml", "file");
    let m1 = dir.path().join("maps/map_01.toml");
    let t = std::fs::read_to_string(&m1).unwrap();
    std::fs::write(&m1, t.replace("level = \"low\"", "level = \"extreme\"")).unwrap();
    assert_bad(&p, "map_01.toml", "level");
    std::fs::remove_file(dir.path().join("maps/map_01.png")).unwrap();
    std::fs::write(&m1, &t).unwrap();
    assert_bad(&p, "map_01.toml", "image");
}

#[test]
fn bad_flags() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 1);
    let (code, err) = run(&["run", study.to_str().unwrap(), "--threads", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("--threads") && err.trim_end().lines().count() == 1, "{err}");
    let (code, err) = run(&["run", study.to_str().unwrap(), "--format", "xlsx"]);
    assert_eq!(code, 2);
    assert!(err.contains("xlsx") && err.trim_end().lines().count() == 1, "{err}");
    let (code, _) = run(&["frobnicate"]);
    assert_eq!(code, 2);
    // bench ompl: a driver that is not there is refused before any problem file is written.
    let out = dir.path().join("ompl-out");
    let (code, err) = run(&["bench", "ompl", "--driver", dir.path().join("no-driver").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--driver") && err.trim_end().lines().count() == 1, "{err}");
    assert!(!out.exists(), "no output left behind");
}

#[test]
fn an_unusable_output_folder_is_bad_input_named_before_the_sweep() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 1);
    // A regular file where the output folder should be.
    let blocker = dir.path().join("taken");
    std::fs::write(&blocker, "x").unwrap();
    let out = blocker.join("res");
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp")).args(["run", study.to_str().unwrap(), "--quiet", "--out", out.to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("taken") && err.contains("output"), "{err}");
    assert!(String::from_utf8_lossy(&o.stdout).is_empty(), "nothing ran");
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn run_in(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_reachgrasp")).current_dir(dir).env_remove("REACHGRASP_ROOT").args(args).output().unwrap()
}

#[test]
fn commands_work_from_a_subfolder_and_say_so_outside_any_tree() {
    // From docs/: the tree is found by walking up.
    let o = run_in(&root().join("docs"), &["robot", "fk", "up6", "0", "0", "0", "0", "0", "0"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let from_root = run_in(root(), &["robot", "fk", "up6", "0", "0", "0", "0", "0", "0"]);
    assert_eq!(o.stdout, from_root.stdout);
    let o = run_in(&root().join("src/hardware"), &["robot", "ik", "up6", "1000", "0", "1000", "180", "0", "0"]);
    assert!(o.status.success() && !o.stdout.is_empty(), "{}", String::from_utf8_lossy(&o.stderr));
    // Outside any tree: one line saying so, exit 2.
    let dir = common::tempdir();
    let o = run_in(dir.path(), &["robot", "fk", "up6", "0", "0", "0", "0", "0", "0"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    assert!(e.contains("no reachgrasp tree") && e.contains("--root"), "{e}");
    // --root names one; a folder that is not a tree is refused by name.
    let o = run_in(dir.path(), &["--root", root().to_str().unwrap(), "robot", "fk", "up6", "0", "0", "0", "0", "0", "0"]);
    assert_eq!(o.stdout, from_root.stdout);
    let o = run_in(dir.path(), &["--root", dir.path().to_str().unwrap(), "findings"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("--root") && e.contains("experiments/"), "{e}");
    // Unknown names list the known ones.
    let o = run_in(root(), &["robot", "fk", "up7", "0"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("unknown robot `up7`") && e.contains("up6") && e.contains("orchard-arm"), "{e}");
    let o = run_in(root(), &["analyze", "smoothing-stdy"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("smoothing-study") && e.contains("home-env"), "{e}");
}

#[test]
fn clap_messages_keep_their_tips_on_one_line() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 1);
    // A missing argument is named, and the pointer is the subcommand's help.
    let (code, err) = run(&["run"]);
    assert_eq!(code, 2);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("<EXPERIMENT>") && err.contains("reachgrasp run --help"), "{err}");
    // A misspelt flag keeps clap's tip.
    let (code, err) = run(&["run", study.to_str().unwrap(), "--thread", "2"]);
    assert_eq!(code, 2);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("--thread") && err.contains("a similar argument exists") && err.contains("--threads"), "{err}");
    // A misspelt command keeps "did you mean".
    let (code, err) = run(&["analyse", "home-env"]);
    assert_eq!(code, 2);
    assert!(err.contains("analyze") && err.trim_end().lines().count() == 1, "{err}");
}

#[test]
fn findings_twice_on_the_same_rows_give_the_same_verdicts() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 5);
    let thesis = dir.path().join("experiments/thesis");
    std::fs::create_dir_all(&thesis).unwrap();
    let o = run_in(dir.path(), &["run", study.to_str().unwrap(), "--quiet", "--out", dir.path().join("results/s").to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(
        thesis.join("findings.toml"),
        r#"[[findings]]
id = "F1"
claim = "RRT-Connect plans faster"
source = "Table 7"
[[findings.checks]]
label = "planning time goal-biased / RRT-Connect"
kind = "ratio"
study = "s"
column = "planning_time_s"
numerator = { algorithm = "goal-biased-rrt" }
denominator = { algorithm = "rrt-connect" }
thesis = 4.41
rel_tolerance = 0.5
partly = [1.0, 1e9]
band_source = "ours: a test's band"
[[findings.checks]]
label = "success rate"
kind = "mean"
study = "s"
column = "success"
thesis = 1.0
tolerance = 0.01
band_source = "ours: a test's band"
"#,
    )
    .unwrap();
    let judge = || {
        let o = run_in(dir.path(), &["findings"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let (a, b) = (judge(), judge());
    assert_eq!(a, b, "the same rows, the same verdicts and intervals");
    assert!(a.contains("F1 (timing)") && a.contains("(timing)") && a.contains("bootstrap"), "{a}");
    let ratio_line = a.lines().find(|l| l.contains("goal-biased / RRT-Connect")).unwrap();
    assert!(ratio_line.contains('[') && ratio_line.contains(']'), "the interval is shown: {ratio_line}");
    assert!(dir.path().join("results/report/findings.md").exists());
    // A band field misspelt, or a judged check without a band source: one line naming the
    // file and the field, exit 2.
    let file = thesis.join("findings.toml");
    let good = std::fs::read_to_string(&file).unwrap();
    for (text, field) in [
        (good.replacen("band_source =", "band_sorce =", 1), "findings[0].checks[0].band_sorce"),
        (good.replacen("band_source = \"ours: a test's band\"\n", "", 1), "findings[0].checks[0].band_source"),
    ] {
        std::fs::write(&file, text).unwrap();
        let o = run_in(dir.path(), &["findings"]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        assert!(e.contains("findings.toml") && e.contains(field), "{e}");
    }
}
