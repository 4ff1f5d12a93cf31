//! Draws a map with the arm at q_init (solid black) and q_goal (dashed red), as the thesis's
//! Figs 35–37 do.

use std::path::Path;

use plotters::prelude::*;

use crate::world::{OccupancyMap, PlanarArm};

/// Renders `map` with `arm` at `q_init` and `q_goal` to a PNG at `out` (one pixel per cell).
pub fn render_map(map: &OccupancyMap, arm: &PlanarArm, q_init: &[f64], q_goal: &[f64], out: &Path) -> crate::base::Result<()> {
    let (w, h) = (map.width(), map.height());
    {
        let root = BitMapBackend::new(out, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| crate::base::Error::Plot(format!("{e:?}")))?;
        let flip = |p: [f64; 2]| (p[0].round() as i32, (h as f64 - 1.0 - p[1]).round() as i32);
        // Obstacles as horizontal runs of occupied pixels.
        for y in 0..h as i64 {
            let mut x = 0i64;
            while x < w as i64 {
                if map.is_occupied(x, y) {
                    let x0 = x;
                    while x < w as i64 && map.is_occupied(x, y) {
                        x += 1;
                    }
                    let row = (h as i64 - 1 - y) as i32;
                    root.draw(&Rectangle::new([(x0 as i32, row), (x as i32, row + 1)], BLACK.mix(0.75).filled()))
                        .map_err(|e| crate::base::Error::Plot(format!("{e:?}")))?;
                } else {
                    x += 1;
                }
            }
        }
        let stroke = 4;
        // Goal: dashed red.
        let goal = arm.forward(q_goal);
        for seg in goal.windows(2) {
            for (a, b) in dashes(seg[0], seg[1], 14.0, 9.0) {
                root.draw(&PathElement::new(vec![flip(a), flip(b)], RED.stroke_width(stroke))).map_err(|e| crate::base::Error::Plot(format!("{e:?}")))?;
            }
        }
        for p in &goal {
            root.draw(&Circle::new(flip(*p), 5, RED.filled())).map_err(|e| crate::base::Error::Plot(format!("{e:?}")))?;
        }
        // Start: solid black.
        let start = arm.forward(q_init);
        root.draw(&PathElement::new(start.iter().map(|p| flip(*p)).collect::<Vec<_>>(), BLACK.stroke_width(stroke)))
            .map_err(|e| crate::base::Error::Plot(format!("{e:?}")))?;
        for p in &start {
            root.draw(&Circle::new(flip(*p), 6, BLACK.filled())).map_err(|e| crate::base::Error::Plot(format!("{e:?}")))?;
        }
        root.draw(&Circle::new(flip(arm.base), 9, BLUE.filled())).map_err(|e| crate::base::Error::Plot(format!("{e:?}")))?;
        root.present().map_err(|e| crate::base::Error::Plot(format!("{e:?}")))?;
    }
    Ok(())
}

/// Splits segment a→b into dashes of length `on` separated by gaps of `off`.
fn dashes(a: [f64; 2], b: [f64; 2], on: f64, off: f64) -> Vec<([f64; 2], [f64; 2])> {
    let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    let mut out = Vec::new();
    let mut s = 0.0;
    while s < len {
        let e = (s + on).min(len);
        let p = |t: f64| [a[0] + (b[0] - a[0]) * t / len, a[1] + (b[1] - a[1]) * t / len];
        out.push((p(s), p(e)));
        s += on + off;
    }
    out
}
