//! docs/EXTENDING.md's worked example, run: a planner written outside the harness
//! (`examples/own_planner.rs`, public API only) registered and swept over the smoothing
//! study's maps to Parquet; and the registry's errors for planners a study cannot take.

use std::path::Path;
use std::sync::Arc;

use crate::common;
use reachgrasp::planner::{GoalKind, Registry};
use reachgrasp::runner::planar::RunRow;
use reachgrasp::runner::{self, RunOptions};

#[path = "../../examples/own_planner.rs"]
mod own_planner;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn a_planner_outside_the_harness_runs_through_a_sweep_to_parquet() {
    let dir = common::tempdir();
    let out = dir.path().join("own");
    let report = own_planner::run(root(), &out, 1, true).unwrap();
    // 2 planners × 12 maps × 1 repetition, one smoother.
    assert_eq!((report.trials, report.rows), (24, 24));
    assert_eq!(report.file, out.join("runs.parquet"));
    let rows: Vec<RunRow> = runner::read_rows(&report.file).unwrap();
    let greedy: Vec<&RunRow> = rows.iter().filter(|r| r.core.algorithm == "greedy-rrt").collect();
    assert_eq!(greedy.len(), 12);
    assert_eq!(rows.iter().filter(|r| r.core.algorithm == "rrt-connect").count(), 12);
    // Its rows carry the harness's columns: CD calls counted by the one counter, verified
    // paths with their metrics, its own setting in the metadata.
    let solved = greedy.iter().filter(|r| r.core.success).count();
    assert!(solved >= 6, "greedy-rrt solved {solved} of 12 maps");
    for r in &greedy {
        assert!(r.core.cd_calls_planning >= 2, "{r:?}");
        assert_eq!(r.core.raw.length_deg.is_some(), r.core.success);
    }
    let meta = runner::read_meta(&report.file).unwrap();
    assert!(meta.values().any(|v| v.contains("greed")), "the planner's own setting is recorded");
    // Same seed, same rows.
    let again = own_planner::run(root(), &dir.path().join("again"), 1, true).unwrap();
    let rows2: Vec<RunRow> = runner::read_rows(&again.file).unwrap();
    let key = |r: &RunRow| (r.core.trial_key.clone(), r.core.cd_calls_planning, r.core.iterations, r.core.raw.length_deg.map(f64::to_bits));
    assert_eq!(rows.iter().map(key).collect::<Vec<_>>(), rows2.iter().map(key).collect::<Vec<_>>());
}

#[test]
fn the_registry_names_the_planners_and_their_settings() {
    let r = own_planner::registry();
    // A registered planner answers first, before the built-in ones (whatever they are: a
    // planner added to the harness does not break this test).
    let builtin = Registry::builtin().known(GoalKind::Config);
    assert_eq!(r.known(GoalKind::Config), format!("greedy-rrt, {builtin}"));
    let names = |kind| Registry::builtin().known(kind).split(", ").map(str::to_string).collect::<Vec<_>>();
    for n in ["goal-biased-rrt", "rrt-connect"] {
        assert!(names(GoalKind::Config).contains(&n.to_string()), "{n}");
    }
    for n in ["gr-rrt", "ikbirrt", "ikbirrt-<wgr name>"] {
        assert!(names(GoalKind::Region).contains(&n.to_string()), "{n}");
    }
    assert!(!names(GoalKind::Region).contains(&"rrt-connect".to_string()));
    let own = |t: &str| -> toml::Table { toml::from_str(t).unwrap() };
    assert_eq!(r.resolve("greedy-rrt", GoalKind::Config, &own("greed = 0.9")).unwrap().name(), "greedy-rrt");
    assert_eq!(Registry::builtin().resolve("ikbirrt-bounded", GoalKind::Region, &own("")).unwrap().name(), "ikbirrt-bounded");
    let e = r.resolve("greedy-rrt", GoalKind::Config, &own("greed = 2.0")).err().unwrap();
    assert_eq!(r.describe(&e, GoalKind::Config), "planner.greed: must lie in [0, 1], got 2");
    let e = r.resolve("gr-rrt", GoalKind::Config, &own("")).err().unwrap();
    assert_eq!(
        r.describe(&e, GoalKind::Config),
        format!("`gr-rrt` plans to sampled goal regions; this study gives a goal configuration (its planners: greedy-rrt, {builtin})")
    );
    assert!(r.check_settings(&own("greed = 0.2\ngoal_bias = 0.3\np_sample = 0.5")).is_ok());
    let e = Registry::builtin().check_settings(&own("greed = 0.2")).unwrap_err();
    assert_eq!(e.key, "greed");
    assert!(e.message.contains("goal_bias") && e.message.contains("p_sample"), "{}", e.message);
    assert!(e.to_string().starts_with("planner.greed: unknown setting"), "{e}");
}

