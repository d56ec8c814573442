//! A small declarative figure description rendered to PNG and SVG.
//!
//! gearvib draws all its figures (Campbell diagrams, frequency responses, time
//! courses of the meshes, bifurcation diagrams, spectra on a logarithmic
//! amplitude axis ([`Panel::log_y`]) with their excitation frequencies marked by
//! vertical lines ([`VLine`]), phase portraits) through this one API so that they
//! share one look: white background, framed axes with light grid lines, outward
//! ticks with "nice" values, an embedded font, and a legend that does not hide
//! data. Physics code only fills in numbers; no plotters type leaks out.
//!
//! Sizes given in pixels (line widths, marker sizes) refer to a figure
//! 1200 px wide and scale with [`Figure::width`], so a figure rendered at double
//! width looks the same, only sharper.
//!
//! Robustness rules: non-finite values are skipped (they break lines into
//! pieces), `x` and `y` of unequal length are truncated to the shorter one, data
//! outside explicit ranges is clipped, and empty panels show "no data" instead of
//! failing. Series never leave their panel: in the PNG no pixel of a series lies
//! outside its plotting rectangle ([`Figure::layout`] tells where that is).
//!
//! # Many points
//!
//! Time courses of long runs and bifurcation diagrams have 10⁵ to 10⁷ points.
//! They are reduced to what the image can show before anything is drawn, without
//! changing the picture: a line keeps at most four points (first, lowest,
//! highest, last) per pixel column, so its envelope is exact, and markers of one
//! series are kept once per pixel (once per output pixel in SVG). The PNG
//! rasterises each series itself, as the union of its strokes and markers, so the
//! drawing cost and the SVG size are bounded by the image size, not by the
//! number of points.
//!
//! # Bifurcation diagrams
//!
//! One panel per gear mesh with every maximum of the gearing deformation as a
//! small light-grey dot and every minimum as a black dot over the parameter,
//! reference lines GD = 0 and GD = −c ([`RefLine`], labelled in place), further
//! marker series for another sweep direction, and beneath the panels thin
//! [`BandStrip`]s that colour the parameter axis by category (mesh regime,
//! period), each with a caption that names the strip and its categories:
//!
//! ```no_run
//! use gearvib_output::plot::{BandStrip, Color, Figure, Legend, MarkerShape, Panel, RefLine, Series};
//! # let (speed, maxima, minima): (Vec<f64>, Vec<f64>, Vec<f64>) = (vec![], vec![], vec![]);
//! # let (steps, regime): (Vec<f64>, Vec<Option<usize>>) = (vec![], vec![]); // one entry per speed step
//! # let c = 0.1;
//! let panel = Panel::new("GD G1 [µm]")
//!     .with_series(Series::markers("maxima", speed.clone(), maxima, MarkerShape::Circle, 0.8, Color::LightGrey))
//!     .with_series(Series::markers("minima", speed, minima, MarkerShape::Circle, 0.8, Color::Black))
//!     .with_ref_line(RefLine::new(0.0, "GD = 0", Color::Black))
//!     .with_ref_line(RefLine::new(-c, "GD = −c", Color::Red))
//!     .with_legend(Legend::Outside);
//! let regimes = BandStrip::new("Mesh regime G1")
//!     .with_category("constant", Color::Rgb(166, 206, 227))
//!     .with_category("interruption", Color::Rgb(253, 191, 111))
//!     .with_category("inverse", Color::Rgb(227, 26, 28))
//!     .with_samples(&steps, &regime); // category index per step, None: unknown
//! Figure::panels("Bifurcation diagram", "input speed [rpm]", vec![panel])
//!     .with_band(regimes)
//!     .write_all("results", "bifurcation")?;
//! # Ok::<(), gearvib_output::OutputError>(())
//! ```

mod geom;
mod raster;
mod render;
mod ticks;

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::atomic::{ensure_dir, write_atomic, write_atomic_with};
use crate::OutputError;

