//! Draws a point-cloud scene with the arm at a configuration in three orthogonal views (top,
//! front, side) and one oblique view, so a person can check a scene file.

use std::path::Path;

use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::charts::{ensure_font, PALETTE};

/// What to draw.
pub struct SceneView<'a> {
    /// Caption.
    pub title: String,
    /// Obstacle points.
    pub obstacles: &'a [[f64; 3]],
    /// Target points.
    pub targets: &'a [[f64; 3]],
    /// Arm polyline (base → joints → TCP).
    pub arm: Vec<Vector3<f64>>,
    /// Workspace corners.
    pub lo: [f64; 3],
    /// Workspace corners.
    pub hi: [f64; 3],
    /// Length unit for axis titles.
    pub unit: String,
    /// TCP traces of planned paths: series index (colour) and points.
    pub paths: Vec<(usize, Vec<Vector3<f64>>)>,
    /// Legend names of the path series.
    pub series_names: Vec<String>,
}

fn err<E: std::fmt::Debug>(e: E) -> crate::base::Error {
    crate::base::Error::Plot(format!("{e:?}"))
}

/// The oblique view of both renders: yaw 35° about z, then pitch 25° towards the viewer.
fn oblique(p: &Vector3<f64>) -> (f64, f64) {
    oblique_view(p, 35.0, 25.0)
}

/// A point seen obliquely: turned by `yaw_deg` about z, then tilted by `pitch_deg` towards
/// the viewer; (horizontal, vertical) on the page.
pub fn oblique_view(p: &Vector3<f64>, yaw_deg: f64, pitch_deg: f64) -> (f64, f64) {
    let (yaw, pitch) = (yaw_deg.to_radians(), pitch_deg.to_radians());
    let x = p.x * yaw.cos() - p.y * yaw.sin();
    let y = p.x * yaw.sin() + p.y * yaw.cos();
    (x, p.z * pitch.cos() + y * pitch.sin())
}

/// Obstacle points a PNG panel draws at most; an SVG (one element per point) draws fewer.
const PNG_POINTS: usize = 40_000;
const SVG_POINTS: usize = 4_000;

/// Writes the four-view PNG.
pub fn render_scene(v: &SceneView, out: &Path) -> crate::base::Result<()> {
    ensure_font();
    draw_scene(&BitMapBackend::new(out, (1600, 1400)).into_drawing_area(), v, PNG_POINTS)
}

/// Writes the four-view SVG (the cloud subsampled to a few thousand points per panel).
pub fn render_scene_svg(v: &SceneView, out: &Path) -> crate::base::Result<()> {
    ensure_font();
    draw_scene(&SVGBackend::new(out, (1600, 1400)).into_drawing_area(), v, SVG_POINTS)
}

fn draw_scene<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, v: &SceneView, max_points: usize) -> crate::base::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(&v.title, ("sans-serif", 30)).map_err(err)?;
    let panels = root.split_evenly((2, 2));
    let corners: Vec<Vector3<f64>> = (0..8)
        .map(|i| {
            Vector3::new(if i & 1 == 0 { v.lo[0] } else { v.hi[0] }, if i & 2 == 0 { v.lo[1] } else { v.hi[1] }, if i & 4 == 0 { v.lo[2] } else { v.hi[2] })
        })
        .collect();
    type Proj = Box<dyn Fn(&Vector3<f64>) -> (f64, f64)>;
    let views: [(&str, &str, &str, Proj); 4] = [
        ("top view (x-y)", "x", "y", Box::new(|p: &Vector3<f64>| (p.x, p.y))),
        ("front view (x-z)", "x", "z", Box::new(|p: &Vector3<f64>| (p.x, p.z))),
        ("side view (y-z)", "y", "z", Box::new(|p: &Vector3<f64>| (p.y, p.z))),
        ("oblique view", "", "", Box::new(oblique)),
    ];
    let step = (v.obstacles.len() / max_points).max(1);
    for (panel, (name, xl, yl, proj)) in panels.iter().zip(views.iter()) {
        let pts: Vec<(f64, f64)> = corners.iter().map(proj).collect();
        let (mut x0, mut x1, mut y0, mut y1) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.0), a.1.max(p.0), a.2.min(p.1), a.3.max(p.1)));
        // Equal aspect: widen the narrower range.
        let (w, h) = (x1 - x0, y1 - y0);
        if w > h {
            let d = (w - h) / 2.0;
            y0 -= d;
            y1 += d;
        } else {
            let d = (h - w) / 2.0;
            x0 -= d;
            x1 += d;
        }
        let mut chart = ChartBuilder::on(panel)
            .caption(*name, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        let mut mesh = chart.configure_mesh();
        mesh.label_style(("sans-serif", 14)).light_line_style(WHITE);
        if !xl.is_empty() {
            mesh.x_desc(format!("{xl} [{}]", v.unit)).y_desc(format!("{yl} [{}]", v.unit));
        } else {
            mesh.disable_x_axis().disable_y_axis();
        }
        mesh.draw().map_err(err)?;
        chart.draw_series(v.obstacles.iter().step_by(step).map(|p| Pixel::new(proj(&Vector3::from(*p)), RGBColor(40, 110, 40).mix(0.6)))).map_err(err)?;
        chart.draw_series(v.targets.iter().map(|p| Circle::new(proj(&Vector3::from(*p)), 2, RED.filled()))).map_err(err)?;
        let mut labelled = vec![false; v.series_names.len()];
        for (k, pts) in &v.paths {
            let color = PALETTE[*k % PALETTE.len()];
            let ann = chart.draw_series(std::iter::once(PathElement::new(pts.iter().map(proj).collect::<Vec<_>>(), color.stroke_width(2)))).map_err(err)?;
            if !labelled.get(*k).copied().unwrap_or(true) {
                labelled[*k] = true;
                ann.label(v.series_names[*k].clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(3)));
            }
        }
        if !v.series_names.is_empty() {
            chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 15)).draw().map_err(err)?;
        }
        chart.draw_series(std::iter::once(PathElement::new(v.arm.iter().map(proj).collect::<Vec<_>>(), BLUE.stroke_width(5)))).map_err(err)?;
        chart.draw_series(v.arm.iter().map(|p| Circle::new(proj(p), 5, BLACK.filled()))).map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// One solution of Fig. 29: its joint path and TCP trace.
