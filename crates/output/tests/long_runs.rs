//! Long, dense time courses (the gearing deformation of long runs: ~20
//! samples per mesh period of ~880 Hz, several stacked panels) must stay in
//! their panels. plotters' own stroker once sent them across titles and other
//! panels in the PNG; the PNG is decoded here and checked pixel by pixel.

use std::f64::consts::PI;
use std::path::Path;

use gearvib_output::plot::{Color, Figure, Legend, LineKind, Panel, PixelRect, RefLine, Series, Style};

/// Decoded RGB pixels of a PNG.
struct Image {
    w: u32,
    h: u32,
    rgb: Vec<u8>,
}

impl Image {
    fn read(path: &Path) -> Image {
        let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        buf.truncate(info.buffer_size());
        Image { w: info.width, h: info.height, rgb: buf }
    }

    fn px(&self, i: u32, j: u32) -> [f64; 3] {
        let k = 3 * (j as usize * self.w as usize + i as usize);
        [self.rgb[k] as f64, self.rgb[k + 1] as f64, self.rgb[k + 2] as f64]
    }
}

/// How much of colour `c` pixel `p` holds: `p` is fitted as `u·(1,1,1) + a·c`,
/// a blend of `c` with any grey (white background, grid, frame, text), by
/// least squares. Returns `a` when the fit is good to 6 levels per channel,
/// else 0 (the pixel is some other colour).
fn share(p: [f64; 3], c: Color) -> f64 {
    let (r, g, b) = c.rgb();
    let c = [r as f64, g as f64, b as f64];
    let (sc, scc): (f64, f64) = (c.iter().sum(), c.iter().map(|v| v * v).sum());
    let (sp, spc): (f64, f64) = (p.iter().sum(), p.iter().zip(&c).map(|(p, c)| p * c).sum());
    let det = 3.0 * scc - sc * sc;
    if det.abs() < 1e-9 {
        return 0.0; // A grey: indistinguishable from the background.
    }
    let u = (sp * scc - spc * sc) / det;
    let a = (3.0 * spc - sc * sp) / det;
    let worst = (0..3).map(|k| (p[k] - u - a * c[k]).abs()).fold(0.0, f64::max);
    if worst <= 6.0 {
        a
    } else {
        0.0
    }
}

/// Deterministic noise in [-0.5, 0.5).
fn noise(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

const COLORS: [Color; 4] = [Color::Blue, Color::Orange, Color::Green, Color::Purple];

/// Four stacked panels of a noisy 880 Hz sine sampled 20 times per period,
/// `n` points each: plain, thin, dashed and wide lines, one with an explicit
/// y range that cuts off the peaks and huge outliers, reference lines and the
/// legends outside, as `simulate` draws them.
fn long_run(n: usize) -> Figure {
    let dt = 1.0 / (880.0 * 20.0);
    let t_ms: Vec<f64> = (0..n).map(|i| 1e3 * i as f64 * dt).collect();
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let styles = [(LineKind::Solid, 2.0), (LineKind::Solid, 1.0), (LineKind::Dashed, 3.0), (LineKind::Solid, 2.5)];
    let panels = (0..4)
        .map(|m| {
            let gd: Vec<f64> = t_ms
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    let spike = if m == 3 && i % 997 == 0 { 1e12 } else { 0.0 };
                    12.0 * (2.0 * PI * 0.88 * t).sin() - 2.0 + 4.0 * noise(&mut state) + spike
                })
                .collect();
            let (kind, width) = styles[m];
            let style = Style { color: COLORS[m], line: kind, width, marker: None };
            let mut p = Panel::new(format!("GD G{} [µm]", m + 1))
                .with_series(Series::new(format!("gearing deformation G{}", m + 1), t_ms.clone(), gd, style))
                .with_ref_line(RefLine::new(0.0, "GD = 0", Color::Black))
                .with_ref_line(RefLine::new(-9.0, "GD = −c", Color::Red))
                .with_legend(Legend::Outside);
            if m == 3 {
                p = p.with_y_range(-10.0, 10.0);
            }
            p
        })
        .collect();
    Figure::panels("Time course of the gearing deformation", "time [ms]", panels)
}

