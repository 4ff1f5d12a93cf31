//! The regression check end to end on the smoothing study at its own size (560 plans, about
//! a second): a baseline, a check with another seed that passes, a changed setting that fails
//! naming the metric, and bad input refused with exit code 2.

use std::path::Path;
use std::process::Command;

use crate::common;

/// A configuration in `dir` checking the repository's smoothing study (10 repetitions, its
/// own design) with the committed thresholds.
fn config(dir: &Path) -> std::path::PathBuf {
    let text = r#"
alpha = 0.01
min_effect_ks = 0.1
min_effect_rate = 0.05
min_samples = 5
check_seed = 1

[[studies]]
name = "smoothing-study"
experiment = "experiments/smoothing-study.toml"
cells = [["algorithm", "smoother", "level_name"], ["algorithm", "smoother"]]
continuous = ["cd_calls_planning", "iterations", "nodes", "cd_calls_smoothing", "path_length_deg", "pic"]
rates = ["success", "is_los"]
"#;
    let p = dir.join("regress.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn regress(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp")).arg("regress").arg("--quiet").args(args).output().unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

#[test]
fn baseline_then_another_seed_passes_and_a_doubled_step_fails_naming_the_metric() {
    let dir = common::tempdir();
    let cfg = config(dir.path());
    let (cfg_s, out) = (cfg.to_str().unwrap(), dir.path().join("reports"));
    let out_s = out.to_str().unwrap();
    let (code, stdout, err) = regress(&["--config", cfg_s, "--update-baseline"]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("smoothing-study: baseline of 560 rows (seed 20150601"), "{stdout}");
    let prov: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("smoothing-study.provenance.json")).unwrap()).unwrap();
    assert_eq!((prov["master_seed"].as_u64(), prov["rows"].as_u64()), (Some(20150601), Some(560)));

    let (code, stdout, err) = regress(&["--config", cfg_s, "--out", out_s]);
    assert_eq!(code, 0, "unchanged code, other seed: {stdout}{err}");
    assert!(stdout.contains("smoothing-study: PASS — 128 tests"), "{stdout}");
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("smoothing-study.json")).unwrap()).unwrap();
    assert_eq!(report["check_seed"].as_u64(), Some(1));
    assert_eq!(report["comparisons"].as_array().unwrap().len(), 16 * 8);
    assert!(std::fs::read_to_string(out.join("smoothing-study.md")).unwrap().contains("| metric | cell |"));

    // ε doubled through the experiment's settings: fewer, longer extensions.
    let (code, stdout, err) = regress(&["--config", cfg_s, "--out", out_s, "--set", "planner.epsilon_deg=20.0"]);
    assert_eq!(code, 1, "{stdout}{err}");
    assert!(stdout.contains("smoothing-study: FAIL"), "{stdout}");
    assert!(err.starts_with("error: regress: distributions shifted: smoothing-study: nodes [algorithm="), "{err}");
    assert!(err.contains("nodes [algorithm=rrt-connect, smoother=triple]"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");

    // The same change as a named perturbation, applied to the studies it lists.
    let pert = dir.path().join("perturbations.toml");
    std::fs::write(
        &pert,
        "false_alarm_study = \"smoothing-study\"\nfalse_alarm_seeds = 2\n[[perturbations]]\nname = \"eps\"\ndescription = \"epsilon doubled\"\nstudies = [\"smoothing-study\"]\nset = { \"planner.epsilon_deg\" = 20.0 }\n",
    )
    .unwrap();
    let pert_s = pert.to_str().unwrap();
    let (code, stdout, err) = regress(&["--config", cfg_s, "--out", out_s, "--perturbations", pert_s, "--perturb", "eps"]);
    assert_eq!(code, 1, "{stdout}{err}");
    assert!(stdout.contains("settings changed: planner.epsilon_deg=20.0"), "{stdout}");
    let (code, _, err) = regress(&["--config", cfg_s, "--out", out_s, "--perturbations", pert_s, "--perturb", "nope"]);
    assert_eq!(code, 2);
    assert!(err.contains("--perturb") && err.contains("unknown perturbation `nope` (known: eps)"), "{err}");
}

#[test]
fn bad_input_is_refused_with_exit_code_2() {
    let dir = common::tempdir();
    let cfg = config(dir.path());
    let cfg_s = cfg.to_str().unwrap();
    // No baseline yet.
    let (code, _, err) = regress(&["--config", cfg_s]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("smoothing-study.parquet") && err.contains("--update-baseline"), "{err}");
    let (code, _, err) = regress(&["--config", cfg_s, "--study", "nope"]);
    assert_eq!(code, 2);
    assert!(err.contains("--study") && err.contains("unknown study `nope`"), "{err}");
    std::fs::write(&cfg, std::fs::read_to_string(&cfg).unwrap().replace("alpha = 0.01", "alpha = 1.5")).unwrap();
    let (code, _, err) = regress(&["--config", cfg_s]);
    assert_eq!(code, 2);
    assert!(err.contains("regress.toml") && err.contains("alpha"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

#[test]
fn the_baselines_seed_and_unknown_settings_are_refused() {
    let dir = common::tempdir();
    let cfg = config(dir.path());
    let cfg_s = cfg.to_str().unwrap();
    // A one-repetition design keeps this quick; the refusals come before any comparison.
    std::fs::write(&cfg, std::fs::read_to_string(&cfg).unwrap().replace("experiment = ", "repetitions = 1\nexperiment = ")).unwrap();
    assert_eq!(regress(&["--config", cfg_s, "--update-baseline"]).0, 0);
    let (code, _, err) = regress(&["--config", cfg_s, "--seed", "20150601"]);
    assert_eq!(code, 2);
    assert!(err.contains("--seed") && err.contains("baseline's master seed"), "{err}");
    let (code, _, err) = regress(&["--config", cfg_s, "--set", "planner.nonsense=1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("smoothing-study.toml") && err.contains("nonsense"), "{err}");
}
