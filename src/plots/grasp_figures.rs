//! Figures of the grasp knowledge (thesis Figs 23–26, 55–57): the graspability map, the
//! successful TCP positions with their region boxes, the mixtures' 95 % ellipses over
//! position and orientation, and the shape-based WGR boxes on the object's cloud.

use std::path::Path;

use nalgebra::{Matrix2, SymmetricEigen, Vector3};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::charts::{ensure_font, PALETTE};
use crate::base::fs::produce_atomically;
use crate::grasp::model::{GraspModel, MapRow};
use crate::grasp::mvbb::Obb;

fn err<E: std::fmt::Debug>(e: E) -> crate::base::Error {
    crate::base::Error::Plot(format!("{e:?}"))
}

/// The 12 edges of a box.
fn box_edges(b: &Obb) -> Vec<[Vector3<f64>; 2]> {
    let c = Vector3::from(b.center);
    let ax: Vec<Vector3<f64>> = (0..3).map(|k| Vector3::from(b.axes[k]) * b.half_extents[k]).collect();
    let corner = |s: [f64; 3]| c + ax[0] * s[0] + ax[1] * s[1] + ax[2] * s[2];
    let mut out = Vec::new();
    for k in 0..3 {
        for a in [-1.0, 1.0] {
            for bb in [-1.0, 1.0] {
                let mut s0 = [0.0; 3];
                let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                s0[i] = a;
                s0[j] = bb;
                let mut s1 = s0;
                s0[k] = -1.0;
                s1[k] = 1.0;
                out.push([corner(s0), corner(s1)]);
            }
        }
    }
    out
}

/// Coloured points and boxes in 3D.
struct Scene3<'a> {
    title: String,
    unit: &'a str,
    points: Vec<(Vector3<f64>, RGBColor)>,
    boxes: Vec<(Obb, RGBColor)>,
}

fn draw3<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &Scene3) -> crate::base::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for (p, _) in &s.points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    for (b, _) in &s.boxes {
        for e in box_edges(b) {
            for p in e {
                lo = lo.inf(&p);
                hi = hi.sup(&p);
            }
        }
    }
    if !lo.x.is_finite() {
        lo = Vector3::repeat(-1.0);
        hi = Vector3::repeat(1.0);
    }
    let c = (lo + hi) / 2.0;
    let h = (hi - lo).max() / 2.0 * 1.05 + 1e-9;
    let mut chart = ChartBuilder::on(root)
        .caption(&s.title, ("sans-serif", 24))
        .margin(20)
        .build_cartesian_3d(c.x - h..c.x + h, c.z - h..c.z + h, c.y - h..c.y + h)
        .map_err(err)?;
    chart.with_projection(|mut p| {
        p.yaw = 0.6;
        p.pitch = 0.4;
        p.scale = 0.85;
        p.into_matrix()
    });
    chart.configure_axes().label_style(("sans-serif", 13)).max_light_lines(3).draw().map_err(err)?;
    let font = ("sans-serif", 17).into_font().color(&BLACK);
    chart
        .draw_series([
            Text::new(format!("x [{}]", s.unit), (c.x + h, c.z - h, c.y - h), font.clone()),
            Text::new(format!("z [{}]", s.unit), (c.x - h, c.z + h, c.y - h), font.clone()),
            Text::new(format!("y [{}]", s.unit), (c.x - h, c.z - h, c.y + h), font.clone()),
        ])
        .map_err(err)?;
    chart.draw_series(s.points.iter().map(|(p, col)| Circle::new((p.x, p.z, p.y), 2, col.filled()))).map_err(err)?;
    for (b, col) in &s.boxes {
        for e in box_edges(b) {
            chart.draw_series(LineSeries::new(e.iter().map(|p| (p.x, p.z, p.y)), col.stroke_width(2))).map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Every region's BIC curve (K against BIC, relative to the curve's own minimum so regions of
/// different sizes share the axis), its minimum marked; a minimum at the largest K offered is
/// drawn hollow (no estimate).
fn draw_bic<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, model: &GraspModel) -> crate::base::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let curves: Vec<Vec<(f64, f64)>> = model
        .regions
        .iter()
        .map(|r| {
            let min = r.bic.iter().map(|(_, b)| *b).fold(f64::INFINITY, f64::min);
            r.bic.iter().map(|(k, b)| (*k as f64, b - min)).collect()
        })
        .collect();
    let kmax = curves.iter().flatten().map(|p| p.0).fold(1.0, f64::max);
    let ymax = curves.iter().flatten().map(|p| p.1).fold(1.0, f64::max);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..kmax + 1.0, (0.5f64..ymax * 1.5).log_scale())
        .map_err(err)?;
    chart.configure_mesh().x_desc("components K").y_desc("BIC − its minimum (+1, log scale)").label_style(("sans-serif", 14)).draw().map_err(err)?;
    for (i, (c, r)) in curves.iter().zip(&model.regions).enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        chart.draw_series(LineSeries::new(c.iter().map(|p| (p.0, p.1 + 1.0)), colour.stroke_width(2))).map_err(err)?;
        let k = r.gmm.weights.len() as f64;
        let style = if r.components_estimate().is_some() { colour.filled() } else { colour.stroke_width(2) };
        chart.draw_series(std::iter::once(Circle::new((k, 1.0), 7, style))).map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

