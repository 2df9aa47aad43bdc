//! Layout helpers shared by the plots.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};

use super::RenderError;
use super::backend::{de, font};
use super::ticks::{fmt_tick, tick_step, ticks};

/// Height reserved for the title (px).
const TITLE_H: u32 = 44;

/// Draws `title` centred at the top of `area` (shrinking the font for long
/// titles) and returns the area below it.
pub(crate) fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, RenderError> {
    let (w, _) = area.dim_in_pixel();
    let (head, body) = area.split_vertically(TITLE_H);
    if !title.is_empty() {
        let mut size = 24.0;
        while size > 11.0 {
            let (tw, _) = area.estimate_text_size(title, &font(size)).map_err(de)?;
            if tw + 20 <= w {
                break;
            }
            size -= 1.0;
        }
        head.draw(&Text::new(
            title.to_string(),
            ((w / 2) as i32, (TITLE_H / 2 + 2) as i32),
            font(size).pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(de)?;
    }
    Ok(body)
}

/// Draws `text` on a translucent white box beside pixel `anchor` (to the
/// right, or to the left if it would leave `bounds` = (x0, y0, x1, y1)).
pub(crate) fn label_box<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    anchor: (i32, i32),
    offset: i32,
    bounds: (i32, i32, i32, i32),
) -> Result<(), RenderError> {
    let style = font(14);
    let (tw, th) = root.estimate_text_size(text, &style).map_err(de)?;
    let (tw, th) = (tw as i32, th as i32);
    let pad = 3;
    let mut x = anchor.0 + offset;
    if x + tw + 2 * pad > bounds.2 {
        x = anchor.0 - offset - tw - 2 * pad;
    }
    x = x.max(bounds.0);
    let y = (anchor.1 - th / 2 - pad)
        .min(bounds.3 - th - 2 * pad)
        .max(bounds.1);
    root.draw(&Rectangle::new(
        [(x, y), (x + tw + 2 * pad, y + th + 2 * pad)],
        WHITE.mix(0.85).filled(),
    ))
    .map_err(de)?;
    root.draw(&Rectangle::new(
        [(x, y), (x + tw + 2 * pad, y + th + 2 * pad)],
        RGBColor(90, 90, 90).stroke_width(1),
    ))
    .map_err(de)?;
    root.draw(&Text::new(
        text.to_string(),
        (x + pad, y + pad + th / 2),
        style.pos(Pos::new(HPos::Left, VPos::Center)),
    ))
    .map_err(de)?;
    Ok(())
}

/// A linear f64 axis with our own tick positions and tick label format.
#[derive(Debug, Clone)]
pub(crate) struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    step: f64,
}

impl Axis {
    /// An axis over `[lo, hi]` with about `target` ticks.
    pub(crate) fn new(lo: f64, hi: f64, target: usize) -> Self {
        Self {
            lo,
            hi,
            ticks: ticks(lo, hi, target),
            step: tick_step(lo, hi, target),
        }
    }

    /// An axis over `[lo, hi]` without ticks.
    pub(crate) fn bare(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            ticks: Vec::new(),
            step: 1.0,
        }
    }
}

impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        let len = f64::from(limit.1 - limit.0);
        if !t.is_finite() {
            return if t > 0.0 { limit.1 } else { limit.0 };
        }
        // Keep far-away points representable (they are clipped anyway).
        let px = (len * t).clamp(-1e6, 1e6);
        if len >= 0.0 {
            limit.0 + (px + 1e-3).floor() as i32
        } else {
            limit.0 + (px - 1e-3).ceil() as i32
        }
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() || hint.max_num_points() == 0 {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for Axis {
    fn format_ext(&self, v: &f64) -> String {
        fmt_tick(*v, self.step, self.lo.abs().max(self.hi.abs()))
    }
}

impl Axis {
    /// Widest tick label in pixels at the given font size.
    pub(crate) fn max_label_width<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        size: f64,
    ) -> Result<u32, RenderError> {
        let style = font(size);
        let mut w = 0;
        for t in &self.ticks {
            let (tw, _) = area
                .estimate_text_size(
                    &fmt_tick(*t, self.step, self.lo.abs().max(self.hi.abs())),
                    &style,
                )
                .map_err(de)?;
            w = w.max(tw);
        }
        Ok(w)
    }
}

/// How a legend entry's key is drawn.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Key {
    /// A solid line of the given colour and width (px).
    Line(RGBColor, u32),
    /// A dashed line.
    Dashed(RGBColor),
    /// A filled dot.
    Dot(RGBColor),
    /// A translucent filled box (colour, opacity).
    Fill(RGBColor, f64),
    /// A highlight ring.
    Ring,
    /// An arrow along a world-frame unit direction (x right, y up).
    Arrow(f64, f64),
}

