//! Heatmaps with a colour bar and markers.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::backend::{base64, de, encode_png, font, render_png, render_svg};
use super::color::{ColorScale, NAN_GREY};
use super::plot::{Axis, draw_title, label_box};
use super::ticks::{axis_range, finite_min_max, fmt_value};
use super::{Heatmap, RenderError};

/// Picture size (px).
const SIZE: (u32, u32) = (900, 700);
/// Most drawn cells along each axis (nearest, block-centre downsampling beyond).
pub(crate) const MAX_CELLS: usize = 250;
/// Colour bar width and its left margin (px).
const BAR_W: u32 = 28;
const BAR_MARGIN: u32 = 10;
/// Tick label and axis description font sizes (px).
const LABEL_PX: f64 = 14.0;
const DESC_PX: f64 = 17.0;
/// Room beside the tick labels for ticks, gaps and the rotated description (px).
const LABEL_AREA_EXTRA: u32 = 42;
/// Fill colour of the SVG placeholder replaced by the embedded raster.
const SENTINEL: RGBColor = RGBColor(1, 2, 3);
const SENTINEL_ATTR: &str = "fill=\"#010203\"";

/// A grid reduced for drawing, with increasing cell edges.
struct Prepared {
    /// Drawn cell edges along x (len `nx + 1`), increasing.
    xe: Vec<f64>,
    /// Drawn cell edges along y (len `ny + 1`), increasing.
    ye: Vec<f64>,
    /// Drawn cell colours, row-major, row 0 at the lowest y.
    rgb: Vec<(u8, u8, u8)>,
    nx: usize,
    scale: ColorScale,
    any_missing: bool,
    all_missing: bool,
}

/// Checks that `c` is finite and strictly monotonic; returns whether it decreases.
fn check_axis(c: &[f64], name: &str) -> Result<bool, RenderError> {
    if c.is_empty() {
        return Err(RenderError::Empty(format!(
            "heatmap {name} axis has no points"
        )));
    }
    if c.iter().any(|v| !v.is_finite()) {
        return Err(RenderError::InvalidInput(format!(
            "heatmap {name} coordinates must be finite"
        )));
    }
    let inc = c.windows(2).all(|w| w[1] > w[0]);
    let dec = c.windows(2).all(|w| w[1] < w[0]);
    if !(inc || dec) {
        return Err(RenderError::InvalidInput(format!(
            "heatmap {name} coordinates must be strictly monotonic"
        )));
    }
    Ok(dec && c.len() > 1)
}

/// Cell edges of increasing centres `c`: midpoints, half a step beyond the ends.
fn edges(c: &[f64]) -> Result<Vec<f64>, RenderError> {
    let n = c.len();
    let mut e = Vec::with_capacity(n + 1);
    if n == 1 {
        e.extend([c[0] - 0.5, c[0] + 0.5]);
    } else {
        e.push(c[0] - 0.5 * (c[1] - c[0]));
        e.extend(c.windows(2).map(|w| 0.5 * w[0] + 0.5 * w[1]));
        e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    }
    if e.iter().any(|v| !v.is_finite()) || e[n] - e[0] == 0.0 || !(e[n] - e[0]).is_finite() {
        return Err(RenderError::InvalidInput(
            "heatmap coordinates span too large or too small a range".to_string(),
        ));
    }
    Ok(e)
}

/// Start index of each of `m` blocks over `n` items, plus `n` at the end.
fn block_starts(n: usize, m: usize) -> Vec<usize> {
    (0..=m)
        .map(|k| (k as u128 * n as u128 / m as u128) as usize)
        .collect()
}