fn write3(stem: &Path, s: &Scene3) -> crate::base::Result<()> {
    produce_atomically(&stem.with_extension("png"), |p| draw3(&BitMapBackend::new(p, (1000, 900)).into_drawing_area(), s))?;
    produce_atomically(&stem.with_extension("svg"), |p| draw3(&SVGBackend::new(p, (1000, 900)).into_drawing_area(), s))?;
    Ok(())
}

fn grade_colour(g: f64) -> RGBColor {
    let g = g.clamp(0.0, 1.0);
    RGBColor((255.0 * g) as u8, (60.0 + 100.0 * (1.0 - (2.0 * g - 1.0).abs())) as u8, (255.0 * (1.0 - g)) as u8)
}

/// The smallest and largest of `values`, or (−1, 1) when there are none: a model without
/// grasp regions (an object its gripper cannot grasp) still gets its empty figures, and no
/// axis is built over an infinite range.
fn finite_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |s, v| (s.0.min(v), s.1.max(v)));
    if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (-1.0, 1.0)
    }
}

/// 95 % ellipse of a 2×2 covariance around a mean.
fn ellipse(mean: (f64, f64), cov: Matrix2<f64>) -> Vec<(f64, f64)> {
    let e = SymmetricEigen::new(cov);
    let k = 5.991f64.sqrt(); // χ²(2, 0.95)
    (0..=72)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 72.0;
            let v = e.eigenvectors.column(0) * (e.eigenvalues[0].max(0.0).sqrt() * k * t.cos())
                + e.eigenvectors.column(1) * (e.eigenvalues[1].max(0.0).sqrt() * k * t.sin());
            (mean.0 + v[0], mean.1 + v[1])
        })
        .collect()
}

