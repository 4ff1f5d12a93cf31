//! `reachgrasp scene render`: a 3D scene drawn with the arm, under a temporary name and
//! renamed when complete.

use std::path::PathBuf;

use crate::base::fs::produce_atomically;
use crate::base::{InputError, Layout, Result};
use crate::plots::scene_render;
use crate::runner::scene::PlanningScene;

/// Draws scene `scene` (a name or a file) with the arm at `config` (degrees; default the
/// scene's q_init) and `target` (default every target) into `out` (default
/// `results/scenes/<name>[-<target>].png`); returns the file written.
pub fn render_scene_file(layout: &Layout, scene: &str, config: &[f64], target: Option<&str>, out: Option<PathBuf>) -> Result<PathBuf> {
    let path = layout.scene(scene);
    let ps = PlanningScene::load(layout, &path)?;
    let s = &ps.file;
    let q = if config.is_empty() { s.q_init_deg.clone() } else { config.to_vec() };
    if q.len() != ps.arm.dof() {
        return Err(InputError::flag("--config", format!("needs {} joint angles, got {}", ps.arm.dof(), q.len())).into());
    }
    if let Some(bad) = q.iter().find(|v| !v.is_finite()) {
        return Err(InputError::flag("--config", format!("joint angles must be finite, got {bad}")).into());
    }
    let chosen: Vec<usize> = match target {
        None => (0..s.targets.len()).collect(),
        Some(t) => {
            vec![s.targets.iter().position(|x| x.name == t).ok_or_else(|| InputError::flag("--target", format!("no target `{t}` in {}", path.display())))?]
        }
    };
    let targets: Vec<[f64; 3]> = chosen.iter().flat_map(|&i| ps.clouds.targets[i].iter().copied()).collect();
    let stem = match target {
        Some(t) => format!("{}-{t}", s.name),
        None => s.name.clone(),
    };
    let out = out.unwrap_or_else(|| layout.scene_renders().join(format!("{stem}.png")));
    let view = scene_render::SceneView {
        title: format!(
            "{}{} — {} obstacle points, arm at [{}] deg",
            s.name,
            target.map(|t| format!(" / {t}")).unwrap_or_default(),
            ps.clouds.obstacles.len(),
            q.iter().map(|v| format!("{v:.0}")).collect::<Vec<_>>().join(", ")
        ),
        obstacles: &ps.clouds.obstacles,
        targets: &targets,
        arm: ps.arm.polyline(&q),
        lo: s.workspace_min,
        hi: s.workspace_max,
        unit: s.unit.clone(),
        paths: Vec::new(),
        series_names: Vec::new(),
    };
    produce_atomically(&out, |tmp| scene_render::render_scene(&view, tmp))?;
    Ok(out)
}