fn prepare(h: &Heatmap) -> Result<Prepared, RenderError> {
    let (nx, ny) = (h.x.len(), h.y.len());
    let x_dec = check_axis(h.x, "x")?;
    let y_dec = check_axis(h.y, "y")?;
    let expected = nx
        .checked_mul(ny)
        .ok_or_else(|| RenderError::InvalidInput("grid too large".to_string()))?;
    if h.values.len() != expected {
        return Err(RenderError::InvalidInput(format!(
            "heatmap has {} values but x × y is {nx} × {ny} = {expected}",
            h.values.len()
        )));
    }
    // Work on increasing axes; remember how to find source indices.
    let mut xs = h.x.to_vec();
    let mut ys = h.y.to_vec();
    if x_dec {
        xs.reverse();
    }
    if y_dec {
        ys.reverse();
    }
    let src_xe = edges(&xs)?;
    let src_ye = edges(&ys)?;

    // Colour limits from the full-resolution data.
    let range = finite_min_max(h.values);
    let scale = match (range, h.diverging) {
        (Some((lo, hi)), true) => {
            let l = lo.abs().max(hi.abs());
            let l = if l > 0.0 { l } else { 1.0 };
            ColorScale {
                lo: -l,
                hi: l,
                diverging: true,
            }
        }
        (None, true) => ColorScale {
            lo: -1.0,
            hi: 1.0,
            diverging: true,
        },
        (Some((lo, hi)), false) => {
            let (lo, hi) = axis_range(lo, hi, 0.0)?;
            ColorScale {
                lo,
                hi,
                diverging: false,
            }
        }
        (None, false) => ColorScale {
            lo: 0.0,
            hi: 1.0,
            diverging: false,
        },
    };

    // Nearest (block-centre) downsampling to at most MAX_CELLS per axis.
    let (mx, my) = (nx.min(MAX_CELLS), ny.min(MAX_CELLS));
    let bx = block_starts(nx, mx);
    let by = block_starts(ny, my);
    let centre = |b: &[usize], k: usize| b[k] + (b[k + 1] - b[k] - 1) / 2;
    let src_cols: Vec<usize> = (0..mx)
        .map(|k| {
            let j = centre(&bx, k);
            if x_dec { nx - 1 - j } else { j }
        })
        .collect();
    let mut rgb = Vec::with_capacity(mx * my);
    for k in 0..my {
        let i = centre(&by, k);
        let src_row = if y_dec { ny - 1 - i } else { i };
        let row = &h.values[src_row * nx..(src_row + 1) * nx];
        rgb.extend(src_cols.iter().map(|&j| scale.color(row[j])));
    }
    let any_missing = h.values.iter().any(|v| !v.is_finite());
    let all_missing = range.is_none();
    Ok(Prepared {
        xe: bx.iter().map(|&i| src_xe[i]).collect(),
        ye: by.iter().map(|&i| src_ye[i]).collect(),
        rgb,
        nx: mx,
        scale,
        any_missing,
        all_missing,
    })
}

/// Index of the cell containing `v` given increasing `edges` (clamped).
fn cell_of(edges: &[f64], v: f64) -> usize {
    let n = edges.len() - 1;
    edges
        .partition_point(|&e| e <= v)
        .saturating_sub(1)
        .min(n - 1)
}

/// Rasterises the drawn cells onto a `w × h` RGB image spanning the grid's extent.
fn raster(p: &Prepared, w: usize, h: usize) -> Vec<u8> {
    let (x0, x1) = (p.xe[0], p.xe[p.xe.len() - 1]);
    let (y0, y1) = (p.ye[0], p.ye[p.ye.len() - 1]);
    let frac = |k: usize, n: usize| {
        if n > 1 {
            k as f64 / (n - 1) as f64
        } else {
            0.5
        }
    };
    let cols: Vec<usize> = (0..w)
        .map(|px| cell_of(&p.xe, x0 + frac(px, w) * (x1 - x0)))
        .collect();
    let mut out = Vec::with_capacity(w * h * 3);
    for py in 0..h {
        let row = cell_of(&p.ye, y1 - frac(py, h) * (y1 - y0));
        let cells = &p.rgb[row * p.nx..(row + 1) * p.nx];
        for &c in &cols {
            let (r, g, b) = cells[c];
            out.extend_from_slice(&[r, g, b]);
        }
    }
    out
}

