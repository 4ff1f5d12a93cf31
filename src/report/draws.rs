//! How good each sampler's goals are: GR-RRT's and GR-RRT-all's seeded draws from an
//! object's grasp regions compared over its graspability map, their figure, and the goals
//! the report's "Beyond the thesis" judges them on. `reachgrasp learn` prints them too
//! (`crate::ops::learn`).

use crate::base::{Layout, Result};
use crate::grasp::informed;
use crate::grasp::learn::{draw_quality, DrawQuality};
use crate::grasp::model::{GraspModel, MapRow};
use crate::grasp::object::GraspObject;
use crate::plots::grasp_figures;
use crate::store::models::{load_or_learn, Learned};

/// Seeded draws from all regions (GR-RRT) and all WGRs (IKBiRRT) in the sampler shares.
pub const DRAWS_PER_SAMPLER: usize = 4000;
/// Seed of those draws (fixed, so the report is the same on every run).
pub const DIAGNOSTIC_SEED: u64 = 7;
/// GR-RRT's and GR-RRT-all's region draws side by side ([`DRAWS_PER_SAMPLER`] of each, seed
/// [`DIAGNOSTIC_SEED`]): what `learn` prints and the report's "Beyond the thesis" judges.
#[derive(Debug, Clone, Copy)]
pub struct DrawComparison {
    /// GR-RRT's draws.
    pub plain: DrawQuality,
    /// GR-RRT-all's.
    pub informed: DrawQuality,
    /// Successful map poses in the regions (the index's).
    pub map_successes: usize,
    /// Failed ones.
    pub map_failures: usize,
}

impl DrawComparison {
    /// GR-RRT-all's TCP spread as a share of GR-RRT's.
    pub fn spread_kept(&self) -> f64 {
        self.informed.position_spread / self.plain.position_spread
    }
}

/// Draws of each sampler drawn in the figure (of the [`DRAWS_PER_SAMPLER`] the diagnostics
/// grade), and the most map poses drawn under them.
pub const FIGURE_DRAWS: usize = 1500;
const FIGURE_MAP_POSES: usize = 5000;

/// The figure of GR-RRT's and GR-RRT-all's goal draws over the map's successes and failures
/// inside the grasp regions (the first [`FIGURE_DRAWS`] of the diagnostics' seeded draws).
pub fn draws_figure(name: &str, obj: &GraspObject, model: &GraspModel, map: &[MapRow]) -> grasp_figures::DrawsFigure {
    let index = informed::index_map(model, map, obj.file.map_spacing);
    fn graded(obj: &GraspObject, mut draw: impl FnMut(&mut rand_pcg::Pcg64) -> Option<nalgebra::Isometry3<f64>>) -> grasp_figures::GradedPoints {
        let mut rng = <rand_pcg::Pcg64 as rand::SeedableRng>::seed_from_u64(DIAGNOSTIC_SEED);
        (0..FIGURE_DRAWS).filter_map(|_| draw(&mut rng)).map(|p| (p.translation.vector, crate::grasp::quality::evaluate(obj, &p).success())).collect()
    }
    let inside: Vec<&MapRow> = map.iter().filter(|r| model.regions.iter().any(|g| g.holds(&nalgebra::Vector3::new(r.x, r.y, r.z), 1e-9))).collect();
    let step = (inside.len() / FIGURE_MAP_POSES).max(1);
    grasp_figures::DrawsFigure {
        title: format!("{name}: goal draws over the map's successful (grey) and failed (pink) poses inside the grasp regions"),
        unit: obj.file.unit.clone(),
        map: inside.iter().step_by(step).map(|r| (nalgebra::Vector3::new(r.x, r.y, r.z), r.success)).collect(),
        samplers: vec![("GR-RRT".into(), graded(obj, |rng| model.sample(rng))), ("GR-RRT-all".into(), graded(obj, |rng| informed::sample(&index, model, rng)))],
    }
}

/// [`DrawComparison`] of a model over its map.
pub fn compare_draws(obj: &GraspObject, model: &GraspModel, map: &[MapRow]) -> DrawComparison {
    let index = informed::index_map(model, map, obj.file.map_spacing);
    let plain = draw_quality(obj, DRAWS_PER_SAMPLER, DIAGNOSTIC_SEED, |rng| model.sample(rng));
    let drawn = draw_quality(obj, DRAWS_PER_SAMPLER, DIAGNOSTIC_SEED, |rng| informed::sample(&index, model, rng));
    let (ok, bad) = index.counts().iter().fold((0, 0), |a, c| (a.0 + c.0, a.1 + c.1));
    DrawComparison { plain, informed: drawn, map_successes: ok, map_failures: bad }
}

/// The goals set for GR-RRT-all, judged on the objects' region draws: draws ≥ 95 %
/// successful, with a TCP spread of at least half of GR-RRT's. A Markdown table, one row per
/// object, each goal marked met or not.
pub fn beyond_draws_table(layout: &Layout, objects: &[&str]) -> Result<String> {
    let mut md = format!(
        "Region draws ({DRAWS_PER_SAMPLER} of each sampler per object, seed {DIAGNOSTIC_SEED}); goals: at least 95 % of GR-RRT-all's draws successful, with a TCP spread at least half of GR-RRT's.\n\n| object | GR-RRT draws succeed | GR-RRT-all | ≥ 95 % | TCP spread kept | ≥ 50 % |\n| --- | --- | --- | --- | --- | --- |\n"
    );
    for name in objects {
        let Learned { object, model, map, .. } = load_or_learn(layout, name, false, true)?;
        let c = compare_draws(&object, &model, &map);
        let mark = |ok: bool| if ok { "met" } else { "not met" };
        md += &format!(
            "| {name} | {:.1} % | {:.1} % | {} | {:.0} % | {} |\n",
            100.0 * c.plain.success,
            100.0 * c.informed.success,
            mark(c.informed.success >= 0.95),
            100.0 * c.spread_kept(),
            mark(c.spread_kept() >= 0.5)
        );
    }
    Ok(md)
}
