//! Colour maps.

use plotters::style::RGBColor;

/// Colour of missing (non-finite) cells and values.
pub(crate) const NAN_GREY: (u8, u8, u8) = (165, 165, 165);
/// Line colour for positive values (red).
pub(crate) const POS_RED: RGBColor = RGBColor(200, 30, 40);
/// Line colour for negative values (blue).
pub(crate) const NEG_BLUE: RGBColor = RGBColor(30, 90, 200);
/// Palette for panels with at most two series.
pub(crate) const PALETTE: [RGBColor; 2] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40)];

/// Viridis control points at t = 0, 1/8, ..., 1 (matplotlib's viridis).
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// Diverging blue–white–red control points at t = 0, 0.1, ..., 1
/// (ColorBrewer RdBu, reversed, with a pure white centre).
const DIVERGING: [(u8, u8, u8); 11] = [
    (5, 48, 97),
    (33, 102, 172),
    (67, 147, 195),
    (146, 197, 222),
    (209, 229, 240),
    (255, 255, 255),
    (253, 219, 199),
    (244, 165, 130),
    (214, 96, 77),
    (178, 24, 43),
    (103, 0, 31),
];

fn lerp_table(table: &[(u8, u8, u8)], t: f64) -> (u8, u8, u8) {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.5
    };
    let n = table.len() - 1;
    let pos = t * n as f64;
    let i = (pos.floor() as usize).min(n - 1);
    let f = pos - i as f64;
    let (a, b) = (table[i], table[i + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + (f64::from(q) - f64::from(p)) * f).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Sequential viridis-like map, `t` in [0, 1] (clamped).
pub(crate) fn viridis(t: f64) -> (u8, u8, u8) {
    lerp_table(&VIRIDIS, t)
}

/// Diverging blue (0) → white (0.5) → red (1) map, `t` clamped to [0, 1].
pub(crate) fn diverging(t: f64) -> (u8, u8, u8) {
    lerp_table(&DIVERGING, t)
}

/// Colour for the `t`-th of a family of lines (e.g. activation levels): blue
/// at `t = 0` through violet and magenta to red at `t = 1`, as 8-bit RGB.
/// `t` is clamped to [0, 1]; NaN gives mid-grey.
pub fn gradient_color(t: f64) -> (u8, u8, u8) {
    if t.is_nan() {
        return (128, 128, 128);
    }
    let t = t.clamp(0.0, 1.0);
    // Hue from 230° (blue) up through 300° (magenta) to 360° (red), with
    // slightly lower value in the middle so neighbours stay distinguishable.
    let hue = 230.0 + 130.0 * t;
    let sat = 0.85;
    let val = 0.85 - 0.1 * (1.0 - (2.0 * t - 1.0).abs());
    hsv(hue % 360.0, sat, val)
}

fn hsv(h: f64, s: f64, v: f64) -> (u8, u8, u8) {
    let c = v * s;
    let hp = h / 60.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let q = |u: f64| ((u + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    (q(r), q(g), q(b))
}

/// Maps values to colours for a heatmap.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ColorScale {
    /// Value at the bottom of the colour bar.
    pub lo: f64,
    /// Value at the top of the colour bar.
    pub hi: f64,
    /// Diverging (blue–white–red) rather than sequential (viridis).
    pub diverging: bool,
}

impl ColorScale {
    /// Colour of a value; grey for non-finite values.
    pub(crate) fn color(&self, v: f64) -> (u8, u8, u8) {
        if !v.is_finite() {
            return NAN_GREY;
        }
        let t = (v - self.lo) / (self.hi - self.lo);
        if self.diverging {
            diverging(t)
        } else {
            viridis(t)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[8]);
        assert_eq!(viridis(f64::NAN), viridis(0.5));
        assert_eq!(diverging(0.5), (255, 255, 255));
        let (r0, _, b0) = gradient_color(0.0);
        let (r1, _, b1) = gradient_color(1.0);
        assert!(b0 > 150 && r0 < 100, "blue at 0");
        assert!(r1 > 150 && b1 < 100, "red at 1");
        assert_eq!(gradient_color(-3.0), gradient_color(0.0));
        assert_eq!(gradient_color(7.0), gradient_color(1.0));
        assert_eq!(gradient_color(f64::NAN), (128, 128, 128));
    }

    #[test]
    fn scale_signs() {
        let s = ColorScale {
            lo: -2.0,
            hi: 2.0,
            diverging: true,
        };
        let (r, _, b) = s.color(-2.0);
        assert!(b > r);
        let (r, _, b) = s.color(2.0);
        assert!(r > b);
        assert_eq!(s.color(0.0), (255, 255, 255));
        assert_eq!(s.color(f64::NAN), NAN_GREY);
    }
}
