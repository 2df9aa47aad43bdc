//! Scatter plots with an optional fitted line (paper Fig. 4b).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::backend::{de, font, render_svg};
use super::plot::{Axis, Key, clip_line, dashed, draw_legend, draw_title};
use super::ticks::{axis_range, finite_min_max, fmt_value};
use super::{RenderError, Scatter};

/// Side of the square plot area (px).
const SIDE: u32 = 560;
const BOTTOM: u32 = 55;
const MARGIN: u32 = 15;
const POINT: RGBColor = RGBColor(31, 119, 180);
const FIT: RGBColor = RGBColor(214, 39, 40);
const REFERENCE: RGBColor = RGBColor(120, 120, 120);

struct Layout {
    pts: Vec<(f64, f64)>,
    x: (f64, f64),
    y: (f64, f64),
    /// Both axes share one range (and show a y = x reference).
    shared: bool,
}

fn layout(s: &Scatter) -> Result<Layout, RenderError> {
    if s.x.len() != s.y.len() {
        return Err(RenderError::InvalidInput(format!(
            "scatter has {} x values but {} y values",
            s.x.len(),
            s.y.len()
        )));
    }
    if s.x.is_empty() {
        return Err(RenderError::Empty("scatter has no points".to_string()));
    }
    let pts: Vec<(f64, f64)> =
        s.x.iter()
            .zip(s.y)
            .map(|(&a, &b)| (a, b))
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .collect();
    let xr = finite_min_max(pts.iter().map(|q| &q.0)).unwrap_or((0.0, 1.0));
    let yr = finite_min_max(pts.iter().map(|q| &q.1)).unwrap_or((0.0, 1.0));
    let (sx, sy) = (xr.1 - xr.0, yr.1 - yr.0);
    let overlap = xr.0.max(yr.0) <= xr.1.min(yr.1);
    let comparable = sx.max(sy) <= 4.0 * sx.min(sy).max(f64::MIN_POSITIVE);
    let shared = overlap && comparable;
    let (x, y) = if shared {
        let r = axis_range(xr.0.min(yr.0), xr.1.max(yr.1), 0.06)?;
        (r, r)
    } else {
        (axis_range(xr.0, xr.1, 0.06)?, axis_range(yr.0, yr.1, 0.06)?)
    };
    Ok(Layout { pts, x, y, shared })
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &Scatter,
    l: &Layout,
    left: u32,
) -> Result<(), RenderError> {
    root.fill(&WHITE).map_err(de)?;
    let body = draw_title(root, s.title)?;
    let mut chart = ChartBuilder::on(&body)
        .margin(MARGIN)
        .x_label_area_size(BOTTOM)
        .y_label_area_size(left)
        .build_cartesian_2d(Axis::new(l.x.0, l.x.1, 8), Axis::new(l.y.0, l.y.1, 8))
        .map_err(de)?;
    chart
        .configure_mesh()
        .set_all_tick_mark_size(5)
        .bold_line_style(RGBColor(228, 228, 228))
        .x_desc(s.x_label)
        .y_desc(s.y_label)
        .axis_desc_style(font(17))
        .label_style(font(14))
        .draw()
        .map_err(de)?;

    let mut entries = vec![(Key::Dot(POINT), format!("data (n = {})", l.pts.len()))];
    if l.shared {
        let a = chart.backend_coord(&(l.x.0, l.x.0));
        let b = chart.backend_coord(&(l.x.1, l.x.1));
        dashed(root, a, b, REFERENCE)?;
        entries.push((Key::Dashed(REFERENCE), "y = x".to_string()));
    }
    if let Some((m, c)) = s.line {
        if let Some((a, b)) = clip_line((m, c), l.x, l.y) {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![a, b],
                    FIT.stroke_width(2),
                )))
                .map_err(de)?;
        }
        let sign = if c < 0.0 { "−" } else { "+" };
        let eq = format!("y = {} x {sign} {}", fmt_value(m), fmt_value(c.abs()));
        let label = if s.line_label.is_empty() {
            eq
        } else {
            format!("{} ({eq})", s.line_label)
        };
        entries.push((Key::Line(FIT, 2), label));
    }
    chart
        .draw_series(
            l.pts
                .iter()
                .map(|&q| Circle::new(q, 4, POINT.mix(0.75).filled())),
        )
        .map_err(de)?;
    if l.pts.is_empty() {
        entries[0].1 = "no finite points".to_string();
    }
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    draw_legend(
        root,
        &entries,
        (xr.start + 10, yr.start + 10),
        14.0,
        20,
        true,
    )?;
    Ok(())
}

pub(crate) fn svg(s: &Scatter) -> Result<String, RenderError> {
    let l = layout(s)?;
    // Size the canvas so that the plot area is square.
    let left = label_width(&l)? + 42;
    let w = SIDE + left + 2 * MARGIN;
    let h = 44 + SIDE + BOTTOM + 2 * MARGIN;
    render_svg((w, h), |root| draw(root, s, &l, left))
}

/// Widest y tick label (px), measured on a scratch canvas.
fn label_width(l: &Layout) -> Result<u32, RenderError> {
    let mut w = 0;
    render_svg((10, 10), |root| {
        w = Axis::new(l.y.0, l.y.1, 8).max_label_width(root, 14.0)?;
        Ok(())
    })?;
    Ok(w)
}