#[test]
fn a_study_refuses_a_planner_it_cannot_take_naming_the_field() {
    let dir = common::tempdir();
    let exp = common::small_study(dir.path(), 1);
    let text = std::fs::read_to_string(&exp).unwrap();
    let run = |t: String| {
        std::fs::write(&exp, t).unwrap();
        match runner::load::<reachgrasp::runner::planar::PlanarStudy>(
            &exp,
            &RunOptions { quiet: true, planners: Arc::new(Registry::builtin()), ..Default::default() },
        ) {
            Err(e) => match e.into_input() {
                Ok(e) => (e.field, e.message),
                Err(e) => panic!("not an input error: {e}"),
            },
            Ok(_) => panic!("accepted"),
        }
    };
    let (f, m) = run(text.replace("\"goal-biased-rrt\", \"rrt-connect\"", "\"ikbirrt\""));
    assert_eq!(f, "blocks[0].factors.algorithm");
    assert!(m.starts_with("`ikbirrt` plans to sampled goal regions; this study gives a goal configuration"), "{m}");
    let (f, m) = run(text.replace("goal_bias = 0.1", "goal_bias = 0.1\ngreed = 0.5"));
    assert_eq!(f, "planner.greed");
    assert!(m.starts_with("unknown setting"), "{m}");
    let (f, _) = run(text.replace("goal_bias = 0.1", "goal_bias = 1.5"));
    assert_eq!(f, "planner.goal_bias");
}

#[test]
fn results_md_lists_every_kinds_columns_as_declared() {
    let doc = std::fs::read_to_string(root().join("docs/RESULTS.md")).unwrap();
    let begin = doc.find("<!-- schema:").expect("docs/RESULTS.md has the generated section");
    let body = &doc[begin..];
    let body = &body[body.find("-->\n").unwrap() + 4..body.find("<!-- schema end -->").expect("the section ends")];
    let want = reachgrasp::kinds::all().schema_markdown();
    assert_eq!(body.trim_end(), want.trim_end(), "docs/RESULTS.md differs from `reachgrasp schema --markdown`: paste its output between the markers");
    // Every kind and every column of each kind is in it.
    for kind in ["planar-arm", "reach-to-grasp", "hardware"] {
        assert!(want.contains(&format!("`world.kind = \"{kind}\"`")), "{kind}");
    }
    use reachgrasp::store::schema::Columns;
    for c in reachgrasp::store::CoreRow::names()
        .into_iter()
        .chain(reachgrasp::hardware::study::HardwareColumns::names())
        .chain(reachgrasp::runner::reach::ReachColumns::names())
    {
        assert!(want.contains(&format!("| {c} | ")), "{c}");
    }
}

#[test]
fn an_unknown_study_kind_is_bad_input_naming_the_known_ones() {
    let dir = common::tempdir();
    let exp = common::small_study(dir.path(), 1);
    let text = std::fs::read_to_string(&exp).unwrap().replace("kind = \"planar-arm\"", "kind = \"planar-arms\"");
    std::fs::write(&exp, text).unwrap();
    let out = reachgrasp::runner::OutputOptions::new(Some(dir.path().join("out")), reachgrasp::store::Format::Parquet);
    match reachgrasp::kinds::all().run_experiment(&exp, &RunOptions { quiet: true, ..Default::default() }, &out) {
        Err(e) if e.is_input() => {
            let e = e.into_input().unwrap();
            assert_eq!(e.field, "world.kind");
            assert_eq!(e.message, "unknown study kind `planar-arms` (known: hardware, planar-arm, reach-to-grasp)");
        }
        other => panic!("{:?}", other.map(|r| r.rows)),
    }
    assert!(!dir.path().join("out").exists(), "nothing written");
    // The runner's own registry has no hardware kind: the CLI's has.
    assert_eq!(reachgrasp::runner::kind::runner().known(), "planar-arm, reach-to-grasp");
}

