//! The primitives of bifurcation diagrams: band strips and reference lines,
//! checked on the decoded PNG.

use std::path::Path;

use gearvib_output::plot::{
    BandStrip, Color, Figure, LineKind, MarkerShape, Panel, PixelRect, RefLine, Series, VLine, BAND_HEIGHT,
};

fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let mut reader = png::Decoder::new(std::fs::File::open(path).unwrap()).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn pixel(img: &(u32, u32, Vec<u8>), i: u32, j: u32) -> (u8, u8, u8) {
    let k = 3 * (j as usize * img.0 as usize + i as usize);
    (img.2[k], img.2[k + 1], img.2[k + 2])
}

/// Output pixel column of data abscissa `x` in rectangle `r` spanning `range`.
fn column(r: &PixelRect, range: (f64, f64), x: f64) -> u32 {
    (r.x0 + (x - range.0) / (range.1 - range.0) * (r.x1 - r.x0)).floor() as u32
}

fn tmp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("gearvib-diagrams-{}-{name}", std::process::id()))
}

const CONSTANT: Color = Color::Rgb(166, 206, 227);
const INTERRUPTION: Color = Color::Rgb(253, 191, 111);
const INVERSE: Color = Color::Rgb(227, 26, 28);

fn regime_band() -> BandStrip {
    BandStrip::new("Mesh regime G1")
        .with_category("constant", CONSTANT)
        .with_category("interruption", INTERRUPTION)
        .with_category("inverse", INVERSE)
        .with_interval(1000.0, 2000.0, 0)
        .with_interval(2000.0, 2600.0, 1)
        .with_interval(2600.0, 3000.0, 2)
        // Not in the table: skipped, stays white.
        .with_interval(3200.0, 3600.0, 9)
        .with_interval(3600.0, 4000.0, 0)
        // One parameter step wide: still drawn.
        .with_interval(3800.0, 3800.5, 2)
}

