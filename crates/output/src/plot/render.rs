//! Layout and drawing of a [`Figure`] on any plotters backend.
//!
//! The figure is drawn with plotters' primitive elements in pixel coordinates
//! rather than with its chart builder: that gives full control over the label
//! area sizes (so long tick labels are never clipped), lets stacked panels share
//! exactly the same plotting width, and lets legends be placed where they cover
//! no data. On the bitmap, series are not stroked by plotters at all but
//! rasterised by [`super::raster`] into a mask of their panel (plotters' wide
//! polylines leave the plot at acute turns).

use plotters::coord::Shift;
use plotters::drawing::DrawingArea;
use plotters::element::{Circle, PathElement, Pixel, Polygon, Rectangle, Text};
use plotters::prelude::DrawingBackend;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color as _, FontDesc, FontFamily, FontStyle, FontTransform, RGBColor, ShapeStyle, WHITE};

use super::geom::{self, Mapping, Rect};
use super::raster::{self, Mask, Stamp};
use super::ticks::{self, Axis};
use super::{
    BandStrip, Cell, Figure, FigureLayout, Legend, LineKind, MarkerShape, Panel, PixelRect, RefLine, Series, VLine,
};
use crate::font::FAMILY;

/// Which backend is drawn on; text placement differs between them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Target {
    Bitmap,
    Svg,
}

// Font metrics of DejaVu Sans in units of the plotters font size `P` used by
// the bitmap backend (ab_glyph scales so that ascent - descent = P, hence
// 1 em = 2048/2384 P = 0.859 P).
/// Height of capitals and digits above the baseline.
const CAP: f64 = 0.626;
/// Depth of descenders below the baseline.
const DESC: f64 = 0.203;
/// Top of the tallest glyphs above the baseline.
const ASC: f64 = 0.70;
/// The SVG backend writes `font-size = P / 1.24`; this factor makes its em equal
/// to the bitmap's 0.859 P so both outputs have the same text size.
const SVG_SIZE: f64 = 0.859 * 1.24;

const TEXT: RGBColor = RGBColor(25, 25, 25);
const GRID: RGBColor = RGBColor(222, 222, 222);
const NOTE: RGBColor = RGBColor(130, 130, 130);
const SWATCH_EDGE: RGBColor = RGBColor(110, 110, 110);

/// All sizes in pixels, derived from the figure width.
struct Sizes {
    s: f64,
    pad: f64,
    title: f64,
    label: f64,
    tick: f64,
    legend: f64,
    tick_len: f64,
    gap: f64,
    ref_font: f64,
    band_font: f64,
    band_gap: f64,
    band_bar: f64,
}

impl Sizes {
    fn new(width: f64) -> Self {
        let s = (width / 1200.0).clamp(0.25, 16.0);
        Sizes {
            s,
            pad: 16.0 * s,
            title: 31.0 * s,
            label: 27.0 * s,
            tick: 24.0 * s,
            legend: 23.0 * s,
            tick_len: 8.0 * s,
            gap: 20.0 * s,
            ref_font: 20.0 * s,
            band_font: 21.0 * s,
            band_gap: 14.0 * s,
            band_bar: 20.0 * s,
        }
    }
    /// Height of the caption line above a band strip.
    fn band_caption_h(&self) -> f64 {
        (ASC + DESC) * self.band_font + 6.0 * self.s
    }
    /// Line width in whole pixels (plotters strokes are integral).
    fn px(&self, w: f64) -> u32 {
        (w * self.s).round().max(1.0) as u32
    }
}

/// Text width in pixels for the plotters size `size`.
fn text_width(text: &str, size: f64) -> f64 {
    FontDesc::new(FontFamily::Name(FAMILY), size, FontStyle::Normal)
        .box_size(text)
        .map(|(w, _)| w as f64)
        .unwrap_or(0.6 * size * text.chars().count() as f64)
}

/// Pixel geometry of one series.
struct SeriesGeom {
    lines: Vec<Vec<(f64, f64)>>,
    points: Vec<(i32, i32)>,
}

/// What the canvas is and how fine its pixels are compared with the output.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Res {
    pub target: Target,
    /// Canvas pixels per output pixel (the oversampling factor).
    pub per_output_px: f64,
}

impl Res {
    /// Width of a decimation column of lines, in canvas pixels: the bitmap is
    /// rasterised at canvas resolution, so its columns are canvas pixels; a
    /// vector file needs no more than one column per output pixel.
    fn line_col(&self) -> f64 {
        match self.target {
            Target::Bitmap => 1.0,
            Target::Svg => self.per_output_px.max(1.0),
        }
    }
    /// Size of the cell within which only one marker is kept: one canvas
    /// pixel for the bitmap (lossless: markers are drawn at integer pixels);
    /// one output pixel for SVG.
    fn marker_cell(&self) -> f64 {
        self.line_col()
    }
}

fn series_geom(s: &Series, map: &Mapping, res: Res) -> SeriesGeom {
    let lines =
        if s.style.line == LineKind::None { Vec::new() } else { geom::polylines(&s.x, &s.y, map, res.line_col()) };
    let points =
        if s.style.marker.is_some() { geom::marker_points(&s.x, &s.y, map, res.marker_cell()) } else { Vec::new() };
    SeriesGeom { lines, points }
}

/// A reference line of a panel in pixels, with its label box.
struct RefGeom<'a> {
    line: &'a RefLine,
    py: f64,
    label: Option<(Rect, f64)>,
}

/// A vertical reference line of a panel in pixels, with its label box.
struct VGeom<'a> {
    line: &'a VLine,
    px: f64,
    label: Option<(Rect, f64)>,
}

/// A band strip in pixels.
struct BandLayout<'a> {
    band: &'a BandStrip,
    caption_baseline: f64,
    bar: Rect,
}

/// Legend placement after resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Place {
    None,
    Inside(Corner),
    Outside,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Corner {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
}

const CORNERS: [Corner; 4] = [Corner::UpperRight, Corner::UpperLeft, Corner::LowerRight, Corner::LowerLeft];

struct LegendBox {
    w: f64,
    h: f64,
    pad: f64,
    row: f64,
    sample: f64,
    sample_gap: f64,
}

impl LegendBox {
    fn new(entries: &[&Series], z: &Sizes) -> Self {
        let pad = 10.0 * z.s;
        let row = 1.38 * z.legend;
        let sample = 44.0 * z.s;
        let sample_gap = 10.0 * z.s;
        let text_w = entries.iter().map(|s| text_width(&s.label, z.legend)).fold(0.0, f64::max);
        LegendBox {
            w: 2.0 * pad + sample + sample_gap + text_w,
            h: 2.0 * pad + row * entries.len() as f64 - (row - (CAP + DESC) * z.legend),
            pad,
            row,
            sample,
            sample_gap,
        }
    }

