//! Renders sample figures to /tmp/gearvib-plot-samples/ for visual inspection
//! (outside the repository) and checks basic properties of the files.

use std::f64::consts::PI;
use std::path::PathBuf;
use std::time::Instant;

use gearvib_output::plot::{BandStrip, Color, Figure, Legend, MarkerShape, Panel, RefLine, Series};

fn out_dir() -> PathBuf {
    let d = std::env::temp_dir().join("gearvib-plot-samples");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn check_png(p: &std::path::Path, w: u32, h: u32) {
    let b = std::fs::read(p).unwrap();
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&b[12..16], b"IHDR");
    assert_eq!(u32::from_be_bytes(b[16..20].try_into().unwrap()), w);
    assert_eq!(u32::from_be_bytes(b[20..24].try_into().unwrap()), h);
}

fn campbell() -> Figure {
    let speed: Vec<f64> = (0..=120).map(|i| 100.0 * i as f64).collect();
    let mut fig = Figure::new("Campbell diagram", "Speed (rpm)", "Frequency (Hz)");
    let modes = [
        ("mode 1 FW", 180.0, 0.006, Color::Blue),
        ("mode 1 BW", 180.0, -0.004, Color::Orange),
        ("mode 2", 330.0, 0.0, Color::Green),
        ("mode 3 FW", 470.0, 0.008, Color::Red),
        ("mode 3 BW", 470.0, -0.006, Color::Purple),
    ];
    for (name, f0, slope, c) in modes {
        let f: Vec<f64> = speed.iter().map(|n| f0 + slope * n).collect();
        fig.add_series(Series::line(name, speed.clone(), f, c));
    }
    for (order, label, c) in [(1.0, "1x", Color::Black), (3.0, "3x", Color::Grey)] {
        let f: Vec<f64> = speed.iter().map(|n| order * n / 60.0).collect();
        fig.add_series(Series::dashed(label, speed.clone(), f, c).with_width(1.5));
    }
    // Critical speeds: crossings of the order lines with the modes.
    let (mut fx, mut fy, mut bx, mut by) = (vec![], vec![], vec![], vec![]);
    for order in [1.0, 3.0] {
        for (_, f0, slope, _) in modes {
            let n = f0 / (order / 60.0 - slope);
            if (0.0..=12000.0).contains(&n) {
                let f = f0 + slope * n;
                if slope >= 0.0 {
                    fx.push(n);
                    fy.push(f);
                } else {
                    bx.push(n);
                    by.push(f);
                }
            }
        }
    }
    fig.add_series(Series::markers("forward", fx, fy, MarkerShape::TriangleUp, 7.0, Color::Black));
    fig.add_series(Series::markers("backward", bx, by, MarkerShape::TriangleDown, 7.0, Color::Grey));
    fig.with_x_range(0.0, 12000.0).with_y_range(0.0, 700.0)
}

fn time_course() -> Figure {
    let n = 5000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-5).collect();
    let mut panels = Vec::new();
    for m in 0..3 {
        let fm = 800.0 * (m + 1) as f64;
        let y: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                if m == 2 && (2000..2100).contains(&i) {
                    return f64::NAN;
                }
                let f = 1.0e3 * (1.0 + 0.2 * (m as f64)) * (1.0 + 1.1 * (2.0 * PI * fm * t).sin());
                f.max(0.0) // contact loss
            })
            .collect();
        let static_load = vec![1.0e3 * (1.0 + 0.2 * m as f64); n];
        panels.push(
            Panel::new(format!("Mesh {} force (N)", m + 1))
                .with_series(Series::line("dynamic", t.clone(), y, Color::Blue).with_width(1.5))
                .with_series(Series::dashed("static", t.clone(), static_load, Color::Red)),
        );
    }
    Figure::panels("Mesh forces, 3000 rpm", "Time (s)", panels)
}