/// Draws a key symbol centred vertically at `y`, spanning `x..x + 24`.
pub(crate) fn draw_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    key: Key,
    (x, y): (i32, i32),
) -> Result<(), RenderError> {
    match key {
        Key::Line(c, w) => area
            .draw(&PathElement::new(
                vec![(x, y), (x + 24, y)],
                c.stroke_width(w),
            ))
            .map_err(de)?,
        Key::Dashed(c) => dashed(area, (x, y), (x + 24, y), c)?,
        Key::Dot(c) => area
            .draw(&Circle::new((x + 12, y), 4, c.filled()))
            .map_err(de)?,
        Key::Fill(c, a) => {
            area.draw(&Rectangle::new(
                [(x, y - 6), (x + 24, y + 6)],
                c.mix(a).filled(),
            ))
            .map_err(de)?;
            area.draw(&Rectangle::new(
                [(x, y - 6), (x + 24, y + 6)],
                c.mix(0.8).stroke_width(1),
            ))
            .map_err(de)?;
        }
        Key::Arrow(dx, dy) => {
            let (ux, uy) = (dx, -dy);
            let c = (f64::from(x) + 12.0, f64::from(y));
            let tail = (
                (c.0 - ux * 11.0).round() as i32,
                (c.1 - uy * 11.0).round() as i32,
            );
            let head = (
                (c.0 + ux * 11.0).round() as i32,
                (c.1 + uy * 11.0).round() as i32,
            );
            area.draw(&PathElement::new(vec![tail, head], BLACK.stroke_width(2)))
                .map_err(de)?;
            let wing = |sgn: f64| {
                let (wx, wy) = (-ux * 8.0 - sgn * uy * 5.0, -uy * 8.0 + sgn * ux * 5.0);
                (
                    (f64::from(head.0) + wx).round() as i32,
                    (f64::from(head.1) + wy).round() as i32,
                )
            };
            area.draw(&Polygon::new(
                vec![head, wing(1.0), wing(-1.0)],
                BLACK.filled(),
            ))
            .map_err(de)?;
        }
        Key::Ring => {
            area.draw(&Circle::new((x + 12, y), 7, BLACK.stroke_width(2)))
                .map_err(de)?;
            area.draw(&Circle::new((x + 12, y), 2, BLACK.filled()))
                .map_err(de)?;
        }
    }
    Ok(())
}

/// Draws `entries` as a legend with its top-left corner at `at`, one entry
/// per `line_h` px, optionally on a white framed box. Returns the legend's size.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Key, String)],
    at: (i32, i32),
    size: f64,
    line_h: i32,
    boxed: bool,
) -> Result<(i32, i32), RenderError> {
    if entries.is_empty() {
        return Ok((0, 0));
    }
    let style = font(size);
    let mut text_w = 0;
    for (_, label) in entries {
        text_w = text_w.max(area.estimate_text_size(label, &style).map_err(de)?.0 as i32);
    }
    let pad = 6;
    let w = pad + 24 + 6 + text_w + pad;
    let h = 2 * pad + line_h * entries.len() as i32 - (line_h - size as i32).max(0) / 2;
    if boxed {
        area.draw(&Rectangle::new(
            [at, (at.0 + w, at.1 + h)],
            WHITE.mix(0.85).filled(),
        ))
        .map_err(de)?;
        area.draw(&Rectangle::new(
            [at, (at.0 + w, at.1 + h)],
            RGBColor(120, 120, 120).stroke_width(1),
        ))
        .map_err(de)?;
    }
    for (k, (key, label)) in entries.iter().enumerate() {
        let y = at.1 + pad + line_h * k as i32 + line_h / 2;
        draw_key(area, *key, (at.0 + pad, y))?;
        area.draw(&Text::new(
            label.clone(),
            (at.0 + pad + 30, y),
            style.clone().pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(de)?;
    }
    Ok((w, h))
}

/// Draws a dashed line between two pixel positions.
pub(crate) fn dashed<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    a: (i32, i32),
    b: (i32, i32),
    color: RGBColor,
) -> Result<(), RenderError> {
    let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
    let len = dx.hypot(dy);
    let (dash, gap) = (7.0, 5.0);
    let mut s = 0.0;
    while s < len {
        let e = (s + dash).min(len);
        let p = |t: f64| {
            (
                a.0 + (dx * t / len).round() as i32,
                a.1 + (dy * t / len).round() as i32,
            )
        };
        area.draw(&PathElement::new(vec![p(s), p(e)], color.stroke_width(2)))
            .map_err(de)?;
        s += dash + gap;
    }
    Ok(())
}

/// The part of the line `y = slope * x + intercept` inside the box
/// `[x0, x1] × [y0, y1]`, if any.
pub(crate) fn clip_line(
    (slope, intercept): (f64, f64),
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    if !(slope.is_finite() && intercept.is_finite()) {
        return None;
    }
    let (mut a, mut b) = (x0, x1);
    if slope != 0.0 {
        let (ta, tb) = ((y0 - intercept) / slope, (y1 - intercept) / slope);
        let (lo, hi) = if ta <= tb { (ta, tb) } else { (tb, ta) };
        a = a.max(lo);
        b = b.min(hi);
    } else if !(y0..=y1).contains(&intercept) {
        return None;
    }
    if a.partial_cmp(&b) != Some(std::cmp::Ordering::Less) {
        return None;
    }
    Some(((a, slope * a + intercept), (b, slope * b + intercept)))
}