/// Series colour: a fixed, colour-blind-friendly-ish palette (matplotlib's
/// "tab10") plus black, greys and free RGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Color {
    /// #1f77b4
    Blue,
    /// #ff7f0e
    Orange,
    /// #2ca02c
    Green,
    /// #d62728
    Red,
    /// #9467bd
    Purple,
    /// #8c564b
    Brown,
    /// #e377c2
    Pink,
    /// #7f7f7f
    Grey,
    /// #bcbd22
    Olive,
    /// #17becf
    Cyan,
    /// #000000
    Black,
    /// #b4b4b4, e.g. for the maxima of a bifurcation diagram.
    LightGrey,
    /// Any colour.
    Rgb(u8, u8, u8),
}

impl Color {
    /// The default colour cycle (the first ten variants).
    pub const CYCLE: [Color; 10] = [
        Color::Blue,
        Color::Orange,
        Color::Green,
        Color::Red,
        Color::Purple,
        Color::Brown,
        Color::Pink,
        Color::Grey,
        Color::Olive,
        Color::Cyan,
    ];

    /// The `i`-th colour of [`Color::CYCLE`], wrapping around; handy for
    /// "one colour per mode/mesh" loops.
    pub fn cycle(i: usize) -> Color {
        Self::CYCLE[i % Self::CYCLE.len()]
    }

    /// The RGB components.
    pub fn rgb(self) -> (u8, u8, u8) {
        match self {
            Color::Blue => (0x1f, 0x77, 0xb4),
            Color::Orange => (0xff, 0x7f, 0x0e),
            Color::Green => (0x2c, 0xa0, 0x2c),
            Color::Red => (0xd6, 0x27, 0x28),
            Color::Purple => (0x94, 0x67, 0xbd),
            Color::Brown => (0x8c, 0x56, 0x4b),
            Color::Pink => (0xe3, 0x77, 0xc2),
            Color::Grey => (0x7f, 0x7f, 0x7f),
            Color::Olive => (0xbc, 0xbd, 0x22),
            Color::Cyan => (0x17, 0xbe, 0xcf),
            Color::Black => (0, 0, 0),
            Color::LightGrey => (0xb4, 0xb4, 0xb4),
            Color::Rgb(r, g, b) => (r, g, b),
        }
    }

    pub(crate) fn to_plotters(self) -> RGBColor {
        let (r, g, b) = self.rgb();
        RGBColor(r, g, b)
    }
}

/// How the points of a series are connected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineKind {
    /// No line (markers only).
    None,
    /// Continuous line.
    Solid,
    /// Dashed line, for reference lines such as the 1x (or mesh-order) speed
    /// line of a Campbell diagram.
    Dashed,
    /// Dotted line.
    Dotted,
}

/// Marker shapes. Forward/backward whirl is conventionally shown with
/// up/down triangles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkerShape {
    /// Filled circle.
    Circle,
    /// Filled triangle pointing up.
    TriangleUp,
    /// Filled triangle pointing down.
    TriangleDown,
    /// Filled square.
    Square,
}

/// A marker: shape and size (half-width in pixels at 1200 px figure width).
/// Use sizes around 1 for scatters with 1e5 points (bifurcation diagrams).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    /// The shape.
    pub shape: MarkerShape,
    /// Half-width (radius) in pixels at 1200 px width.
    pub size: f64,
}

/// Appearance of a series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// Colour of line and markers.
    pub color: Color,
    /// Line kind ([`LineKind::None`] for a pure scatter).
    pub line: LineKind,
    /// Line width in pixels at 1200 px width.
    pub width: f64,
    /// Optional marker at every point.
    pub marker: Option<Marker>,
}

impl Style {
    /// Solid line, 2 px wide.
    pub fn solid(color: Color) -> Self {
        Style { color, line: LineKind::Solid, width: 2.0, marker: None }
    }

    /// Dashed line, 2 px wide.
    pub fn dashed(color: Color) -> Self {
        Style { line: LineKind::Dashed, ..Self::solid(color) }
    }

