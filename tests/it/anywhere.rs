//! Every command works from any subfolder of a tree, and from anywhere with `--root` or
//! REACHGRASP_ROOT: paths inside experiment, spec and regress files resolve against the
//! tree's root, never the working folder. A copy of the tree's data (experiments/,
//! analysis/, the reconstruction notes) in a temporary folder runs the smoothing study,
//! analyses it, draws it, checks it against a baseline of its own and reproduces it.

use std::path::Path;
use std::process::{Command, Output};

use crate::common;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let (src, dst) = (e.path(), to.join(e.file_name()));
        if src.is_dir() {
            copy_dir(&src, &dst);
        } else {
            std::fs::copy(&src, &dst).unwrap();
        }
    }
}

/// The binary in `cwd`, with a stand-in three.js for the viewer (no npm).
fn run(cwd: &Path, three: &Path, args: &[&str]) -> Output {
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .current_dir(cwd)
        .env_remove("REACHGRASP_ROOT")
        .env_remove("REACHGRASP_MODEL_CACHE")
        .env("REACHGRASP_VIEWER_DIR", three)
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{args:?} in {}: {}", cwd.display(), String::from_utf8_lossy(&o.stderr));
    o
}

#[test]
fn analyze_reproduce_view_and_regress_work_from_a_subfolder_and_from_outside() {
    let dir = common::tempdir();
    let tree = dir.path().join("tree");
    copy_dir(&root().join("experiments"), &tree.join("experiments"));
    copy_dir(&root().join("analysis"), &tree.join("analysis"));
    std::fs::create_dir_all(tree.join("docs/notes")).unwrap();
    std::fs::copy(root().join("docs/RECONSTRUCTION.md"), tree.join("docs/RECONSTRUCTION.md")).unwrap();
    let (sub, outside) = (tree.join("docs/notes"), dir.path().to_path_buf());
    let three = common::stand_in_three(dir.path());
    let tree_s = tree.to_str().unwrap();
    let res = tree.join("results/smoothing-study");

    // run and analyze from a subfolder: the spec's data and its C-space figure's experiment
    // file are found under the tree's root.
    run(&sub, &three, &["run", "../../experiments/smoothing-study.toml", "--quiet"]);
    assert!(res.join("runs.parquet").is_file());
    let o = run(&sub, &three, &["analyze", "smoothing-study"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("figures"), "{}", String::from_utf8_lossy(&o.stdout));
    assert!(res.join("figures/fig_40.png").is_file() && res.join("tables/table_4.md").is_file());
    // The provenance names the runs file by its SHA-256 and the rows the tables describe.
    let prov: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(res.join("tables/provenance.json")).unwrap()).unwrap();
    use sha2::Digest;
    let sha: String = sha2::Sha256::digest(std::fs::read(res.join("runs.parquet")).unwrap()).iter().map(|b| format!("{b:02x}")).collect();
    assert_eq!(prov["data_sha256"], sha.as_str());
    assert_eq!((prov["rows"].as_u64(), prov["rows_after_filters"].as_u64()), (Some(560), Some(440)));
    let md = std::fs::read_to_string(res.join("tables/tables.md")).unwrap();
    assert!(md.contains("(560 rows; 440 after the spec's filters") && md.contains(&sha), "{}", &md[..400.min(md.len())]);

    // ... and from outside the tree, with --root and with REACHGRASP_ROOT.
    std::fs::remove_dir_all(res.join("figures")).unwrap();
    run(&outside, &three, &["--root", tree_s, "analyze", "smoothing-study"]);
    assert!(res.join("figures/fig_40.png").is_file());
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .current_dir(&outside)
        .env("REACHGRASP_ROOT", &tree)
        .args(["analyze", "smoothing-study"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // view: the run recorded its experiment file relative to the subfolder; from outside
    // with --root it is found in the tree's experiments/, and with the file gone the stored
    // text stands for it.
    let runs = res.join("runs.parquet");
    let key = {
        let rows: Vec<reachgrasp::runner::planar::RunRow> = reachgrasp::runner::read_rows(&runs).unwrap();
        rows.iter().find(|r| r.core.success).unwrap().core.trial_key.clone()
    };
    let json = dir.path().join("view.json");
    let view = |cwd: &Path, root: Option<&str>| {
        let mut args = root.map(|r| vec!["--root", r]).unwrap_or_default();
        args.extend(["view", runs.to_str().unwrap(), "--trial", &key, "--json", "--out", json.to_str().unwrap()]);
        let _ = std::fs::remove_file(&json);
        run(cwd, &three, &args);
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(v[0]["key"], key.as_str());
    };
    view(&sub, None);
    view(&outside, Some(tree_s));
    let exp = tree.join("experiments/smoothing-study.toml");
    let kept = dir.path().join("smoothing-study.toml.kept");
    std::fs::rename(&exp, &kept).unwrap();
    view(&outside, Some(tree_s));
    std::fs::rename(&kept, &exp).unwrap();

    // regress: the tree's own configuration and baselines, from the subfolder and outside.
    let baselines = tree.join("tests/baselines");
    std::fs::create_dir_all(&baselines).unwrap();
    let cfg = "alpha = 0.01\nmin_effect_ks = 0.1\nmin_effect_rate = 0.05\nmin_samples = 5\ncheck_seed = 1\n\n[[studies]]\nname = \"smoothing-study\"\nexperiment = \"experiments/smoothing-study.toml\"\nrepetitions = 5\ncells = [[\"algorithm\", \"smoother\"]]\ncontinuous = [\"cd_calls_planning\", \"path_length_deg\"]\nrates = [\"success\"]\n";
    std::fs::write(baselines.join("regress.toml"), cfg).unwrap();
    run(&sub, &three, &["regress", "--update-baseline", "--quiet"]);
    assert!(baselines.join("smoothing-study.parquet").is_file());
    run(&outside, &three, &["--root", tree_s, "regress", "--quiet"]);
    assert!(tree.join("results/regress/smoothing-study.md").is_file());

    // reproduce, one study, from the subfolder: its report in the tree's results/.
    let o = run(&sub, &three, &["reproduce", "--study", "smoothing-study"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("smoothing-study: 560 rows"), "{out}");
    assert!(!out.contains("home-env:"), "only the study asked for: {out}");
    // A report of the smoothing study learns no grasp model (the other studies' goals are
    // judged only when those studies are run).
    assert!(!tree.join("results/grasp-models").exists() && !tree.join("results/grasp-maps").exists(), "no model learned");
    let html = std::fs::read_to_string(tree.join("results/report/index.html")).unwrap();
    assert!(html.contains("Appendix: what we chose where the thesis is silent"));
    // An unknown study is bad input naming the known ones.
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp")).current_dir(&sub).args(["reproduce", "--study", "smoothing"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--study: unknown study `smoothing` (known: smoothing-study,"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
