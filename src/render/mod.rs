//! Encoders and pictures: SVG/PNG plots and NPY arrays.
//!
//! Plain functions on plain, borrowed data types; nothing here knows about
//! HTTP or async runtimes. Every drawing function returns
//! `Result<_, RenderError>` and never panics on odd input:
//!
//! - **Structurally empty input** (no grid axis, no x samples, no panels, no
//!   points at all) is an error, [`RenderError::Empty`]. Shape mismatches are
//!   [`RenderError::InvalidInput`].
//! - **Non-finite values** (NaN, ±∞) are treated as missing: grey cells in a
//!   heatmap, gaps in a line, skipped points in a scatter or profile. A picture
//!   whose values are *all* missing is still drawn (with a "no finite values"
//!   note), since its geometry is valid.
//! - **Degenerate ranges** (all-equal values, a single row or column) are
//!   padded so that axes and colour bars stay readable.
//!
//! Text is drawn with DejaVu Sans, embedded in the binary and registered with
//! plotters on first use, so PNG output does not depend on system fonts. SVG
//! output names the `sans-serif` family and leaves glyphs to the viewer.

mod backend;
mod color;
mod heatmap;
mod npy;
mod plot;
mod profile;
mod scatter;
mod ticks;
mod timeplot;

pub use color::gradient_color;
pub use npy::{npy_f64, npy_f64_of};

/// Errors from rendering pictures or encoding arrays.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// There is nothing to draw (e.g. an empty grid axis or no panels).
    #[error("nothing to draw: {0}")]
    Empty(String),
    /// The input is inconsistent (length mismatch, non-monotonic grid, zero direction, ...).
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// The embedded font could not be loaded.
    #[error("the embedded font could not be registered")]
    Font,
    /// The drawing backend reported an error.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Png(String),
}

/// One marked point on a heatmap (e.g. the min/max configurations), in the
/// heatmap's data coordinates, with a text label drawn beside the symbol.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Position along the heatmap's x axis (x data units).
    pub x: f64,
    /// Position along the heatmap's y axis (y data units).
    pub y: f64,
    /// Text drawn next to the marker symbol.
    pub label: String,
}

/// A heatmap over a regular grid. `values` is row-major with rows indexed by
/// `y` and columns by `x`: `values[i * x.len() + j]` is at `(x[j], y[i])`.
/// Non-finite cells are drawn grey.
///
/// `x` and `y` must be finite and strictly monotonic (increasing or
/// decreasing); each value fills the cell between the midpoints to its
/// neighbours (half a step beyond the ends; ±0.5 units for a single point).
///
/// **Downsampling:** grids larger than 250 cells along an axis are reduced
/// for drawing by *nearest sampling*: each axis is split into 250 contiguous
/// blocks of ⌊n/250⌋ or ⌈n/250⌉ source cells, and each drawn cell (spanning
/// its whole block) takes the value of the block's centre cell. Unlike a
/// block mean this keeps sign boundaries sharp and shows only values that
/// occur in the data (a mean across a +/− boundary would draw a spurious
/// white line). The colour limits and colour bar use the full-resolution data.
#[derive(Debug, Clone, Copy)]
pub struct Heatmap<'a> {
    /// Title drawn above the picture.
    pub title: &'a str,
    /// Column coordinates (x data units), length = number of columns.
    pub x: &'a [f64],
    /// Row coordinates (y data units), length = number of rows.
    pub y: &'a [f64],
    /// x axis label with units, e.g. "OC angle φ (deg)".
    pub x_label: &'a str,
    /// y axis label with units, e.g. "C7 angle θ (deg)".
    pub y_label: &'a str,
    /// Row-major cell values, `y.len() * x.len()` of them.
    pub values: &'a [f64],
    /// Colour bar label with units, e.g. "FRA (rad/s² per N)".
    pub colorbar_label: &'a str,
    /// Diverging colour map centred on zero (blue negative, white 0, red
    /// positive) with symmetric limits ±max|v|; otherwise a sequential
    /// (viridis-like) map from min to max.
    pub diverging: bool,
    /// Points to mark; markers with non-finite coordinates or outside the
    /// grid's extent are not drawn.
    pub markers: &'a [Marker],
}

/// Renders a heatmap as an SVG document (900×700 px).
///
/// The cell raster is embedded as a PNG image (at the plot area's pixel
/// resolution) so the document stays small for any grid size; axes, colour
/// bar, markers and text are vector elements.
pub fn heatmap_svg(h: &Heatmap) -> Result<String, RenderError> {
    heatmap::svg(h)
}

/// Renders a heatmap as PNG file bytes (900×700 px, 8-bit RGB).
pub fn heatmap_png(h: &Heatmap) -> Result<Vec<u8>, RenderError> {
    heatmap::png(h)
}

/// A sample along a head profile with its admittance (paper Fig. 4a).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileSample {
    /// Sample point on the outline, world coordinates (m).
    pub point: [f64; 2],
    /// Value at the point (units given by [`ProfilePlot::value_label`]);
    /// non-finite values are drawn as a grey dot without a line.
    pub value: f64,
}