    /// Markers only.
    pub fn markers(shape: MarkerShape, size: f64, color: Color) -> Self {
        Style { color, line: LineKind::None, width: 2.0, marker: Some(Marker { shape, size }) }
    }
}

/// One data series. An empty `label` keeps it out of the legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; empty for no legend entry.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`; the longer one is truncated).
    pub y: Vec<f64>,
    /// Appearance.
    pub style: Style,
}

impl Series {
    /// A series with an explicit style.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, style: Style) -> Self {
        Series { label: label.into(), x, y, style }
    }

    /// A legend entry only: a filled square of `color` named `label`, no data
    /// (for the colours of [`Cell`]s).
    pub fn swatch(label: impl Into<String>, color: Color) -> Self {
        Series::new(label, Vec::new(), Vec::new(), Style::markers(MarkerShape::Square, 7.0, color))
    }

    /// Solid line.
    pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, color: Color) -> Self {
        Self::new(label, x, y, Style::solid(color))
    }

    /// Dashed line.
    pub fn dashed(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, color: Color) -> Self {
        Self::new(label, x, y, Style::dashed(color))
    }

    /// Markers only.
    pub fn markers(
        label: impl Into<String>,
        x: Vec<f64>,
        y: Vec<f64>,
        shape: MarkerShape,
        size: f64,
        color: Color,
    ) -> Self {
        Self::new(label, x, y, Style::markers(shape, size, color))
    }

    /// Sets the line width (pixels at 1200 px width).
    pub fn with_width(mut self, width: f64) -> Self {
        self.style.width = width;
        self
    }

    /// Adds (or replaces) a marker, keeping the line.
    pub fn with_marker(mut self, shape: MarkerShape, size: f64) -> Self {
        self.style.marker = Some(Marker { shape, size });
        self
    }
}

/// Where a panel's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Legend {
    /// The inside corner (upper right, upper left, lower right, lower left, in
    /// this order of preference) whose legend box covers no data; if every corner
    /// would cover data, outside to the right of the plot.
    #[default]
    Auto,
    /// Inside, upper left corner.
    UpperLeft,
    /// Inside, upper right corner.
    UpperRight,
    /// Inside, lower left corner.
    LowerLeft,
    /// Inside, lower right corner.
    LowerRight,
    /// Outside, right of the plotting area (never covers data).
    Outside,
    /// No legend.
    Hidden,
}

/// A horizontal reference line across the whole width of a panel, e.g.
/// GD = 0 (contact lost) or GD = −c (inverse mesh) in a time course or a
/// bifurcation diagram. It is labelled in place, at its right end (above the
/// line, or below it when there is no room), on a translucent white box so the
/// label stays readable over dense data; it has no legend entry. Its `y` counts
/// towards an automatic y range, so the line is always in view.
#[derive(Debug, Clone, PartialEq)]
pub struct RefLine {
    /// Ordinate in data units; a non-finite value draws nothing.
    pub y: f64,
    /// Label; empty for none.
    pub label: String,
    /// Colour of line and label.
    pub color: Color,
    /// Line kind ([`LineKind::None`] draws only the label).
    pub line: LineKind,
    /// Line width in pixels at 1200 px width.
    pub width: f64,
}

impl RefLine {
    /// A dashed, 1.5 px wide reference line.
    pub fn new(y: f64, label: impl Into<String>, color: Color) -> Self {
        RefLine { y, label: label.into(), color, line: LineKind::Dashed, width: 1.5 }
    }

    /// Sets the line kind (builder style).
    pub fn with_line(mut self, line: LineKind) -> Self {
        self.line = line;
        self
    }

    /// Sets the line width in pixels at 1200 px width (builder style).
    pub fn with_width(mut self, width: f64) -> Self {
        self.width = width;
        self
    }
}

