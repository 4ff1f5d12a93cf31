//! `reachgrasp maps render`: the planar maps drawn with the arm at start and goal, each
//! under a temporary name and renamed when complete.

use std::path::{Path, PathBuf};

use crate::base::fs::produce_atomically;
use crate::base::Result;
use crate::plots::map_render;
use crate::runner::planar::{load_map, map_path, maps_dir, read_planar};

/// Draws `maps` (default every map of the experiment) with the experiment's arm at q_init
/// and q_goal into `out`; returns the files written.
pub fn render_maps(exp_path: &Path, maps: &[PathBuf], out: &Path) -> Result<Vec<PathBuf>> {
    let exp = read_planar(exp_path)?;
    let arm = &exp.file.world.arm;
    let list: Vec<PathBuf> = if maps.is_empty() {
        let dir = maps_dir(exp_path, &exp.file.world);
        (1..=12).map(|i| map_path(&dir, i)).filter(|p| p.exists()).collect()
    } else {
        maps.to_vec()
    };
    let mut written = Vec::new();
    for mp in list {
        let (m, _) = load_map(&mp, arm)?;
        let name = mp.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "map".into());
        let target = out.join(format!("{name}.png"));
        produce_atomically(&target, |tmp| map_render::render_map(&m.grid, arm, &m.spec.q_init_deg, &m.spec.q_goal_deg, tmp))?;
        written.push(target);
    }
    Ok(written)
}
