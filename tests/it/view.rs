//! `reachgrasp view`: trials re-run with their trees recorded and drawn from the harness's own
//! kinematics, as JSON and as a page with three.js inlined.

use std::io::Read as _;
use std::path::Path;
use std::process::Command;

use base64::Engine as _;
use reachgrasp::runner::planar::RunRow;
use reachgrasp::world::PlanarArm;
use serde_json::Value;

use crate::common;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
}

/// The tiny planar study run into `dir/out`; its runs file.
fn planar_runs(dir: &Path) -> std::path::PathBuf {
    let exp = common::small_study(dir, 2);
    let o = bin().current_dir(dir).args(["run", exp.to_str().unwrap(), "--quiet", "--out", "out"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    dir.join("out/runs.parquet")
}

fn view_json(dir: &Path, runs: &Path, keys: &[&str]) -> Vec<Value> {
    let out = dir.join("view.json");
    let mut c = bin();
    c.current_dir(dir).arg("view").arg(runs).args(["--json", "--out"]).arg(&out);
    for k in keys {
        c.args(["--trial", k]);
    }
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice::<Vec<Value>>(&std::fs::read(&out).unwrap()).unwrap()
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn a_planar_trial_is_rerun_with_its_trees_and_drawn_from_its_kinematics() {
    let dir = common::tempdir();
    let runs = planar_runs(dir.path());
    let rows: Vec<RunRow> = reachgrasp::runner::read_rows(&runs).unwrap();
    let row =
        rows.iter().find(|r| r.core.trial_key.contains("map=2") && r.core.algorithm == "rrt-connect" && r.success).expect("a solved trial through the gap");
    let views = view_json(dir.path(), &runs, &[&row.core.trial_key]);
    assert_eq!(views.len(), 1);
    let v = &views[0];
    assert_eq!(v["key"], row.core.trial_key.as_str());
    assert_eq!(v["planar"], true);
    assert_eq!(v["unit"], "px");
    // The re-run is the stored trial: same status, iterations, nodes, CD calls.
    assert_eq!(v["rerun_differs"].as_array().unwrap().len(), 0, "{}", v["rerun_differs"]);
    assert_eq!((v["scene"]["map"]["width"].as_u64(), v["scene"]["map"]["height"].as_u64()), (Some(200), Some(200)));
    // Both trees, their sizes the row's, every non-root node an edge.
    let trees = v["trees"].as_array().unwrap();
    assert_eq!(trees.len(), 2);
    assert_eq!(trees[0]["nodes"].as_u64(), Some(row.core.nodes_start_tree));
    assert_eq!(trees[1]["nodes"].as_u64(), Some(row.core.nodes_goal_tree));
    for t in trees {
        assert_eq!(t["drawn"].as_u64(), Some(t["nodes"].as_u64().unwrap() - 1));
        assert_eq!(t["segments"].as_array().unwrap().len() as u64, 6 * t["drawn"].as_u64().unwrap());
    }
    // One motion per smoother of the trial (one: the design is independent; the raw path is
    // a trace); each frame poses the 3 links.
    let motions = v["motions"].as_array().unwrap();
    let names: Vec<&str> = motions.iter().map(|m| m["name"].as_str().unwrap()).collect();
    assert_eq!(names, [format!("smoothed ({})", row.core.smoother).as_str()]);
    let traces: Vec<&str> = v["traces"].as_array().unwrap().iter().map(|t| t["name"].as_str().unwrap()).collect();
    assert_eq!(traces, [format!("TCP, smoothed ({})", row.core.smoother).as_str(), "TCP, raw path"]);
    assert_eq!(v["links"].as_u64(), Some(3));
    let arm =
        PlanarArm { base: [100.0, 100.0], link_lengths: vec![40.0, 30.0, 20.0], joint_ranges_deg: vec![[-180.0, 180.0], [-170.0, 170.0], [-170.0, 170.0]] };
    for m in motions {
        let times = nums(&m["times"]);
        let a = &m["arms"][0];
        assert_eq!(a["poses"].as_array().unwrap().len(), times.len() * 3 * 7);
        assert!(times.windows(2).all(|w| w[0] <= w[1]) && times[0] == 0.0);
        // The TCP trail runs from the start's tip to the goal's (map 2: q_init, q_goal).
        let tcp = nums(&a["tcp"]);
        let (start, goal) = (arm.forward(&[180.0, 0.0, 0.0]), arm.forward(&[0.0, 0.0, 0.0]));
        let near = |p: &[f64], q: [f64; 2]| (p[0] - q[0]).abs() < 0.06 && (p[1] - q[1]).abs() < 0.06 && p[2] == 0.0;
        assert!(near(&tcp[..3], start[3]) && near(&tcp[tcp.len() - 3..], goal[3]), "{:?} .. {:?}", &tcp[..3], &tcp[tcp.len() - 3..]);
        // Link 1's frame stands at the base at every frame.
        let poses = nums(&a["poses"]);
        assert!(poses.chunks(21).all(|f| f[0] == 100.0 && f[1] == 100.0));
    }
    let markers: Vec<&str> = v["markers"].as_array().unwrap().iter().map(|m| m["name"].as_str().unwrap()).collect();
    assert_eq!(markers, ["start", "goal"]);
}

#[test]
fn without_keys_the_median_and_the_slowest_plan_are_drawn_and_an_unknown_key_is_refused() {
    let dir = common::tempdir();
    let runs = planar_runs(dir.path());
    let views = view_json(dir.path(), &runs, &[]);
    let labels: Vec<&str> = views.iter().map(|v| v["label"].as_str().unwrap()).collect();
    assert!(!labels.is_empty() && labels.len() <= 2, "{labels:?}");
    assert!(labels[0].starts_with("median plan (") && labels.iter().any(|l| l.contains("slowest plan (")), "{labels:?}");
    // Bad input: one line naming the flag, exit 2, nothing written.
    let out = dir.path().join("bad.json");
    let o = bin().current_dir(dir.path()).arg("view").arg(&runs).args(["--trial", "block=main;rep=99", "--json", "--out"]).arg(&out).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("--trial") && e.contains("block=main;rep=99"), "{e}");
    assert!(!out.exists());
}

#[test]
fn the_page_inlines_three_js_and_carries_the_trials_it_was_asked_for() {
    let dir = common::tempdir();
    let runs = planar_runs(dir.path());
    // A stand-in for the npm package: the page inlines whatever the pinned folder holds.
    let three = common::stand_in_three(dir.path());
    let page = dir.path().join("view.html");
    let o = bin().current_dir(dir.path()).env("REACHGRASP_VIEWER_DIR", &three).arg("view").arg(&runs).arg("--out").arg(&page).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(&page).unwrap();
    let b64 = |s: &str| base64::engine::general_purpose::STANDARD.encode(s);
    assert!(html.contains(&format!("\"three\":\"data:text/javascript;base64,{}\"", b64("export const REVISION = 'stand-in';"))));
    assert!(html.contains(&format!("\"three/addons/controls/OrbitControls.js\":\"data:text/javascript;base64,{}\"", b64("export class OrbitControls {}"))));
    assert!(
        html.contains("<div class=\"rgv\" data-trials=\"rgv-trials\"></div>")
            && html.contains("import { OrbitControls } from 'three/addons/controls/OrbitControls.js';")
    );
    // Nothing is fetched when the page is opened.
    assert!(!html.contains("http://") && !html.contains("https://") && !html.contains(" src=\""), "the page refers to something outside it");
    // The data is the JSON `--json` writes, gzipped.
    let start = html.find("<script type=\"application/gzip+base64\" id=\"rgv-trials\">").unwrap();
    let body = &html[start..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</script>").unwrap()];
    let gz = base64::engine::general_purpose::STANDARD.decode(body).unwrap();
    let mut json = String::new();
    flate2::read::GzDecoder::new(&gz[..]).read_to_string(&mut json).unwrap();
    let mut payload: Value = serde_json::from_str(&json).unwrap();
    // Each scene once: the trials name theirs by index.
    let scenes = payload["scenes"].as_array().unwrap().clone();
    let maps: std::collections::BTreeSet<&str> =
        payload["trials"].as_array().unwrap().iter().map(|t| t["key"].as_str().unwrap().split(';').find(|f| f.starts_with("map=")).unwrap()).collect();
    assert_eq!(scenes.len(), maps.len(), "one scene per map drawn");
    assert!(scenes.iter().all(|s| s["map"]["width"] == 200));
    let inline: Vec<Value> = payload["trials"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .map(|t| {
            let k = t["scene"].as_u64().unwrap() as usize;
            t["scene"] = scenes[k].clone();
            t.clone()
        })
        .collect();
    let mut written = view_json(dir.path(), &runs, &[]);
    // The re-runs differ in their wall-clock facts only.
    let strip = |vs: &mut Vec<Value>| vs.iter_mut().for_each(|v| v["facts"] = Value::Null);
    let mut inline = inline;
    strip(&mut inline);
    strip(&mut written);
    assert_eq!(inline.len(), written.len());
    for (a, b) in inline.iter().zip(&written) {
        for (k, x) in a.as_object().unwrap() {
            assert!(x == &b[k], "trial {}: `{k}` differs between the page and --json", a["key"]);
        }
    }
}
