//! `gearvib sweep … --lyapunov` (issue 14, item 3) on the Kahraman–Singh gear pair (the
//! backlash oscillator of tests/kahraman_singh.rs, ζ = 0.05, F_m = 0.1): a period-1 point
//! whose largest Lyapunov exponent must match its Floquet multiplier found independently by
//! shooting, a chaotic point with λ₁ > 0 and K ≈ 1, and a sweep without the flag that is
//! unchanged by it.
//!
//! The motor and brake springs of the pair are a second, slow mode (ω_t = ω_n/100). Undamped,
//! as in examples/kahraman-singh.toml, its multiplier has modulus 1 − 1e-5: λ₁ ≈ 0 from that
//! neutral mode would hide the sign of the mesh's own exponent on a periodic orbit. Here the
//! springs carry critical damping (ζ_t = 1), so the slow mode decays by e^{−ω_t T} per mesh
//! period and λ₁ of a periodic orbit is clearly negative; on a chaotic orbit the mesh's
//! stretching dominates.

mod common;

use gearvib::analysis::{shoot, ForcedSystem, ShootingOptions};
use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::model::Model;
use gearvib::simulate::GearboxSystem;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::ks_pair::Variant;

/// Damping ratio of the motor and brake springs (see the module docs).
const SUPPORT_ZETA: f64 = 0.7;

/// The pair at mesh frequency Ω̄ ω_n and forcing F_a (TE amplitude F_a b / Ω̄²), as in
/// tests/kahraman_singh.rs (tests/common/ks_pair.rs), with damped motor and brake springs; and
/// its speed in rpm.
fn model_text(omega_bar: f64, fa: f64) -> (String, f64) {
    let variant = Variant {
        damping_mode: Some("always"),
        support_zeta: Some(SUPPORT_ZETA),
        analysis: "rtol = 1e-10\natol = 1e-16\n",
    };
    common::ks_pair::text(omega_bar, fa, variant)
}

fn gearvib(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearvib")).args(args).output().expect("run gearvib")
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// sweep.csv as (header, rows) of cells.
fn csv(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let mut lines = text.lines().map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>());
    (lines.next().unwrap(), lines.collect())
}

fn cell<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    &row[header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"))]
}

