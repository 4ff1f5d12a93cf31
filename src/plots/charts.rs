//! Generic charts for the study figures: grouped bars or points with 95 % CI error bars, lines
//! over a categorical x with error bars, and 3-joint C-space paths. Each figure is written as
//! PNG (bundled DejaVu Sans, so it renders the same on every machine) and SVG.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;

use crate::base::fs::produce_atomically;
use plotters::prelude::*;

static FONT: Once = Once::new();

/// Registers the bundled font as "sans-serif" for bitmap text (once per process).
pub fn ensure_font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, include_bytes!("fonts/DejaVuSans.ttf"));
    });
}

/// Series colours (colour-blind-safe Okabe–Ito palette).
pub const PALETTE: [RGBColor; 6] =
    [RGBColor(0, 114, 178), RGBColor(213, 94, 0), RGBColor(0, 158, 115), RGBColor(204, 121, 167), RGBColor(230, 159, 0), RGBColor(86, 180, 233)];

/// One value with its 95 % interval.
#[derive(Debug, Clone, Copy)]
pub struct Estimate {
    /// Point estimate.
    pub mean: f64,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// A categorical chart: categories on x, one estimate per (series, category).
#[derive(Debug, Clone)]
pub struct CategoricalChart {
    /// Caption.
    pub title: String,
    /// x-axis title.
    pub x_label: String,
    /// y-axis title (with unit).
    pub y_label: String,
    /// Category names, left to right.
    pub categories: Vec<String>,
    /// Series: name and one estimate per category (`None` = absent).
    pub series: Vec<(String, Vec<Option<Estimate>>)>,
    /// Draw bars (true) or connected points (false).
    pub bars: bool,
    /// Whether the y axis starts at 0.
    pub from_zero: bool,
}

fn err<E: std::fmt::Debug>(e: E) -> crate::base::Error {
    crate::base::Error::Plot(format!("{e:?}"))
}

/// The frame both categorical charts share: caption, categories at x = 0, 1, … with their
/// names as tick labels, axis titles, and the y range.
fn category_axes<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    title: &str,
    categories: &[String],
    x_label: &str,
    y_label: &str,
    y: std::ops::Range<f64>,
) -> crate::base::Result<ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>>
where
    DB::ErrorType: 'static,
{
    let n = categories.len();
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 26))
        .margin(18)
        .x_label_area_size(55)
        .y_label_area_size(85)
        .build_cartesian_2d(-0.5f64..n as f64 - 0.5, y)
        .map_err(err)?;
    let cats = categories.to_vec();
    let label = move |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < cats.len() {
            cats[i as usize].clone()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n.max(2))
        .x_label_formatter(&label)
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 17))
        .axis_desc_style(("sans-serif", 19))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

fn draw_categorical<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &CategoricalChart) -> crate::base::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let vals: Vec<f64> = c.series.iter().flat_map(|(_, v)| v.iter().flatten().flat_map(|e| [e.lo, e.hi, e.mean])).filter(|v| v.is_finite()).collect();
    let (mut lo, mut hi) = vals.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if c.from_zero {
        lo = lo.min(0.0);
    }
    let pad = (hi - lo).max(1e-9) * 0.08;
    let (ylo, yhi) = (if c.from_zero { lo } else { lo - pad }, hi + pad);
    let mut chart = category_axes(root, &c.title, &c.categories, &c.x_label, &c.y_label, ylo..yhi)?;
    let k = c.series.len().max(1);
    let width = 0.8 / k as f64;
    for (s, (name, ests)) in c.series.iter().enumerate() {
        let color = PALETTE[s % PALETTE.len()];
        let off = |i: usize| i as f64 - 0.4 + width * (s as f64 + 0.5);
        let pts: Vec<(f64, Estimate)> = ests.iter().enumerate().filter_map(|(i, e)| e.map(|e| (off(i), e))).collect();
        if c.bars {
            chart
                .draw_series(
                    pts.iter()
                        .map(|(x, e)| Rectangle::new([(x - width * 0.45, ylo.max(0.0).min(e.mean)), (x + width * 0.45, e.mean)], color.mix(0.85).filled())),
                )
                .map_err(err)?
                .label(name.clone())
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], color.filled()));
        } else {
            chart
                .draw_series(LineSeries::new(pts.iter().map(|(x, e)| (*x, e.mean)), color.stroke_width(2)).point_size(5))
                .map_err(err)?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(3)));
            chart.draw_series(pts.iter().map(|(x, e)| Circle::new((*x, e.mean), 5, color.filled()))).map_err(err)?;
        }
        chart
            .draw_series(pts.iter().filter(|(_, e)| e.hi > e.lo).map(|(x, e)| ErrorBar::new_vertical(*x, e.lo, e.mean, e.hi, BLACK.stroke_width(2), 10)))
            .map_err(err)?;
    }
    if c.series.len() > 1 || !c.series.first().is_some_and(|s| s.0.is_empty()) {
        legend(&mut chart)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// The series legend of the category charts, upper right.
fn legend<'a, DB: DrawingBackend + 'a, X: Ranged, Y: Ranged>(chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>) -> crate::base::Result<()> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 17))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)
}