#[path = "../../examples/own_kind.rs"]
mod own_kind;

#[test]
fn a_study_kind_outside_the_harness_runs_with_its_own_column() {
    use reachgrasp::store::Row;
    let dir = common::tempdir();
    let report = own_kind::run(&dir.path().join("pd"), 2, true).unwrap();
    // 2 planners × 4 disc counts × 2 repetitions, one smoother.
    assert_eq!((report.trials, report.rows), (16, 16));
    let rows: Vec<Row<own_kind::PointColumns>> = runner::read_rows(&report.file).unwrap();
    assert!(rows.iter().all(|r| r.core.success), "every point-discs problem is solvable");
    for r in &rows {
        let c = r.kind.min_clearance;
        if r.core.environment == "discs-0" {
            assert_eq!(c, None);
        } else {
            assert!(c.is_some_and(|c| c > 0.0 && c < 100.0), "{:?}", r.kind);
        }
    }
    assert_eq!(runner::read_meta(&report.file).unwrap()["reachgrasp.kind"], "point-discs");
    // Its column is in the generated docs beside the runner's kinds', and its summary is its own.
    let kinds = own_kind::kinds();
    assert!(kinds
        .schema_markdown()
        .contains("### `world.kind = \"point-discs\"`\n\n| column | type | meaning |\n| --- | --- | --- |\n| min_clearance | float64? |"));
    assert_eq!(reachgrasp::runner::kind::summarize_file(&kinds, &report.file).unwrap(), "point-discs: 16 of 16 rows solved\n");
    assert_eq!(kinds.known(), "point-discs, planar-arm, reach-to-grasp");
}

/// A planner of one's own that breaks the seam's contract in the way `mode` says.
struct Careless(u8);

impl reachgrasp::planner::Planner for Careless {
    fn name(&self) -> String {
        "careless".into()
    }
    fn goal_kind(&self) -> GoalKind {
        GoalKind::Config
    }
    fn solve(
        &self,
        request: &mut reachgrasp::planner::Request<'_>,
        _: &mut reachgrasp::planner::Context<'_, '_>,
    ) -> (reachgrasp::planner::Status, Option<reachgrasp::planner::Path>) {
        use reachgrasp::planner::{Goal, Path, Status};
        let Goal::Config(goal) = request.goal else { unreachable!() };
        let off: Vec<f64> = request.start.iter().map(|x| x + 1.0).collect();
        match self.0 {
            0 => (Status::IterationLimit, Some(Path::from_vertices(&[request.start, goal]))),
            1 => (Status::Solved, None),
            2 => (Status::Solved, Some(Path::from_vertices(&[&off, goal]))),
            _ => (Status::Solved, Some(Path::from_vertices(&[request.start, goal]))),
        }
    }
}

#[test]
fn the_wrapper_holds_a_planner_of_ones_own_to_the_contract() {
    use reachgrasp::base::JointBounds;
    use reachgrasp::planner::{Problem, Status};
    struct Free;
    impl reachgrasp::collision::ValidityChecker for Free {
        fn dim(&self) -> usize {
            2
        }
        fn is_valid(&self, _: &[f64]) -> bool {
            true
        }
    }
    let p = Problem { start: vec![0.0, 0.0], goal: vec![5.0, 0.0], bounds: JointBounds { lo: vec![-10.0; 2], hi: vec![10.0; 2] } };
    let settings = reachgrasp::planner::PlannerSettings::default();
    let run = |m: u8| {
        let o = reachgrasp::planner::plan_to(&Careless(m), &p, &settings, &Free, &mut rand_pcg::Pcg64::seed_from_u64(1));
        (o.status, o.path.is_some())
    };
    use rand::SeedableRng;
    // A path with a failure status is dropped; a solved run without a path, or with one from
    // elsewhere, is path_invalid; a good one is kept.
    assert_eq!(run(0), (Status::IterationLimit, false));
    assert_eq!(run(1), (Status::PathInvalid, false));
    assert_eq!(run(2), (Status::PathInvalid, false));
    assert_eq!(run(3), (Status::Solved, true));
}

#[path = "../../examples/own_metric.rs"]
mod own_metric;