/// A vertical reference line across the whole height of a panel, e.g. a mesh
/// harmonic or a bearing frequency in a spectrum. Its label (optional) goes at
/// the top of the panel, right of the line (left of it near the right edge),
/// on a translucent white box; a label
/// that would overlap an earlier one moves down a row (up to three rows), and
/// is left out if it still overlaps, so earlier lines' labels win. It has no
/// legend entry and does not count towards the x range: a line outside the
/// range is not drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct VLine {
    /// Abscissa in data units; a non-finite value draws nothing.
    pub x: f64,
    /// Label; empty for none.
    pub label: String,
    /// Colour of line and label.
    pub color: Color,
    /// Line kind ([`LineKind::None`] draws only the label).
    pub line: LineKind,
    /// Line width in pixels at 1200 px width.
    pub width: f64,
}

impl VLine {
    /// A dashed, 1.5 px wide vertical line.
    pub fn new(x: f64, label: impl Into<String>, color: Color) -> Self {
        VLine { x, label: label.into(), color, line: LineKind::Dashed, width: 1.5 }
    }

    /// Sets the line kind (builder style).
    pub fn with_line(mut self, line: LineKind) -> Self {
        self.line = line;
        self
    }
}

/// One category of a [`BandStrip`]: its legend label and colour.
#[derive(Debug, Clone, PartialEq)]
pub struct BandCategory {
    /// Legend text.
    pub label: String,
    /// Fill colour.
    pub color: Color,
}

/// A thin strip beneath the panels that colours intervals of the shared x axis
/// by category, e.g. the mesh regime (constant / interruption / inverse) or the
/// period (1, 2, 4, 8, aperiodic) of every parameter value of a bifurcation
/// diagram.
///
/// Above the strip a caption line shows `label` followed by a swatch and the
/// label of every category, in table order. Intervals are drawn in order (a
/// later one wins where they overlap), each at least one pixel wide, so that a
/// narrow window (one parameter step) stays visible; x not covered by any
/// interval stays white. An interval whose category is not in the table, or
/// with a non-finite bound, is skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct BandStrip {
    /// Name of the strip, shown at the start of its caption.
    pub label: String,
    /// The category table; intervals refer to it by index.
    pub categories: Vec<BandCategory>,
    /// `(x_from, x_to, category index)`, in data units of the x axis.
    pub intervals: Vec<(f64, f64, usize)>,
}

impl BandStrip {
    /// An empty strip.
    pub fn new(label: impl Into<String>) -> Self {
        BandStrip { label: label.into(), categories: Vec::new(), intervals: Vec::new() }
    }

    /// Appends a category to the table (builder style); its index is the
    /// number of categories before it.
    pub fn with_category(mut self, label: impl Into<String>, color: Color) -> Self {
        self.categories.push(BandCategory { label: label.into(), color });
        self
    }

    /// Adds an interval `[from, to]` of category `category` (builder style).
    pub fn with_interval(mut self, from: f64, to: f64, category: usize) -> Self {
        self.intervals.push((from, to, category));
        self
    }

    /// Adds the intervals of a sampled parameter sweep (builder style): sample
    /// `i` at `x[i]` has category `category[i]` (`None`: unknown, left white)
    /// and owns the x range half-way to its neighbours; runs of one category
    /// become one interval. The samples are sorted by x first; non-finite x
    /// are skipped and the longer slice is truncated.
    pub fn with_samples(mut self, x: &[f64], category: &[Option<usize>]) -> Self {
        let mut s: Vec<(f64, Option<usize>)> =
            x.iter().zip(category).filter(|(x, _)| x.is_finite()).map(|(&x, &c)| (x, c)).collect();
        s.sort_by(|a, b| a.0.total_cmp(&b.0));
        let n = s.len();
        let bound = |i: usize| -> f64 {
            // Boundary between sample i - 1 and sample i (0 < i < n).
            0.5 * s[i - 1].0 + 0.5 * s[i].0
        };
        let mut i = 0;
        while i < n {
            let mut j = i + 1;
            while j < n && s[j].1 == s[i].1 {
                j += 1;
            }
            if let Some(c) = s[i].1 {
                let from = if i == 0 { s[0].0 - if n > 1 { 0.5 * (s[1].0 - s[0].0) } else { 0.0 } } else { bound(i) };
                let to = if j == n {
                    s[n - 1].0 + if n > 1 { 0.5 * (s[n - 1].0 - s[n - 2].0) } else { 0.0 }
                } else {
                    bound(j)
                };
                self.intervals.push((from, to, c));
            }
            i = j;
        }
        self
    }
}