/// Writes `<stem>.png` and `<stem>.svg`.
pub fn write_categorical(stem: &Path, c: &CategoricalChart) -> crate::base::Result<()> {
    ensure_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    produce_atomically(&png, |p| draw_categorical(&BitMapBackend::new(p, (1100, 700)).into_drawing_area(), c))?;
    produce_atomically(&svg, |p| draw_categorical(&SVGBackend::new(p, (1100, 700)).into_drawing_area(), c))?;
    Ok(())
}

/// Lines over a logarithmic x axis (time): per series its (x, y) points.
#[derive(Debug, Clone)]
pub struct LineChart {
    /// Caption.
    pub title: String,
    /// x-axis title.
    pub x_label: String,
    /// y-axis title (with unit).
    pub y_label: String,
    /// Series: name and points, x ascending.
    pub lines: Vec<(String, Vec<(f64, f64)>)>,
}

fn draw_lines<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &LineChart) -> crate::base::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let pts = || c.lines.iter().flat_map(|l| l.1.iter());
    let (x0, x1) = pts().fold((f64::INFINITY, 0.0f64), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = pts().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let (x0, x1) = if x0.is_finite() && x1 > x0 { (x0, x1) } else { (1e-3, 1.0) };
    let (y0, y1) = if y0.is_finite() && y1 > y0 { (y0 - 0.05 * (y1 - y0), y1 + 0.05 * (y1 - y0)) } else { (0.0, 1.0) };
    let mut chart = ChartBuilder::on(root)
        .caption(&c.title, ("sans-serif", 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
        .map_err(err)?;
    chart.configure_mesh().x_desc(&c.x_label).y_desc(&c.y_label).label_style(("sans-serif", 16)).axis_desc_style(("sans-serif", 18)).draw().map_err(err)?;
    for (k, (name, points)) in c.lines.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(points.iter().copied(), color.stroke_width(3)))
            .map_err(err)?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(3)));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 16)).draw().map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Writes `<stem>.png` and `<stem>.svg`.
pub fn write_lines(stem: &Path, c: &LineChart) -> crate::base::Result<()> {
    ensure_font();
    produce_atomically(&stem.with_extension("png"), |p| draw_lines(&BitMapBackend::new(p, (1100, 700)).into_drawing_area(), c))?;
    produce_atomically(&stem.with_extension("svg"), |p| draw_lines(&SVGBackend::new(p, (1100, 700)).into_drawing_area(), c))?;
    Ok(())
}

/// A 3-joint C-space figure: paths (name, colour index, vertices) and shaded configurations.
#[derive(Debug, Clone)]
pub struct CSpaceChart {
    /// Caption.
    pub title: String,
    /// Axis ranges, degrees.
    pub ranges: [(f64, f64); 3],
    /// Paths: series index (for colour and legend) and vertices.
    pub paths: Vec<(usize, Vec<[f64; 3]>)>,
    /// Legend names per series index.
    pub series_names: Vec<String>,
    /// Configurations drawn as grey points (e.g. colliding ones near the goal).
    pub shaded: Vec<[f64; 3]>,
    /// Start and goal.
    pub endpoints: ([f64; 3], [f64; 3]),
}

fn draw_cspace<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &CSpaceChart) -> crate::base::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let [(x0, x1), (y0, y1), (z0, z1)] = c.ranges;
    let mut chart = ChartBuilder::on(root).caption(&c.title, ("sans-serif", 24)).margin(20).build_cartesian_3d(x0..x1, z0..z1, y0..y1).map_err(err)?;
    chart.with_projection(|mut p| {
        p.yaw = 0.7;
        p.pitch = 0.35;
        p.scale = 0.85;
        p.into_matrix()
    });
    chart.configure_axes().label_style(("sans-serif", 14)).max_light_lines(3).draw().map_err(err)?;
    // Axis titles at the axis ends (plotters' 3D axes carry no descriptions): q1 along x,
    // q3 vertical, q2 along depth.
    let font = ("sans-serif", 18).into_font().color(&BLACK);
    chart
        .draw_series([
            Text::new("q1 [deg]", (x1, z0, y0), font.clone()),
            Text::new("q3 [deg]", (x0, z1, y0), font.clone()),
            Text::new("q2 [deg]", (x0, z0, y1), font.clone()),
        ])
        .map_err(err)?;
    chart.draw_series(c.shaded.iter().map(|q| Circle::new((q[0], q[2], q[1]), 1, RGBColor(120, 120, 120).mix(0.25).filled()))).map_err(err)?;
    let mut labelled = vec![false; c.series_names.len()];
    for (s, verts) in &c.paths {
        let color = PALETTE[*s % PALETTE.len()];
        let ann = chart.draw_series(LineSeries::new(verts.iter().map(|q| (q[0], q[2], q[1])), color.stroke_width(2))).map_err(err)?;
        if !labelled[*s] {
            labelled[*s] = true;
            ann.label(c.series_names[*s].clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(3)));
        }
    }
    let (a, b) = c.endpoints;
    chart.draw_series([Circle::new((a[0], a[2], a[1]), 7, BLACK.filled()), Circle::new((b[0], b[2], b[1]), 7, RED.filled())]).map_err(err)?;
    chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 16)).draw().map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Writes `<stem>.png` and `<stem>.svg`.