    fn rect_at(&self, corner: Corner, plot: &Rect, margin: f64) -> Rect {
        let (x0, y0) = match corner {
            Corner::UpperRight => (plot.x1 - margin - self.w, plot.y0 + margin),
            Corner::UpperLeft => (plot.x0 + margin, plot.y0 + margin),
            Corner::LowerRight => (plot.x1 - margin - self.w, plot.y1 - margin - self.h),
            Corner::LowerLeft => (plot.x0 + margin, plot.y1 - margin - self.h),
        };
        Rect { x0, y0, x1: x0 + self.w, y1: y0 + self.h }
    }
}

/// Per-panel state of the layout.
struct PanelLayout<'a> {
    panel: &'a Panel,
    y: Axis,
    has_data: bool,
    entries: Vec<&'a Series>,
    legend: Option<LegendBox>,
    place: Place,
    rect: Rect,
    geoms: Vec<SeriesGeom>,
    refs: Vec<RefGeom<'a>>,
    vrefs: Vec<VGeom<'a>>,
}

impl PanelLayout<'_> {
    fn legend_rect(&self, z: &Sizes) -> Option<Rect> {
        let lb = self.legend.as_ref()?;
        match self.place {
            Place::None => None,
            Place::Inside(corner) => Some(lb.rect_at(corner, &self.rect, 10.0 * z.s)),
            Place::Outside => {
                let x0 = self.rect.x1 + 14.0 * z.s;
                Some(Rect { x0, y0: self.rect.y0, x1: x0 + lb.w, y1: self.rect.y0 + lb.h })
            }
        }
    }
}

/// Finite extent of `values`.
fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

fn finite_cells(p: &Panel) -> impl Iterator<Item = &Cell> + '_ {
    p.cells.iter().filter(|c| [c.x0, c.x1, c.y0, c.y1].iter().all(|v| v.is_finite()))
}

fn finite_points(s: &Series) -> impl Iterator<Item = (f64, f64)> + '_ {
    s.x.iter().zip(&s.y).map(|(&x, &y)| (x, y)).filter(|(x, y)| x.is_finite() && y.is_finite())
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// A figure laid out on a canvas: everything needed to draw it.
pub(crate) struct Scene<'a> {
    z: Sizes,
    res: Res,
    layouts: Vec<PanelLayout<'a>>,
    bands: Vec<BandLayout<'a>>,
    x_axis: Axis,
    /// From the top left of the first panel to the bottom right of the last
    /// panel or band.
    plot: Rect,
    x_tick_block: f64,
}

