//! Stacked line plots sharing an x axis, with an optional shaded series.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::backend::{de, finite_runs, font, render_png, render_svg};
use super::color::{PALETTE, gradient_color};
use super::plot::{Axis, Key, draw_legend, draw_title};
use super::ticks::{axis_range, finite_min_max};
use super::{RenderError, Series, TimePlot};

const WIDTH: u32 = 900;
/// Width of the legend column on the right (px).
const LEGEND_W: u32 = 190;
/// Minimum plot height of a panel (px).
const MIN_PANEL_H: u32 = 190;
/// Legend line height (px).
const LINE_H: u32 = 17;
/// Most legend entries listed per panel (the rest are summarised).
const MAX_ENTRIES: usize = 36;
/// Most panels in one picture.
const MAX_PANELS: usize = 24;
/// Height of the bottom x label area (px).
const X_LABELS_H: u32 = 50;
/// Vertical gap between panels (px).
const GAP: u32 = 10;
const TITLE_H: u32 = 44;
/// Series longer than this are decimated for drawing.
const DECIMATE_ABOVE: usize = 4000;
/// Number of index buckets when decimating.
const BUCKETS: usize = 1000;
/// Colour of the shaded series.
const SHADE: RGBColor = RGBColor(110, 110, 110);
const SHADE_ALPHA: f64 = 0.22;

/// Validated input plus layout.
struct Layout {
    x: (f64, f64),
    /// Per panel: y range and the plot height (px).
    panels: Vec<((f64, f64), u32)>,
    shade: Option<(f64, f64)>,
    height: u32,
}

fn check_len(name: &str, s: &Series, n: usize) -> Result<(), RenderError> {
    if s.y.len() == n {
        Ok(())
    } else {
        Err(RenderError::InvalidInput(format!(
            "series {name:?} has {} values but x has {n}",
            s.y.len()
        )))
    }
}

fn legend_entries(p: &TimePlot, panel: usize) -> usize {
    let n = p.panels[panel].series.len().min(MAX_ENTRIES);
    n + usize::from(p.shade.is_some())
}

fn layout(p: &TimePlot) -> Result<Layout, RenderError> {
    if p.x.is_empty() {
        return Err(RenderError::Empty("time plot has no x values".to_string()));
    }
    if p.panels.is_empty() {
        return Err(RenderError::Empty("time plot has no panels".to_string()));
    }
    if p.panels.len() > MAX_PANELS {
        return Err(RenderError::InvalidInput(format!(
            "time plot has {} panels; at most {MAX_PANELS} are drawn",
            p.panels.len()
        )));
    }
    let n = p.x.len();
    for panel in &p.panels {
        for s in &panel.series {
            check_len(s.label, s, n)?;
        }
    }
    if let Some(s) = &p.shade {
        check_len(s.label, s, n)?;
    }
    let (x0, x1) = finite_min_max(p.x).unwrap_or((0.0, 1.0));
    let x = axis_range(x0, x1, 0.0)?;
    let mut panels = Vec::with_capacity(p.panels.len());
    for (k, panel) in p.panels.iter().enumerate() {
        let r = finite_min_max(panel.series.iter().flat_map(|s| s.y.iter())).unwrap_or((0.0, 1.0));
        let r = axis_range(r.0, r.1, 0.06)?;
        // Few panels share ~560 px; many get at least MIN_PANEL_H each.
        let fair = 560 / p.panels.len().min(560) as u32;
        let h = MIN_PANEL_H
            .max(fair)
            .max(LINE_H * legend_entries(p, k) as u32 + 24);
        panels.push((r, h));
    }
    let shade = match &p.shade {
        Some(s) => {
            let (lo, hi) = finite_min_max(s.y).unwrap_or((0.0, 1.0));
            Some(
                axis_range(lo.min(0.0), hi.max(0.0), 0.0)
                    .map(|(lo, hi)| (lo, lo + (hi - lo) * 1.06))?,
            )
        }
        None => None,
    };
    let height = TITLE_H + panels.iter().map(|(_, h)| h + GAP).sum::<u32>() + X_LABELS_H + 10;
    Ok(Layout {
        x,
        panels,
        shade,
        height,
    })
}