/// A rectangle of the rendered image in output pixels: the edges of the
/// pixels it covers, so pixel `(i, j)` (the unit square `[i, i+1) x [j, j+1)`)
/// belongs to it when that square overlaps `[x0, x1) x [y0, y1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelRect {
    /// Left edge.
    pub x0: f64,
    /// Top edge.
    pub y0: f64,
    /// Right edge (exclusive).
    pub x1: f64,
    /// Bottom edge (exclusive).
    pub y1: f64,
}

impl PixelRect {
    /// Whether pixel `(i, j)` overlaps the rectangle.
    pub fn contains_pixel(&self, i: u32, j: u32) -> bool {
        let (x, y) = (f64::from(i), f64::from(j));
        x + 1.0 > self.x0 && x < self.x1 && y + 1.0 > self.y0 && y < self.y1
    }
}

/// Where [`Figure::write_png`] puts things, in pixels of the PNG.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureLayout {
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
    /// Per panel, its plotting area including the frame. Series (lines and
    /// markers) are clipped to it: no pixel of a series lies outside.
    pub panels: Vec<PixelRect>,
    /// Per panel, its legend box, if one is drawn.
    pub legends: Vec<Option<PixelRect>>,
    /// Per band strip, the coloured bar (without the caption line).
    pub bands: Vec<PixelRect>,
}

/// One set of axes. A [`Figure`] stacks panels vertically; they share the x axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Y-axis label, with unit, e.g. `"Mesh force (N)"`.
    pub y_label: String,
    /// Explicit y range; `None` for automatic (data extent plus 5 %).
    pub y_range: Option<(f64, f64)>,
    /// The series, drawn in order (later ones on top).
    pub series: Vec<Series>,
    /// Horizontal reference lines, drawn over the series.
    pub ref_lines: Vec<RefLine>,
    /// Vertical reference lines, drawn over the series.
    pub v_lines: Vec<VLine>,
    /// Logarithmic y axis (decades): values ≤ 0 are not drawn (they break
    /// lines like non-finite values), ticks sit at powers of ten (and at 2 and
    /// 5 times them when the range spans less than two decades), labelled
    /// `10⁻⁶` etc.; an explicit `y_range` is in data units (both bounds > 0).
    pub log_y: bool,
    /// Legend placement.
    pub legend: Legend,
    /// Filled rectangles in data units, drawn under the series (the cells of a
    /// regime map, see [`Cell`]); they count for the automatic ranges.
    pub cells: Vec<Cell>,
}

/// A filled rectangle `[x0, x1] × [y0, y1]` in data units: one cell of a 2-D
/// map over two parameters (mesh regime or motion type per grid point). A map
/// names its colours in the legend with label-only series
/// ([`Series::swatch`]). Cells with a non-finite corner are skipped; cells are
/// clipped to the plotting area and drawn at least one pixel wide and high, so
/// a fine grid never loses a cell; cells of 6 px and more leave a one-pixel
/// seam of background at their right and lower edge, so that the grid of a
/// coarse map shows where neighbours share a colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Left and right edge.
    pub x0: f64,
    pub x1: f64,
    /// Lower and upper edge.
    pub y0: f64,
    pub y1: f64,
    /// Fill colour.
    pub color: Color,
}