pub fn write_cspace(stem: &Path, c: &CSpaceChart) -> crate::base::Result<()> {
    ensure_font();
    produce_atomically(&stem.with_extension("png"), |p| draw_cspace(&BitMapBackend::new(p, (1000, 900)).into_drawing_area(), c))?;
    produce_atomically(&stem.with_extension("svg"), |p| draw_cspace(&SVGBackend::new(p, (1000, 900)).into_drawing_area(), c))?;
    Ok(())
}

/// Five-number summary of one box (Tukey whiskers: the most extreme values within 1.5 IQR).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxStats {
    /// Lower whisker.
    pub whisker_lo: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Upper whisker.
    pub whisker_hi: f64,
}

impl BoxStats {
    /// Quartiles by linear interpolation (R's type 7); `None` for no data.
    pub fn of(v: &[f64]) -> Option<Self> {
        let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        if s.is_empty() {
            return None;
        }
        s.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let h = (s.len() - 1) as f64 * p;
            let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
            s[lo] + (h - lo as f64) * (s[hi] - s[lo])
        };
        let (q1, median, q3) = (q(0.25), q(0.5), q(0.75));
        let iqr = q3 - q1;
        let whisker_lo = s.iter().copied().find(|x| *x >= q1 - 1.5 * iqr).unwrap_or(q1);
        let whisker_hi = s.iter().rev().copied().find(|x| *x <= q3 + 1.5 * iqr).unwrap_or(q3);
        Some(Self { whisker_lo, q1, median, q3, whisker_hi })
    }
}

/// Box plots over a categorical x, one box per (series, category).
#[derive(Debug, Clone)]
pub struct BoxChart {
    /// Caption.
    pub title: String,
    /// x-axis title.
    pub x_label: String,
    /// y-axis title (with unit).
    pub y_label: String,
    /// Category names, left to right.
    pub categories: Vec<String>,
    /// Series: name and one box per category.
    pub series: Vec<(String, Vec<Option<BoxStats>>)>,
}

fn draw_boxes<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &BoxChart) -> crate::base::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let vals: Vec<f64> = c.series.iter().flat_map(|(_, v)| v.iter().flatten().flat_map(|b| [b.whisker_lo, b.whisker_hi])).collect();
    let (lo, hi) = vals.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    let (lo, hi) = if lo.is_finite() { (lo.min(0.0), hi.max(lo + 1e-9)) } else { (0.0, 1.0) };
    let yhi = hi + (hi - lo) * 0.08;
    let mut chart = category_axes(root, &c.title, &c.categories, &c.x_label, &c.y_label, lo..yhi)?;
    let k = c.series.len().max(1);
    let width = 0.8 / k as f64;
    for (s, (name, boxes)) in c.series.iter().enumerate() {
        let color = PALETTE[s % PALETTE.len()];
        let pts: Vec<(f64, BoxStats)> = boxes.iter().enumerate().filter_map(|(i, b)| b.map(|b| (i as f64 - 0.4 + width * (s as f64 + 0.5), b))).collect();
        let hw = width * 0.38;
        chart
            .draw_series(pts.iter().map(|(x, b)| Rectangle::new([(x - hw, b.q1), (x + hw, b.q3)], color.mix(0.35).filled())))
            .map_err(err)?
            .label(name.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], color.filled()));
        chart.draw_series(pts.iter().map(|(x, b)| Rectangle::new([(x - hw, b.q1), (x + hw, b.q3)], color.stroke_width(2)))).map_err(err)?;
        chart.draw_series(pts.iter().map(|(x, b)| PathElement::new(vec![(x - hw, b.median), (x + hw, b.median)], BLACK.stroke_width(3)))).map_err(err)?;
        for (x, b) in &pts {
            chart
                .draw_series([
                    PathElement::new(vec![(*x, b.q3), (*x, b.whisker_hi)], color.stroke_width(2)),
                    PathElement::new(vec![(*x, b.q1), (*x, b.whisker_lo)], color.stroke_width(2)),
                    PathElement::new(vec![(x - hw / 2.0, b.whisker_hi), (x + hw / 2.0, b.whisker_hi)], color.stroke_width(2)),
                    PathElement::new(vec![(x - hw / 2.0, b.whisker_lo), (x + hw / 2.0, b.whisker_lo)], color.stroke_width(2)),
                ])
                .map_err(err)?;
        }
    }
    legend(&mut chart)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Writes `<stem>.png` and `<stem>.svg`.
pub fn write_boxes(stem: &Path, c: &BoxChart) -> crate::base::Result<()> {
    ensure_font();
    produce_atomically(&stem.with_extension("png"), |p| draw_boxes(&BitMapBackend::new(p, (1300, 720)).into_drawing_area(), c))?;
    produce_atomically(&stem.with_extension("svg"), |p| draw_boxes(&SVGBackend::new(p, (1300, 720)).into_drawing_area(), c))?;
    Ok(())
}