#[test]
fn a_metric_of_ones_own_is_a_column_of_the_smoothing_study_and_in_its_docs() {
    use reachgrasp::store::{schema::Columns, PathRow};
    let dir = common::tempdir();
    let report = own_metric::run(root(), &dir.path().join("m"), 1, true).unwrap();
    type MetricRow = reachgrasp::store::Row<(reachgrasp::runner::planar::PlanarColumns, own_metric::SegmentMetric)>;
    let rows: Vec<MetricRow> = runner::read_rows(&report.file).unwrap();
    assert_eq!(rows.len(), report.rows);
    // The columns are in the file, after the thesis's.
    let names = MetricRow::names();
    assert_eq!(names[names.len() - 2..], ["raw_longest_segment_deg", "longest_segment_deg"]);
    // Their values are the longest segments of the stored paths, computed here again.
    let paths = PathRow::from_dataframe(&reachgrasp::store::read_parquet(&report.file.with_file_name("paths.parquet")).unwrap()).unwrap();
    let longest = |trial: u64, name: &str| {
        let v: Vec<&PathRow> = paths.iter().filter(|p| p.trial == trial && p.path == name).collect();
        v.windows(2)
            .map(|w| w[0].q_deg.iter().zip(&w[1].q_deg).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt())
            .fold(None, |m: Option<f64>, s| Some(m.map_or(s, |m| m.max(s))))
    };
    let solved = rows.iter().filter(|r| r.core.success).count();
    assert!(solved >= rows.len() / 2, "{solved} of {} solved", rows.len());
    for r in &rows {
        let (raw, smoothed) = (&r.kind.1.raw, &r.kind.1.smoothed);
        assert_eq!(raw.longest_segment_deg, longest(r.core.trial, "raw"), "{}", r.core.trial_key);
        assert_eq!(smoothed.longest_segment_deg, longest(r.core.trial, &r.core.smoother), "{}", r.core.trial_key);
        assert_eq!(raw.longest_segment_deg.is_some(), r.core.success);
        // A raw path steps at most ε = 10° at a time; shortcuts are longer straight motions.
        if let (Some(a), Some(b)) = (raw.longest_segment_deg, smoothed.longest_segment_deg) {
            assert!(a <= 10.0 + 1e-9 && a > 0.0, "{a}");
            assert!(b >= a - 1e-9 || r.core.smoothed.vertices == Some(2), "{b} < {a}");
        }
    }
    // The rows' thesis columns are those of the built-in kind (timing aside).
    let plain = reachgrasp::kinds::all()
        .run_experiment(
            &root().join("experiments/smoothing-study.toml"),
            &RunOptions { quiet: true, repetitions: Some(1), ..Default::default() },
            &runner::OutputOptions::new(Some(dir.path().join("plain")), reachgrasp::store::Format::Parquet),
        )
        .unwrap();
    let plain: Vec<RunRow> = runner::read_rows(&plain.file).unwrap();
    let key =
        |c: &reachgrasp::store::CoreRow| (c.trial_key.clone(), c.smoother.clone(), c.cd_calls_planning, c.cd_calls_smoothing, c.smoothed.pic.map(f64::to_bits));
    assert_eq!(rows.iter().map(|r| key(&r.core)).collect::<Vec<_>>(), plain.iter().map(|r| key(&r.core)).collect::<Vec<_>>());
    // The generated docs list both columns under the planar kind, which is listed once.
    let md = own_metric::kinds().schema_markdown();
    assert!(md.contains("| raw_longest_segment_deg | float64? | Longest segment of the raw path, Euclidean, degrees. |"), "{md}");
    assert!(md.contains("| longest_segment_deg | float64? | Longest segment of the smoothed path, Euclidean, degrees. |"));
    assert_eq!(md.matches("`world.kind = \"planar-arm\"`").count(), 1);
    assert_eq!(own_metric::kinds().known(), "planar-arm, reach-to-grasp");
}

#[path = "../../examples/own_home_planner.rs"]
mod own_home_planner;

/// The example's command line (the harness's with one more planner), run in this process.
fn own_cli(args: &[&str]) -> i32 {
    let mut all = vec!["own_home_planner".to_string(), "--root".into(), root().display().to_string()];
    all.extend(args.iter().map(|a| a.to_string()));
    reachgrasp::cli::exit_code_with(all, own_home_planner::extensions())
}