impl Panel {
    /// An empty panel with automatic range and legend.
    pub fn new(y_label: impl Into<String>) -> Self {
        Panel {
            y_label: y_label.into(),
            y_range: None,
            series: Vec::new(),
            ref_lines: Vec::new(),
            v_lines: Vec::new(),
            log_y: false,
            legend: Legend::Auto,
            cells: Vec::new(),
        }
    }

    /// Adds a filled cell (builder style; see [`Cell`]).
    pub fn with_cell(mut self, cell: Cell) -> Self {
        self.cells.push(cell);
        self
    }

    /// Adds a vertical reference line (builder style).
    pub fn with_v_line(mut self, line: VLine) -> Self {
        self.v_lines.push(line);
        self
    }

    /// Makes the y axis logarithmic (builder style; see [`Panel::log_y`]).
    pub fn with_log_y(mut self) -> Self {
        self.log_y = true;
        self
    }

    /// Adds a series (builder style).
    pub fn with_series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Adds a horizontal reference line (builder style).
    pub fn with_ref_line(mut self, line: RefLine) -> Self {
        self.ref_lines.push(line);
        self
    }

    /// Sets the y range (builder style).
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Sets the legend placement (builder style).
    pub fn with_legend(mut self, legend: Legend) -> Self {
        self.legend = legend;
        self
    }
}