/// Lays `fig` out on a `w x h` canvas.
pub(crate) fn layout(fig: &Figure, w: f64, h: f64, res: Res) -> Scene<'_> {
    let z = Sizes::new(w);
    static EMPTY: std::sync::OnceLock<Panel> = std::sync::OnceLock::new();
    let panels: Vec<&Panel> =
        if fig.panels.is_empty() { vec![EMPTY.get_or_init(|| Panel::new(""))] } else { fig.panels.iter().collect() };
    let n = panels.len() as f64;

    // ---- ranges -----------------------------------------------------------
    let band_x =
        fig.bands.iter().flat_map(|b| b.intervals.iter()).flat_map(|&(a, b, _)| [a, b]).filter(|x| x.is_finite());
    let cell_x = panels.iter().flat_map(|p| finite_cells(p)).flat_map(|c| [c.x0, c.x1]);
    let x_data = extent(
        panels
            .iter()
            .flat_map(|p| p.series.iter())
            .flat_map(|s| finite_points(s).map(|(x, _)| x))
            .chain(band_x)
            .chain(cell_x),
    );
    let x_range = ticks::resolve_range(fig.x_range, x_data, 0.02);
    let in_x = |x: f64| fig.x_range.is_none() || (x >= x_range.0 && x <= x_range.1);

    // ---- vertical layout ----------------------------------------------------
    let top = z.pad + if fig.title.is_empty() { 0.5 * z.tick } else { (ASC + DESC) * z.title + 14.0 * z.s };
    let x_tick_block = z.tick_len + 7.0 * z.s + (CAP + DESC) * z.tick;
    let bottom = x_tick_block + if fig.x_label.is_empty() { 0.0 } else { 12.0 * z.s + (CAP + DESC) * z.label } + z.pad;
    let band_h = z.band_gap + z.band_caption_h() + z.band_bar;
    let bands_h = band_h * fig.bands.len() as f64;
    let panel_h = ((h - top - bottom - bands_h - z.gap * (n - 1.0)) / n).max(10.0);

    let mut layouts: Vec<PanelLayout> = panels
        .iter()
        .map(|&p| {
            let refs = p.ref_lines.iter().map(|r| r.y).filter(|y| y.is_finite());
            let cells = finite_cells(p).filter(|c| in_x(c.x0) || in_x(c.x1)).flat_map(|c| [c.y0, c.y1]);
            let y_data = extent(
                p.series
                    .iter()
                    .flat_map(finite_points)
                    .filter(|&(x, _)| in_x(x))
                    .map(|(_, y)| y)
                    .chain(refs)
                    .chain(cells),
            );
            let (lo, hi) = ticks::resolve_range(p.y_range, y_data, 0.05);
            let target = (panel_h / (80.0 * z.s)).round().clamp(2.0, 8.0) as usize;
            let entries: Vec<&Series> = p.series.iter().filter(|s| !s.label.is_empty()).collect();
            let legend = (p.legend != Legend::Hidden && !entries.is_empty()).then(|| LegendBox::new(&entries, &z));
            PanelLayout {
                panel: p,
                y: if p.log_y { ticks::make_log_axis(lo, hi, target) } else { ticks::make_axis(lo, hi, target) },
                has_data: false,
                entries,
                legend,
                place: Place::None,
                rect: Rect { x0: 0.0, y0: 0.0, x1: 0.0, y1: 0.0 },
                geoms: Vec::new(),
                refs: Vec::new(),
                vrefs: Vec::new(),
            }
        })
        .collect();

    // ---- horizontal layout --------------------------------------------------
    let y_tick_w = layouts.iter().flat_map(|l| l.y.labels.iter()).map(|t| text_width(t, z.tick)).fold(0.0, f64::max);
    let any_y_label = layouts.iter().any(|l| !l.y.decorate_label(&l.panel.y_label).is_empty());
    let left =
        z.pad + if any_y_label { (ASC + DESC) * z.label + 12.0 * z.s } else { 0.0 } + y_tick_w + 7.0 * z.s + z.tick_len;

    // Legends placed outside explicitly need their room in any case; reserving
    // it now saves a second layout pass (and decimation) in the common case.
    let fixed_outside = layouts
        .iter()
        .filter(|l| l.panel.legend == Legend::Outside)
        .filter_map(|l| l.legend.as_ref().map(|b| b.w))
        .fold(0.0, f64::max);
    let mut right_legend = if fixed_outside > 0.0 { fixed_outside + 14.0 * z.s + z.pad } else { 0.0 };
    let mut x_axis;
    let mut right;
    let mut pass = 0;
    loop {
        pass += 1;
        // X ticks for the current width, then make room for the label of the
        // last tick, which is centred on its tick and may stick out.
        let mut right_ticks = z.pad;
        let mut plot_w;
        let mut it = 0;
        loop {
            it += 1;
            right = right_ticks.max(right_legend);
            plot_w = (w - left - right).max(10.0);
            x_axis = x_ticks(x_range, plot_w, &z);
            let overhang = match (x_axis.ticks.last(), x_axis.labels.last()) {
                (Some(&t), Some(l)) => {
                    let px = (t - x_range.0) / (x_range.1 - x_range.0) * plot_w;
                    (px + 0.5 * text_width(l, z.tick) + 4.0 * z.s - plot_w).max(0.0)
                }
                _ => 0.0,
            };
            let needed = z.pad.max(overhang);
            if needed <= right_ticks + 0.5 || it >= 3 {
                break;
            }
            right_ticks = needed;
        }

        for (i, l) in layouts.iter_mut().enumerate() {
            let y0 = top + i as f64 * (panel_h + z.gap);
            l.rect = Rect { x0: left, y0, x1: left + plot_w, y1: y0 + panel_h };
            let map = Mapping { rect: l.rect, x: (x_axis.lo, x_axis.hi), y: (l.y.lo, l.y.hi) };
            l.geoms = l.panel.series.iter().map(|s| series_geom(s, &map, res)).collect();
            // "No data" means nothing visible, e.g. also all points outside an
            // explicit range, but not a line that merely crosses the area.
            l.has_data = l.geoms.iter().any(|g| !g.lines.is_empty() || !g.points.is_empty())
                || finite_cells(l.panel).next().is_some();
            l.refs = ref_geoms(l.panel, &map, &z);
            l.vrefs = v_geoms(l.panel, &map, &z);
        }

        // Legend placement; going outside changes the width, so redo once.
        let mut wants_outside = 0.0f64;
        for l in layouts.iter_mut() {
            let Some(lb) = &l.legend else {
                l.place = Place::None;
                continue;
            };
            l.place = match l.panel.legend {
                Legend::Hidden => Place::None,
                Legend::Outside => Place::Outside,
                Legend::UpperLeft => Place::Inside(Corner::UpperLeft),
                Legend::UpperRight => Place::Inside(Corner::UpperRight),
                Legend::LowerLeft => Place::Inside(Corner::LowerLeft),
                Legend::LowerRight => Place::Inside(Corner::LowerRight),
                Legend::Auto => {
                    let margin = 10.0 * z.s;
                    // A legend larger than the plotting area cannot go inside.
                    let fits = lb.w + 2.0 * margin <= l.rect.width() && lb.h + 2.0 * margin <= l.rect.height();
                    CORNERS
                        .into_iter()
                        .filter(|_| fits)
                        .find(|&c| {
                            let r = lb.rect_at(c, &l.rect, margin).expanded(4.0 * z.s);
                            !covers_data(&r, l, &z)
                        })
                        .map(Place::Inside)
                        .unwrap_or(Place::Outside)
                }
            };
            if l.place == Place::Outside {
                wants_outside = wants_outside.max(lb.w);
            }
        }
        let needed = if wants_outside > 0.0 { wants_outside + 14.0 * z.s + z.pad } else { 0.0 };
        if needed <= right_legend + 0.5 || pass >= 2 {
            break;
        }
        // Reserve room for every legend that may end up outside.
        right_legend = layouts
            .iter()
            .filter(|l| matches!(l.panel.legend, Legend::Auto | Legend::Outside))
            .filter_map(|l| l.legend.as_ref().map(|b| b.w))
            .fold(needed - 14.0 * z.s - z.pad, f64::max)
            + 14.0 * z.s
            + z.pad;
    }

    // ---- band strips ----------------------------------------------------------
    let last = &layouts[layouts.len() - 1].rect;
    let mut cursor = last.y1;
    let bands = fig
        .bands
        .iter()
        .map(|band| {
            cursor += z.band_gap;
            let caption_baseline = cursor + ASC * z.band_font;
            cursor += z.band_caption_h();
            let bar = Rect { x0: last.x0, y0: cursor, x1: last.x1, y1: cursor + z.band_bar };
            cursor += z.band_bar;
            BandLayout { band, caption_baseline, bar }
        })
        .collect();
    let plot = Rect { x0: left, y0: top, x1: last.x1, y1: cursor };
    Scene { z, res, layouts, bands, x_axis, plot, x_tick_block }
}

/// Reference lines of a panel in pixels, with label boxes that stay inside
/// the plotting area and do not overlap each other.
fn ref_geoms<'a>(p: &'a Panel, map: &Mapping, z: &Sizes) -> Vec<RefGeom<'a>> {
    let r = map.rect;
    let mut boxes: Vec<Rect> = Vec::new();
    let mut out = Vec::new();
    for line in &p.ref_lines {
        let py = map.py(line.y);
        if !(py.is_finite() && py >= r.y0 - 0.5 && py <= r.y1 + 0.5) {
            continue;
        }
        let label = (!line.label.is_empty()).then(|| {
            let f = z.ref_font;
            let pad = 4.0 * z.s;
            let (bw, bh) = (text_width(&line.label, f) + 2.0 * pad, (CAP + DESC) * f + 2.0 * pad);
            let off = 0.5 * line.width.max(0.0) * z.s + 3.0 * z.s;
            let x1 = r.x1 - 10.0 * z.s;
            let above = Rect { x0: x1 - bw, y0: py - off - bh, x1, y1: py - off };
            let below = Rect { x0: x1 - bw, y0: py + off, x1, y1: py + off + bh };
            let inside = |b: &Rect| b.y0 >= r.y0 + 2.0 * z.s && b.y1 <= r.y1 - 2.0 * z.s;
            let free = |b: &Rect| !boxes.iter().any(|o| o.overlaps(b));
            let mut b = [above, below].into_iter().find(|b| inside(b) && free(b)).unwrap_or(if inside(&above) {
                above
            } else {
                below
            });
            // Still on another label: move left of it.
            for _ in 0..boxes.len() {
                match boxes.iter().find(|o| o.overlaps(&b)) {
                    Some(o) => {
                        let dx = b.x1 - (o.x0 - 8.0 * z.s);
                        b = Rect { x0: b.x0 - dx, x1: b.x1 - dx, ..b };
                    }
                    None => break,
                }
            }
            boxes.push(b);
            (b, b.y0 + pad + CAP * f)
        });
        out.push(RefGeom { line, py, label });
    }
    out
}