/// docs/EXTENDING.md's home-scene example, as a user runs it: a goal-region planner of one's
/// own beside GR-RRT through `run`, `analyze`, `view` and `regress` of the example's command
/// line, from the example file alone.
#[test]
fn a_goal_region_planner_of_ones_own_runs_on_the_home_scenes_through_the_command_line() {
    use reachgrasp::runner::reach::ReachRow;
    let dir = common::tempdir();
    let res = dir.path().join("res");
    let exp = root().join("experiments/home-own-planner.toml");
    let out = res.display().to_string();
    assert_eq!(own_cli(&["run", exp.to_str().unwrap(), "--repetitions", "2", "--out", &out, "--quiet"]), 0);
    // 2 planners x 2 scenes x 2 targets x 2 repetitions, one smoother.
    let rows: Vec<ReachRow> = runner::read_rows(&res.join("runs.parquet")).unwrap();
    assert_eq!(rows.len(), 16);
    let own: Vec<&ReachRow> = rows.iter().filter(|r| r.core.algorithm == "gr-rrt-biased").collect();
    assert_eq!((own.len(), rows.iter().filter(|r| r.core.algorithm == "gr-rrt").count()), (8, 8));
    let solved: Vec<&&ReachRow> = own.iter().filter(|r| r.core.success).collect();
    assert!(solved.len() >= 6, "gr-rrt-biased solved {} of 8", solved.len());
    for r in &own {
        // Its goal roots came from the grasp regions and were counted; solved plans are graded.
        assert!(r.kind.goal_samples >= 1 && r.kind.goal_roots >= 1 && r.core.cd_calls_planning > r.kind.goal_roots, "{r:?}");
        assert_eq!(r.kind.grasp_verdict == "no_path", !r.core.success, "{r:?}");
        assert_eq!(r.kind.tcp_x.is_some(), r.core.success, "{r:?}");
    }
    let meta = runner::read_meta(&res.join("runs.parquet")).unwrap();
    assert!(meta["reachgrasp.experiment"].contains("root_bias = 0.2"));

    // analyze: the example's spec on these rows.
    assert_eq!(own_cli(&["analyze", "home-own-planner", "--data", &format!("{out}/runs.parquet"), "--out", &out]), 0);
    let s1 = std::fs::read_to_string(res.join("tables/table_S1.md")).unwrap();
    assert!(s1.contains("gr-rrt-biased") && s1.contains("gr-rrt"), "{s1}");
    assert!(res.join("figures/fig_O1.png").is_file() && res.join("figures/fig_O2.png").is_file());

    // view: a solved trial of the planner re-run with its trees recorded.
    let key = solved[0].core.trial_key.clone();
    let json = dir.path().join("view.json");
    assert_eq!(own_cli(&["view", &format!("{out}/runs.parquet"), "--trial", &key, "--json", "--out", json.to_str().unwrap()]), 0);
    let views: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(views[0]["key"], key.as_str());
    let trees: Vec<String> = views[0]["trees"].as_array().unwrap().iter().map(|t| t["name"].as_str().unwrap().to_string()).collect();
    assert!(trees.iter().any(|t| t.starts_with("start tree (")) && trees.iter().any(|t| t.starts_with("goal tree (")), "{trees:?}");

    // regress: a baseline of its own, then the check with another seed passes.
    let config = dir.path().join("regress.toml");
    let cfg = std::fs::read_to_string(root().join("experiments/regress/home-own-planner.toml")).unwrap().replace("repetitions = 10", "repetitions = 3");
    std::fs::write(&config, cfg).unwrap();
    let reports = dir.path().join("regress").display().to_string();
    let c = config.to_str().unwrap();
    assert_eq!(own_cli(&["regress", "--config", c, "--update-baseline", "--quiet", "--out", &reports]), 0);
    assert!(dir.path().join("home-own-planner.parquet").is_file(), "the baseline beside the config");
    assert_eq!(own_cli(&["regress", "--config", c, "--quiet", "--out", &reports]), 0);

    // The harness's own command line does not know the planner: bad input, exit 2.
    let plain = reachgrasp::cli::main_exit_code(vec![
        "reachgrasp".into(),
        "run".into(),
        exp.display().to_string(),
        "--out".into(),
        dir.path().join("plain").display().to_string(),
        "--quiet".into(),
    ]);
    assert_eq!(plain, 2);
    assert!(!dir.path().join("plain/runs.parquet").exists());
}
