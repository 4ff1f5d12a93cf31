//! `reachgrasp learn`: an object's grasp model from the cache (or freshly learned), its
//! figures, and the diagnostics that say how good each sampler's goals are (the draws
//! compared in [`crate::report::draws`]).

use crate::base::{Layout, Result};
use crate::grasp::learn::{region_success, sampler_success};
use crate::plots::grasp_figures;
use crate::report::draws::{compare_draws, draws_figure, DIAGNOSTIC_SEED, DRAWS_PER_SAMPLER};
use crate::store::models::{load_or_learn, Learned};

/// Seeded draws per grasp region in the per-region success share.
pub const DRAWS_PER_REGION: usize = 500;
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
