//! Head-profile admittance plots (paper Fig. 4a).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::backend::{de, finite_runs, font, render_svg};
use super::color::{NAN_GREY, NEG_BLUE, POS_RED};
use super::plot::{Axis, Key, draw_legend, draw_title, label_box};
use super::ticks::{axis_range, finite_min_max, fmt_value};
use super::{ProfilePlot, RenderError};

/// Longer side of the plot area (px).
const PLOT_PX: f64 = 620.0;
/// Narrowest plot area (px), so that title and caption fit.
const MIN_W_PX: f64 = 480.0;
const LEFT: u32 = 80;
const BOTTOM: u32 = 55;
const MARGIN: u32 = 15;
const CAPTION_H: u32 = 96;

/// Everything needed to draw, in world coordinates.
struct Layout {
    dir: [f64; 2],
    /// Line length per unit |value| (m per value unit).
    per_value: f64,
    max_abs: Option<f64>,
    extent: f64,
    x: (f64, f64),
    y: (f64, f64),
    plot_px: (u32, u32),
}

fn layout(p: &ProfilePlot) -> Result<Layout, RenderError> {
    if p.outline.is_empty() && p.samples.is_empty() {
        return Err(RenderError::Empty(
            "profile has no outline and no samples".to_string(),
        ));
    }
    let [dx, dy] = p.direction;
    let n = dx.hypot(dy);
    if !(n.is_finite() && n > 0.0) {
        return Err(RenderError::InvalidInput(
            "force direction must be finite and non-zero".to_string(),
        ));
    }
    let dir = [dx / n, dy / n];
    if !(p.max_line_fraction.is_finite() && p.max_line_fraction > 0.0) {
        return Err(RenderError::InvalidInput(
            "max_line_fraction must be finite and positive".to_string(),
        ));
    }
    let bbox = |pts: &mut dyn Iterator<Item = [f64; 2]>| {
        let pts: Vec<[f64; 2]> = pts
            .filter(|q| q[0].is_finite() && q[1].is_finite())
            .collect();
        let xs = finite_min_max(pts.iter().map(|q| &q[0]));
        let ys = finite_min_max(pts.iter().map(|q| &q[1]));
        xs.zip(ys)
    };
    let outline_box = bbox(&mut p.outline.iter().copied());
    let sample_box = bbox(&mut p.samples.iter().map(|s| s.point));
    let size = |b: Option<((f64, f64), (f64, f64))>| {
        b.map(|((x0, x1), (y0, y1))| (x1 - x0).max(y1 - y0))
            .filter(|e| *e > 0.0 && e.is_finite())
    };
    let extent = size(outline_box).or(size(sample_box)).unwrap_or(0.1);
    if outline_box.is_none() && sample_box.is_none() {
        return Err(RenderError::Empty(
            "profile has no finite points".to_string(),
        ));
    }

    let max_abs = finite_min_max(
        p.samples
            .iter()
            .filter(|s| s.point[0].is_finite() && s.point[1].is_finite())
            .map(|s| &s.value),
    )
    .map(|(lo, hi)| lo.abs().max(hi.abs()));
    let per_value = match max_abs {
        Some(m) if m > 0.0 => p.max_line_fraction * extent / m,
        _ => 0.0,
    };

    // Bounding box of everything drawn.
    let mut pts: Vec<[f64; 2]> = p.outline.to_vec();
    for s in p.samples {
        pts.push(s.point);
        if s.value.is_finite() {
            let l = s.value.abs() * per_value;
            pts.push([s.point[0] - dir[0] * l, s.point[1] - dir[1] * l]);
        }
    }
    let (bx, by) = bbox(&mut pts.into_iter()).unwrap_or(((0.0, 1.0), (0.0, 1.0)));
    let pad = 0.08 * extent;
    let (mut x0, mut x1) = axis_range(bx.0 - pad, bx.1 + pad, 0.0)?;
    let (mut y0, mut y1) = axis_range(by.0 - pad, by.1 + pad, 0.0)?;
    // Equal scale: metres per pixel the same on both axes.
    let scale = (PLOT_PX / (x1 - x0)).min(PLOT_PX / (y1 - y0));
    let mut w = (x1 - x0) * scale;
    let h = (y1 - y0) * scale;
    if w < MIN_W_PX {
        let extra = (MIN_W_PX - w) / scale / 2.0;
        x0 -= extra;
        x1 += extra;
        w = MIN_W_PX;
    }
    if !(w.is_finite() && h.is_finite()) {
        return Err(RenderError::InvalidInput(
            "profile coordinates out of range".to_string(),
        ));
    }
    // Keep y the same scale after the pixel sizes are rounded.
    let (wp, hp) = (w.round().max(1.0) as u32, h.round().max(1.0) as u32);
    let yc = 0.5 * (y0 + y1);
    let half = 0.5 * f64::from(hp) * (x1 - x0) / f64::from(wp);
    (y0, y1) = (yc - half, yc + half);
    Ok(Layout {
        dir,
        per_value,
        max_abs,
        extent,
        x: (x0, x1),
        y: (y0, y1),
        plot_px: (wp, hp),
    })
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    p: &ProfilePlot,
    l: &Layout,
) -> Result<(), RenderError> {
    root.fill(&WHITE).map_err(de)?;
    let body = draw_title(root, p.title)?;
    let (_, bh) = body.dim_in_pixel();
    let (plot_area, caption) = body.split_vertically(bh.saturating_sub(CAPTION_H));
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(MARGIN)
        .x_label_area_size(BOTTOM)
        .y_label_area_size(LEFT)
        .build_cartesian_2d(Axis::new(l.x.0, l.x.1, 8), Axis::new(l.y.0, l.y.1, 8))
        .map_err(de)?;
    chart
        .configure_mesh()
        .set_all_tick_mark_size(5)
        .bold_line_style(RGBColor(225, 225, 225))
        .x_desc("x (m)")
        .y_desc("y (m)")
        .axis_desc_style(font(17))
        .label_style(font(14))
        .draw()
        .map_err(de)?;

    // Outline.
    let xs: Vec<f64> = p.outline.iter().map(|q| q[0]).collect();
    let ys: Vec<f64> = p.outline.iter().map(|q| q[1]).collect();
    for run in finite_runs(&xs, &ys) {
        chart
            .draw_series(std::iter::once(PathElement::new(
                run,
                RGBColor(60, 60, 60).stroke_width(2),
            )))
            .map_err(de)?;
    }

    // Sample lines, then sample points on top.
    for s in p.samples {
        let [sx, sy] = s.point;
        if !(sx.is_finite() && sy.is_finite() && s.value.is_finite()) {
            continue;
        }
        let len = s.value.abs() * l.per_value;
        if len > 0.0 {
            let color = if s.value > 0.0 { POS_RED } else { NEG_BLUE };
            let end = (sx - l.dir[0] * len, sy - l.dir[1] * len);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(sx, sy), end],
                    color.stroke_width(2),
                )))
                .map_err(de)?;
        }
    }
    for s in p.samples {
        let [sx, sy] = s.point;
        if !(sx.is_finite() && sy.is_finite()) {
            continue;
        }
        let c = if s.value.is_finite() {
            BLACK
        } else {
            RGBColor(NAN_GREY.0, NAN_GREY.1, NAN_GREY.2)
        };
        let r = if s.value.is_finite() { 2 } else { 4 };
        chart
            .draw_series(std::iter::once(Circle::new((sx, sy), r, c.filled())))
            .map_err(de)?;
    }

    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let bounds = (xr.start, yr.start, xr.end, yr.end);

    // Highlighted sample.
    if let Some(s) = p.highlight.and_then(|i| p.samples.get(i)) {
        let [sx, sy] = s.point;
        if sx.is_finite() && sy.is_finite() {
            let px = chart.backend_coord(&(sx, sy));
            root.draw(&Circle::new(px, 9, BLACK.stroke_width(2)))
                .map_err(de)?;
            root.draw(&Circle::new(px, 12, WHITE.stroke_width(1)))
                .map_err(de)?;
            let label = format!("{} = {}", short_label(p.value_label), fmt_value(s.value));
            label_box(root, &label, px, 16, bounds)?;
        }
    }

    // Caption: scale and colour key.
    let lines = match l.max_abs {
        Some(m) if m > 0.0 => vec![
            format!(
                "Line length ∝ |{}|, drawn toward where the force comes from.",
                p.value_label
            ),
            format!(
                "Longest line: |value| = {} → {:.0}% of the outline extent ({} m).",
                fmt_value(m),
                100.0 * p.max_line_fraction,
                fmt_value(p.max_line_fraction * l.extent),
            ),
        ],
        Some(_) => vec![format!("All values of {} are zero.", p.value_label)],
        None => vec![format!("No finite values of {}.", p.value_label)],
    };
    for (k, text) in lines.into_iter().enumerate() {
        caption
            .draw(&Text::new(
                text,
                (20, 6 + 20 * k as i32),
                font(14).pos(Pos::new(HPos::Left, VPos::Top)),
            ))
            .map_err(de)?;
    }
    let mut entries = vec![
        (Key::Line(POS_RED, 2), "value > 0".to_string()),
        (Key::Line(NEG_BLUE, 2), "value < 0".to_string()),
    ];
    if p.samples.iter().any(|s| !s.value.is_finite()) {
        entries.push((
            Key::Dot(RGBColor(NAN_GREY.0, NAN_GREY.1, NAN_GREY.2)),
            "no value".to_string(),
        ));
    }
    if p.highlight.is_some_and(|i| i < p.samples.len()) {
        entries.push((Key::Ring, "highlighted sample".to_string()));
    }
    entries.push((
        Key::Arrow(l.dir[0], l.dir[1]),
        "force direction".to_string(),
    ));
    // Lay the key out in one row.
    let mut x = 14;
    for e in &entries {
        let (w, _) = draw_legend(&caption, std::slice::from_ref(e), (x, 46), 14.0, 20, false)?;
        x += w + 10;
    }
    Ok(())
}

/// The name part of a label like "FRA (rad/s² per N)" → "FRA".
fn short_label(label: &str) -> &str {
    let name = label.split(" (").next().unwrap_or(label).trim();
    if name.is_empty() { "value" } else { name }
}

pub(crate) fn svg(p: &ProfilePlot) -> Result<String, RenderError> {
    let l = layout(p)?;
    let w = l.plot_px.0 + LEFT + 2 * MARGIN;
    let h = 44 + l.plot_px.1 + BOTTOM + 2 * MARGIN + CAPTION_H;
    render_svg((w, h), |root| draw(root, p, &l))
}