fn draw_ellipses<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, model: &GraspModel, ok: &[&MapRow], unit: &str) -> crate::base::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 24)).map_err(err)?;
    let panels = root.split_evenly((1, 2));
    let views: [(usize, usize, String, String); 2] =
        [(0, 1, format!("x [{unit}]"), format!("y [{unit}]")), (3, 4, "roll in the region's chart [rad]".into(), "pitch in the region's chart [rad]".into())];
    for (panel, (a, b, xl, yl)) in panels.iter().zip(views.iter()) {
        let mut curves: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
        for (ri, r) in model.regions.iter().enumerate() {
            let d = r.gmm.dim;
            for (m, c) in r.gmm.means.iter().zip(&r.gmm.covariances) {
                let cov = Matrix2::new(c[a * d + a], c[a * d + b], c[b * d + a], c[b * d + b]);
                curves.push((ri, ellipse((m[*a], m[*b]), cov)));
            }
        }
        // Each pose in the chart of the region whose box holds it, as its mixture sees it.
        let pts: Vec<(f64, f64)> = ok
            .iter()
            .filter_map(|r| {
                let p = nalgebra::Vector3::new(r.x, r.y, r.z);
                model.regions.iter().find(|g| g.holds(&p, 1e-9)).map(|g| g.chart_coords(r))
            })
            .map(|v| (v[*a], v[*b]))
            .collect();
        let all: Vec<(f64, f64)> = pts.iter().copied().chain(curves.iter().flat_map(|c| c.1.iter().copied())).collect();
        let (x0, x1) = finite_range(all.iter().map(|p| p.0));
        let (y0, y1) = finite_range(all.iter().map(|p| p.1));
        let (px, py) = (((x1 - x0) * 0.05).max(1e-6), ((y1 - y0) * 0.05).max(1e-6));
        let mut chart = ChartBuilder::on(panel)
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0 - px..x1 + px, y0 - py..y1 + py)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(xl.as_str())
            .y_desc(yl.as_str())
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(err)?;
        chart.draw_series(pts.iter().map(|p| Circle::new(*p, 1, RGBColor(150, 150, 150).filled()))).map_err(err)?;
        for (ri, c) in curves {
            chart.draw_series(LineSeries::new(c, PALETTE[ri % PALETTE.len()].stroke_width(2))).map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// The stems [`write_all`] and [`write_draws`] write for `object` (each as `.png` and `.svg`).
pub fn stems(object: &str) -> [String; 6] {
    ["map", "regions", "gmm", "bic", "wgr", "draws"].map(|k| format!("{object}_{k}"))
}

/// Positions in the object frame, each marked by whether its grasp succeeds.
pub type GradedPoints = Vec<(Vector3<f64>, bool)>;

/// Goal draws of two samplers over the map they were learned from (beyond the thesis: GR-RRT's
/// and GR-RRT-all's): TCP positions in the object frame, each draw marked by whether it grades
/// as a successful grasp.
pub struct DrawsFigure {
    /// Caption.
    pub title: String,
    /// Length unit of the object.
    pub unit: String,
    /// The map's poses inside the regions: position and success.
    pub map: GradedPoints,
    /// Each sampler's name and its draws: position and success.
    pub samplers: Vec<(String, GradedPoints)>,
}

/// The two axes of the object frame along which `pts` spread most, in axis order.
fn widest_axes(pts: &[Vector3<f64>]) -> (usize, usize) {
    let n = pts.len().max(1) as f64;
    let mean = pts.iter().sum::<Vector3<f64>>() / n;
    let var = pts.iter().fold(Vector3::zeros(), |v, p| v + (p - mean).component_mul(&(p - mean)));
    let narrow = (0..3).min_by(|a, b| var[*a].total_cmp(&var[*b])).unwrap_or(2);
    let mut keep = (0..3).filter(|k| *k != narrow);
    (keep.next().unwrap_or(0), keep.next().unwrap_or(1))
}

fn draw_draws<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &DrawsFigure) -> crate::base::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(&f.title, ("sans-serif", 24)).map_err(err)?;
    let all: Vec<Vector3<f64>> = f.map.iter().map(|p| p.0).chain(f.samplers.iter().flat_map(|s| s.1.iter().map(|p| p.0))).collect();
    let (a, b) = widest_axes(&all);
    let (mut lo, mut hi) = all.iter().fold((Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    if all.is_empty() {
        (lo, hi) = (Vector3::repeat(-1.0), Vector3::repeat(1.0));
    }
    let pad = ((hi - lo).max() * 0.05).max(1e-6);
    let axis = ["x", "y", "z"];
    // The failures first: the fewer successes stay visible over them.
    let (fail_map, ok_map) = (RGBColor(250, 200, 200), RGBColor(120, 120, 120));
    for (panel, (name, draws)) in root.split_evenly((1, f.samplers.len().max(1))).iter().zip(&f.samplers) {
        let ok = draws.iter().filter(|d| d.1).count();
        let caption = format!("{name}: {:.1} % of {} draws successful", 100.0 * ok as f64 / draws.len().max(1) as f64, draws.len());
        let mut chart = ChartBuilder::on(panel)
            .caption(caption, ("sans-serif", 18))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(lo[a] - pad..hi[a] + pad, lo[b] - pad..hi[b] + pad)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(format!("{} [{}]", axis[a], f.unit))
            .y_desc(format!("{} [{}]", axis[b], f.unit))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        for (good, colour, label) in [(false, fail_map, "map: failed grasp"), (true, ok_map, "map: successful grasp")] {
            chart
                .draw_series(f.map.iter().filter(|p| p.1 == good).map(|p| Circle::new((p.0[a], p.0[b]), 1, colour.filled())))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| Circle::new((x, y), 4, colour.filled()));
        }
        for (good, colour, label) in [(true, RGBColor(20, 110, 40), "draw: successful"), (false, RGBColor(200, 0, 0), "draw: failed")] {
            chart
                .draw_series(draws.iter().filter(|d| d.1 == good).map(|d| Cross::new((d.0[a], d.0[b]), 3, colour.stroke_width(1))))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| Cross::new((x, y), 4, colour.stroke_width(2)));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 14)).draw().map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Writes `<object>_draws` (PNG + SVG) into `dir`.
pub fn write_draws(dir: &Path, object: &str, f: &DrawsFigure) -> crate::base::Result<()> {
    ensure_font();
    let stem = dir.join(format!("{object}_draws"));
    produce_atomically(&stem.with_extension("png"), |p| draw_draws(&BitMapBackend::new(p, (1600, 800)).into_drawing_area(), f))?;
    produce_atomically(&stem.with_extension("svg"), |p| draw_draws(&SVGBackend::new(p, (1600, 800)).into_drawing_area(), f))?;
    Ok(())
}

