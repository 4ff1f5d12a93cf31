//! Drawings of the worlds: a 3D scene with the arm (`reachgrasp scene render`) and the
//! planar maps with the arm at start and goal (`reachgrasp maps render`). Each image is
//! drawn under a temporary name and renamed when complete.

use std::path::{Path, PathBuf};

use crate::base::fs::produce_atomically;
use crate::base::{InputError, Layout, Result};
use crate::collision::PlanarArmChecker;
use crate::plots::{map_render, scene_render};
use crate::robot::ik::IkSolver;
use crate::robot::{pose, SerialChain};
use crate::runner::planar::{map_path, maps_dir, read_planar, validate_endpoints};
use crate::runner::scene::PlanningScene;
use crate::world::MapFile;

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
        let m = MapFile::load(&mp)?;
        let checker = PlanarArmChecker::new(arm.clone(), m.grid.clone());
        validate_endpoints(&m, &checker)?;
        let name = mp.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "map".into());
        let target = out.join(format!("{name}.png"));
        produce_atomically(&target, |tmp| map_render::render_map(&m.grid, arm, &m.spec.q_init_deg, &m.spec.q_goal_deg, tmp))?;
        written.push(target);
    }
    Ok(written)
}

/// Output for standard output and notes for standard error.
#[derive(Debug, Clone, Default)]
pub struct Printed {
    /// The result lines.
    pub out: String,
    /// Notes about them.
    pub err: String,
}

impl Printed {
    /// Prints both streams.
    pub fn print(&self) {
        print!("{}", self.out);
        eprint!("{}", self.err);
    }
}

fn finite(flag: &str, v: &[f64]) -> Result<(), InputError> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(bad) => Err(InputError::flag(flag, format!("values must be finite, got {bad}"))),
        None => Ok(()),
    }
}

/// TCP pose of `robot` at joint angles `q` (degrees): position, then the rotation matrix
/// row by row; a note when `q` is outside the joint limits.
pub fn forward_kinematics(layout: &Layout, robot: &str, q: &[f64]) -> Result<Printed> {
    let chain = SerialChain::by_name(layout, robot)?;
    if q.len() != chain.dof() {
        return Err(InputError::flag("q", format!("{robot} has {} joints, got {} angles", chain.dof(), q.len())).into());
    }
    finite("q", q)?;
    let qr: Vec<f64> = q.iter().map(|v| v.to_radians()).collect();
    let t = chain.tcp(&qr);
    let p = t.translation.vector;
    let mut out = format!("{:.6} {:.6} {:.6}\n", p.x, p.y, p.z);
    for row in SerialChain::rotation_rows(&t) {
        out += &format!("{:.9} {:.9} {:.9}\n", row[0], row[1], row[2]);
    }
    let err = if chain.within_limits(&qr) { String::new() } else { "note: the configuration is outside the joint limits\n".into() };
    Ok(Printed { out, err })
}

/// Every IK solution of `robot` within its limits (degrees, one per line) for the TCP pose
/// x y z rx ry rz (degrees; extrinsic roll-pitch-yaw).
pub fn inverse_kinematics(layout: &Layout, robot: &str, p: &[f64]) -> Result<Printed> {
    let chain = SerialChain::by_name(layout, robot)?;
    if p.len() != 6 {
        return Err(InputError::flag("pose", format!("needs x y z rx ry rz, got {} values", p.len())).into());
    }
    finite("pose", p)?;
    let solver = IkSolver::new(&chain).map_err(|e| InputError::flag("robot", e.to_string()))?;
    let t = pose([p[0], p[1], p[2]], [p[3].to_radians(), p[4].to_radians(), p[5].to_radians()]);
    let sols = solver.solve(&t);
    let mut out = String::new();
    for s in &sols {
        out += &s.iter().map(|v| format!("{:.6}", v.to_degrees())).collect::<Vec<_>>().join(" ");
        out += "\n";
    }
    Ok(Printed { out, err: format!("{} solution(s) within limits\n", sols.len()) })
}
