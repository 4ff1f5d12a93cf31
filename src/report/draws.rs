//! `reachgrasp learn`: an object's grasp model from the cache (or freshly learned), its
//! figures, and the diagnostics that say how good each sampler's goals are.

use crate::base::{Layout, Result};
use crate::grasp::informed;
use crate::grasp::learn::{draw_quality, region_success, sampler_success, DrawQuality};
use crate::grasp::model::{GraspModel, MapRow};
use crate::grasp::object::GraspObject;
use crate::plots::grasp_figures;
use crate::store::models::{load_or_learn, Learned};

/// Seeded draws per grasp region in the per-region success share.
pub const DRAWS_PER_REGION: usize = 500;
/// Seeded draws from all regions (GR-RRT) and all WGRs (IKBiRRT) in the sampler shares.
pub const DRAWS_PER_SAMPLER: usize = 4000;
/// Seed of those draws (fixed, so the report is the same on every run).
pub const DIAGNOSTIC_SEED: u64 = 7;
/// Spacing of the object's surface cloud in the figures, as a fraction of its box diagonal.
pub const FIGURE_CLOUD_DIVISOR: f64 = 40.0;

/// Learns (or loads) `name`'s model, draws its figures when they are stale, and returns the
/// report `reachgrasp learn` prints.
pub fn learn_object(layout: &Layout, name: &str, force: bool) -> Result<String> {
    let started = std::time::Instant::now();
    let fig_dir = layout.grasp_figures();
    let model_path = layout.grasp_model(name);
    // A cached model whose figures are already drawn needs no redraw.
    let drawn = !force && grasp_figures::up_to_date(&fig_dir, name, &model_path);
    // The map is read even for drawn figures: GR-RRT-all's diagnostics draw against it.
    let Learned { object: obj, model, map, cached } = load_or_learn(layout, name, force, true)?;
    let mut out = String::new();
    if cached {
        out += &format!("{name}: inputs unchanged, using {}\n", model_path.display());
    }
    if !(cached && drawn) {
        let (lo, hi) = obj.aabb();
        let cloud: Vec<nalgebra::Vector3<f64>> = obj.surface_cloud((hi - lo).max() / FIGURE_CLOUD_DIVISOR).into_iter().map(|(p, _)| p).collect();
        grasp_figures::write_all(&fig_dir, name, &obj.file.unit, &model, &map, &cloud)?;
        grasp_figures::write_draws(&fig_dir, name, &draws_figure(name, &obj, &model, &map))?;
    }
    let comps: Vec<usize> = model.regions.iter().map(|r| r.gmm.weights.len()).collect();
    let components = match (comps.iter().min(), comps.iter().max()) {
        (Some(a), Some(b)) if comps.len() == 1 => format!("{} in it", crate::base::plural(*a.max(b), "GMM component")),
        (Some(a), Some(b)) if a == b => format!("{} in each", crate::base::plural(*a, "GMM component")),
        (Some(a), Some(b)) => format!("GMM components per region {a}–{b}"),
        _ => "no GMM components".to_string(),
    };
    out += &format!(
        "{name}: map {} poses, {} successful ({:.1} %); {}; {components}; {} ({:.1} s)\n",
        model.map_size,
        model.map_successes,
        100.0 * model.map_successes as f64 / model.map_size.max(1) as f64,
        crate::base::plural(model.regions.len(), "grasp region"),
        crate::base::plural(model.wgrs.len(), "WGR"),
        started.elapsed().as_secs_f64()
    );
    let total: f64 = model.regions.iter().map(|r| r.weight()).sum();
    for (i, (r, ok)) in model.regions.iter().zip(region_success(&obj, &model, DRAWS_PER_REGION, DIAGNOSTIC_SEED)).enumerate() {
        let ks = r.bic.iter().map(|(k, _)| *k);
        let (k_lo, k_hi) = (ks.clone().min().unwrap_or(1), ks.max().unwrap_or(1));
        let comps = match r.components_estimate() {
            Some(k) => format!("{k:>2} components (BIC minimum over K = {k_lo}..{k_hi})"),
            None => format!("no estimate of its components (BIC still falling at the largest K offered, {k_hi}; {} kept)", r.gmm.weights.len()),
        };
        out += &format!(
            "  region {:>2}: {:>6} poses, {comps}, drawn {:>5.1} % of the time, {:>5.1} % of its draws succeed\n",
            i + 1,
            r.n_poses,
            100.0 * r.weight() / total,
            100.0 * ok
        );
    }
    let held: usize = model.regions.iter().map(|r| r.n_poses).sum();
    out += &format!(
        "{name}: the grasp regions hold {held} of the map's {} successful poses ({:.1} %)\n",
        model.map_successes,
        100.0 * held as f64 / model.map_successes.max(1) as f64
    );
    let (gr, wgr) = sampler_success(&obj, &model, DRAWS_PER_SAMPLER, DIAGNOSTIC_SEED);
    out += &format!(
        "{name}: of {DRAWS_PER_SAMPLER} seeded draws, {:.1} % from the grasp regions (GR-RRT) and {:.1} % from the WGRs (IKBiRRT) grade as successful grasps\n",
        100.0 * gr,
        100.0 * wgr
    );
    // Beyond the thesis: the draws weighed against the map's failures (GR-RRT-all), on the
    // same seed, with the spread that shows a sampler has not collapsed onto a few poses.
    if model.regions.is_empty() {
        // Nothing to draw from: no sampler to compare.
        out += &format!("{name}: no grasp regions, so no region draws to weigh against the map (GR-RRT-all)\n");
        return Ok(out);
    }
    let c = compare_draws(&obj, &model, &map);
    out += &format!(
        "{name}: against all {} map poses in the regions ({} successful, {} failed), {:.1} % of {DRAWS_PER_SAMPLER} draws succeed (GR-RRT-all) against {:.1} % (GR-RRT); TCP spread {:.4} vs {:.4} {unit} ({:.0} %), closing-axis spread {:.3} vs {:.3}\n",
        c.map_successes + c.map_failures,
        c.map_successes,
        c.map_failures,
        100.0 * c.informed.success,
        100.0 * c.plain.success,
        c.informed.position_spread,
        c.plain.position_spread,
        100.0 * c.spread_kept(),
        c.informed.axis_spread,
        c.plain.axis_spread,
        unit = obj.file.unit
    );
    Ok(out)
}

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
