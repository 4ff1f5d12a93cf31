//! `reachgrasp analyze` end to end on a small study: tables, models.json and figures.

use crate::common;
use std::process::Command;

use reachgrasp::runner::planar::PlanarStudy;
use reachgrasp::runner::{self, RunOptions};

const SPEC: &str = r#"
study = "tiny-study"
factors = ["level"]
filters = ['block == "main"']
[reference]
algorithm = "goal-biased-rrt"

[[descriptives]]
table = "4"
title = "Success rate by algorithm"
response = "success"
by = ["algorithm"]

[[descriptives]]
table = "7"
title = "Planning time"
response = "planning_time_s"
by = ["environment_id", "algorithm"]

[[models]]
table = "11"
title = "ANOVA for PIC"
kind = "anova"
formula = "pic ~ algorithm * smoother"
filters = ["success == true"]

[[models]]
table = "13"
title = "GLM for CD calls"
kind = "glm"
formula = "cd_calls_planning ~ algorithm * smoother"
family = "gamma"
eliminate = true

[[figures]]
figure = "43"
title = "Success rate by algorithm"
kind = "means"
response = "success"
x = "algorithm"
y_label = "Success rate"

[[figures]]
figure = "40"
title = "Paths in C-space"
kind = "cspace"
map = 2
block = "main"
experiment = "EXPERIMENT"
"#;

#[test]
fn analyze_writes_tables_models_and_figures() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 4);
    let opts = RunOptions { threads: Some(2), repetitions: None, quiet: true, ..Default::default() };
    let exp: PlanarStudy = runner::load(&study, &opts).unwrap();
    let sweep = runner::sweep(&exp, &opts).unwrap();
    let res = dir.path().join("results");
    runner::write_results(&res, reachgrasp::store::Format::Parquet, &sweep, &runner::metadata(&exp, &opts), 3).unwrap();
    let spec = dir.path().join("tiny-study.toml");
    std::fs::write(&spec, SPEC.replace("EXPERIMENT", study.to_str().unwrap())).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .args(["analyze", spec.to_str().unwrap(), "--data", res.join("runs.parquet").to_str().unwrap(), "--out", res.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // --out DIR: tables in DIR/tables, figures in DIR/figures, and nothing else left there.
    let out = res.join("tables");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains(&format!("to {}", out.display())) && stdout.contains(&format!("to {}", res.join("figures").display())), "{stdout}");
    assert!(!std::fs::read_dir(&res).unwrap().any(|e| e.unwrap().file_name().to_string_lossy().starts_with(".analyze")), "no staging folder left");
    // Table 4: both planners solve every tiny run; 2 maps × 4 reps × 2 smoothers = 16 rows each.
    let t4 = std::fs::read_to_string(out.join("table_4.csv")).unwrap();
    assert!(t4.contains("goal-biased-rrt,1.000,16,0.000") && t4.contains("rrt-connect,1.000,16,0.000"), "{t4}");
    // Table 7 has a Total row per map.
    let t7 = std::fs::read_to_string(out.join("table_7.csv")).unwrap();
    assert_eq!(t7.lines().filter(|l| l.contains("Total")).count(), 2, "{t7}");
    // The ANOVA has SPSS's rows.
    let t11 = std::fs::read_to_string(out.join("table_11.md")).unwrap();
    for row in ["Corrected Model", "Intercept", "algorithm * smoother", "Error", "Corrected Total"] {
        assert!(t11.contains(row), "{row} in {t11}");
    }
    // Elimination: the full model is kept beside the final one when a term was dropped, and
    // models.json records every stage.
    let models: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("models.json")).unwrap()).unwrap();
    let stages: Vec<&str> = models.as_array().unwrap().iter().filter(|m| m["table"] == "13").map(|m| m["stage"].as_str().unwrap()).collect();
    assert_eq!(stages[0], "full");
    if stages.len() > 1 {
        assert!(out.join("table_13_full.md").exists());
        assert_eq!(*stages.last().unwrap(), "final");
    }
    assert!(out.join("table_13.md").exists() && out.join("tables.md").exists());
    // Figures: PNG and SVG, with drawn content.
    let figs = dir.path().join("results/figures");
    for f in ["fig_43", "fig_40"] {
        let png = image::open(figs.join(format!("{f}.png"))).unwrap().to_rgb8();
        let coloured = png.pixels().filter(|p| !(p.0[0] == p.0[1] && p.0[1] == p.0[2])).count();
        assert!(coloured > 1000, "{f} has drawn series ({coloured} coloured pixels)");
        assert!(std::fs::read_to_string(figs.join(format!("{f}.svg"))).unwrap().contains("<svg"));
    }
}

