//! Figures of the hardware stage (thesis ch. 5): joint trajectories commanded against fed
//! back over time, and the arm drawn at chosen configurations in an oblique view of the scene
//! (Figs 31–33), with highlighted parts (the cable loop that touched an obstacle).

use std::path::Path;

use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::charts::{ensure_font, PALETTE};
use super::scene_render::oblique_view;
use crate::base::fs::produce_atomically;

fn err<E: std::fmt::Debug>(e: E) -> crate::base::Error {
    crate::base::Error::Plot(format!("{e:?}"))
}

/// Joint angles over time: per joint, the commanded and the executed (servo) angle.
pub struct JointTraces {
    /// Caption.
    pub title: String,
    /// Times, seconds.
    pub time_s: Vec<f64>,
    /// Commanded angles per sample, degrees.
    pub commanded: Vec<Vec<f64>>,
    /// Executed angles per sample, degrees.
    pub executed: Vec<Vec<f64>>,
}

fn draw_traces<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &JointTraces) -> crate::base::Result<()> {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(&c.title, ("sans-serif", 26)).map_err(err)?;
    let dof = c.commanded.first().map_or(0, Vec::len);
    let panels = root.split_evenly((2, dof.div_ceil(2).max(1)));
    let t1 = c.time_s.last().copied().unwrap_or(1.0).max(1e-3);
    for j in 0..dof {
        let vals = c.commanded.iter().chain(&c.executed).map(|q| q[j]);
        let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| (a.0.min(v), a.1.max(v)));
        let pad = ((hi - lo) * 0.08).max(1.0);
        let mut chart = ChartBuilder::on(&panels[j])
            .caption(format!("q{}", j + 1), ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..t1, (lo - pad)..(hi + pad))
            .map_err(err)?;
        chart.configure_mesh().x_desc("time [s]").y_desc("deg").label_style(("sans-serif", 13)).draw().map_err(err)?;
        let series = |v: &Vec<Vec<f64>>| c.time_s.iter().zip(v).map(|(t, q)| (*t, q[j])).collect::<Vec<_>>();
        chart
            .draw_series(LineSeries::new(series(&c.commanded), PALETTE[0].stroke_width(2)))
            .map_err(err)?
            .label("commanded")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], PALETTE[0].stroke_width(3)));
        chart
            .draw_series(LineSeries::new(series(&c.executed), PALETTE[1].stroke_width(2)))
            .map_err(err)?
            .label("fed back")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], PALETTE[1].stroke_width(3)));
        if j == 0 {
            chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 14)).draw().map_err(err)?;
        }
    }
    root.present().map_err(err)
}

/// Writes `<stem>.png` and `<stem>.svg` of joint traces.
pub fn write_traces(stem: &Path, c: &JointTraces) -> crate::base::Result<()> {
    ensure_font();
    produce_atomically(&stem.with_extension("png"), |p| draw_traces(&BitMapBackend::new(p, (1500, 800)).into_drawing_area(), c))?;
    produce_atomically(&stem.with_extension("svg"), |p| draw_traces(&SVGBackend::new(p, (1500, 800)).into_drawing_area(), c))
}

/// One panel: the arm's body as segments, and highlighted segments.
pub struct PosePanel {
    /// Caption, e.g. `(b) offset pose`.
    pub caption: String,
    /// Links and gripper parts as (start, end) segments.
    pub body: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Parts drawn in red (an unmodelled cable loop).
    pub highlight: Vec<(Vector3<f64>, Vector3<f64>)>,
}

/// The scene and a row of arm poses.
pub struct PoseFigure {
    /// Caption.
    pub title: String,
    /// Obstacle points.
    pub obstacles: Vec<[f64; 3]>,
    /// Target points.
    pub target: Vec<[f64; 3]>,
    /// Panels, left to right.
    pub panels: Vec<PosePanel>,
}

/// The view from the table's far side (the home scenes' arm stands at the origin).
fn oblique(p: &Vector3<f64>) -> (f64, f64) {
    oblique_view(p, -55.0, 25.0)
}

fn draw_poses<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &PoseFigure) -> crate::base::Result<()> {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(&f.title, ("sans-serif", 26)).map_err(err)?;
    let panels = root.split_evenly((1, f.panels.len().max(1)));
    let all: Vec<(f64, f64)> = f
        .obstacles
        .iter()
        .map(|p| oblique(&Vector3::from(*p)))
        .chain(f.panels.iter().flat_map(|p| p.body.iter().flat_map(|(a, b)| [oblique(a), oblique(b)])))
        .collect();
    let (x0, x1, y0, y1) =
        all.iter().fold((f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.0), a.1.max(p.0), a.2.min(p.1), a.3.max(p.1)));
    let step = (f.obstacles.len() / 30_000).max(1);
    for (area, p) in panels.iter().zip(&f.panels) {
        let mut chart = ChartBuilder::on(area)
            .caption(&p.caption, ("sans-serif", 20))
            .margin(10)
            .build_cartesian_2d(x0..x1.max(x0 + 1.0), y0..y1.max(y0 + 1.0))
            .map_err(err)?;
        chart.configure_mesh().disable_x_axis().disable_y_axis().light_line_style(WHITE).draw().map_err(err)?;
        chart.draw_series(f.obstacles.iter().step_by(step).map(|q| Pixel::new(oblique(&Vector3::from(*q)), RGBColor(40, 110, 40).mix(0.5)))).map_err(err)?;
        chart.draw_series(f.target.iter().map(|q| Circle::new(oblique(&Vector3::from(*q)), 1, RGBColor(120, 120, 120).filled()))).map_err(err)?;
        chart.draw_series(p.body.iter().map(|(a, b)| PathElement::new(vec![oblique(a), oblique(b)], BLUE.stroke_width(4)))).map_err(err)?;
        chart.draw_series(p.highlight.iter().map(|(a, b)| PathElement::new(vec![oblique(a), oblique(b)], RED.stroke_width(6)))).map_err(err)?;
    }
    root.present().map_err(err)
}

/// Writes `<stem>.png` of a pose figure.
pub fn write_poses(stem: &Path, f: &PoseFigure) -> crate::base::Result<()> {
    ensure_font();
    let w = 650 * f.panels.len().max(1) as u32;
    produce_atomically(&stem.with_extension("png"), |p| draw_poses(&BitMapBackend::new(p, (w, 700)).into_drawing_area(), f))
}