/// Keeps the first, minimum, maximum and last point of each bucket of
/// `bucket` consecutive points (in index order), preserving peaks.
fn thin(run: Vec<(f64, f64)>, bucket: usize) -> Vec<(f64, f64)> {
    if bucket <= 1 || run.len() <= 4 {
        return run;
    }
    let mut out = Vec::with_capacity(run.len() / bucket * 4 + 4);
    for chunk in run.chunks(bucket) {
        let (mut imin, mut imax) = (0, 0);
        for (i, q) in chunk.iter().enumerate() {
            if q.1 < chunk[imin].1 {
                imin = i;
            }
            if q.1 > chunk[imax].1 {
                imax = i;
            }
        }
        let mut idx = [0, imin, imax, chunk.len() - 1];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for i in idx {
            if i != last {
                out.push(chunk[i]);
                last = i;
            }
        }
    }
    out
}

/// Finite runs of a series, decimated when long.
fn runs(x: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let bucket = if x.len() > DECIMATE_ABOVE {
        x.len().div_ceil(BUCKETS)
    } else {
        1
    };
    finite_runs(x, y)
        .into_iter()
        .map(|r| thin(r, bucket))
        .collect()
}

fn series_color(k: usize, n: usize) -> RGBColor {
    if n <= PALETTE.len() {
        PALETTE[k % PALETTE.len()]
    } else {
        let (r, g, b) = gradient_color(k as f64 / (n - 1) as f64);
        RGBColor(r, g, b)
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    p: &TimePlot,
    l: &Layout,
) -> Result<(), RenderError> {
    root.fill(&WHITE).map_err(de)?;
    let body = draw_title(root, p.title)?;
    let (plots, legend) = body.split_horizontally(WIDTH - LEGEND_W);

    // Same label widths in every panel so that the x axes line up.
    let x_axis = Axis::new(l.x.0, l.x.1, 10);
    let mut left = 0;
    for ((r, _), _) in l.panels.iter().zip(&p.panels) {
        left = left.max(Axis::new(r.0, r.1, 8).max_label_width(root, 14.0)?);
    }
    let left = left + 42;
    let right = match l.shade {
        Some((lo, hi)) => Axis::new(lo, hi, 5).max_label_width(root, 14.0)? + 42,
        None => 0,
    };

    let mut breaks = Vec::new();
    let mut y = 0;
    for (k, (_, h)) in l.panels.iter().enumerate() {
        y += h
            + GAP
            + if k + 1 == l.panels.len() {
                X_LABELS_H
            } else {
                0
            };
        breaks.push(y as i32);
    }
    breaks.pop();
    let areas = plots.split_by_breakpoints::<i32, i32, Vec<i32>, Vec<i32>>(vec![], breaks);

    let n_panels = p.panels.len();
    for (k, ((panel, area), ((ylo, yhi), _))) in
        p.panels.iter().zip(&areas).zip(&l.panels).enumerate()
    {
        let bottom = k + 1 == n_panels;
        let chart = ChartBuilder::on(area)
            .margin_top(GAP)
            .margin_left(5)
            .margin_right(5)
            .y_label_area_size(left)
            .right_y_label_area_size(right)
            .x_label_area_size(if bottom { X_LABELS_H } else { 0 })
            .build_cartesian_2d(x_axis.clone(), Axis::new(*ylo, *yhi, 8))
            .map_err(de)?;
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let x_desc = if bottom { Some(p.x_label) } else { None };

        let mut entries = Vec::new();
        if let (Some(shade), Some((slo, shi))) = (&p.shade, l.shade) {
            // The secondary axes take over the right label area; set them up
            // before drawing the primary mesh so it only labels the left.
            let mut chart = chart.set_secondary_coord(x_axis.clone(), Axis::new(slo, shi, 5));
            draw_mesh(&mut chart, panel.y_label, x_desc)?;
            chart
                .configure_secondary_axes()
                .set_all_tick_mark_size(5)
                .y_desc(p.shade_label)
                .axis_desc_style(font(16))
                .label_style(font(14))
                .draw()
                .map_err(de)?;
            let base = slo.max(0.0).min(shi);
            for run in runs(p.x, shade.y) {
                let mut poly = run.clone();
                if let (Some(first), Some(last)) = (run.first(), run.last()) {
                    poly.push((last.0, base));
                    poly.push((first.0, base));
                }
                chart
                    .draw_secondary_series(std::iter::once(Polygon::new(
                        poly,
                        SHADE.mix(SHADE_ALPHA).filled(),
                    )))
                    .map_err(de)?;
                chart
                    .draw_secondary_series(std::iter::once(PathElement::new(
                        run,
                        SHADE.mix(0.7).stroke_width(1),
                    )))
                    .map_err(de)?;
            }
            let label = if shade.label.is_empty() {
                p.shade_label
            } else {
                shade.label
            };
            entries.push((Key::Fill(SHADE, SHADE_ALPHA), label.to_string()));
            // Series are drawn after the shade, on the primary axes.
            draw_series(&mut chart, p, panel)?;
        } else {
            let mut chart = chart;
            draw_mesh(&mut chart, panel.y_label, x_desc)?;
            draw_series(&mut chart, p, panel)?;
        }

        let n = panel.series.len();
        for (j, s) in panel.series.iter().enumerate() {
            if j + 1 == MAX_ENTRIES && n > MAX_ENTRIES {
                let (c, last) = (series_color(n - 1, n), panel.series[n - 1].label);
                entries.push((
                    Key::Line(c, 2),
                    format!("… {} more, last: {last}", n - j - 1),
                ));
                break;
            }
            entries.push((Key::Line(series_color(j, n), 2), s.label.to_string()));
        }
        let (_, ly0) = legend.get_base_pixel();
        let font_px = if entries.len() > 20 { 12.0 } else { 13.0 };
        draw_legend(
            &legend,
            &entries,
            (4, yr.start - ly0),
            font_px,
            LINE_H as i32,
            false,
        )?;
        if panel
            .series
            .iter()
            .all(|s| s.y.iter().all(|v| !v.is_finite()))
        {
            root.draw(&Text::new(
                "no finite values",
                ((xr.start + xr.end) / 2, (yr.start + yr.end) / 2),
                font(16).pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(de)?;
        }
    }
    Ok(())
}

fn series_elements<'a>(
    p: &'a TimePlot,
    panel: &'a super::Panel,
) -> impl Iterator<Item = (RGBColor, u32, Vec<(f64, f64)>)> + 'a {
    let n = panel.series.len();
    let width = if n <= 5 { 2 } else { 1 };
    panel.series.iter().enumerate().flat_map(move |(j, s)| {
        let c = series_color(j, n);
        runs(p.x, s.y).into_iter().map(move |r| (c, width, r))
    })
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;

fn draw_mesh<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    y_label: &str,
    x_label: Option<&str>,
) -> Result<(), RenderError> {
    let mut mesh = chart.configure_mesh();
    mesh.set_all_tick_mark_size(5)
        .bold_line_style(RGBColor(228, 228, 228))
        .y_desc(y_label)
        .axis_desc_style(font(16))
        .label_style(font(14));
    if let Some(x) = x_label {
        mesh.x_desc(x);
    }
    mesh.draw().map_err(de)
}

fn draw_series<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    p: &TimePlot,
    panel: &super::Panel,
) -> Result<(), RenderError> {
    for (c, w, run) in series_elements(p, panel) {
        if run.len() == 1 {
            chart
                .draw_series(std::iter::once(Circle::new(run[0], 2, c.filled())))
                .map_err(de)?;
        } else {
            chart
                .draw_series(std::iter::once(PathElement::new(run, c.stroke_width(w))))
                .map_err(de)?;
        }
    }
    Ok(())
}

pub(crate) fn svg(p: &TimePlot) -> Result<String, RenderError> {
    let l = layout(p)?;
    render_svg((WIDTH, l.height), |root| draw(root, p, &l))
}

pub(crate) fn png(p: &TimePlot) -> Result<Vec<u8>, RenderError> {
    let l = layout(p)?;
    render_png((WIDTH, l.height), |root| draw(root, p, &l))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_extremes() {
        let run: Vec<(f64, f64)> = (0..100)
            .map(|i| (i as f64, if i == 37 { 50.0 } else { 0.0 }))
            .collect();
        let t = thin(run, 10);
        assert!(t.len() <= 40);
        assert!(t.contains(&(37.0, 50.0)));
        assert_eq!(t.first(), Some(&(0.0, 0.0)));
        assert_eq!(t.last(), Some(&(99.0, 0.0)));
    }
}