#[test]
fn render_samples() {
    let dir = out_dir();
    let fig = campbell();
    let files = fig.write_all(&dir, "campbell").unwrap();
    check_png(&files[0], 1200, 800);
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    assert!(svg.contains("Campbell diagram"));

    let fig = time_course();
    let files = fig.write_all(&dir, "time_course").unwrap();
    check_png(&files[0], fig.width, fig.height);

    // Same Campbell figure with the legend forced inside, and at double size.
    campbell()
        .with_legend(Legend::UpperLeft)
        .with_size(2400, 1600)
        .write_png(dir.join("campbell_2x_inside.png"))
        .unwrap();
}

#[test]
fn bifurcation_scatter_is_fast() {
    let dir = out_dir();
    let n_speed = 1000;
    let per = 50;
    let (mut xmax, mut ymax, mut xmin, mut ymin) = (vec![], vec![], vec![], vec![]);
    for i in 0..n_speed {
        let s = 1000.0 + 5.0 * i as f64;
        let chaotic = (2500.0..3500.0).contains(&s);
        for k in 0..per {
            let r = if chaotic {
                ((k as f64 * 12.9898 + s * 78.233).sin() * 43758.5453).fract()
            } else {
                (k % 2) as f64 * 0.1
            };
            xmax.push(s);
            ymax.push(1e-5 * (2.0 + (s / 800.0).sin() + r));
            xmin.push(s);
            ymin.push(1e-5 * (-1.0 - (s / 900.0).cos() - r));
        }
    }
    let fig = Figure::new("Bifurcation diagram", "Speed (rpm)", "Relative displacement (m)")
        .with_series(Series::markers("maxima", xmax, ymax, MarkerShape::Circle, 1.0, Color::LightGrey))
        .with_series(Series::markers("minima", xmin, ymin, MarkerShape::Circle, 1.0, Color::Black));
    let t0 = Instant::now();
    fig.write_png(dir.join("bifurcation.png")).unwrap();
    let png_s = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    fig.write_svg(dir.join("bifurcation.svg")).unwrap();
    let svg_s = t0.elapsed().as_secs_f64();
    let svg_len = std::fs::metadata(dir.join("bifurcation.svg")).unwrap().len();
    eprintln!("1e5-point scatter: PNG {png_s:.3} s, SVG {svg_s:.3} s ({svg_len} bytes)");
    check_png(&dir.join("bifurcation.png"), 1200, 800);
    // Generous bound: debug-ish test profile on a busy machine.
    assert!(png_s < 20.0, "PNG took {png_s} s");
}

#[test]
fn render_edge_case_samples() {
    let dir = out_dir();
    let nan = f64::NAN;
    Figure::new("Empty figure", "Speed (rpm)", "Amplitude (m)").write_png(dir.join("edge_empty.png")).unwrap();
    Figure::new("Gaps and a constant", "x (-)", "y (-)")
        .with_series(
            Series::line(
                "gaps",
                vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
                vec![0.0, 1.0, nan, 3.0, f64::INFINITY, 5.0, nan, 4.0],
                Color::Green,
            )
            .with_width(3.0),
        )
        .with_series(Series::dashed("constant", vec![0.0, 7.0], vec![2.5, 2.5], Color::Red))
        .write_png(dir.join("edge_gaps.png"))
        .unwrap();
    Figure::new("Small figure, tiny values", "Time (s)", "Displacement (m)")
        .with_series(Series::line(
            "x",
            (0..100).map(|i| i as f64 * 1e-3).collect(),
            (0..100).map(|i| 3e-7 * (i as f64 * 0.2).sin()).collect(),
            Color::Blue,
        ))
        .with_size(500, 350)
        .write_png(dir.join("edge_small.png"))
        .unwrap();
}