/// How the cell raster is put on the canvas.
#[derive(Clone, Copy, PartialEq)]
enum RasterMode {
    /// Blit the pixels (bitmap backends).
    Blit,
    /// Draw a placeholder rectangle, replaced afterwards by an `<image>`.
    Placeholder,
}

/// Pixel rectangle of the plot area: (x, y, width, height).
type PixelRect = (i32, i32, u32, u32);

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    h: &Heatmap,
    p: &Prepared,
    mode: RasterMode,
) -> Result<PixelRect, RenderError> {
    root.fill(&WHITE).map_err(de)?;
    let body = draw_title(root, h.title)?;
    let (bw, _) = body.dim_in_pixel();
    let (x_lo, x_hi) = (p.xe[0], p.xe[p.xe.len() - 1]);
    let (y_lo, y_hi) = (p.ye[0], p.ye[p.ye.len() - 1]);
    let (x_axis, y_axis) = (Axis::new(x_lo, x_hi, 10), Axis::new(y_lo, y_hi, 10));
    let bar_axis = Axis::new(p.scale.lo, p.scale.hi, 10);
    let bar_labels = bar_axis.max_label_width(root, LABEL_PX)? + LABEL_AREA_EXTRA;
    let y_labels = y_axis.max_label_width(root, LABEL_PX)? + 42;
    let (main, bar) = body.split_horizontally(bw.saturating_sub(BAR_MARGIN + BAR_W + bar_labels));

    let mut chart = ChartBuilder::on(&main)
        .margin_top(10)
        .margin_left(10)
        .margin_right(15)
        .margin_bottom(10)
        .x_label_area_size(55)
        .y_label_area_size(y_labels)
        .build_cartesian_2d(x_axis, y_axis)
        .map_err(de)?;
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let rect: PixelRect = (
        xr.start,
        yr.start,
        (xr.end - xr.start).max(1) as u32,
        (yr.end - yr.start).max(1) as u32,
    );

    match mode {
        RasterMode::Blit => {
            let img = raster(p, rect.2 as usize, rect.3 as usize);
            let elem = BitMapElement::with_owned_buffer((rect.0, rect.1), (rect.2, rect.3), img)
                .ok_or_else(|| RenderError::Draw("raster buffer size mismatch".to_string()))?;
            root.draw(&elem).map_err(de)?;
        }
        RasterMode::Placeholder => {
            root.draw(&Rectangle::new(
                [
                    (rect.0, rect.1),
                    (rect.0 + rect.2 as i32, rect.1 + rect.3 as i32),
                ],
                SENTINEL.filled(),
            ))
            .map_err(de)?;
        }
    }

    chart
        .configure_mesh()
        .disable_mesh()
        .set_all_tick_mark_size(5)
        .x_desc(h.x_label)
        .y_desc(h.y_label)
        .axis_desc_style(font(DESC_PX))
        .label_style(font(LABEL_PX))
        .draw()
        .map_err(de)?;
    root.draw(&Rectangle::new(
        [
            (rect.0, rect.1),
            (rect.0 + rect.2 as i32, rect.1 + rect.3 as i32),
        ],
        BLACK.stroke_width(1),
    ))
    .map_err(de)?;

    if p.all_missing {
        root.draw(&Text::new(
            "no finite values",
            (rect.0 + rect.2 as i32 / 2, rect.1 + rect.3 as i32 / 2),
            font(20).pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(de)?;
    }

    // Markers.
    for (k, m) in h.markers.iter().enumerate() {
        if !(m.x.is_finite() && m.y.is_finite())
            || m.x < x_lo
            || m.x > x_hi
            || m.y < y_lo
            || m.y > y_hi
        {
            continue;
        }
        let (px, py) = chart.backend_coord(&(m.x, m.y));
        draw_marker(root, k, (px, py))?;
        if !m.label.is_empty() {
            label_box(
                root,
                &m.label,
                (px, py),
                12,
                (
                    rect.0,
                    rect.1,
                    rect.0 + rect.2 as i32,
                    rect.1 + rect.3 as i32,
                ),
            )?;
        }
    }

    draw_colorbar(&bar, h, p, rect, bar_axis, bar_labels)?;
    Ok(rect)
}

/// Draws marker symbol number `k` (circle, square, triangle, ...) at a pixel position.
fn draw_marker<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    k: usize,
    (x, y): (i32, i32),
) -> Result<(), RenderError> {
    let r = 7;
    let outline = BLACK.stroke_width(2);
    match k % 3 {
        0 => {
            root.draw(&Circle::new((x, y), r, WHITE.filled()))
                .map_err(de)?;
            root.draw(&Circle::new((x, y), r, outline)).map_err(de)?;
        }
        1 => {
            let c = [(x - r + 1, y - r + 1), (x + r - 1, y + r - 1)];
            root.draw(&Rectangle::new(c, WHITE.filled())).map_err(de)?;
            root.draw(&Rectangle::new(c, outline)).map_err(de)?;
        }
        _ => {
            let pts = vec![(x, y - r - 1), (x + r, y + r - 2), (x - r, y + r - 2)];
            root.draw(&Polygon::new(pts.clone(), WHITE.filled()))
                .map_err(de)?;
            let mut closed = pts;
            closed.push((x, y - r - 1));
            root.draw(&PathElement::new(closed, outline)).map_err(de)?;
        }
    }
    root.draw(&Circle::new((x, y), 2, BLACK.filled()))
        .map_err(de)?;
    Ok(())
}

fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    h: &Heatmap,
    p: &Prepared,
    plot: PixelRect,
    axis: Axis,
    label_area: u32,
) -> Result<(), RenderError> {
    let (lo, hi) = (p.scale.lo, p.scale.hi);
    let (ax0, ay0) = area.get_base_pixel();
    let (_, ah) = area.dim_in_pixel();
    // Align the bar with the plot area vertically.
    let top = (plot.1 - ay0).max(0) as u32;
    let bottom = (ah as i32 - (plot.1 - ay0) - plot.3 as i32).max(0) as u32;
    let mut chart = ChartBuilder::on(area)
        .margin_top(top)
        .margin_bottom(bottom)
        .margin_left(BAR_MARGIN)
        .margin_right(0)
        .y_label_area_size(0)
        .right_y_label_area_size(label_area)
        .build_cartesian_2d(Axis::bare(0.0, 1.0), axis)
        .map_err(de)?;
    let n = 160;
    chart
        .draw_series((0..n).map(|k| {
            let v0 = lo + (hi - lo) * k as f64 / n as f64;
            let v1 = lo + (hi - lo) * (k + 1) as f64 / n as f64;
            let (r, g, b) = p.scale.color(0.5 * (v0 + v1));
            Rectangle::new([(0.0, v0), (1.0, v1)], RGBColor(r, g, b).filled())
        }))
        .map_err(de)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .set_all_tick_mark_size(5)
        .disable_x_axis()
        .label_style(font(LABEL_PX))
        .draw()
        .map_err(de)?;
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    area.draw(&Rectangle::new(
        [
            (xr.start - ax0, yr.start - ay0),
            (xr.end - ax0, yr.end - ay0),
        ],
        BLACK.stroke_width(1),
    ))
    .map_err(de)?;
    // The label reads bottom to top like the y axis label, to the right of
    // the tick labels (drawn here rather than by plotters, whose right-hand
    // rotated description can be clipped at the canvas edge in bitmaps).
    let tick_w = label_area.saturating_sub(LABEL_AREA_EXTRA) as i32;
    area.draw(&Text::new(
        h.colorbar_label.to_string(),
        (xr.end - ax0 + 14 + tick_w, (yr.start + yr.end) / 2 - ay0),
        font(DESC_PX)
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Top)),
    ))
    .map_err(de)?;
    if p.any_missing {
        let (x, y) = (xr.start - ax0, yr.end - ay0 + 12);
        area.draw(&Rectangle::new(
            [(x, y), (x + 16, y + 16)],
            RGBColor(NAN_GREY.0, NAN_GREY.1, NAN_GREY.2).filled(),
        ))
        .map_err(de)?;
        area.draw(&Rectangle::new(
            [(x, y), (x + 16, y + 16)],
            BLACK.stroke_width(1),
        ))
        .map_err(de)?;
        area.draw(&Text::new(
            "no value",
            (x + 22, y + 8),
            font(14).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(de)?;
    }
    if p.scale.diverging {
        let note = format!("±{}", fmt_value(hi));
        area.draw(&Text::new(
            note,
            (xr.start - ax0, (yr.start - ay0 - 6).max(8)),
            font(13).pos(Pos::new(HPos::Left, VPos::Bottom)),
        ))
        .map_err(de)?;
    }
    Ok(())
}

pub(crate) fn png(h: &Heatmap) -> Result<Vec<u8>, RenderError> {
    let p = prepare(h)?;
    render_png(SIZE, |root| draw(root, h, &p, RasterMode::Blit).map(|_| ()))
}

pub(crate) fn svg(h: &Heatmap) -> Result<String, RenderError> {
    let p = prepare(h)?;
    let mut rect = (0, 0, 1, 1);
    let doc = render_svg(SIZE, |root| {
        rect = draw(root, h, &p, RasterMode::Placeholder)?;
        Ok(())
    })?;
    let (x, y, w, hh) = rect;
    let img = raster(&p, w as usize, hh as usize);
    let png = encode_png(w, hh, &img)?;
    let image = format!(
        "<image x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{hh}\" preserveAspectRatio=\"none\" \
         image-rendering=\"optimizeSpeed\" style=\"image-rendering:pixelated\" \
         xmlns:xlink=\"http://www.w3.org/1999/xlink\" xlink:href=\"data:image/png;base64,{}\"/>",
        base64(&png)
    );
    replace_placeholder(&doc, &image)
}

/// Replaces the placeholder `<rect .../>` element with `replacement`.
fn replace_placeholder(doc: &str, replacement: &str) -> Result<String, RenderError> {
    let missing = || RenderError::Draw("SVG raster placeholder not found".to_string());
    let at = doc.find(SENTINEL_ATTR).ok_or_else(missing)?;
    let start = doc[..at].rfind("<rect").ok_or_else(missing)?;
    let end = at + doc[at..].find("/>").ok_or_else(missing)? + 2;
    let mut out = String::with_capacity(doc.len() + replacement.len());
    out.push_str(&doc[..start]);
    out.push_str(replacement);
    out.push_str(&doc[end..]);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_cover_everything() {
        let b = block_starts(1000, 250);
        assert_eq!((b[0], b[250], b.len()), (0, 1000, 251));
        assert!(b.windows(2).all(|w| w[1] - w[0] == 4));
        let b = block_starts(300, 250);
        assert!(b.windows(2).all(|w| (1..=2).contains(&(w[1] - w[0]))));
    }

    #[test]
    fn edges_of_grid() {
        assert_eq!(
            edges(&[0.0, 1.0, 2.0]).ok(),
            Some(vec![-0.5, 0.5, 1.5, 2.5])
        );
        assert_eq!(edges(&[3.0]).ok(), Some(vec![2.5, 3.5]));
        assert_eq!(cell_of(&[0.0, 1.0, 2.0], -5.0), 0);
        assert_eq!(cell_of(&[0.0, 1.0, 2.0], 1.5), 1);
        assert_eq!(cell_of(&[0.0, 1.0, 2.0], 9.0), 1);
    }

    #[test]
    fn decreasing_axes_are_flipped() {
        let h = Heatmap {
            title: "",
            x: &[2.0, 1.0],
            y: &[0.0],
            x_label: "",
            y_label: "",
            values: &[5.0, -5.0],
            colorbar_label: "",
            diverging: true,
            markers: &[],
        };
        let p = prepare(&h).expect("valid");
        assert_eq!(p.xe, vec![0.5, 1.5, 2.5]);
        // Left cell (x = 1) holds -5 (blue), right cell (x = 2) holds +5 (red).
        assert!(p.rgb[0].2 > p.rgb[0].0);
        assert!(p.rgb[1].0 > p.rgb[1].2);
    }
}