#[test]
fn analyze_reads_a_csv_run_and_writes_nothing_on_bad_input() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 2);
    std::fs::create_dir_all(dir.path().join("experiments")).unwrap();
    let res = dir.path().join("results/tiny-study");
    let bin = || Command::new(env!("CARGO_BIN_EXE_reachgrasp"));
    let o = bin().args(["run", study.to_str().unwrap(), "--quiet", "--format", "csv", "--out", res.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(res.join("runs.csv").exists() && res.join("paths.csv").exists() && !res.join("runs.parquet").exists());
    let spec = dir.path().join("tiny-study.toml");
    std::fs::write(&spec, SPEC.replace("EXPERIMENT", study.to_str().unwrap())).unwrap();
    // No --data: the study's runs are found in the format the run wrote; the C-space figure
    // reads paths.csv beside them.
    let o = bin().args(["--root", dir.path().to_str().unwrap(), "analyze", spec.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(res.join("tables/table_4.csv").exists() && res.join("figures/fig_40.svg").exists());
    // Bad input found only when the figures are drawn (the paths file gone): exit 2, one
    // line, and no tables or figures written.
    std::fs::remove_file(res.join("paths.csv")).unwrap();
    let out = dir.path().join("fresh-out");
    let o = bin().args(["analyze", spec.to_str().unwrap(), "--data", res.join("runs.csv").to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("paths.csv") && e.trim_end().lines().count() == 1, "{e}");
    assert!(!out.exists(), "nothing written: {:?}", std::fs::read_dir(&out).map(|d| d.count()));
}

#[test]
fn analyze_rejects_bad_specs() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 1);
    let opts = RunOptions { threads: Some(1), repetitions: None, quiet: true, ..Default::default() };
    let exp: PlanarStudy = runner::load(&study, &opts).unwrap();
    let sweep = runner::sweep(&exp, &opts).unwrap();
    let res = dir.path().join("results");
    runner::write_results(&res, reachgrasp::store::Format::Parquet, &sweep, &runner::metadata(&exp, &opts), 3).unwrap();
    let spec = dir.path().join("bad.toml");
    let run = |text: &str| {
        std::fs::write(&spec, text).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
            .args(["analyze", spec.to_str().unwrap(), "--data", res.join("runs.parquet").to_str().unwrap(), "--out", dir.path().join("t").to_str().unwrap()])
            .output()
            .unwrap();
        (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (code, err) = run("study = \"x\"\n[[models]]\ntable = \"1\"\ntitle = \"t\"\nkind = \"glm\"\nformula = \"pic ~ nosuch\"\nfamily = \"gamma\"\n");
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("nosuch") && err.trim_end().lines().count() == 1, "{err}");
    let (code, err) =
        run("study = \"x\"\n[[models]]\ntable = \"1\"\ntitle = \"t\"\nkind = \"glm\"\nformula = \"planning_time_s ~ algorithm\"\nfamily = \"binomial\"\n");
    assert_eq!(code, Some(2));
    assert!(err.contains("planning_time_s") && err.contains("0/1"), "{err}");
    let (code, err) =
        run("study = \"x\"\n[[models]]\ntable = \"1\"\ntitle = \"t\"\nkind = \"glm\"\nformula = \"algorithm ~ smoother\"\nfamily = \"gaussian\"\n");
    assert_eq!(code, Some(2));
    assert!(err.contains("numeric"), "{err}");
    let (code, err) = run("study = \"x\"\nwobble = 1\n");
    assert_eq!(code, Some(2));
    assert!(err.contains("wobble"), "{err}");
    // Typed kinds: an unknown model or figure kind names its field.
    let (code, err) = run("study = \"x\"\n[[models]]\ntable = \"1\"\ntitle = \"t\"\nkind = \"lasso\"\nformula = \"pic ~ algorithm\"\n");
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("models[0].kind") && err.contains("lasso"), "{err}");
    let (code, err) = run("study = \"x\"\n[[figures]]\nfigure = \"9\"\ntitle = \"t\"\nkind = \"pie\"\n");
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("figures[0].kind") && err.contains("pie"), "{err}");
    // Numbers out of range.
    let (code, err) = run("study = \"x\"\n[[models]]\ntable = \"1\"\ntitle = \"t\"\nkind = \"glm\"\nformula = \"pic ~ algorithm\"\nn_agq = 0\n");
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("models[1].n_agq"), "{err}");
}