/// A bifurcation diagram as the paper draws them: one panel per mesh with the
/// maxima (light grey) and minima (black) of the gearing deformation over the
/// speed, the reference lines GD = 0 and GD = −c, an up- and a down-sweep, and
/// band strips for the mesh regime and the period.
fn bifurcation_with_bands(per: usize) -> Figure {
    let speeds: Vec<f64> = (0..400).map(|i| 1000.0 + 10.0 * i as f64).collect();
    let c = 1.2;
    let period = |s: f64| -> usize {
        match s {
            s if s < 2000.0 => 1,
            s if s < 2600.0 => 2,
            s if s < 2900.0 => 4,
            s if s < 3000.0 => 8,
            s if s < 3800.0 => 0, // aperiodic
            _ => 1,
        }
    };
    let mut panels = Vec::new();
    let mut regimes = Vec::new();
    for mesh in 0..2 {
        let (mut xs, mut hi, mut lo, mut xd, mut hid) = (vec![], vec![], vec![], vec![], vec![]);
        let mut regime = Vec::new();
        for &s in &speeds {
            let p = period(s);
            let base = 1.5 + (s / 700.0 + mesh as f64).sin();
            let amp = 0.4 + 1.6 * ((s - 1000.0) / 3000.0);
            let mut lowest = f64::INFINITY;
            for k in 0..per {
                let branch = if p == 0 {
                    ((k as f64 * 12.9898 + s * 78.233).sin() * 43758.5453).fract().abs()
                } else {
                    (k % p) as f64 / p as f64
                };
                xs.push(s);
                hi.push(base + amp * (0.5 + 0.5 * branch));
                let m = base - amp * (1.0 + branch);
                lowest = lowest.min(m);
                lo.push(m);
                // A down-sweep that stays on another branch around 3000 rpm.
                if (2800.0..3300.0).contains(&s) {
                    xd.push(s);
                    hid.push(base + 0.8 * amp * (0.5 + 0.5 * branch) + 0.4);
                }
            }
            regime.push(Some(if lowest > 0.0 {
                0
            } else if lowest > -c {
                1
            } else {
                2
            }));
        }
        regimes.push(regime);
        panels.push(
            Panel::new(format!("GD G{} [µm]", mesh + 1))
                .with_series(Series::markers("maxima", xs.clone(), hi, MarkerShape::Circle, 0.8, Color::LightGrey))
                .with_series(Series::markers("minima", xs, lo, MarkerShape::Circle, 0.8, Color::Black))
                .with_series(Series::markers("maxima, down-sweep", xd, hid, MarkerShape::Circle, 0.8, Color::Orange))
                .with_ref_line(RefLine::new(0.0, "GD = 0", Color::Black))
                .with_ref_line(RefLine::new(-c, "GD = −c", Color::Red))
                .with_legend(Legend::Outside),
        );
    }
    let mut fig = Figure::panels("Bifurcation diagram", "input speed [rpm]", panels);
    for (mesh, regime) in regimes.iter().enumerate() {
        fig = fig.with_band(
            BandStrip::new(format!("Mesh regime G{}", mesh + 1))
                .with_category("constant", Color::Rgb(166, 206, 227))
                .with_category("interruption", Color::Rgb(253, 191, 111))
                .with_category("inverse", Color::Rgb(227, 26, 28))
                .with_samples(&speeds, regime),
        );
    }
    let periods: Vec<Option<usize>> = speeds
        .iter()
        .map(|&s| {
            Some(match period(s) {
                1 => 0,
                2 => 1,
                4 => 2,
                8 => 3,
                _ => 4,
            })
        })
        .collect();
    fig.with_band(
        BandStrip::new("Period")
            .with_category("1", Color::Rgb(199, 233, 192))
            .with_category("2", Color::Rgb(116, 196, 118))
            .with_category("4", Color::Rgb(35, 139, 69))
            .with_category("8", Color::Rgb(0, 68, 27))
            .with_category("aperiodic", Color::Purple)
            .with_samples(&speeds, &periods),
    )
}

#[test]
fn render_bifurcation_with_bands() {
    let dir = out_dir();
    let fig = bifurcation_with_bands(50);
    let files = fig.write_all(&dir, "bifurcation_bands").unwrap();
    check_png(&files[0], fig.width, fig.height);
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    for text in ["Mesh regime G1", "interruption", "aperiodic", "GD = −c"] {
        assert!(svg.contains(text), "SVG lacks {text}");
    }
}
