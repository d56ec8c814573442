//! `gearvib simulate --analysis`: the single-point views (spectrum, phase portrait, Poincaré
//! map) of the Kahraman–Singh example, a single-DOF gear pair forced at its mesh order.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gearvib(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearvib")).args(args).output().expect("run gearvib")
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Columns of a CSV file with a header row, by name.
fn csv(path: &Path) -> Vec<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let mut columns: Vec<(String, Vec<f64>)> =
        lines.next().unwrap().split(',').map(|h| (h.to_string(), Vec::new())).collect();
    for line in lines {
        for (c, v) in columns.iter_mut().zip(line.split(',')) {
            c.1.push(v.parse().unwrap());
        }
    }
    columns
}

fn column<'a>(table: &'a [(String, Vec<f64>)], name: &str) -> &'a [f64] {
    &table.iter().find(|c| c.0 == name).unwrap_or_else(|| panic!("no column {name}")).1
}

/// At 800 rpm the 30-tooth pinion meshes at 30 · 800/60 = 400 Hz, and the example's only
/// forcing is a torque of that order. With ζ = 0.05 at ω_n = 1000π rad/s a linear transient
/// decays as e^{−ζω_n t}, by e^{−23.6} ≈ 6e-11 over the first half (0.15 s); the state it
/// settles to at Ω = 0.8 is the period-1 orbit with single-sided impacts (the example's
/// documented response), so the spectrum's largest peak is the mesh frequency and every
/// Poincaré point t = kT is the same point.
#[test]
fn the_views_of_a_period_one_state_peak_at_the_mesh_frequency_with_one_poincare_point() {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/kahraman-singh.toml");
    let out = scratch("analysis-ks");
    let o =
        gearvib(&["simulate", model.to_str().unwrap(), "--t-end", "0.3", "--analysis", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "spectrum.csv",
        "spectrum.npy",
        "spectrum.png",
        "spectrum.svg",
        "poincare.csv",
        "poincare.npy",
        "phase_portrait_G.png",
        "phase_portrait_G.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let spectrum = csv(&out.join("spectrum.csv"));
    let (f, a) = (column(&spectrum, "frequency_hz"), column(&spectrum, "amplitude_G_m"));
    let df = f[1] - f[0];
    let peak = (1..a.len()).max_by(|&i, &j| a[i].total_cmp(&a[j])).unwrap();
    assert!((f[peak] - 400.0).abs() <= df, "peak at {} Hz (Δf = {df} Hz)", f[peak]);
    // Mean removed: nothing of the static GD (a few µm) is left at DC.
    assert!(a[0] < 1e-6 * a[peak], "DC {} vs peak {}", a[0], a[peak]);

    let courses = csv(&out.join("time_courses.csv"));
    let (t, gd) = (column(&courses, "t_s"), column(&courses, "gd_G_m"));
    let second: Vec<f64> = t.iter().zip(gd).filter(|(t, _)| **t >= 0.15).map(|(_, g)| *g).collect();
    let range =
        second.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v)) - second.iter().fold(f64::INFINITY, |m, v| m.min(*v));
    // The Hann amplitude of the period-1 orbit's fundamental cannot exceed half its range.
    assert!(a[peak] <= 0.5 * range * (1.0 + 1e-9), "{} vs range {range}", a[peak]);

    let poincare = csv(&out.join("poincare.csv"));
    let (pt, pg, pr) = (column(&poincare, "t_s"), column(&poincare, "gd_m"), column(&poincare, "gd_rate_m_per_s"));
    // Every mesh period of the second half, t = 0.15, 0.1525, …, 0.3 s.
    assert_eq!(pt.len(), 61, "{pt:?}");
    assert!(pt.iter().all(|t| *t >= 0.15 - 1e-12));
    let spread =
        |v: &[f64]| v.iter().fold(f64::NEG_INFINITY, |m, x| m.max(*x)) - v.iter().fold(f64::INFINITY, |m, x| m.min(*x));
    let rates = column(&courses, "gd_rate_G_m_per_s");
    let rate_range = spread(rates);
    // Coincide to 1e-6 of the orbit's size (the transient has decayed by far more).
    assert!(spread(pg) < 1e-6 * range, "GD spread {} of range {range}", spread(pg));
    assert!(spread(pr) < 1e-6 * rate_range, "rate spread {} of {rate_range}", spread(pr));
    // And they are the time course at t = kT (40 grid points per period: every 40th sample),
    // from the output grid, an independent path through the dense output.
    for (tk, gk) in pt.iter().zip(pg) {
        let i = t.iter().position(|s| (s - tk).abs() < 1e-9).expect("t = kT on the grid");
        assert!((gd[i] - gk).abs() < 1e-9 * range, "t = {tk}: {} vs {gk}", gd[i]);
    }

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let analysis = &summary["results"]["analysis"];
    assert_eq!(analysis["window"], "hann");
    assert_eq!(analysis["from_s"].as_f64(), Some(0.15));
    assert_eq!(analysis["meshes"][0]["mesh_frequency_hz"].as_f64(), Some(400.0));
    assert_eq!(analysis["meshes"][0]["poincare_points"].as_u64(), Some(61));
    // A whole number of mesh periods: the harmonic sits on a bin.
    let periods = analysis["spectrum_periods"].as_f64().unwrap();
    assert!((400.0 / df - periods).abs() < 1e-9, "{periods} periods, Δf = {df}");
}

#[test]
fn analysis_from_outside_the_run_is_refused_before_any_work() {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/kahraman-singh.toml");
    let out = scratch("analysis-bad");
    let o = gearvib(&[
        "simulate",
        model.to_str().unwrap(),
        "--t-end",
        "0.1",
        "--analysis",
        "--analysis-from",
        "0.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--analysis-from") && err.contains("outside the run"), "{err}");
    assert!(!out.exists());
    // Without --analysis it is a usage error of clap.
    let o = gearvib(&["simulate", model.to_str().unwrap(), "--analysis-from", "0.05"]);
    assert!(!o.status.success());
}