/// Vertical reference lines of a panel in pixels, with label boxes at the top
/// (up to three rows) that stay inside the plotting area and do not overlap.
fn v_geoms<'a>(p: &'a Panel, map: &Mapping, z: &Sizes) -> Vec<VGeom<'a>> {
    let r = map.rect;
    let mut boxes: Vec<Rect> = Vec::new();
    let mut out = Vec::new();
    for line in &p.v_lines {
        let px = map.px(line.x);
        if !(px.is_finite() && px >= r.x0 - 0.5 && px <= r.x1 + 0.5) {
            continue;
        }
        let label = (!line.label.is_empty()).then_some(()).and_then(|()| {
            let f = z.ref_font;
            let pad = 3.0 * z.s;
            let (bw, bh) = (text_width(&line.label, f) + 2.0 * pad, (CAP + DESC) * f + 2.0 * pad);
            // Right of the line; left of it where the right edge is too close.
            let gap = 0.5 * line.width.max(0.0) * z.s + 2.0 * z.s;
            let x0 = if px + gap + bw <= r.x1 - 2.0 * z.s { px + gap } else { (px - gap - bw).max(r.x0 + 2.0 * z.s) };
            (0..3)
                .map(|row| {
                    let y0 = r.y0 + 4.0 * z.s + row as f64 * (bh + 2.0 * z.s);
                    Rect { x0, y0, x1: x0 + bw, y1: y0 + bh }
                })
                .find(|b| b.x0 >= r.x0 && b.y1 <= r.y1 && !boxes.iter().any(|o| o.overlaps(b)))
                .map(|b| {
                    boxes.push(b);
                    (b, b.y0 + pad + CAP * f)
                })
        });
        out.push(VGeom { line, px, label });
    }
    out
}

impl Scene<'_> {
    /// The rectangles of the layout in output pixels (see [`FigureLayout`]).
    pub(crate) fn pixel_layout(&self, width: u32, height: u32) -> FigureLayout {
        let k = self.res.per_output_px.max(1.0);
        let px = |r: &Rect| PixelRect {
            x0: f64::from(ip(r.x0)) / k,
            y0: f64::from(ip(r.y0)) / k,
            x1: f64::from(ip(r.x1)) / k,
            y1: f64::from(ip(r.y1)) / k,
        };
        FigureLayout {
            width,
            height,
            panels: self.layouts.iter().map(|l| px(&l.rect)).collect(),
            legends: self.layouts.iter().map(|l| l.legend_rect(&self.z).map(|r| px(&r))).collect(),
            bands: self.bands.iter().map(|b| px(&b.bar)).collect(),
        }
    }

    /// Number of drawing primitives for the data of panel `i`: points of all
    /// line runs and markers kept after decimation.
    #[cfg(test)]
    pub(crate) fn data_primitives(&self, i: usize) -> (usize, usize) {
        let g = &self.layouts[i].geoms;
        (g.iter().flat_map(|g| &g.lines).map(Vec::len).sum(), g.iter().map(|g| g.points.len()).sum())
    }

    /// The plotting rectangle of panel `i` in canvas pixels.
    #[cfg(test)]
    pub(crate) fn panel_rect(&self, i: usize) -> Rect {
        self.layouts[i].rect
    }
}

/// Draws `fig` on `root`.
pub(crate) fn draw<DB: DrawingBackend>(fig: &Figure, root: &DrawingArea<DB, Shift>, res: Res) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let (w, h) = root.dim_in_pixel();
    let scene = layout(fig, w as f64, h as f64, res);
    let z = &scene.z;
    let c = Canvas { root, target: res.target };
    let last = scene.layouts.len() - 1;
    for (i, l) in scene.layouts.iter().enumerate() {
        draw_panel(&c, fig, l, &scene.x_axis, z, i == last && scene.bands.is_empty())?;
    }
    let min_cols = scene.res.per_output_px.round().max(1.0) as i64;
    for (i, b) in scene.bands.iter().enumerate() {
        draw_band(&c, b, &scene.x_axis, z, min_cols, i + 1 == scene.bands.len())?;
    }
    let plot = scene.plot;
    let label = scene.x_axis.decorate_label(&fig.x_label);
    if !label.is_empty() {
        let baseline = plot.y1 + scene.x_tick_block + 12.0 * z.s + CAP * z.label;
        c.text(&label, 0.5 * (plot.x0 + plot.x1), baseline, z.label, HPos::Center, TEXT)?;
    }
    if !fig.title.is_empty() {
        let baseline = z.pad + ASC * z.title;
        // Centred over the plot, but moved to stay inside the image when a wide outside
        // legend leaves the plot off-centre.
        let half = 0.5 * text_width(&fig.title, z.title);
        let (lo, hi) = (z.pad + half, w as f64 - z.pad - half);
        let cx = if lo <= hi { (0.5 * (plot.x0 + plot.x1)).clamp(lo, hi) } else { 0.5 * w as f64 };
        c.text(&fig.title, cx, baseline, z.title, HPos::Center, TEXT)?;
    }
    for l in &scene.layouts {
        draw_legend(&c, l, z)?;
    }
    Ok(())
}

/// X ticks with as many intervals as fit without the labels touching.
fn x_ticks(range: (f64, f64), plot_w: f64, z: &Sizes) -> Axis {
    let mut target = (plot_w / (150.0 * z.s)).round().clamp(2.0, 10.0) as usize;
    loop {
        let axis = ticks::make_axis(range.0, range.1, target);
        let widths: f64 = axis.labels.iter().map(|l| text_width(l, z.tick)).sum();
        // Labels plus a gap of 1.5 font sizes each must fit in the axis length.
        let fits = widths + z.tick * 1.5 * axis.labels.len() as f64 <= plot_w;
        if fits || target <= 2 {
            return axis;
        }
        target -= 1;
    }
}

/// Whether anything drawn in panel `l` touches `r`.
fn covers_data(r: &Rect, l: &PanelLayout, z: &Sizes) -> bool {
    let series = l.geoms.iter().zip(&l.panel.series).any(|(g, s)| {
        let rm = s.style.marker.map_or(0.0, |m| m.size * z.s * 1.4);
        let grown = r.expanded(rm);
        g.points.iter().any(|&(x, y)| grown.contains((x as f64, y as f64)))
            || g.lines.iter().any(|run| {
                if run.len() == 1 {
                    return r.contains(run[0]);
                }
                run.windows(2).any(|ab| geom::segment_hits(ab[0], ab[1], r))
            })
    });
    // Reference lines span the whole width (or height).
    series
        || l.refs.iter().any(|g| {
            (g.line.line != LineKind::None && g.py >= r.y0 && g.py <= r.y1)
                || g.label.is_some_and(|(b, _)| b.overlaps(r))
        })
        || l.vrefs.iter().any(|g| {
            (g.line.line != LineKind::None && g.px >= r.x0 && g.px <= r.x1)
                || g.label.is_some_and(|(b, _)| b.overlaps(r))
        })
}