#[test]
fn progress_figure_draws_the_anytime_curves_beside_the_reference_level() {
    // rrt-star beside rrt-connect on the tiny maps with an iteration budget of 1,500: the
    // sweep's progress table goes to progress.parquet, and a `progress` figure draws rrt-star's
    // median best length over time and rrt-connect's smoothed length as a level line.
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 3);
    let text = std::fs::read_to_string(&study)
        .unwrap()
        .replace("max_iterations = 20000", "max_iterations = 1500")
        .replace(r#"["goal-biased-rrt", "rrt-connect"]"#, r#"["rrt-connect", "rrt-star"]"#);
    std::fs::write(&study, text).unwrap();
    let opts = RunOptions { threads: Some(2), repetitions: None, quiet: true, ..Default::default() };
    let exp: PlanarStudy = runner::load(&study, &opts).unwrap();
    let sweep = runner::sweep(&exp, &opts).unwrap();
    let star: Vec<u64> = sweep.rows.iter().filter(|r| r.core.algorithm == "rrt-star").map(|r| r.core.trial).collect();
    assert!(!sweep.progress.is_empty() && sweep.progress.iter().all(|g| star.contains(&g.trial)), "only rrt-star records progress");
    let res = dir.path().join("results");
    runner::write_results(&res, reachgrasp::store::Format::Parquet, &sweep, &runner::metadata(&exp, &opts), 3).unwrap();
    let back = reachgrasp::store::ProgressRow::from_dataframe(&reachgrasp::store::read_parquet(&res.join("progress.parquet")).unwrap()).unwrap();
    assert_eq!(back, sweep.progress, "progress.parquet reads back as written");
    let spec = dir.path().join("tiny-study.toml");
    let figure = "study = \"tiny-study\"\n[[figures]]\nfigure = \"P\"\ntitle = \"Best length\"\nkind = \"progress\"\nresponse = \"best_length_deg\"\nreference = \"path_length_deg\"\nseries = [\"algorithm\"]\nfilters = ['smoother == \"triple\"']\n";
    std::fs::write(&spec, figure).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .args(["analyze", spec.to_str().unwrap(), "--data", res.join("runs.parquet").to_str().unwrap(), "--out", res.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(res.join("figures/fig_P.svg")).unwrap();
    assert!(svg.contains("rrt-star") && svg.contains("rrt-connect (path_length_deg)"), "both series in the legend");
    let png = image::open(res.join("figures/fig_P.png")).unwrap().to_rgb8();
    assert!(png.pixels().filter(|p| !(p.0[0] == p.0[1] && p.0[1] == p.0[2])).count() > 1000, "drawn lines");
}