/// One point at Ω̄ = `omega_bar` with `extra` options; the folder.
fn point(name: &str, omega_bar: f64, fa: f64, extra: &[&str]) -> PathBuf {
    let dir = scratch(name);
    let (text, rpm) = model_text(omega_bar, fa);
    let model = dir.join("pair.toml");
    std::fs::write(&model, text).unwrap();
    let out = dir.join("out");
    let rpm = format!("{rpm}");
    let mut args = vec![
        "sweep",
        model.to_str().unwrap(),
        "--param",
        "rpm",
        "--from",
        &rpm,
        "--to",
        &rpm,
        "--steps",
        "1",
        "--threads",
        "1",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = gearvib(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// The point's stored record.
fn stored(out: &Path) -> gearvib::sweep::store::StoredPoint {
    serde_json::from_str(&std::fs::read_to_string(out.join("points/row-000000.json")).unwrap()).unwrap()
}

/// The gearbox of `model_text` and its mesh period.
fn gearbox(omega_bar: f64, fa: f64) -> Gearbox {
    let (text, _) = model_text(omega_bar, fa);
    let model = Model::from_toml_str(&text, "pair.toml").unwrap_or_else(|e| panic!("{e}"));
    let opts = GearboxOptions { shaft_modes: None, housing_modes: None, cache: None };
    Gearbox::from_model(&model, &opts).unwrap().0
}

const FA: f64 = 0.15;
/// Lyapunov periods of the tests (the default).
const N: f64 = 200.0;

/// Ω̄ = 0.5, F_a = 0.15: the large period-1 orbit with double-sided impacts (inverse mesh,
/// tests/kahraman_singh.rs), so the variational run crosses four contact switches per period.
/// Its λ₁ must be ln|μ₁|/T of the largest Floquet multiplier of the orbit, found
/// independently by shooting (Newton on the period map from the sweep's end state). The sweep
/// averages the tangent vector's growth over N = 200 periods after aligning it for 50, so
/// λ₁T = ln|μ₁| + ln(c)/N with c the ratio of the final to the initial projection on the
/// leading direction (bounded, for the complex pair of the damped support mode, by its
/// eigenvectors' condition, a few): |λ₁T − ln|μ₁|| below 2/N = 0.01 (0.0067 measured, with
/// ln|μ₁| = −0.059) — and over 4N periods below 2/(4N), the 1/N convergence of the estimate.
#[test]
fn a_period_one_point_has_the_exponent_of_its_floquet_multiplier_and_k_zero() {
    let long = point(
        "period-one-long",
        0.5,
        FA,
        &["--lyapunov", "--lyapunov-periods", "800", "--record", "200", "--transient", "300"],
    );
    let (h, rows) = csv(&long);
    let l1_long: f64 = cell(&h, &rows[0], "lyapunov_1").parse().unwrap();
    let out = point("period-one", 0.5, FA, &["--lyapunov", "--record", "200", "--transient", "300"]);
    let (h, rows) = csv(&out);
    let row = &rows[0];
    assert_eq!(cell(&h, row, "period_G"), "1");
    assert_eq!(cell(&h, row, "regime_G"), "inverse");
    assert_eq!(cell(&h, row, "motion"), "periodic-1");
    let l1: f64 = cell(&h, row, "lyapunov_1").parse().unwrap();
    let k: f64 = cell(&h, row, "chaos_01").parse().unwrap();
    let p = stored(&out);
    let g = gearbox(0.5, FA);
    let t = g.meshes[0].mesh.period();
    let t0 = p.end_periods.unwrap() as f64 * t;
    let y0 = p.end_state.unwrap();
    let mut sys = GearboxSystem::new(&g, t0, &y0);
    assert!((sys.period().unwrap() - t).abs() < 1e-15);
    let o = gearvib_ode::Options::default().with_tol(1e-11, 1e-17);
    let orbit = shoot(&mut sys, t0, &y0, 1, &ShootingOptions::new(o)).unwrap();
    let (re, im) = orbit.multipliers[0];
    let floquet = (re * re + im * im).sqrt().ln();
    eprintln!("λ₁T = {} (sweep), ln|μ₁| = {floquet} (shooting), multipliers {:?}, K = {k}", l1 * t, orbit.multipliers);
    assert!(floquet < -0.05, "the orbit is stable: ln|μ₁| = {floquet}");
    eprintln!("over 4N periods λ₁T = {}", l1_long * t);
    assert!((l1 * t - floquet).abs() < 2.0 / N, "λ₁T = {} vs ln|μ₁| = {floquet}", l1 * t);
    assert!((l1_long * t - floquet).abs() < 2.0 / (4.0 * N), "λ₁T = {} vs ln|μ₁| = {floquet}", l1_long * t);
    // A period-1 orbit's samples repeat (at the period test's resolution): K = 0 exactly.
    assert_eq!(k, 0.0);
}

/// Ω̄ = 0.57, F_a = 0.15: inside the irregular window of the down sweep in
/// tests/kahraman_singh.rs (Ω̄ ≈ 0.56–0.58 here, where the period test finds no period up to
/// 32 in 200 samples). λ₁ > 0 by far more than the estimate's error (λ₁T ≈ 0.4 measured
/// against 1/N = 0.005) and K near 1 (0.98 measured; > 0.8 asserted: Gottwald & Melbourne's
/// K for 200 samples scatters by ~0.1 below 1: 0.86 measured here, 0.98 with 400). The variational estimate
/// must agree with two-trajectory divergence on the same reference trajectory (no Jacobian,
/// no saltation), to their method errors through the ~1000 contact switches (1.5e-4 relative
/// measured; 0.5 % asserted, as for the switching pendulum in tests/analysis.rs).
#[test]
fn a_chaotic_point_has_a_positive_exponent_and_k_near_one() {
    let out = point("chaotic", 0.57, FA, &["--lyapunov", "--record", "200", "--transient", "300"]);
    let (h, rows) = csv(&out);
    let row = &rows[0];
    assert_eq!(cell(&h, row, "period_G"), "0");
    assert_eq!(cell(&h, row, "motion"), "chaotic");
    let l1: f64 = cell(&h, row, "lyapunov_1").parse().unwrap();
    let k: f64 = cell(&h, row, "chaos_01").parse().unwrap();
    let g = gearbox(0.57, FA);
    let t = g.meshes[0].mesh.period();
    eprintln!("λ₁ = {l1} 1/s, λ₁T = {}, K = {k}", l1 * t);
    assert!(l1 * t > 0.1, "λ₁T = {}", l1 * t);
    assert!(k > 0.8, "K = {k}");
    let p = stored(&out);
    let t0 = p.end_periods.unwrap() as f64 * t;
    let y0 = p.end_state.unwrap();
    let sys = GearboxSystem::new(&g, t0, &y0);
    // The sweep's integration options: per-component tolerances (rtol for the unit tangent).
    let o = gearvib_ode::Options {
        rtol: gearvib_ode::Tolerance::Vector(vec![1e-10; y0.len()]),
        atol: gearvib_ode::Tolerance::Vector(vec![1e-16; y0.len()]),
        ..gearvib_ode::Options::default()
    };
    let lo = gearvib::analysis::LyapunovOptions::new(o, 50.0 * t, N * t);
    let d = gearvib::analysis::lyapunov_two_trajectory(&sys, t0, &y0, 1e-7, &lo).unwrap();
    eprintln!("{d:?}");
    // The same options as the sweep's run: the same number to round-off.
    assert!((d.variational / l1 - 1.0).abs() < 1e-9, "{d:?} vs {l1}");
    assert!((d.two_trajectory / d.variational - 1.0).abs() < 5e-3, "{d:?}");
}

/// Without --lyapunov the table has no chaos columns and the point files no `lyapunov` key;
/// with it, every other column is the same (the chain continues from the record window's
/// end either way), and an interrupted sweep resumed keeps the columns byte for byte.
#[test]
fn the_flag_adds_columns_changes_nothing_else_and_resumes() {
    let dir = scratch("flag");
    let (text, r0) = model_text(0.5, FA);
    let model = dir.join("pair.toml");
    std::fs::write(&model, text).unwrap();
    let (_, r1) = model_text(0.6, FA);
    let (r0, r1) = (format!("{r0}"), format!("{r1}"));
    let sweep = |name: &str, extra: &[&str]| -> (PathBuf, Output) {
        let out = dir.join(name);
        let mut args = vec![
            "sweep",
            model.to_str().unwrap(),
            "--param",
            "rpm",
            "--from",
            &r0,
            "--to",
            &r1,
            "--steps",
            "3",
            "--threads",
            "1",
            "--transient",
            "100",
            "--record",
            "100",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = gearvib(&args);
        (out, o)
    };
    let run = |name: &str, extra: &[&str]| -> PathBuf {
        let (out, o) = sweep(name, extra);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let plain = run("plain", &[]);
    let with = run("with", &["--lyapunov", "--lyapunov-periods", "50"]);
    let (hp, rp) = csv(&plain);
    let (hw, rw) = csv(&with);
    assert!(!hp.iter().any(|h| h == "lyapunov_1" || h == "chaos_01" || h == "motion"), "{hp:?}");
    let extra: Vec<&String> = hw.iter().filter(|h| !hp.contains(h)).collect();
    assert_eq!(extra, ["lyapunov_1", "lyapunov_1_stderr", "lyapunov_1_drift", "chaos_01", "motion"]);
    for (a, b) in rp.iter().zip(&rw) {
        for (name, value) in hp.iter().zip(a) {
            assert_eq!(cell(&hw, b, name), value, "column {name}");
        }
        // 100 samples: enough for the 0–1 test; every point gets an exponent.
        assert!(cell(&hw, b, "lyapunov_1").parse::<f64>().unwrap().is_finite());
        assert!(cell(&hw, b, "lyapunov_1_stderr").parse::<f64>().unwrap() >= 0.0);
        assert!(cell(&hw, b, "lyapunov_1_drift").parse::<f64>().unwrap().is_finite());
        assert!(cell(&hw, b, "chaos_01").parse::<f64>().unwrap().is_finite());
    }
    let point_file = std::fs::read_to_string(plain.join("points/row-000000.json")).unwrap();
    assert!(!point_file.contains("lyapunov"), "{point_file}");
    // Interrupted after two points (the last point's file gone), then resumed.
    let full = std::fs::read(with.join("sweep.csv")).unwrap();
    std::fs::remove_file(with.join("points/row-000002.json")).unwrap();
    std::fs::remove_file(with.join("sweep.csv")).unwrap();
    run("with", &["--lyapunov", "--lyapunov-periods", "50", "--resume"]);
    assert_eq!(std::fs::read(with.join("sweep.csv")).unwrap(), full);
    // Resuming without the flag is another request.
    let (_, o) = sweep("with", &["--resume"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("another model or other settings"));
}

/// `simulate --analysis --lyapunov` (issue 14, item 5: the single-point views): the same
/// estimate for one run, from its end state. At the period-1 point (Ω̄ = 0.5) after 500
/// mesh periods, λ₁T must match ln|μ₁| of the Floquet multiplier found by shooting from the
/// run's final state, to the estimate's 2/N, with K = 0 on the window's 250 Poincaré
/// samples and the motion periodic-1; at the chaotic point (Ω̄ = 0.57) λ₁T > 0.1 and K > 0.8
/// as for the sweep's point above.
#[test]
fn simulate_reports_the_exponent_of_one_operating_point() {
    let run = |name: &str, omega_bar: f64| {
        let dir = scratch(name);
        let (text, _) = model_text(omega_bar, FA);
        let model = dir.join("pair.toml");
        std::fs::write(&model, text).unwrap();
        let t = gearbox(omega_bar, FA).meshes[0].mesh.period();
        let out = dir.join("out");
        let t_end = format!("{}", 500.0 * t);
        let o = gearvib(&[
            "simulate",
            model.to_str().unwrap(),
            "--t-end",
            &t_end,
            "--points-per-period",
            "20",
            "--analysis",
            "--lyapunov",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stdout = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(stdout.contains("Lyapunov exponent over 200 mesh periods"), "{stdout}");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        (out, summary["results"]["analysis"]["lyapunov"].clone(), t)
    };

    let (out, l, t) = run("simulate-period-one", 0.5);
    assert_eq!(l["periods"], 200);
    assert_eq!(l["motion"], "periodic-1", "{l}");
    assert_eq!(l["chaos_01"].as_f64(), Some(0.0), "{l}");
    let l1 = l["lyapunov_1"].as_f64().unwrap();
    assert!((l["lyapunov_1_per_mesh_period"].as_f64().unwrap() - l1 * t).abs() < 1e-12 * l1.abs());
    let g = gearbox(0.5, FA);
    let y0 = gearvib_output::read_npy_vector(out.join("final_state.npy")).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let t0 = summary["results"]["t_reached"].as_f64().unwrap();
    let mut sys = GearboxSystem::new(&g, t0, &y0);
    let o = gearvib_ode::Options::default().with_tol(1e-11, 1e-17);
    let orbit = shoot(&mut sys, t0, &y0, 1, &ShootingOptions::new(o)).unwrap();
    let (re, im) = orbit.multipliers[0];
    let floquet = (re * re + im * im).sqrt().ln();
    let se = l["lyapunov_1_stderr"].as_f64().unwrap();
    eprintln!("simulate: λ₁T = {} ± {} (2σ), ln|μ₁| = {floquet}", l1 * t, 2.0 * se * t);
    assert!(floquet < -0.05, "ln|μ₁| = {floquet}");
    assert!((l1 * t - floquet).abs() < 2.0 / N, "λ₁T = {} vs ln|μ₁| = {floquet}", l1 * t);

    let (_, l, t) = run("simulate-chaotic", 0.57);
    let l1 = l["lyapunov_1"].as_f64().unwrap();
    let k = l["chaos_01"].as_f64().unwrap();
    let se = l["lyapunov_1_stderr"].as_f64().unwrap();
    eprintln!("simulate, chaotic: λ₁T = {} ± {} (2σ), K = {k}, {}", l1 * t, 2.0 * se * t, l["motion"]);
    assert!(l1 * t > 0.1, "λ₁T = {}", l1 * t);
    assert!(k > 0.8, "K = {k}");
    assert_eq!(l["motion"], "chaotic", "{l}");
}