/// A figure: a title, a shared x axis and one or more vertically stacked panels.
///
/// ```no_run
/// use gearvib_output::plot::{Color, Figure, MarkerShape, Series};
/// let speed: Vec<f64> = (0..=60).map(|i| 100.0 * i as f64).collect();
/// let one_x: Vec<f64> = speed.iter().map(|n| n / 60.0).collect();
/// let fig = Figure::new("Campbell diagram", "Speed (rpm)", "Frequency (Hz)")
///     .with_series(Series::line("mode 1", speed.clone(), vec![80.0; 61], Color::Blue))
///     .with_series(Series::dashed("1x", speed.clone(), one_x, Color::Black))
///     .with_series(Series::markers(
///         "forward",
///         vec![4800.0],
///         vec![80.0],
///         MarkerShape::TriangleUp,
///         6.0,
///         Color::Red,
///     ));
/// fig.write_all("results", "campbell")?; // results/campbell.png + .svg
/// # Ok::<(), gearvib_output::OutputError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above the plot; empty for none.
    pub title: String,
    /// X-axis label (shown under the bottom panel).
    pub x_label: String,
    /// Explicit x range; `None` for automatic (data extent of all panels plus 2 %).
    pub x_range: Option<(f64, f64)>,
    /// The panels, top to bottom. An empty list renders like one empty panel.
    pub panels: Vec<Panel>,
    /// Band strips beneath the panels, top to bottom (see [`BandStrip`]).
    pub bands: Vec<BandStrip>,
    /// Draw grid lines at the major ticks.
    pub grid: bool,
    /// Image width in pixels (also the SVG canvas size).
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Figure {
    /// A single-panel figure, 1200 x 800 px.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            x_label: x_label.into(),
            x_range: None,
            panels: vec![Panel::new(y_label)],
            bands: Vec::new(),
            grid: true,
            width: 1200,
            height: 800,
        }
    }

    /// Vertically stacked panels sharing the x axis (e.g. one panel per gear
    /// mesh in a time-course figure). The height grows with the number of panels.
    pub fn panels(title: impl Into<String>, x_label: impl Into<String>, panels: Vec<Panel>) -> Self {
        let n = panels.len().max(1) as u32;
        Figure {
            title: title.into(),
            x_label: x_label.into(),
            x_range: None,
            panels,
            bands: Vec::new(),
            grid: true,
            width: 1200,
            height: (170 + 310 * n).min(4000),
        }
    }

    /// Adds a series to the last panel (creating one if there is none).
    pub fn add_series(&mut self, s: Series) {
        if self.panels.is_empty() {
            self.panels.push(Panel::new(""));
        }
        if let Some(p) = self.panels.last_mut() {
            p.series.push(s);
        }
    }

    /// Adds a series to the last panel (builder style).
    pub fn with_series(mut self, s: Series) -> Self {
        self.add_series(s);
        self
    }

    /// Adds a band strip beneath the panels (builder style) and makes the
    /// image [`BAND_HEIGHT`] pixels taller, so the panels keep their height.
    /// (Pushing onto [`Figure::bands`] directly keeps the size.)
    pub fn with_band(mut self, band: BandStrip) -> Self {
        self.bands.push(band);
        self.height = self.height.saturating_add(BAND_HEIGHT);
        self
    }

    /// Sets the x range (builder style).
    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Sets the y range of the last panel (builder style).
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        if let Some(p) = self.panels.last_mut() {
            p.y_range = Some((lo, hi));
        }
        self
    }

    /// Sets the legend placement of every panel (builder style).
    pub fn with_legend(mut self, legend: Legend) -> Self {
        for p in &mut self.panels {
            p.legend = legend;
        }
        self
    }

    /// Sets the image size in pixels (builder style).
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }

    /// Image size clamped to what the backends can handle.
    fn size(&self) -> (u32, u32) {
        (self.width.clamp(100, 20_000), self.height.clamp(100, 20_000))
    }

    /// Renders the figure as PNG to `path` (atomically; the directory is created).
    ///
    /// plotters rasterises without anti-aliasing, so figures of up to
    /// 8 Mpixel are drawn at twice the size and averaged down 2 x 2, which gives
    /// smooth lines and text at the final size. Series are rasterised by this
    /// crate, not by plotters, clipped to their panel (see [`Figure::layout`]).
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<(), OutputError> {
        let path = path.as_ref();
        let plot_err = |message: String| OutputError::Plot { path: path.to_path_buf(), message };
        crate::font::ensure_font().map_err(plot_err)?;
        let (w, h) = self.size();
        let ss = png_oversample(w, h);
        let (bw, bh) = (w * ss, h * ss);
        let mut big = vec![255u8; 3 * bw as usize * bh as usize];
        {
            let root = BitMapBackend::with_buffer(&mut big, (bw, bh)).into_drawing_area();
            let res = render::Res { target: render::Target::Bitmap, per_output_px: f64::from(ss) };
            render::draw(&self.log_view(), &root, res).map_err(plot_err)?;
            root.present().map_err(|e| plot_err(e.to_string()))?;
        }
        let pixels = if ss == 1 { big } else { downsample(&big, bw as usize, bh as usize, ss as usize) };
        write_atomic_with(path, |tmp| {
            let mut backend = BitMapBackend::new(tmp, (w, h));
            backend.blit_bitmap((0, 0), (w, h), &pixels).map_err(|e| plot_err(e.to_string()))?;
            backend.present().map_err(|e| plot_err(e.to_string()))
        })
    }

    /// The pixel rectangles of panels, legends and band strips in the PNG that
    /// [`Figure::write_png`] writes (the SVG's differ by rounding only), e.g.
    /// to check a rendering or to annotate it. Computing them costs about as
    /// much as the decimation of the data, not the drawing.
    pub fn layout(&self) -> Result<FigureLayout, String> {
        crate::font::ensure_font()?;
        let (w, h) = self.size();
        let ss = png_oversample(w, h);
        let res = render::Res { target: render::Target::Bitmap, per_output_px: f64::from(ss) };
        Ok(render::layout(&self.log_view(), f64::from(w * ss), f64::from(h * ss), res).pixel_layout(w, h))
    }

    /// Renders the figure as SVG to `path` (atomically; the directory is created).
    pub fn write_svg(&self, path: impl AsRef<Path>) -> Result<(), OutputError> {
        let path = path.as_ref();
        let svg = self.to_svg_string().map_err(|message| OutputError::Plot { path: path.to_path_buf(), message })?;
        write_atomic(path, svg.as_bytes())
    }

    /// Renders the figure as an SVG document in memory.
    ///
    /// plotters writes integer coordinates, which makes slanted lines visibly
    /// stair-stepped; the drawing is therefore made on a canvas
    /// [`SVG_OVERSAMPLE`] times larger and the `viewBox` maps it back to
    /// `width x height`. Lines are decimated to at most four points per output
    /// pixel column and markers to one per output pixel, so the file size is
    /// bounded by the image size, not by the number of points.
    pub fn to_svg_string(&self) -> Result<String, String> {
        crate::font::ensure_font()?;
        let (w, h) = self.size();
        let (bw, bh) = (w * SVG_OVERSAMPLE, h * SVG_OVERSAMPLE);
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (bw, bh)).into_drawing_area();
            let res = render::Res { target: render::Target::Svg, per_output_px: f64::from(SVG_OVERSAMPLE) };
            render::draw(&self.log_view(), &root, res)?;
            root.present().map_err(|e| e.to_string())?;
        }
        let big = format!("width=\"{bw}\" height=\"{bh}\"");
        let small = format!("width=\"{w}\" height=\"{h}\"");
        Ok(svg.replacen(&big, &small, 1))
    }

    /// The figure as the renderer sees it: the y data, reference lines and
    /// ranges of every [`Panel::log_y`] panel in decades (log10; values ≤ 0
    /// become NaN, which the renderer skips). Other figures are not copied.
    fn log_view(&self) -> std::borrow::Cow<'_, Figure> {
        if !self.panels.iter().any(|p| p.log_y) {
            return std::borrow::Cow::Borrowed(self);
        }
        let log = |v: f64| if v > 0.0 { v.log10() } else { f64::NAN };
        let mut fig = self.clone();
        for p in fig.panels.iter_mut().filter(|p| p.log_y) {
            for s in &mut p.series {
                s.y.iter_mut().for_each(|v| *v = log(*v));
            }
            for r in &mut p.ref_lines {
                r.y = log(r.y);
            }
            p.y_range = p.y_range.map(|(a, b)| (log(a), log(b)));
        }
        std::borrow::Cow::Owned(fig)
    }

    /// Writes `dir/stem.png` and `dir/stem.svg` and returns both paths.
    pub fn write_all(&self, dir: impl AsRef<Path>, stem: &str) -> Result<Vec<PathBuf>, OutputError> {
        let dir = dir.as_ref();
        ensure_dir(dir)?;
        let png = dir.join(format!("{stem}.png"));
        let svg = dir.join(format!("{stem}.svg"));
        self.write_png(&png)?;
        self.write_svg(&svg)?;
        Ok(vec![png, svg])
    }
}