/// Whether every figure of `object` in `dir` exists and is no older than `source` (the model
/// file they were drawn from), so a cached model need not be drawn again.
pub fn up_to_date(dir: &Path, object: &str, source: &Path) -> bool {
    let Ok(made) = std::fs::metadata(source).and_then(|m| m.modified()) else { return false };
    stems(object)
        .iter()
        .flat_map(|s| ["png", "svg"].map(|e| dir.join(format!("{s}.{e}"))))
        .all(|f| std::fs::metadata(&f).and_then(|m| m.modified()).is_ok_and(|t| t >= made))
}

/// Writes `<object>_map`, `<object>_regions`, `<object>_gmm`, `<object>_bic` and `<object>_wgr` (PNG + SVG)
/// into `dir`.
pub fn write_all(dir: &Path, object: &str, unit: &str, model: &GraspModel, map: &[MapRow], cloud: &[Vector3<f64>]) -> crate::base::Result<()> {
    ensure_font();
    std::fs::create_dir_all(dir).map_err(|e| crate::base::Error::io(dir, e))?;
    let grey = RGBColor(170, 170, 170);
    let cloud_pts: Vec<(Vector3<f64>, RGBColor)> = cloud.iter().step_by((cloud.len() / 3000).max(1)).map(|p| (*p, grey)).collect();
    // Map: per TCP position, the best grade over orientations.
    let mut best: std::collections::BTreeMap<(i64, i64, i64), (Vector3<f64>, f64)> = std::collections::BTreeMap::new();
    for r in map {
        let key = ((r.x * 1e6).round() as i64, (r.y * 1e6).round() as i64, (r.z * 1e6).round() as i64);
        let e = best.entry(key).or_insert((Vector3::new(r.x, r.y, r.z), 0.0));
        e.1 = e.1.max(r.grade);
    }
    let mut pts = cloud_pts.clone();
    pts.extend(best.values().filter(|(_, g)| *g > 0.0).map(|(p, g)| (*p, grade_colour(*g))));
    write3(
        &dir.join(format!("{object}_map")),
        &Scene3 { title: format!("{object}: graspability map (best grade per TCP position; red = 1)"), unit, points: pts, boxes: vec![] },
    )?;
    let ok: Vec<&MapRow> = map.iter().filter(|r| r.success).collect();
    let mut pts = cloud_pts.clone();
    pts.extend(ok.iter().step_by((ok.len() / 6000).max(1)).map(|r| (Vector3::new(r.x, r.y, r.z), RGBColor(30, 30, 30))));
    let boxes = model.regions.iter().enumerate().map(|(i, r)| (r.obb.clone(), PALETTE[i % PALETTE.len()])).collect();
    write3(
        &dir.join(format!("{object}_regions")),
        &Scene3 {
            title: format!("{object}: successful TCP positions and {}", crate::base::plural(model.regions.len(), "grasp region")),
            unit,
            points: pts,
            boxes,
        },
    )?;
    let t = format!("{object}: GMM components, 95 % ellipses (position x-y, orientation roll-pitch)");
    produce_atomically(&dir.join(format!("{object}_gmm.png")), |p| {
        draw_ellipses(&BitMapBackend::new(p, (1600, 800)).into_drawing_area(), &t, model, &ok, unit)
    })?;
    produce_atomically(&dir.join(format!("{object}_gmm.svg")), |p| draw_ellipses(&SVGBackend::new(p, (1600, 800)).into_drawing_area(), &t, model, &ok, unit))?;
    let t = format!("{object}: BIC of the mixtures by number of components, per grasp region (minimum marked)");
    produce_atomically(&dir.join(format!("{object}_bic.png")), |p| draw_bic(&BitMapBackend::new(p, (1100, 700)).into_drawing_area(), &t, model))?;
    produce_atomically(&dir.join(format!("{object}_bic.svg")), |p| draw_bic(&SVGBackend::new(p, (1100, 700)).into_drawing_area(), &t, model))?;
    let boxes = model.wgrs.iter().enumerate().map(|(i, w)| (w.frame.clone(), PALETTE[i % PALETTE.len()])).collect();
    write3(&dir.join(format!("{object}_wgr")), &Scene3 { title: format!("{object}: {} shape-based WGRs", model.wgrs.len()), unit, points: cloud_pts, boxes })?;
    Ok(())
}