struct Canvas<'a, DB: DrawingBackend> {
    root: &'a DrawingArea<DB, Shift>,
    target: Target,
}

impl<DB: DrawingBackend> Canvas<'_, DB> {
    /// Horizontal text with its baseline at `baseline`.
    fn text(&self, text: &str, x: f64, baseline: f64, size: f64, h: HPos, color: RGBColor) -> Result<(), String> {
        self.text_impl(text, x, baseline, size, h, color, false)
    }

    /// Text reading upwards, centred on `center_y`, baseline at x = `baseline_x`.
    fn text_up(&self, text: &str, baseline_x: f64, center_y: f64, size: f64, color: RGBColor) -> Result<(), String> {
        self.text_impl(text, baseline_x, center_y, size, HPos::Center, color, true)
    }

    #[allow(clippy::too_many_arguments)]
    fn text_impl(
        &self,
        text: &str,
        a: f64,
        b: f64,
        size: f64,
        h: HPos,
        color: RGBColor,
        rotated: bool,
    ) -> Result<(), String> {
        if text.is_empty() || size < 1.0 {
            return Ok(());
        }
        // Distance from the anchor (text top, VPos::Top) to the baseline.
        let (backend_size, to_baseline) = match self.target {
            // ab_glyph puts the baseline at half the font size below the anchor.
            Target::Bitmap => (size, 0.5 * size),
            // SVG: dy = 0.76 em with em = backend_size / 1.24.
            Target::Svg => (size * SVG_SIZE, 0.76 * size * SVG_SIZE / 1.24),
        };
        let font = FontDesc::new(FontFamily::Name(FAMILY), backend_size, FontStyle::Normal);
        let mut style = font.color(&color).pos(Pos::new(h, VPos::Top));
        let pos = if rotated {
            style = style.transform(FontTransform::Rotate270);
            (a - to_baseline, b)
        } else {
            (a, b - to_baseline)
        };
        let pos = (pos.0.round() as i32, pos.1.round() as i32);
        self.root.draw(&Text::new(text, pos, style)).map_err(err)
    }

    /// A rectangle outline of `t` pixels drawn inside `(a, b)` as four filled
    /// bars: both backends ignore the stroke width of unfilled rectangles.
    fn outline(&self, a: (i32, i32), b: (i32, i32), t: u32, color: RGBColor) -> Result<(), String> {
        let t = t.max(1) as i32;
        let style = color.filled();
        let (x0, y0, x1, y1) = (a.0, a.1, b.0, b.1);
        for bar in
            [[(x0, y0), (x1, y0 + t)], [(x0, y1 - t), (x1, y1)], [(x0, y0), (x0 + t, y1)], [(x1 - t, y0), (x1, y1)]]
        {
            self.root.draw(&Rectangle::new(bar, style)).map_err(err)?;
        }
        Ok(())
    }

    fn fill(&self, a: (i32, i32), b: (i32, i32), color: RGBColor) -> Result<(), String> {
        self.root.draw(&Rectangle::new([a, b], color.filled())).map_err(err)
    }

    fn line(&self, pts: Vec<(i32, i32)>, style: ShapeStyle) -> Result<(), String> {
        self.root.draw(&PathElement::new(pts, style)).map_err(err)
    }
}

fn ip(x: f64) -> i32 {
    x.round() as i32
}

fn draw_panel<DB: DrawingBackend>(
    c: &Canvas<DB>,
    fig: &Figure,
    l: &PanelLayout,
    x_axis: &Axis,
    z: &Sizes,
    is_bottom: bool,
) -> Result<(), String> {
    let r = l.rect;
    let map = Mapping { rect: r, x: (x_axis.lo, x_axis.hi), y: (l.y.lo, l.y.hi) };
    let (x0, y0, x1, y1) = (ip(r.x0), ip(r.y0), ip(r.x1), ip(r.y1));
    let frame_w = z.px(1.3);
    let tick_style = ShapeStyle { color: TEXT.to_rgba(), filled: false, stroke_width: frame_w };

    // Grid (under the data).
    if fig.grid {
        let grid = ShapeStyle { color: GRID.to_rgba(), filled: false, stroke_width: z.px(1.0) };
        for &t in &x_axis.ticks {
            let px = ip(map.px(t));
            if px > x0 + 1 && px < x1 - 1 {
                c.line(vec![(px, y0), (px, y1)], grid)?;
            }
        }
        for &t in &l.y.ticks {
            let py = ip(map.py(t));
            if py > y0 + 1 && py < y1 - 1 {
                c.line(vec![(x0, py), (x1, py)], grid)?;
            }
        }
    }

    // Cells (over the grid: a map's cells tile the area), clipped to the frame.
    for cell in finite_cells(l.panel) {
        let (a, b) = (map.px(cell.x0).min(map.px(cell.x1)), map.px(cell.x0).max(map.px(cell.x1)));
        let (t, u) = (map.py(cell.y0).min(map.py(cell.y1)), map.py(cell.y0).max(map.py(cell.y1)));
        let (a, b) = (a.max(r.x0), b.min(r.x1));
        let (t, u) = (t.max(r.y0), u.min(r.y1));
        if a > b || t > u {
            continue;
        }
        // Cells of 6 px and more keep a seam of background at their right and lower edge, so
        // that the grid of a coarse map stays visible where neighbours share a colour.
        let seam = |w: f64| if w >= 6.0 * z.s { z.s.max(1.0) } else { 0.0 };
        let (ia, it) = (ip(a), ip(t));
        let (ib, iu) = (ip(b - seam(b - a)), ip(u - seam(u - t)));
        c.fill((ia, it), (ib.max(ia + 1), iu.max(it + 1)), cell.color.to_plotters())?;
    }

    // Data, then the reference lines over it.
    for (s, g) in l.panel.series.iter().zip(&l.geoms) {
        let ink = Ink {
            color: s.style.color.to_plotters(),
            kind: s.style.line,
            width: s.style.width,
            marker: s.style.marker.map(|m| (m.shape, m.size.max(0.0) * z.s)),
        };
        paint(c, &r, &ink, &g.lines, &g.points, z)?;
    }
    for g in &l.refs {
        let ink = Ink { color: g.line.color.to_plotters(), kind: g.line.line, width: g.line.width, marker: None };
        if g.line.line != LineKind::None {
            paint(c, &r, &ink, &[vec![(r.x0, g.py), (r.x1, g.py)]], &[], z)?;
        }
        if let Some((b, baseline)) = g.label {
            c.root
                .draw(&Rectangle::new([(ip(b.x0), ip(b.y0)), (ip(b.x1), ip(b.y1))], WHITE.mix(0.85).filled()))
                .map_err(err)?;
            let pad = 4.0 * z.s;
            c.text(&g.line.label, b.x1 - pad, baseline, z.ref_font, HPos::Right, ink.color)?;
        }
    }
    for g in &l.vrefs {
        let ink = Ink { color: g.line.color.to_plotters(), kind: g.line.line, width: g.line.width, marker: None };
        if g.line.line != LineKind::None {
            paint(c, &r, &ink, &[vec![(g.px, r.y0), (g.px, r.y1)]], &[], z)?;
        }
        if let Some((b, baseline)) = g.label {
            c.root
                .draw(&Rectangle::new([(ip(b.x0), ip(b.y0)), (ip(b.x1), ip(b.y1))], WHITE.mix(0.85).filled()))
                .map_err(err)?;
            c.text(&g.line.label, b.x0 + 3.0 * z.s, baseline, z.ref_font, HPos::Left, ink.color)?;
        }
    }

    // Frame, ticks and tick labels (over the data, so lines end cleanly).
    c.outline((x0, y0), (x1, y1), frame_w, TEXT)?;
    let tl = z.tick_len;
    for (&t, label) in l.y.ticks.iter().zip(&l.y.labels) {
        let py = map.py(t);
        c.line(vec![(ip(r.x0 - tl), ip(py)), (x0, ip(py))], tick_style)?;
        let x = r.x0 - tl - 7.0 * z.s;
        c.text(label, x, py + 0.5 * CAP * z.tick, z.tick, HPos::Right, TEXT)?;
    }
    draw_x_ticks(c, &r, &map, x_axis, z, is_bottom)?;
    let y_label = l.y.decorate_label(&l.panel.y_label);
    if !y_label.is_empty() {
        c.text_up(&y_label, z.pad + ASC * z.label, 0.5 * (r.y0 + r.y1), z.label, TEXT)?;
    }
    if !l.has_data {
        let cy = 0.5 * (r.y0 + r.y1) + 0.5 * CAP * z.label;
        c.text("no data", 0.5 * (r.x0 + r.x1), cy, z.label, HPos::Center, NOTE)?;
    }
    Ok(())
}

