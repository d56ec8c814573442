//! Every writer produces files that parse back; degenerate input never panics.

use std::fs;
use std::path::{Path, PathBuf};

use gearvib_output::plot::{Color, Figure, Legend, LineKind, MarkerShape, Panel, Series, Style};
use gearvib_output::{write_atomic, write_json, write_npy_matrix, write_npy_vector, write_summary, OutputError, Table};

/// A fresh directory per test under the system temp dir.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearvib-output-test-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    d
}

/// Minimal RFC 4180 reader: quoted fields, doubled quotes, embedded newlines.
fn parse_csv(text: &str) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    let mut row = Vec::new();
    let mut field = String::new();
    let mut chars = text.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        if quoted {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    field.push('"');
                    chars.next();
                }
                '"' => quoted = false,
                _ => field.push(c),
            }
        } else {
            match c {
                '"' => quoted = true,
                ',' => row.push(std::mem::take(&mut field)),
                '\n' => {
                    row.push(std::mem::take(&mut field));
                    rows.push(std::mem::take(&mut row));
                }
                _ => field.push(c),
            }
        }
    }
    assert!(!quoted, "unterminated quote");
    assert!(field.is_empty() && row.is_empty(), "missing final newline");
    rows
}

fn no_temp_files(dir: &Path) {
    for e in fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp"), "left-over temporary file {name}");
    }
}

#[test]
fn csv_round_trip() {
    let dir = tmp("csv");
    let speed = vec![0.0, 1500.5, 1.0 / 3.0, -2.5e-9, 1e22];
    let freq = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.1 + 0.2, 5e-324];
    let whirl: Vec<String> =
        ["forward", "back,ward", "say \"hi\"", "multi\nline", ""].iter().map(|s| s.to_string()).collect();
    let t = Table::new()
        .with_column("speed_rpm", speed.clone())
        .with_column("frequency, hz", freq.clone())
        .with_text_column("whirl", whirl.clone());
    let path = dir.join("sub/campbell.csv");
    t.write_csv(&path).unwrap();
    let rows = parse_csv(&fs::read_to_string(&path).unwrap());
    assert_eq!(rows[0], ["speed_rpm", "frequency, hz", "whirl"]);
    assert_eq!(rows.len(), 6);
    for (i, r) in rows[1..].iter().enumerate() {
        assert_eq!(r.len(), 3);
        // Shortest round-trip text, with an exponent exactly where the plain form would be long
        // (README "Results": |x| outside 1e-5 ≤ |x| < 1e16, e.g. -2.5e-9 and 1e22 here).
        let x = speed[i].abs();
        let exponent = x != 0.0 && !(1e-5..1e16).contains(&x);
        assert_eq!(r[0].contains('e'), exponent, "{}", r[0]);
        assert_eq!(r[0].parse::<f64>().unwrap().to_bits(), speed[i].to_bits());
        let f: f64 = match r[1].as_str() {
            "NaN" => f64::NAN,
            "Inf" => f64::INFINITY,
            "-Inf" => f64::NEG_INFINITY,
            s => s.parse().unwrap(),
        };
        assert!(f.to_bits() == freq[i].to_bits() || (f.is_nan() && freq[i].is_nan()));
        assert_eq!(r[2], whirl[i]);
    }
    no_temp_files(&dir.join("sub"));
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn csv_numeric_only_is_loadtxt_friendly() {
    let t = Table::new().with_column("a", vec![1.0, 2.0]).with_column("b", vec![-0.5, f64::NAN]);
    let s = t.to_csv_string().unwrap();
    assert_eq!(s, "a,b\n1,-0.5\n2,NaN\n");
    // Every data row has the same number of plain numeric fields.
    for line in s.lines().skip(1) {
        assert_eq!(line.split(',').count(), 2);
    }
    assert_eq!(Table::new().to_csv_string().unwrap(), "\n");
}