/// Outline of a head profile in world coordinates (metres), with a line drawn
/// at each sample: the line starts at the sample point, runs along
/// `-direction` (toward where the force comes from), its length proportional
/// to |value| (the longest line = `max_line_fraction` of the outline's
/// extent), coloured by the sign of value (red positive, blue negative). The
/// sample with `highlight` index is marked (e.g. the minimum |FRA|). A caption
/// states the scale and units. Axes are "x (m)" and "y (m)" at equal scale.
#[derive(Debug, Clone, Copy)]
pub struct ProfilePlot<'a> {
    /// Title drawn above the picture.
    pub title: &'a str,
    /// Outline vertices (m), drawn as a polyline in order (repeat the first
    /// point to close it). Non-finite vertices break the line.
    pub outline: &'a [[f64; 2]],
    /// Samples along the outline.
    pub samples: &'a [ProfileSample],
    /// Force direction in the world frame (normalised here; must be finite
    /// and non-zero).
    pub direction: [f64; 2],
    /// Name and units of the sample values, e.g. "FRA (rad/s² per N)".
    pub value_label: &'a str,
    /// Index into `samples` to mark; ignored if out of range.
    pub highlight: Option<usize>,
    /// Length of the longest line as a fraction of the outline's extent (the
    /// larger side of its bounding box), e.g. 0.6; must be finite and > 0.
    pub max_line_fraction: f64,
}

/// Renders a head-profile admittance plot as an SVG document. The canvas
/// follows the outline's aspect ratio: the plot area is 620 px on its longer
/// side (at least 480 px wide), plus axes, title and caption.
pub fn profile_svg(p: &ProfilePlot) -> Result<String, RenderError> {
    profile::svg(p)
}

/// One named line: `y[k]` is plotted at the owning plot's `x[k]`.
/// Non-finite values leave gaps.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Legend text.
    pub label: &'a str,
    /// Values, same length as the plot's x axis (units of the panel's y label).
    pub y: &'a [f64],
}

/// One panel of a [`TimePlot`]: a y axis and the lines drawn against it.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    /// y axis label with units, e.g. "ω (rad/s)".
    pub y_label: &'a str,
    /// Lines in this panel. Two or fewer get distinct palette colours; more
    /// are coloured along [`gradient_color`] (blue first → red last).
    pub series: Vec<Series<'a>>,
}

/// Line series over a common x axis, stacked panels sharing x (e.g. angular
/// velocity and acceleration over time), with an optional shaded band series
/// in every panel (e.g. the force, drawn as a translucent filled area on a
/// secondary right-hand scale, labelled) — like the paper's Fig. 2 / 5c–e.
///
/// Series longer than about 4000 points are decimated for drawing by keeping
/// the first, minimum, maximum and last point of each of ~1000 index buckets,
/// which preserves peaks.
#[derive(Debug, Clone)]
pub struct TimePlot<'a> {
    /// Title drawn above the picture.
    pub title: &'a str,
    /// Shared x values (e.g. time in ms); non-finite entries are skipped.
    pub x: &'a [f64],
    /// x axis label with units, e.g. "t (ms)".
    pub x_label: &'a str,
    /// Panels, top to bottom (1 to 24).
    pub panels: Vec<Panel<'a>>,
    /// Optional shaded series (e.g. force magnitude in N), same length as `x`,
    /// drawn in every panel against a right-hand axis.
    pub shade: Option<Series<'a>>,
    /// Right-hand axis label for the shade, with units, e.g. "F (N)".
    pub shade_label: &'a str,
}

/// Renders a stacked time plot as an SVG document (900 px wide, height
/// growing with the number of panels and legend entries).
pub fn time_plot_svg(p: &TimePlot) -> Result<String, RenderError> {
    timeplot::svg(p)
}

/// Renders a stacked time plot as PNG file bytes (same layout as
/// [`time_plot_svg`], 8-bit RGB).
pub fn time_plot_png(p: &TimePlot) -> Result<Vec<u8>, RenderError> {
    timeplot::png(p)
}

/// A scatter with an optional fitted line (e.g. paper Fig. 4b: predicted vs
/// simulated peak). When the x and y data ranges overlap and their spans are
/// within a factor 4 of each other, both axes share one range and a dashed
/// y = x reference is drawn; otherwise each axis gets its own range.
#[derive(Debug, Clone, Copy)]
pub struct Scatter<'a> {
    /// Title drawn above the picture.
    pub title: &'a str,
    /// x values; pairs with a non-finite coordinate are skipped.
    pub x: &'a [f64],
    /// y values, same length as `x`.
    pub y: &'a [f64],
    /// x axis label with units.
    pub x_label: &'a str,
    /// y axis label with units.
    pub y_label: &'a str,
    /// Optional fitted line `y = slope * x + intercept`.
    pub line: Option<(f64, f64)>,
    /// Legend text for the fitted line.
    pub line_label: &'a str,
}

/// Renders a scatter plot as an SVG document (about 760×720 px, square plot area).
pub fn scatter_svg(s: &Scatter) -> Result<String, RenderError> {
    scatter::svg(s)
}