pub struct Solution {
    /// Row caption (e.g. ND_e and ND_cb).
    pub label: String,
    /// Vertices, degrees (6 joints).
    pub q: Vec<Vec<f64>>,
    /// TCP trace (densely interpolated).
    pub tcp: Vec<Vector3<f64>>,
    /// Arm polyline at the final configuration.
    pub arm: Vec<Vector3<f64>>,
}

/// Thesis Fig. 29: per solution, the path in two 3-joint C-space views (q1–q3, q4–q6) and in
/// the workspace (oblique view of the obstacles with the TCP trace and the final arm).
pub fn render_solutions(title: &str, sols: &[Solution], obstacles: &[[f64; 3]], target: &[[f64; 3]], out: &Path) -> crate::base::Result<()> {
    ensure_font();
    let root = BitMapBackend::new(out, (1800, 650 * sols.len().max(1) as u32)).into_drawing_area();
    draw_solutions(&root, title, sols, obstacles, target, PNG_POINTS * 3 / 4)
}

/// [`render_solutions`] as SVG.
pub fn render_solutions_svg(title: &str, sols: &[Solution], obstacles: &[[f64; 3]], target: &[[f64; 3]], out: &Path) -> crate::base::Result<()> {
    ensure_font();
    let root = SVGBackend::new(out, (1800, 650 * sols.len().max(1) as u32)).into_drawing_area();
    draw_solutions(&root, title, sols, obstacles, target, SVG_POINTS)
}

fn draw_solutions<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    sols: &[Solution],
    obstacles: &[[f64; 3]],
    target: &[[f64; 3]],
    max_points: usize,
) -> crate::base::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 28)).map_err(err)?;
    let rows = root.split_evenly((sols.len().max(1), 3));
    for (r, sol) in sols.iter().enumerate() {
        for (c, joints) in [[0usize, 1, 2], [3, 4, 5]].iter().enumerate() {
            let panel = &rows[r * 3 + c];
            let range = |j: usize| {
                let (a, b) = sol.q.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| (a.min(q[j]), b.max(q[j])));
                let pad = ((b - a) * 0.1).max(5.0);
                (a - pad)..(b + pad)
            };
            let (x, y, z) = (range(joints[0]), range(joints[2]), range(joints[1]));
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{} — q{}, q{}, q{} [deg]", sol.label, joints[0] + 1, joints[1] + 1, joints[2] + 1), ("sans-serif", 18))
                .margin(15)
                .build_cartesian_3d(x, y, z)
                .map_err(err)?;
            chart.with_projection(|mut p| {
                p.yaw = 0.7;
                p.pitch = 0.35;
                p.scale = 0.8;
                p.into_matrix()
            });
            chart.configure_axes().label_style(("sans-serif", 12)).max_light_lines(3).draw().map_err(err)?;
            let pts: Vec<(f64, f64, f64)> = sol.q.iter().map(|q| (q[joints[0]], q[joints[2]], q[joints[1]])).collect();
            chart.draw_series(LineSeries::new(pts.iter().copied(), PALETTE[0].stroke_width(2))).map_err(err)?;
            if let (Some(a), Some(b)) = (pts.first(), pts.last()) {
                chart.draw_series([Circle::new(*a, 6, BLACK.filled()), Circle::new(*b, 6, RED.filled())]).map_err(err)?;
            }
        }
        let panel = &rows[r * 3 + 2];
        let all: Vec<(f64, f64)> =
            obstacles.iter().map(|p| oblique(&Vector3::from(*p))).chain(sol.tcp.iter().map(oblique)).chain(sol.arm.iter().map(oblique)).collect();
        let (x0, x1, y0, y1) = all
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.0), a.1.max(p.0), a.2.min(p.1), a.3.max(p.1)));
        let mut chart = ChartBuilder::on(panel)
            .caption("workspace (oblique view)", ("sans-serif", 18))
            .margin(15)
            .build_cartesian_2d(x0..x1.max(x0 + 1.0), y0..y1.max(y0 + 1.0))
            .map_err(err)?;
        chart.configure_mesh().disable_x_axis().disable_y_axis().light_line_style(WHITE).draw().map_err(err)?;
        let step = (obstacles.len() / max_points).max(1);
        chart.draw_series(obstacles.iter().step_by(step).map(|p| Pixel::new(oblique(&Vector3::from(*p)), RGBColor(40, 110, 40).mix(0.5)))).map_err(err)?;
        chart.draw_series(target.iter().map(|p| Circle::new(oblique(&Vector3::from(*p)), 1, RED.filled()))).map_err(err)?;
        chart.draw_series(std::iter::once(PathElement::new(sol.tcp.iter().map(oblique).collect::<Vec<_>>(), PALETTE[1].stroke_width(3)))).map_err(err)?;
        chart.draw_series(std::iter::once(PathElement::new(sol.arm.iter().map(oblique).collect::<Vec<_>>(), BLUE.stroke_width(4)))).map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}