#[test]
fn band_pixels_have_their_category_colour() {
    let range = (1000.0, 4000.0);
    let panel = Panel::new("GD G1 [µm]").with_series(Series::markers(
        "maxima",
        vec![1500.0, 3500.0],
        vec![1.0, 2.0],
        MarkerShape::Circle,
        1.0,
        Color::LightGrey,
    ));
    let fig = Figure::panels("Bands", "speed [rpm]", vec![panel])
        .with_band(regime_band())
        .with_band(BandStrip::new("Period").with_category("1", Color::Green).with_interval(0.0, 1e9, 0))
        .with_x_range(range.0, range.1);
    assert_eq!(fig.height, 170 + 310 + 2 * BAND_HEIGHT);
    let dir = tmp("bands");
    let files = fig.write_all(&dir, "bands").unwrap();
    let img = decode(&files[0]);
    let layout = fig.layout().unwrap();
    assert_eq!(layout.bands.len(), 2);
    let (p, b0, b1) = (layout.panels[0], layout.bands[0], layout.bands[1]);
    // Stacked: panel, then the strips, all as wide as the panel.
    assert!(p.y1 < b0.y0 && b0.y1 < b1.y0 && b1.y1 < layout.height as f64);
    assert!(b0.x0 == p.x0 && b0.x1 == p.x1);

    let row = (0.5 * (b0.y0 + b0.y1)) as u32;
    let at = |x: f64| pixel(&img, column(&b0, range, x), row);
    assert_eq!(at(1500.0), CONSTANT.rgb());
    assert_eq!(at(1990.0), CONSTANT.rgb());
    assert_eq!(at(2010.0), INTERRUPTION.rgb());
    assert_eq!(at(2800.0), INVERSE.rgb());
    assert_eq!(at(3100.0), (255, 255, 255), "no interval");
    assert_eq!(at(3400.0), (255, 255, 255), "unknown category");
    assert_eq!(at(3700.0), CONSTANT.rgb());
    // The one-step interval: a full output pixel of "inverse" around 3800
    // (drawn later, so it wins over "constant").
    let c = column(&b0, range, 3800.0);
    let hits = (c.saturating_sub(2)..=c + 2).filter(|&i| pixel(&img, i, row) == INVERSE.rgb()).count();
    assert!(hits >= 1, "narrow interval not visible near column {c}");
    // The second strip is clipped to the x range: green over its full width.
    let row1 = (0.5 * (b1.y0 + b1.y1)) as u32;
    let inner = (b1.x0 as u32 + 3)..(b1.x1 as u32 - 3);
    assert!(inner.clone().all(|i| pixel(&img, i, row1) == Color::Green.rgb()));
    // Nothing of the bar outside its frame.
    assert_ne!(pixel(&img, b1.x1 as u32 + 2, row1), Color::Green.rgb());
    assert_ne!(pixel(&img, b1.x0 as u32 - 2, row1), Color::Green.rgb());

    // The caption above each bar shows a swatch of every category.
    for cat in [CONSTANT, INTERRUPTION, INVERSE] {
        let found = (b0.y0 as u32 - 30..b0.y0 as u32)
            .any(|j| (b0.x0 as u32..layout.width).any(|i| pixel(&img, i, j) == cat.rgb()));
        assert!(found, "no swatch of {cat:?}");
    }
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    for text in ["Mesh regime G1", "constant", "interruption", "inverse", "Period"] {
        assert!(svg.contains(text), "SVG lacks {text}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bands_from_samples() {
    let b = BandStrip::new("p")
        .with_category("a", Color::Red)
        .with_category("b", Color::Blue)
        .with_samples(&[4.0, 0.0, 1.0, 2.0, 3.0, f64::NAN, 5.0], &[Some(1), Some(0), Some(0), Some(1), None, Some(0)]);
    // Sorted: 0 a, 1 a, 2 b, 3 -, 4 b (NaN skipped, 5.0 has no category).
    assert_eq!(b.intervals, [(-0.5, 1.5, 0), (1.5, 2.5, 1), (3.5, 4.5, 1)]);
    let one = BandStrip::new("p").with_samples(&[2.0], &[Some(0)]);
    assert_eq!(one.intervals, [(2.0, 2.0, 0)]);
    assert!(BandStrip::new("p").with_samples(&[], &[]).intervals.is_empty());
}

#[test]
fn reference_lines_are_drawn_labelled_and_in_range() {
    // The data stay above 0; the line at -c must still be in view.
    let x: Vec<f64> = (0..200).map(|i| i as f64).collect();
    let y: Vec<f64> = x.iter().map(|x| 1.0 + 0.5 * (x * 0.1).sin()).collect();
    let c = 2.0;
    let fig = Figure::new("Reference lines", "speed [rpm]", "GD [µm]")
        .with_series(Series::markers("max", x, y, MarkerShape::Circle, 1.0, Color::Black))
        .with_legend(gearvib_output::plot::Legend::Hidden);
    let mut fig = fig;
    fig.panels[0] = fig.panels[0]
        .clone()
        .with_ref_line(RefLine::new(0.0, "GD = 0", Color::Blue).with_line(LineKind::Solid).with_width(2.0))
        .with_ref_line(RefLine::new(-c, "GD = −c", Color::Red))
        .with_ref_line(RefLine::new(f64::NAN, "nothing", Color::Green));
    let dir = tmp("ref");
    let files = fig.write_all(&dir, "ref").unwrap();
    let img = decode(&files[0]);
    let r = fig.layout().unwrap().panels[0];
    let count = |color: Color| {
        let mut rows = std::collections::BTreeMap::new();
        for j in r.y0 as u32..r.y1 as u32 {
            for i in r.x0 as u32..r.x1 as u32 {
                if pixel(&img, i, j) == color.rgb() {
                    *rows.entry(j).or_insert(0usize) += 1;
                }
            }
        }
        rows
    };
    // The solid blue line: one or two rows that run across the whole width.
    let blue = count(Color::Blue);
    let full = blue.values().filter(|&&n| n as f64 > 0.9 * (r.x1 - r.x0)).count();
    assert!((1..=2).contains(&full), "{blue:?}");
    // The dashed red line: about 60 % of a row is red; it lies below the blue one.
    let red = count(Color::Red);
    let (&red_row, &n) = red.iter().max_by_key(|(_, &n)| n).unwrap();
    assert!(n as f64 > 0.4 * (r.x1 - r.x0) && (n as f64) < 0.8 * (r.x1 - r.x0), "{n}");
    assert!(red_row > *blue.keys().next().unwrap());
    assert!(count(Color::Green).is_empty());
    // Both labels are written (SVG text), the NaN line is not.
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    assert!(svg.contains("GD = 0") && svg.contains("GD = −c") && !svg.contains("nothing"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A spectrum-like panel: log y axis and vertical marker lines. A horizontal
/// line at 1e-6 in a range 1e-8 … 1e-4 sits at the middle of the panel (the
/// middle in decades, not in value, where it would hug the bottom); a vertical
/// line at x = 400 of 0 … 1000 lies in the panel's column 40 %; values ≤ 0 are
/// skipped, not a failure.
#[test]
fn log_axes_map_decades_linearly_and_vertical_lines_mark_abscissae() {
    let range = (0.0, 1000.0);
    let red = Color::Rgb(200, 0, 0);
    let green = Color::Rgb(0, 160, 0);
    let panel = Panel::new("amplitude [m]")
        .with_series(Series::line("flat", vec![0.0, 1000.0], vec![1e-6, 1e-6], red).with_width(3.0))
        .with_series(Series::line("zeros", vec![0.0, 1000.0], vec![0.0, -1.0], Color::Blue))
        .with_v_line(VLine::new(400.0, "1×", green).with_line(LineKind::Solid))
        .with_v_line(VLine::new(2000.0, "outside", green))
        .with_log_y()
        .with_y_range(1e-8, 1e-4)
        .with_legend(gearvib_output::Legend::Hidden);
    let fig = Figure::panels("Log", "f [Hz]", vec![panel]).with_x_range(range.0, range.1);
    let dir = tmp("log");
    let files = fig.write_all(&dir, "log").unwrap();
    let img = decode(&files[0]);
    let p = fig.layout().unwrap().panels[0];
    // The red line's rows in a column at x = 800 (away from the vertical line).
    let col = column(&p, range, 800.0);
    let rows: Vec<u32> = (p.y0 as u32..p.y1 as u32).filter(|&j| pixel(&img, col, j) == red.rgb()).collect();
    assert!(!rows.is_empty(), "no red pixel in column {col}");
    let mid = 0.5 * (p.y0 + p.y1);
    let mean = rows.iter().map(|&j| f64::from(j) + 0.5).sum::<f64>() / rows.len() as f64;
    assert!((mean - mid).abs() < 2.0, "line at row {mean}, panel middle {mid}");
    // The vertical line: green pixels in its column over most of the panel's height.
    let vcol = column(&p, range, 400.0);
    let green_rows = (p.y0 as u32..p.y1 as u32)
        .filter(|&j| (vcol.saturating_sub(1)..=vcol + 1).any(|i| pixel(&img, i, j) == green.rgb()))
        .count();
    assert!(green_rows as f64 > 0.8 * (p.y1 - p.y0), "{green_rows} green rows");
    // No green beyond the 40 % line's neighbourhood on a row below the labels (the 2000 Hz line
    // is outside the range and not drawn).
    let row = (p.y0 + 0.75 * (p.y1 - p.y0)) as u32;
    let stray = (p.x0 as u32 + 2..p.x1 as u32 - 2)
        .filter(|&i| i.abs_diff(vcol) > 3)
        .any(|i| pixel(&img, i, row) == green.rgb());
    assert!(!stray);
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    assert!(svg.contains("10⁻⁶") && svg.contains("10⁻⁸") && svg.contains("1×"));
    assert!(!svg.contains("outside"));
}

/// The cells of a regime map: each in its place with its colour, clipped to the plotting
/// area, the grid readable (a seam between same-coloured neighbours), and named in the legend
/// by label-only swatches.
#[test]
fn cells_fill_their_data_rectangles_and_stay_inside_the_frame() {
    use gearvib_output::Cell;
    let cell = |x0: f64, x1: f64, y0: f64, y1: f64, color: Color| Cell { x0, x1, y0, y1, color };
    let panel = Panel::new("load [rad]")
        .with_cell(cell(0.0, 1.0, 0.0, 1.0, CONSTANT))
        .with_cell(cell(1.0, 2.0, 0.0, 1.0, CONSTANT))
        // Reaches beyond the x range: clipped there.
        .with_cell(cell(0.0, 5.0, 1.0, 2.0, INVERSE))
        // A non-finite corner: skipped.
        .with_cell(cell(f64::NAN, 1.0, 0.0, 1.0, Color::Green))
        .with_series(Series::swatch("constant mesh", CONSTANT))
        .with_series(Series::swatch("inverse mesh", INVERSE));
    let fig = Figure::panels("Cells", "rpm", vec![panel]).with_x_range(0.0, 2.0).with_y_range(0.0, 2.0);
    let dir = tmp("cells");
    let files = fig.write_all(&dir, "cells").unwrap();
    let img = decode(&files[0]);
    let p = fig.layout().unwrap().panels[0];
    let at = |x: f64, y: f64| {
        let i = (p.x0 + x / 2.0 * (p.x1 - p.x0)) as u32;
        let j = (p.y1 - y / 2.0 * (p.y1 - p.y0)) as u32;
        pixel(&img, i, j)
    };
    assert_eq!(at(0.5, 0.5), CONSTANT.rgb());
    assert_eq!(at(1.5, 0.5), CONSTANT.rgb());
    assert_eq!(at(0.5, 1.5), INVERSE.rgb());
    assert_eq!(at(1.9, 1.5), INVERSE.rgb());
    // The seam at x = 1 between the two constant cells is not all cell colour.
    let j = (p.y1 - 0.25 * (p.y1 - p.y0)) as u32;
    let seam = (p.x0 + 0.5 * (p.x1 - p.x0)) as u32;
    assert!((seam - 3..=seam + 3).any(|i| pixel(&img, i, j) != CONSTANT.rgb()), "no seam between the cells");
    // Nothing of the clipped cell right of the frame.
    let row = (p.y1 - 0.75 * (p.y1 - p.y0)) as u32;
    assert_ne!(pixel(&img, p.x1 as u32 + 3, row), INVERSE.rgb());
    // Not "no data", and the swatches are in the legend.
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    assert!(!svg.contains("no data"));
    assert!(svg.contains("constant mesh") && svg.contains("inverse mesh"));
    let _ = std::fs::remove_dir_all(&dir);
}