#[test]
fn npy_round_trip() {
    let dir = tmp("npy");
    let t = Table::new()
        .with_column("x", vec![1.0, 2.0, 3.0])
        .with_text_column("label", vec!["a".into(), "b".into(), "c".into()])
        .with_column("y", vec![f64::NAN, -0.0, 1e300]);
    assert_eq!(t.numeric_names(), ["x", "y"]);
    let p = dir.join("table.npy");
    t.write_npy(&p).unwrap();
    let npy = npyz::NpyFile::new(std::io::Cursor::new(fs::read(&p).unwrap())).unwrap();
    assert_eq!(npy.shape(), &[3, 2]);
    assert_eq!(npy.order(), npyz::Order::C);
    let v: Vec<f64> = npy.into_vec().unwrap();
    let want = [1.0, f64::NAN, 2.0, -0.0, 3.0, 1e300];
    for (a, b) in v.iter().zip(want) {
        assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
    }

    let p = dir.join("m.npy");
    write_npy_matrix(&p, 2, 3, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
    let npy = npyz::NpyFile::new(std::io::Cursor::new(fs::read(&p).unwrap())).unwrap();
    assert_eq!(npy.shape(), &[2, 3]);
    assert_eq!(npy.into_vec::<f64>().unwrap(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);

    let p = dir.join("v.npy");
    write_npy_vector(&p, &[0.5, 1.5]).unwrap();
    let npy = npyz::NpyFile::new(std::io::Cursor::new(fs::read(&p).unwrap())).unwrap();
    assert_eq!(npy.shape(), &[2]);
    assert_eq!(npy.into_vec::<f64>().unwrap(), [0.5, 1.5]);

    let p = dir.join("empty.npy");
    Table::new().write_npy(&p).unwrap();
    let npy = npyz::NpyFile::new(std::io::Cursor::new(fs::read(&p).unwrap())).unwrap();
    assert_eq!(npy.shape(), &[0, 0]);

    let err = write_npy_matrix(dir.join("bad.npy"), 2, 2, &[1.0]).unwrap_err();
    assert!(matches!(err, OutputError::Data { .. }));
    assert!(err.to_string().contains("bad.npy"), "{err}");
    assert!(!dir.join("bad.npy").exists());
    no_temp_files(&dir);
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn summary_json_atomic() {
    #[derive(serde::Serialize)]
    struct Summary {
        model: String,
        critical_speeds_rpm: Vec<f64>,
        converged: bool,
    }
    let dir = tmp("json");
    let s =
        Summary { model: "two-stage \"test\"".into(), critical_speeds_rpm: vec![1234.5, f64::NAN], converged: true };
    let p = write_summary(dir.join("run1"), &s).unwrap();
    assert_eq!(p, dir.join("run1/summary.json"));
    let text = fs::read_to_string(&p).unwrap();
    assert!(text.ends_with("}\n") && text.contains("\n  \"model\""));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["critical_speeds_rpm"][0], 1234.5);
    assert!(v["critical_speeds_rpm"][1].is_null());
    // Overwriting replaces the file completely.
    write_json(&p, &serde_json::json!({"a": 1})).unwrap();
    assert_eq!(fs::read_to_string(&p).unwrap(), "{\n  \"a\": 1\n}\n");
    no_temp_files(&dir.join("run1"));
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn errors_name_the_path() {
    let dir = tmp("errors");
    fs::create_dir_all(&dir).unwrap();
    // A file where a directory is needed.
    let blocker = dir.join("blocker");
    fs::write(&blocker, b"x").unwrap();
    let target = blocker.join("out.json");
    let err = write_json(&target, &1).unwrap_err();
    assert!(matches!(err, OutputError::Io { .. }));
    assert!(err.to_string().contains("blocker"), "{err}");
    let err = Figure::new("t", "x", "y").write_png(blocker.join("fig.png")).unwrap_err();
    assert!(err.to_string().contains("blocker"), "{err}");
    // Writing onto a directory name fails at the rename and leaves no temp file.
    fs::create_dir_all(dir.join("isdir")).unwrap();
    let err = write_atomic(dir.join("isdir"), b"data").unwrap_err();
    assert!(err.to_string().contains("isdir"), "{err}");
    no_temp_files(&dir);
    let _ = fs::remove_dir_all(&dir);
}

fn check_png(p: &Path, w: u32, h: u32) {
    let b = fs::read(p).unwrap();
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{}", p.display());
    assert_eq!(&b[12..16], b"IHDR");
    assert_eq!(u32::from_be_bytes(b[16..20].try_into().unwrap()), w);
    assert_eq!(u32::from_be_bytes(b[20..24].try_into().unwrap()), h);
    assert!(b.len() > 1000);
}

/// Crude well-formedness check: one root, balanced tags, escaped text.
fn check_svg(p: &Path, must_contain: &[&str]) -> String {
    let s = fs::read_to_string(p).unwrap();
    assert!(s.trim_start().starts_with("<svg"));
    assert!(s.trim_end().ends_with("</svg>"));
    let mut stack: Vec<String> = Vec::new();
    let mut rest = s.as_str();
    while let Some(i) = rest.find('<') {
        let j = rest[i..].find('>').expect("unclosed tag") + i;
        let tag = &rest[i + 1..j];
        assert!(!tag.contains('<'), "nested '<' in {tag}");
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop().as_deref(), Some(name.trim()));
        } else if !tag.ends_with('/') && !tag.starts_with('?') && !tag.starts_with('!') {
            stack.push(tag.split_whitespace().next().unwrap().to_string());
        }
        rest = &rest[j + 1..];
    }
    assert!(stack.is_empty(), "unclosed {stack:?}");
    for m in must_contain {
        assert!(s.contains(m), "SVG lacks {m}");
    }
    s
}

#[test]
fn figure_png_and_svg() {
    let dir = tmp("fig");
    let x: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
    let y: Vec<f64> = x.iter().map(|x| x.sin()).collect();
    let fig = Figure::new("Response <A&B>", "Time (s)", "Amplitude (m)")
        .with_series(Series::line("sin", x.clone(), y.clone(), Color::Blue))
        .with_series(Series::dashed("ref", vec![0.0, 10.0], vec![0.0, 0.0], Color::Black))
        .with_series(
            Series::markers("pts", x, y, MarkerShape::Square, 3.0, Color::Red).with_marker(MarkerShape::Circle, 2.0),
        );
    let files = fig.write_all(dir.join("figs"), "response").unwrap();
    assert_eq!(files, [dir.join("figs/response.png"), dir.join("figs/response.svg")]);
    check_png(&files[0], 1200, 800);
    check_svg(&files[1], &["Response &lt;A&amp;B&gt;", "Time (s)", "width=\"1200\""]);
    no_temp_files(&dir.join("figs"));
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn degenerate_figures_never_panic() {
    let dir = tmp("degenerate");
    let nan = f64::NAN;
    let cases: Vec<(&str, Figure)> = vec![
        ("empty", Figure::new("Empty", "x", "y")),
        ("no_panels", Figure::panels("No panels", "x", vec![])),
        (
            "all_nan",
            Figure::new("All NaN", "x", "y").with_series(Series::line(
                "nan",
                vec![nan, nan],
                vec![1.0, nan],
                Color::Blue,
            )),
        ),
        (
            "gaps",
            Figure::new("Gaps", "x", "y").with_series(Series::line(
                "gaps",
                vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
                vec![0.0, 1.0, nan, 3.0, f64::INFINITY, 5.0, f64::NEG_INFINITY],
                Color::Green,
            )),
        ),
        (
            "constant",
            Figure::new("Constant", "x", "y").with_series(Series::line(
                "c",
                vec![1.0, 2.0, 3.0],
                vec![5.0; 3],
                Color::Red,
            )),
        ),
        (
            "single_point",
            Figure::new("Single", "x", "y").with_series(Series::markers(
                "p",
                vec![3.0],
                vec![0.0],
                MarkerShape::TriangleDown,
                5.0,
                Color::Black,
            )),
        ),
        (
            "unequal_lengths_and_ranges",
            Figure::new("Unequal", "x", "y")
                .with_series(Series::line("u", vec![0.0, 1.0, 2.0], vec![1.0], Color::Blue))
                .with_x_range(5.0, 5.0)
                .with_y_range(nan, 3.0),
        ),
        (
            "huge_values",
            Figure::new("Huge", "x", "y").with_series(Series::new(
                "h",
                vec![-f64::MAX, 0.0, f64::MAX],
                vec![f64::MAX, -f64::MAX, 1e-300],
                Style { color: Color::Rgb(10, 20, 30), line: LineKind::Dotted, width: 0.0, marker: None },
            )),
        ),
        (
            "outside_range",
            Figure::new("Clipped", "x", "y")
                .with_series(Series::line("far", vec![-1e9, 1e9], vec![-1e9, 1e9], Color::Blue))
                .with_x_range(0.0, 1.0)
                .with_y_range(0.0, 1.0),
        ),
        (
            "tiny",
            Figure::new("Tiny figure with a long title", "a long x label", "a long y label")
                .with_series(Series::line("l", vec![0.0, 1.0], vec![0.0, 1.0], Color::Blue))
                .with_size(1, 1),
        ),
        (
            "hidden_legend_unlabelled",
            Figure::panels(
                "Panels",
                "",
                vec![
                    Panel::new("").with_legend(Legend::Hidden),
                    Panel::new("b").with_series(Series::line("", vec![0.0, 1.0], vec![1.0, 0.0], Color::Blue)),
                ],
            ),
        ),
    ];
    for (name, fig) in cases {
        let files = fig.write_all(&dir, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (w, h) = (fig.width.clamp(100, 20_000), fig.height.clamp(100, 20_000));
        check_png(&files[0], w, h);
        let svg = check_svg(&files[1], &[]);
        // The "unequal" case has its only point outside the explicit x range.
        let no_data = matches!(
            name,
            "empty" | "no_panels" | "all_nan" | "unequal_lengths_and_ranges" | "hidden_legend_unlabelled"
        );
        assert_eq!(svg.contains("no data"), no_data, "{name}");
    }
    no_temp_files(&dir);
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn legend_auto_avoids_data() {
    // Data fills the upper right corner only: Auto must choose another corner,
    // so the figure keeps its full width (no legend column on the right).
    let x: Vec<f64> = (0..100).map(|i| 0.5 + 0.005 * i as f64).collect();
    let y: Vec<f64> = x.iter().map(|x| 0.5 + (x - 0.5) * 0.9).collect();
    let fig = Figure::new("Legend", "x", "y")
        .with_series(Series::markers("data", x, y, MarkerShape::Circle, 3.0, Color::Blue))
        .with_series(Series::line("corner", vec![0.0, 0.0], vec![0.0, 0.0], Color::Red))
        .with_x_range(0.0, 1.0)
        .with_y_range(0.0, 1.0);
    let svg = fig.to_svg_string().unwrap();
    // The legend text is left-anchored; in the upper-left corner it starts near
    // the plot's left edge, i.e. well inside the left half of the canvas.
    let pos = svg.find(">\ndata\n<").expect("legend entry");
    let tag_start = svg[..pos].rfind("<text").unwrap();
    let tag = &svg[tag_start..pos];
    let x: f64 = tag.split("x=\"").nth(1).unwrap().split('"').next().unwrap().parse().unwrap();
    let canvas_w = 1200.0 * gearvib_output::plot::SVG_OVERSAMPLE as f64;
    assert!(x < 0.5 * canvas_w, "legend at x = {x}");
}