/// Oversampling factor of the SVG canvas (see [`Figure::to_svg_string`]).
pub const SVG_OVERSAMPLE: u32 = 4;

/// Height in pixels that [`Figure::with_band`] adds for one band strip.
pub const BAND_HEIGHT: u32 = 60;

/// Oversampling factor of the PNG canvas: 2 up to 8 Mpixel, else 1.
fn png_oversample(w: u32, h: u32) -> u32 {
    if u64::from(w) * u64::from(h) <= 8_000_000 {
        2
    } else {
        1
    }
}

/// Box-filter an RGB image by an integer factor.
fn downsample(src: &[u8], w: usize, h: usize, f: usize) -> Vec<u8> {
    let (ow, oh) = (w / f, h / f);
    let mut out = vec![0u8; 3 * ow * oh];
    let n = (f * f) as u32;
    for oy in 0..oh {
        for ox in 0..ow {
            let mut acc = [0u32; 3];
            for dy in 0..f {
                let row = (oy * f + dy) * w;
                for dx in 0..f {
                    let i = 3 * (row + ox * f + dx);
                    acc[0] += u32::from(src[i]);
                    acc[1] += u32::from(src[i + 1]);
                    acc[2] += u32::from(src[i + 2]);
                }
            }
            let o = 3 * (oy * ow + ox);
            for c in 0..3 {
                out[o + c] = ((acc[c] + n / 2) / n) as u8;
            }
        }
    }
    out
}