/// Outward x ticks under `r`, with labels if `labels`.
fn draw_x_ticks<DB: DrawingBackend>(
    c: &Canvas<DB>,
    r: &Rect,
    map: &Mapping,
    x_axis: &Axis,
    z: &Sizes,
    labels: bool,
) -> Result<(), String> {
    let tick_style = ShapeStyle { color: TEXT.to_rgba(), filled: false, stroke_width: z.px(1.3) };
    let tl = z.tick_len;
    for (&t, label) in x_axis.ticks.iter().zip(&x_axis.labels) {
        let px = map.px(t);
        c.line(vec![(ip(px), ip(r.y1)), (ip(px), ip(r.y1 + tl))], tick_style)?;
        if labels {
            let baseline = r.y1 + tl + 7.0 * z.s + CAP * z.tick;
            c.text(label, px, baseline, z.tick, HPos::Center, TEXT)?;
        }
    }
    Ok(())
}

/// A band strip: caption with the category legend, then the coloured bar.
fn draw_band<DB: DrawingBackend>(
    c: &Canvas<DB>,
    b: &BandLayout,
    x_axis: &Axis,
    z: &Sizes,
    min_cols: i64,
    is_bottom: bool,
) -> Result<(), String> {
    let f = z.band_font;
    let bar = b.bar;
    let mut x = bar.x0;
    if !b.band.label.is_empty() {
        c.text(&b.band.label, x, b.caption_baseline, f, HPos::Left, TEXT)?;
        x += text_width(&b.band.label, f) + 16.0 * z.s;
    }
    let sq = CAP * f;
    for cat in &b.band.categories {
        let (a, e) = ((ip(x), ip(b.caption_baseline - sq)), (ip(x + sq), ip(b.caption_baseline)));
        c.fill(a, e, cat.color.to_plotters())?;
        c.outline(a, e, z.px(1.0), SWATCH_EDGE)?;
        x += sq + 6.0 * z.s;
        c.text(&cat.label, x, b.caption_baseline, f, HPos::Left, TEXT)?;
        x += text_width(&cat.label, f) + 18.0 * z.s;
    }

    // One category per pixel column (later intervals win), merged into runs:
    // at most one rectangle per column however many intervals there are.
    let map = Mapping { rect: bar, x: (x_axis.lo, x_axis.hi), y: (0.0, 1.0) };
    let (x0, y0, x1, y1) = (ip(bar.x0), ip(bar.y0), ip(bar.x1), ip(bar.y1));
    for (xa, xb, cat) in band_columns(b.band, &map, x0, x1, min_cols) {
        c.fill((xa, y0), (xb, y1), b.band.categories[cat].color.to_plotters())?;
    }
    c.outline((x0, y0), (x1, y1), z.px(1.0), TEXT)?;
    // Only the bottom strip carries the x axis.
    if is_bottom {
        draw_x_ticks(c, &bar, &map, x_axis, z, true)?;
    }
    Ok(())
}

/// The coloured runs of a band strip in pixel columns `x0..x1`, as
/// `(first column, end column (exclusive), category)`; every interval in
/// range covers at least `min_cols` columns (one output pixel).
fn band_columns(band: &BandStrip, map: &Mapping, x0: i32, x1: i32, min_cols: i64) -> Vec<(i32, i32, usize)> {
    let n = (x1 - x0).max(0) as usize;
    let mut col: Vec<Option<usize>> = vec![None; n];
    for &(from, to, cat) in &band.intervals {
        if cat >= band.categories.len() || !(from.is_finite() && to.is_finite()) {
            continue;
        }
        let (a, b) = (map.px(from.min(to)), map.px(from.max(to)));
        if !(a.is_finite() && b.is_finite()) || b < map.rect.x0 - 0.5 || a > map.rect.x1 + 0.5 {
            continue;
        }
        // Column i covers [i - 0.5, i + 0.5). A narrow interval becomes the
        // output pixel (block of `min_cols` columns) that holds its centre.
        let (lo, hi) = (i64::from(x0), i64::from(x1));
        let (mut ca, mut cb) = (a.max(map.rect.x0 - 1.0).round() as i64, b.min(map.rect.x1 + 1.0).round() as i64);
        if cb - ca < min_cols {
            ca = ((0.5 * a + 0.5 * b).round() as i64).div_euclid(min_cols) * min_cols;
            cb = ca + min_cols;
        }
        let (ca, cb) = (ca.clamp(lo, hi), cb.clamp(lo, hi));
        for i in ca..cb {
            col[(i - i64::from(x0)) as usize] = Some(cat);
        }
    }
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        let Some(cat) = col[i] else {
            i += 1;
            continue;
        };
        let start = i;
        while i < n && col[i] == Some(cat) {
            i += 1;
        }
        out.push((x0 + start as i32, x0 + i as i32, cat));
    }
    out
}

