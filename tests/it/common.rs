//! Helpers shared by the integration tests: small worlds written to temporary folders.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use reachgrasp::world::bitmap::Rect;
use reachgrasp::world::{DensityLevel, MapFile, OccupancyMap};

/// A 200 × 200 map with a vertical wall at x ∈ [172, 178) and a gap at y ∈ [gap_lo, gap_hi).
/// Only the last link (the wrist reaches x ≤ 170) can pass it, and only through the gap.
pub fn wall_with_gap(gap_lo: u32, gap_hi: u32) -> OccupancyMap {
    let mut m = OccupancyMap::empty(200, 200);
    m.fill_rect(Rect { x0: 172, y0: 0, x1: 178, y1: gap_lo });
    m.fill_rect(Rect { x0: 172, y0: gap_hi, x1: 178, y1: 200 });
    m
}

/// The small arm used by the tests: base (100, 100), links 40 + 30 + 20.
pub const ARM: &str = r#"
[world.arm]
base = [100.0, 100.0]
link_lengths = [40.0, 30.0, 20.0]
joint_ranges_deg = [[-180.0, 180.0], [-170.0, 170.0], [-170.0, 170.0]]
"#;

/// Writes map `id` (PNG + TOML) into `dir`.
pub fn write_map(dir: &Path, id: i64, grid: &OccupancyMap, q_init: [f64; 3], q_goal: [f64; 3]) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let spec = MapFile {
        id,
        level: DensityLevel::Low,
        image: format!("map_{id:02}.png"),
        q_init_deg: q_init.to_vec(),
        q_goal_deg: q_goal.to_vec(),
        density: grid.density(),
        bug_trap: false,
        note: String::new(),
        obstacles: vec![],
    };
    grid.save_png(&dir.join(&spec.image)).unwrap();
    let p = dir.join(format!("map_{id:02}.toml"));
    std::fs::write(&p, toml::to_string(&spec).unwrap()).unwrap();
    p
}

/// An experiment file over maps 1..=n in `dir/maps`, with the given repetitions.
pub fn experiment_text(name: &str, maps: &[i64], repetitions: u32) -> String {
    let maps: Vec<String> = maps.iter().map(|m| m.to_string()).collect();
    format!(
        r#"[study]
name = "{name}"
master_seed = 42

[world]
kind = "planar-arm"
maps_dir = "maps"
{ARM}
[planner]
epsilon_deg = 10.0
goal_bias = 0.1
max_iterations = 20000
time_limit_s = 60.0
resolution_deg = 2.0

[smoothing]
methods = ["classical", "triple"]
triple_k = 16

[[blocks]]
name = "main"
repetitions = {repetitions}
factors.algorithm = ["goal-biased-rrt", "rrt-connect"]
factors.map = [{}]
"#,
        maps.join(", ")
    )
}

/// A temporary study: an empty map 1 and a wall-with-gap map 2.
pub fn small_study(dir: &Path, repetitions: u32) -> PathBuf {
    let maps = dir.join("maps");
    // Start reaching left, goal reaching right through the gap (the tip at x = 190).
    write_map(&maps, 1, &OccupancyMap::empty(200, 200), [180.0, 0.0, 0.0], [0.0, 0.0, 0.0]);
    write_map(&maps, 2, &wall_with_gap(70, 130), [180.0, 0.0, 0.0], [0.0, 0.0, 0.0]);
    let p = dir.join("study.toml");
    std::fs::write(&p, experiment_text("tiny-study", &[1, 2], repetitions)).unwrap();
    p
}

/// A folder under the system temp dir, unique per call, removed (with its contents) on drop.
/// Written here rather than taken from `tempfile`: that dev-dependency turned on features of
/// crates the binary shares with polars, so `cargo test` rebuilt polars.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A fresh, empty temporary folder.
pub fn tempdir() -> TempDir {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let p = std::env::temp_dir().join(format!("reachgrasp-test-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    TempDir(p)
}

/// A stand-in for the pinned three.js npm package under `dir/three` (no npm in tests): the
/// viewer inlines whatever the folder holds, here `REVISION = 'stand-in'` and an empty
/// `OrbitControls`. Point `REACHGRASP_VIEWER_DIR` at the returned folder.
pub fn stand_in_three(dir: &Path) -> PathBuf {
    let three = dir.join("three");
    let pkg = three.join("node_modules/three");
    std::fs::create_dir_all(pkg.join("build")).unwrap();
    std::fs::create_dir_all(pkg.join("examples/jsm/controls")).unwrap();
    std::fs::write(pkg.join("package.json"), format!("{{\"version\":\"{}\"}}", reachgrasp::report::viewer::THREE_VERSION)).unwrap();
    std::fs::write(pkg.join("build/three.module.min.js"), "export const REVISION = 'stand-in';").unwrap();
    std::fs::write(pkg.join("examples/jsm/controls/OrbitControls.js"), "export class OrbitControls {}").unwrap();
    three
}

/// The folder `.ci/fetch-vamp` downloads VAMP's Panda resources into (`REACHGRASP_VAMP_DIR`,
/// default `~/.cache/reachgrasp-vamp/0.6.4`), which the URDF and MoveIt tests read.
pub fn vamp_dir() -> PathBuf {
    std::env::var_os("REACHGRASP_VAMP_DIR").map(PathBuf::from).unwrap_or_else(|| {
        let home = std::env::var_os("HOME").map(PathBuf::from).unwrap_or_else(std::env::temp_dir);
        home.join(".cache").join("reachgrasp-vamp").join("0.6.4")
    })
}