/// Every pixel holding a noticeable share of panel `m`'s colour lies in panel
/// `m`'s plotting rectangle or in its legend; returns how many there are per
/// panel.
fn check_confined(img: &Image, panels: &[PixelRect], legends: &[Option<PixelRect>]) -> Vec<usize> {
    let mut inside = vec![0; panels.len()];
    for j in 0..img.h {
        for i in 0..img.w {
            let p = img.px(i, j);
            for (m, &c) in COLORS.iter().enumerate().take(panels.len()) {
                if share(p, c) < 0.2 {
                    continue;
                }
                if panels[m].contains_pixel(i, j) {
                    inside[m] += 1;
                } else {
                    let in_legend = legends[m].is_some_and(|l| l.contains_pixel(i, j));
                    assert!(in_legend, "pixel ({i}, {j}) = {p:?} of panel {m} lies outside {:?}", panels[m]);
                }
            }
        }
    }
    inside
}

#[test]
fn long_dense_time_course_stays_in_its_panels() {
    let dir = std::env::temp_dir().join(format!("gearvib-long-run-{}", std::process::id()));
    // 400 000 points per panel: 22.7 s of simulated time.
    let fig = long_run(400_000);
    let files = fig.write_all(&dir, "long_run").unwrap();
    let layout = fig.layout().unwrap();
    let img = Image::read(&files[0]);
    assert_eq!((img.w, img.h), (layout.width, layout.height));
    assert_eq!(layout.panels.len(), 4);
    let inside = check_confined(&img, &layout.panels, &layout.legends);
    // The check is not vacuous: the dense lines fill most of their panels.
    for (m, (&n, r)) in inside.iter().zip(&layout.panels).enumerate() {
        let area = (r.x1 - r.x0) * (r.y1 - r.y0);
        assert!(n as f64 > 0.3 * area, "panel {m}: only {n} pixels of its colour in {area} px²");
    }
    // Nothing coloured in the title band above the first panel (reference
    // labels are black and red, legends lie beside the panels).
    for j in 0..layout.panels[0].y0 as u32 {
        for i in 0..img.w {
            let p = img.px(i, j);
            let chroma = p.iter().copied().fold(0.0, f64::max) - p.iter().copied().fold(255.0, f64::min);
            assert!(chroma < 12.0, "coloured pixel ({i}, {j}) = {p:?} in the title area");
        }
    }

    // The SVG's polylines of each series stay in their panel too.
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    let k = gearvib_output::plot::SVG_OVERSAMPLE as f64;
    let mut seen = [0usize; 4];
    for tag in svg.split("<polyline").skip(1) {
        let tag = &tag[..tag.find("/>").unwrap()];
        let stroke = tag.split("stroke=\"#").nth(1).unwrap().get(..6).unwrap();
        let Some(m) = COLORS.iter().position(|c| {
            let (r, g, b) = c.rgb();
            format!("{r:02X}{g:02X}{b:02X}") == stroke
        }) else {
            continue;
        };
        let r = layout.panels[m];
        let points = tag.split("points=\"").nth(1).unwrap();
        for xy in points[..points.find('"').unwrap()].split_whitespace() {
            let (x, y) = xy.split_once(',').unwrap();
            let (x, y) = (x.parse::<f64>().unwrap() / k, y.parse::<f64>().unwrap() / k);
            let in_legend = layout.legends[m].is_some_and(|l| x >= l.x0 && x <= l.x1 && y >= l.y0 && y <= l.y1);
            assert!(
                in_legend || (x >= r.x0 - 1.0 && x <= r.x1 + 1.0 && y >= r.y0 - 1.0 && y <= r.y1 + 1.0),
                "SVG point ({x}, {y}) of panel {m} outside {r:?}"
            );
            seen[m] += 1;
        }
    }
    assert!(seen.iter().all(|&n| n > 1000), "{seen:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn short_run_is_confined_too() {
    // The same figure with few points (lines clearly resolved, sharp turns
    // between samples) and with markers on the lines.
    let mut fig = long_run(3000);
    for p in &mut fig.panels {
        p.series[0] = p.series[0].clone().with_marker(gearvib_output::plot::MarkerShape::Square, 3.0);
    }
    let dir = std::env::temp_dir().join(format!("gearvib-short-run-{}", std::process::id()));
    let path = dir.join("short_run.png");
    fig.write_png(&path).unwrap();
    let layout = fig.layout().unwrap();
    let inside = check_confined(&Image::read(&path), &layout.panels, &layout.legends);
    assert!(inside.iter().all(|&n| n > 1000), "{inside:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