/// How one series (or legend sample, or reference line) is drawn.
struct Ink {
    color: RGBColor,
    kind: LineKind,
    /// Line width in pixels at 1200 px width.
    width: f64,
    /// Marker shape and radius in canvas pixels.
    marker: Option<(MarkerShape, f64)>,
}

/// Line width in canvas pixels; at least one pixel.
fn width_px(width: f64, z: &Sizes) -> f64 {
    (width.max(0.0) * z.s).max(1.0)
}

/// The pieces of a run as drawn with `kind` and width `sw` (canvas pixels).
fn pieces(run: &[(f64, f64)], kind: LineKind, sw: f64, z: &Sizes) -> Vec<Vec<(f64, f64)>> {
    match kind {
        LineKind::None => Vec::new(),
        LineKind::Solid => vec![run.to_vec()],
        LineKind::Dashed => raster::dashes(run, (11.0 * z.s).max(2.0 * sw), (7.0 * z.s).max(1.5 * sw)),
        LineKind::Dotted => raster::dashes(run, sw.max(1.0), (2.5 * sw).max(3.0 * z.s)),
    }
}

/// Radius of the dot that stands for an isolated point of a line.
fn dot_radius(sw: f64, z: &Sizes) -> f64 {
    (0.9 * sw).max(2.0 * z.s).round().max(1.0)
}

/// Draws line runs and markers of one colour, nothing outside `clip`.
///
/// On the bitmap everything goes into one coverage mask of `clip` (see
/// [`raster`]) drawn as pixel runs; on SVG lines become polylines and markers
/// vector shapes (the decimation has already bounded their number).
fn paint<DB: DrawingBackend>(
    c: &Canvas<DB>,
    clip: &Rect,
    ink: &Ink,
    lines: &[Vec<(f64, f64)>],
    points: &[(i32, i32)],
    z: &Sizes,
) -> Result<(), String> {
    let sw = width_px(ink.width, z);
    let is_dot = |run: &[(f64, f64)]| run.iter().all(|&p| p == run[0]);
    match c.target {
        Target::Bitmap => {
            let mut mask = Mask::new(ip(clip.x0), ip(clip.y0), ip(clip.x1), ip(clip.y1));
            for run in lines.iter().filter(|r| !r.is_empty()) {
                if is_dot(run) {
                    mask.disc(run[0], dot_radius(sw, z));
                    continue;
                }
                for piece in pieces(run, ink.kind, sw, z) {
                    raster::stroke(&mut mask, &piece, sw);
                }
            }
            if let Some((shape, r)) = ink.marker {
                let stamp = marker_stamp(shape, r);
                for &p in points {
                    mask.stamp(&stamp, p);
                }
            }
            let style = ink.color.filled();
            for (y, a, b) in mask.runs() {
                c.root.draw(&Rectangle::new([(a, y), (b + 1, y + 1)], style)).map_err(err)?;
            }
        }
        Target::Svg => {
            let style =
                ShapeStyle { color: ink.color.to_rgba(), filled: false, stroke_width: z.px(ink.width.max(0.0)) };
            for run in lines.iter().filter(|r| !r.is_empty()) {
                if is_dot(run) {
                    let r = dot_radius(sw, z) as u32;
                    c.root.draw(&Circle::new((ip(run[0].0), ip(run[0].1)), r, style.filled())).map_err(err)?;
                    continue;
                }
                for piece in pieces(run, ink.kind, sw, z) {
                    let mut pts: Vec<(i32, i32)> = piece.iter().map(|p| (ip(p.0), ip(p.1))).collect();
                    pts.dedup();
                    if pts.len() == 1 {
                        pts.push(pts[0]);
                    }
                    c.line(pts, style)?;
                }
            }
            if let Some((shape, r)) = ink.marker {
                for &p in points {
                    draw_marker(c, shape, p, r, style.filled())?;
                }
            }
        }
    }
    Ok(())
}

/// The pixels of a marker (same shapes as [`draw_marker`]).
fn marker_stamp(shape: MarkerShape, r: f64) -> Stamp {
    if r < 0.75 {
        return Stamp::pixel();
    }
    match shape {
        MarkerShape::Circle => Stamp::disc(r),
        MarkerShape::Square => {
            let a = 0.85 * r;
            Stamp::convex(&[(-a, -a), (a, -a), (a, a), (-a, a)])
        }
        MarkerShape::TriangleUp | MarkerShape::TriangleDown => {
            let t = 1.3 * r;
            let sign = if shape == MarkerShape::TriangleUp { 1.0 } else { -1.0 };
            Stamp::convex(&[(0.0, -sign * t), (-0.866 * t, sign * 0.5 * t), (0.866 * t, sign * 0.5 * t)])
        }
    }
}

fn draw_marker<DB: DrawingBackend>(
    c: &Canvas<DB>,
    shape: MarkerShape,
    (x, y): (i32, i32),
    r: f64,
    style: ShapeStyle,
) -> Result<(), String> {
    let root = c.root;
    if r < 0.75 {
        return root.draw(&Pixel::new((x, y), style.color)).map_err(err);
    }
    let (xf, yf) = (x as f64, y as f64);
    match shape {
        MarkerShape::Circle => root.draw(&Circle::new((x, y), r.round().max(1.0) as u32, style)).map_err(err),
        MarkerShape::Square => {
            let a = (0.85 * r).round().max(1.0) as i32;
            root.draw(&Rectangle::new([(x - a, y - a), (x + a, y + a)], style)).map_err(err)
        }
        MarkerShape::TriangleUp | MarkerShape::TriangleDown => {
            // Slightly larger than the circle so the areas look alike.
            let t = 1.3 * r;
            let sign = if shape == MarkerShape::TriangleUp { 1.0 } else { -1.0 };
            let pts = vec![
                (ip(xf), ip(yf - sign * t)),
                (ip(xf - 0.866 * t), ip(yf + sign * 0.5 * t)),
                (ip(xf + 0.866 * t), ip(yf + sign * 0.5 * t)),
            ];
            root.draw(&Polygon::new(pts, style)).map_err(err)
        }
    }
}

fn draw_legend<DB: DrawingBackend>(c: &Canvas<DB>, l: &PanelLayout, z: &Sizes) -> Result<(), String> {
    let (Some(lb), Some(rect)) = (&l.legend, l.legend_rect(z)) else { return Ok(()) };
    let corners = [(ip(rect.x0), ip(rect.y0)), (ip(rect.x1), ip(rect.y1))];
    c.root.draw(&Rectangle::new(corners, WHITE.mix(0.92).filled())).map_err(err)?;
    c.outline(corners[0], corners[1], z.px(1.0), RGBColor(170, 170, 170))?;
    for (i, s) in l.entries.iter().enumerate() {
        let cy = rect.y0 + lb.pad + i as f64 * lb.row + 0.5 * (CAP + DESC) * z.legend;
        let sx0 = rect.x0 + lb.pad;
        let sx1 = sx0 + lb.sample;
        let (cx, cy) = (ip(0.5 * (sx0 + sx1)), ip(cy));
        let sample =
            if s.style.line == LineKind::None { Vec::new() } else { vec![vec![(sx0, cy as f64), (sx1, cy as f64)]] };
        // Legend markers are never smaller than readable.
        let marker = s.style.marker.map(|m| (m.shape, (m.size * z.s).max(3.5 * z.s)));
        let ink = Ink { color: s.style.color.to_plotters(), kind: s.style.line, width: s.style.width, marker };
        paint(c, &rect, &ink, &sample, &[(cx, cy)], z)?;
        c.text(&s.label, sx1 + lb.sample_gap, cy as f64 + 0.5 * CAP * z.legend, z.legend, HPos::Left, TEXT)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::{Color, MarkerShape, Series, SVG_OVERSAMPLE};

    /// Deterministic noise in [0, 1).
    fn noise(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    fn targets() -> [Res; 2] {
        [
            Res { target: Target::Bitmap, per_output_px: 2.0 },
            Res { target: Target::Svg, per_output_px: SVG_OVERSAMPLE as f64 },
        ]
    }

    #[test]
    fn decimated_lines_are_bounded_by_the_pixel_width() {
        crate::font::ensure_font().unwrap();
        let n = 1_000_000;
        let mut st = 7;
        let x: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
        let y: Vec<f64> =
            x.iter().map(|t| (2.0 * std::f64::consts::PI * 8.8 * t).sin() + 0.3 * noise(&mut st)).collect();
        let fig = Figure::new("", "t", "y").with_series(Series::line("", x, y, Color::Blue));
        for res in targets() {
            let k = res.per_output_px;
            let scene = layout(&fig, 1200.0 * k, 800.0 * k, res);
            let columns = (scene.panel_rect(0).width() / res.line_col()).ceil() as usize + 1;
            let (points, markers) = scene.data_primitives(0);
            assert_eq!(markers, 0);
            assert!(points <= 4 * columns, "{:?}: {points} points for {columns} columns", res.target);
            // Dense data keeps its envelope: more than one point per column.
            assert!(points >= 2 * columns, "{:?}: {points} points for {columns} columns", res.target);
        }
    }

    #[test]
    fn deduplicated_markers_are_bounded_by_the_pixel_area() {
        crate::font::ensure_font().unwrap();
        let n = 1_000_000;
        let mut st = 11;
        let x: Vec<f64> = (0..n).map(|_| noise(&mut st)).collect();
        let y: Vec<f64> = (0..n).map(|_| noise(&mut st)).collect();
        let fig = Figure::new("", "p", "y")
            .with_series(Series::markers("", x, y, MarkerShape::Circle, 1.0, Color::Black))
            .with_x_range(0.0, 1.0)
            .with_y_range(0.0, 1.0);
        for res in targets() {
            let k = res.per_output_px;
            let scene = layout(&fig, 1200.0 * k, 800.0 * k, res);
            let r = scene.panel_rect(0);
            let cells =
                ((r.width() / res.marker_cell()).ceil() + 2.0) * ((r.height() / res.marker_cell()).ceil() + 2.0);
            let (_, markers) = scene.data_primitives(0);
            assert!((markers as f64) <= cells, "{:?}: {markers} markers for {cells} cells", res.target);
        }
        // And the SVG file: one circle per output pixel at most.
        let svg = fig.to_svg_string().unwrap();
        let r = layout(&fig, 4800.0, 3200.0, targets()[1]).panel_rect(0);
        let out_px = (r.width() / 4.0 + 2.0) * (r.height() / 4.0 + 2.0);
        let circles = svg.matches("<circle").count();
        assert!((circles as f64) <= out_px, "{circles} circles for {out_px} output pixels");
        assert!(circles > 100_000, "{circles}");
    }

    #[test]
    fn band_columns_are_bounded_and_ordered() {
        let mut band = BandStrip::new("b").with_category("a", Color::Red).with_category("b", Color::Blue);
        // 100 000 alternating intervals over 100 px, one huge interval of an
        // unknown category, a reversed one and one outside the range.
        for i in 0..100_000 {
            let x = i as f64 / 100_000.0;
            band = band.with_interval(x, x + 1e-5, i % 2);
        }
        band = band.with_interval(0.0, 1.0, 7).with_interval(0.75, 0.25, 0).with_interval(2.0, 3.0, 1);
        let map = Mapping { rect: Rect { x0: 10.0, y0: 0.0, x1: 110.0, y1: 5.0 }, x: (0.0, 1.0), y: (0.0, 1.0) };
        let runs = band_columns(&band, &map, 10, 110, 1);
        assert!(runs.len() <= 100, "{}", runs.len());
        // Columns 35..=85 belong to the reversed interval drawn last (category 0).
        let at = |col: i32| runs.iter().find(|r| r.0 <= col && col < r.1).map(|r| r.2);
        assert!((35..85).all(|c| at(c) == Some(0)));
        // Nothing of the interval beyond the range.
        assert!(runs.iter().all(|r| r.0 >= 10 && r.1 <= 110));
        // A single very narrow interval still gets its pixel column.
        let thin = BandStrip::new("t").with_category("x", Color::Red).with_interval(0.5, 0.5 + 1e-9, 0);
        assert_eq!(band_columns(&thin, &map, 10, 110, 1), [(60, 61, 0)]);
        assert_eq!(band_columns(&thin, &map, 10, 110, 2), [(60, 62, 0)]);
        assert_eq!(band_columns(&thin, &map, 10, 110, 4), [(60, 64, 0)]);
        let thin = BandStrip::new("t").with_category("x", Color::Red).with_interval(0.513, 0.513, 0);
        assert_eq!(band_columns(&thin, &map, 10, 110, 2), [(60, 62, 0)]);
    }
}
