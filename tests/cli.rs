//! The command-line contract: exit codes, files written, and the content of `summary.json`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gearvib(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearvib")).args(args).output().expect("run gearvib")
}

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name).display().to_string()
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("summary.json exists")).expect("valid JSON")
}

#[test]
fn check_accepts_the_shipped_example_and_prints_a_summary() {
    let out = gearvib(&["check", &example("friswell-5.9.1.toml")]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("is valid"));
    assert!(stdout.contains("rotor"));
    assert!(stdout.contains("42 DOF"), "7 nodes x 6 DOF: {stdout}");
    assert!(stdout.contains("4000.00 rpm"), "{stdout}");
}

/// The value printed after `key = ` on the line of `name` in `check`'s output.
fn printed(stdout: &str, name: &str, key: &str) -> f64 {
    let line = stdout
        .lines()
        .find(|l| l.trim_start().starts_with(&format!("{name} ")))
        .unwrap_or_else(|| panic!("no line for `{name}` in:\n{stdout}"));
    let rest = line.split_once(&format!("{key} = ")).unwrap_or_else(|| panic!("no `{key} =` in `{line}`")).1;
    let value = rest.split([' ', ',']).next().unwrap();
    value.parse().unwrap_or_else(|_| panic!("`{value}` in `{line}` is not a number"))
}

/// `check` lists every disc with its mass and inertias, every bearing (linear and rolling) and
/// every torsional coupling. The discs' values are recomputed here from their geometry in the
/// model files (hollow cylinders: m = ρπ(r_o² − r_i²)w, I_p = m(r_o² + r_i²)/2,
/// I_d = m(3(r_o² + r_i²) + w²)/12); `check` prints four significant digits, so they agree
/// to half a unit in the fourth digit, ≤ 5e-4 relative.
#[test]
fn check_lists_every_coupling_and_every_disc_with_its_inertia() {
    let close = |printed: f64, exact: f64, what: &str| {
        assert!((printed - exact).abs() <= 5e-4 * exact.abs(), "{what}: printed {printed}, exact {exact}");
    };
    let hollow = |rho: f64, outer: f64, inner: f64, width: f64| {
        let (r2, ri2) = (outer * outer / 4.0, inner * inner / 4.0);
        let m = rho * std::f64::consts::PI * (r2 - ri2) * width;
        (m, 0.5 * m * (r2 + ri2), m * (3.0 * (r2 + ri2) + width * width) / 12.0)
    };
    let out = gearvib(&["check", &example("friswell-5.9.1.toml")]);
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    for (disc, outer) in [("disc-1", 0.28), ("disc-2", 0.35)] {
        let (m, ip, id) = hollow(7810.0, outer, 0.05, 0.07);
        close(printed(&stdout, disc, "m"), m, disc);
        close(printed(&stdout, disc, "I_p"), ip, disc);
        close(printed(&stdout, disc, "I_d"), id, disc);
    }
    for bearing in ["bearing-left", "bearing-right"] {
        assert!(stdout.contains(&format!("{bearing} ")), "{stdout}");
        assert_eq!(printed(&stdout, bearing, "kxx"), 1e6);
        assert_eq!(printed(&stdout, bearing, "kyy"), 1e6);
    }
    assert!(stdout.contains("rotor:0 -> ground: linear"), "{stdout}");
    assert!(stdout.contains("torsional couplings: none"), "{stdout}");

    let out = gearvib(&["check", &example("reference-gearbox.toml")]);
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    for (disc, outer, inner, width) in [("coupling-hub", 0.09, 0.03, 0.05), ("brake-hub", 0.12, 0.04, 0.06)] {
        let (m, ip, id) = hollow(7850.0, outer, inner, width);
        close(printed(&stdout, disc, "m"), m, disc);
        close(printed(&stdout, disc, "I_p"), ip, disc);
        close(printed(&stdout, disc, "I_d"), id, disc);
    }
    for gear in ["G1-pinion", "G2-pinion", "G1-wheel", "G2-idler"] {
        for key in ["m", "I_p", "I_d"] {
            assert!(printed(&stdout, gear, key) > 0.0, "{gear} {key}");
        }
    }
    for (bearing, seat) in [("B1", "driving:4 -> housing:B1"), ("B4", "driven:10 -> housing:B4")] {
        assert!(stdout.contains(&format!("{seat}: rolling, 20 rollers")), "{bearing}: {stdout}");
    }
    for bearing in ["B1", "B2", "B3", "B4"] {
        assert_eq!(printed(&stdout, bearing, "clearance"), 5e-6, "{bearing}");
    }
    close(printed(&stdout, "motor", "k_t"), 2000.0, "motor");
    close(printed(&stdout, "brake", "k_t"), 4521.7391, "brake");
    assert!(stdout.contains("G1               G1-pinion -> G1-wheel"), "{stdout}");
}

#[test]
fn check_lists_the_excitations_with_their_frequency_at_the_operating_speed() {
    let out = gearvib(&["check", &example("kahraman-singh.toml")]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    // Order 30 (the pinion's teeth) at 800 rpm: 30 · 800/60 = 400 Hz.
    assert!(stdout.contains("excitations:"), "{stdout}");
    assert!(stdout.contains("mesh-order-torque pinion-shaft:1 rz amplitude 17.505022711282887 N m"), "{stdout}");
    assert!(stdout.contains("order 30 (400.00 Hz at 800 rpm)"), "{stdout}");
}

#[test]
fn modes_writes_frequencies_per_subsystem_to_summary_json() {
    let dir = scratch("modes");
    let out = gearvib(&[
        "modes",
        &example("friswell-5.9.1.toml"),
        "--subsystem",
        "rotor",
        "--count",
        "10",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["command"], "modes");
    assert_eq!(s["model_name"], "friswell-5.9.1");
    assert_eq!(s["gearvib_version"], env!("CARGO_PKG_VERSION"));
    let rotor = &s["results"]["subsystems"][0];
    assert_eq!(rotor["subsystem"], "rotor");
    let f = rotor["frequencies_hz"].as_array().unwrap();
    assert_eq!(f.len(), 10);
    // Two rigid-body modes (axial translation and torsion: the bearings are radial only).
    assert_eq!(rotor["rigid_body_modes"], 2);
    let first_lateral = f[2].as_f64().unwrap();
    assert!((first_lateral - 86.66 / (2.0 * std::f64::consts::PI)).abs() < 0.02, "{first_lateral}");
    assert!(dir.join("modes.csv").exists());
}

/// A model with a housing: `modes` reduces it too and reports its frequencies, highest retained
/// frequency and residuals (the paper's m₃ = 100 housing modes reach about 5 kHz).
#[test]
fn modes_covers_the_housing() {
    let dir = scratch("modes-housing");
    let cache = dir.join("cache");
    let out = gearvib(&[
        "modes",
        &example("shafts-in-housing.toml"),
        "--uncoupled",
        "--count",
        "6",
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = json(&dir.join("summary.json"));
    let h = &s["results"]["housing"];
    assert_eq!(h["frequencies_hz"].as_array().unwrap().len(), 100);
    assert!(h["max_residual"].as_f64().unwrap() < 1e-8);
    assert_eq!(h["sturm_count"], 100);
    let top = h["highest_frequency_hz"].as_f64().unwrap();
    assert!((3000.0..8000.0).contains(&top), "{top}");
    assert!(dir.join("housing/modes.csv").exists());
    assert_eq!(s["results"]["subsystems"].as_array().unwrap().len(), 2);
}

#[test]
fn campbell_writes_table_plots_and_summary() {
    let dir = scratch("campbell");
    let out = gearvib(&[
        "campbell",
        &example("friswell-5.9.1.toml"),
        "--subsystem",
        "rotor",
        "--rpm",
        "0:8000:9",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["campbell.csv", "campbell.npy", "campbell.png", "campbell.svg", "summary.json"] {
        assert!(dir.join(f).metadata().map(|m| m.len() > 0).unwrap_or(false), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("campbell.csv")).unwrap();
    assert!(csv.starts_with("speed_rpm,mode,frequency_hz,log_decrement,whirl_code,whirl"));
    assert_eq!(csv.lines().count(), 1 + 9 * 8);
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["settings"]["rpm"]["count"], 9);
    let modes = s["results"]["diagram"]["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 9);
    // At 4000 rpm (index 4) the first pair is split into backward 85.39 and forward 87.80 rad/s.
    let at4000 = modes[4].as_array().unwrap();
    assert_eq!(at4000[0]["whirl"], "backward");
    assert_eq!(at4000[1]["whirl"], "forward");
}

#[test]
fn bad_speed_sweep_is_a_usage_error() {
    let out = gearvib(&["campbell", &example("friswell-5.9.1.toml"), "--rpm", "0:100"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("START:STOP:COUNT"));
}

#[test]
fn unknown_shaft_is_reported_with_the_available_names() {
    let dir = scratch("campbell-bad-shaft");
    let out =
        gearvib(&["campbell", &example("friswell-5.9.1.toml"), "--shaft", "nope", "--out", dir.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no shaft named `nope`") && err.contains("rotor"), "{err}");
}

#[test]
fn missing_model_file_is_reported_without_panic() {
    let out = gearvib(&["check", "/nonexistent/model.toml"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent/model.toml") && !err.contains("panicked"), "{err}");
}

#[test]
fn demo_runs_without_files() {
    let dir = scratch("demo");
    let cache = dir.join("cache");
    let out = gearvib(&[
        "demo",
        "--quick",
        "--t-end",
        "0.01",
        "--damping-t-end",
        "0.005",
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains(dir.to_str().unwrap()));
    assert!(dir.join("summary.json").exists() && dir.join("gearing_deformation.png").exists());
    assert!(dir.join("rotor/campbell.png").exists() && dir.join("rotor/modes/summary.json").exists());
    for f in ["fig9-gd-g1.png", "fig10-gd-g2.svg", "damping_time_courses.csv"] {
        assert!(dir.join("damping").join(f).exists(), "{f}");
    }
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["command"], "simulate");
    assert_eq!(s["results"]["completed"], true);
    // The regimes of G1 at the demo's four operating points (over the second half of the
    // run, after the start from the static state), one per regime of the paper's Fig. 6 on the
    // calibrated reference gearbox (docs/reference-gearbox.md): the paper's load (2300 rpm,
    // 0.03 rad) interrupts the mesh as in the paper's Fig. 4, 0.05 rad still interrupts it,
    // 0.1 rad keeps it in constant mesh, and a very light load at 3500 rpm strikes the back
    // flanks.
    for (sub, regime) in [
        ("", "mesh interruption (single-sided impacts)"),
        ("interruption", "mesh interruption (single-sided impacts)"),
        ("constant-mesh", "constant mesh"),
        ("inverse-mesh", "inverse mesh (double-sided impacts)"),
    ] {
        let s = json(&dir.join(sub).join("summary.json"));
        assert_eq!(s["results"]["meshes"][0]["mesh"], "G1");
        assert_eq!(s["results"]["meshes"][0]["regime"], regime, "{sub}");
        assert!(dir.join(sub).join("bearing_forces.png").exists());
        // The single-point views of each operating point.
        assert!(dir.join(sub).join("spectrum.png").exists() && dir.join(sub).join("phase_portrait_G1.png").exists());
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("QUICK"), "the console says it is the quick run: {stdout}");
    // The bifurcation diagrams of the paper's Figs. 4–8, each a sweep folder.
    assert!(dir.join("map/map.csv").exists() && dir.join("map/regime_G1.png").exists());
    assert!(dir.join("cascade/cascade.csv").exists() && dir.join("cascade/summary.json").exists());
    for sub in ["speed", "speed-zoom", "load", "damping-constant", "damping-cai"] {
        for f in ["sweep.csv", "bifurcation.png", "poincare.png", "summary.json"] {
            assert!(dir.join(sub).join(f).exists(), "{sub}/{f}");
        }
    }
    // The report: every figure of report.md embedded in report.html, nothing fetched from
    // outside, and it says that it is a quick run.
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    // Every number of the report is read from a table or summary of the folder.
    assert!(!md.contains("NaN"), "a finding read a missing value: {md}");
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(md.contains("**Quick run**") && html.contains("<b>Quick run</b>"));
    let figures = md.matches("![").count();
    assert!(figures >= 20, "{figures} figures");
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), figures);
    for bad in ["<script", "<link", "src=\"http", "url(", "could not be read"] {
        assert!(!html.contains(bad), "{bad}");
    }
    // The load section's finding for G1 is read from load/sweep.csv: at Δφ = 0.005 rad (the
    // first point) the static mesh deformation, about 0.4 µm (2.2 µm at 0.03 rad,
    // docs/reference-gearbox.md), is far below the 5 µm transmission error, so G1 must lose
    // contact there, and the table and the report must both say so.
    let csv = std::fs::read_to_string(dir.join("load/sweep.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let first_up = csv.lines().skip(1).map(|l| l.split(',').collect::<Vec<_>>()).find(|r| r[col("direction")] == "up");
    let first_up = first_up.unwrap();
    assert_eq!(first_up[col("param")], "0.005");
    assert_ne!(first_up[col("regime_G1")], "constant");
    let load = md.split("\n## ").find(|s| s.starts_with(|c: char| c.is_ascii_digit()) && s.contains("GD versus load"));
    let load = load.unwrap();
    assert!(
        load.contains("G1 loses contact (up sweep) at 0.005 rad")
            || load.contains("G1 loses contact (up sweep) 0.005–"),
        "{load}"
    );
}

/// `gearvib simulate` writes time courses, plots and a summary with regimes and counters.
#[test]
fn simulate_writes_time_courses_and_summary() {
    let dir = scratch("simulate");
    let cache = dir.join("cache");
    let out = gearvib(&[
        "simulate",
        &example("reference-gearbox.toml"),
        "--rpm",
        "2200",
        "--t-end",
        "0.005",
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in
        ["time_courses.csv", "time_courses.npy", "gearing_deformation.png", "gearing_deformation.svg", "summary.json"]
    {
        assert!(dir.join(f).exists(), "{f}");
    }
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["settings"]["speed_rpm"], 2200.0);
    let r = &s["results"];
    assert!(r["steps"].as_u64().unwrap() > 100);
    assert!(r["static_residual"].as_f64().unwrap() < 1e-2);
    assert_eq!(r["meshes"].as_array().unwrap().len(), 2);
    let csv = std::fs::read_to_string(dir.join("time_courses.csv")).unwrap();
    assert!(csv.starts_with(
        "t_s,gd_G1_m,gd_rate_G1_m_per_s,force_G1_n,gd_G2_m,gd_rate_G2_m_per_s,force_G2_n,bearing_B1_fx_n"
    ));
    // Bearing forces of all four bearings follow, then nothing (no --dof).
    let header = csv.lines().next().unwrap();
    assert!(header.ends_with("bearing_B4_fx_n,bearing_B4_fy_n,bearing_B4_fz_n"), "{header}");
    assert!(dir.join("bearing_forces.png").exists());
}

/// `--dof` records a node DOF in physical units; bad specifications are refused by name.
#[test]
fn simulate_records_requested_dofs() {
    let dir = scratch("simulate-dof");
    let cache = dir.join("cache");
    let run = |dofs: &[&str]| {
        let model = example("reference-gearbox.toml");
        let mut args = vec!["simulate", model.as_str(), "--t-end", "0.002"];
        for d in dofs {
            args.extend(["--dof", d]);
        }
        args.extend(["--cache", cache.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
        let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        let refs: Vec<&str> = args.iter().map(|a| a.as_str()).collect();
        gearvib(&refs)
    };
    let out = run(&["driving:7:uy", "driven:14:rz", "housing:B1:uy", "housing:1200:uz"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(dir.join("time_courses.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(
        header[header.len() - 4..],
        ["dof_driving_7_uy_m", "dof_driven_14_rz_rad", "dof_housing_B1_uy_m", "dof_housing_1200_uz_m"]
    );
    assert!(dir.join("dofs.png").exists());
    // A static twist of a few mrad at the brake end, a lateral deflection of microns.
    let last: Vec<f64> = csv.lines().nth(1).unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    let (uy, rz, seat) = (last[last.len() - 4], last[last.len() - 3], last[last.len() - 2]);
    assert!(uy.abs() < 1e-4 && rz.abs() > 1e-5 && rz.abs() < 0.05, "uy {uy}, rz {rz}");
    // The seat of B1 moves under the bearing load: elastic, sub-micron to microns.
    assert!(seat != 0.0 && seat.abs() < 1e-4, "seat {seat}");
    for (bad, says) in [
        ("driving:7", "is not one of"),
        ("nowhere:1:ux", "no subsystem `nowhere`"),
        ("driving:99:ux", "has no DOF ux at node 99"),
        ("driving:x:ux", "is not a node index"),
        ("housing:B9:ux", "has no seat `B9` (its seats: B1, B2, B3, B4; or give a node id)"),
        ("housing:99999:ux", "has no node 99999"),
        ("housing:1200:rx", "housing node 1200 has no rx"),
    ] {
        let out = run(&[bad]);
        assert_eq!(out.status.code(), Some(1), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says) && !err.contains("panicked"), "{bad}: {err}");
    }
}

#[test]
fn simulate_rejects_non_physical_settings() {
    let out = gearvib(&["simulate", &example("reference-gearbox.toml"), "--rpm=-5", "--no-cache"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--rpm must be positive"));
    for (bad, says) in [
        (["--rtol", "0"], "--rtol (or analysis.rtol) must lie in (0, 1), got 0"),
        (["--atol=-1", "--rtol=1e-6"], "--atol (or analysis.atol) must be positive, got -1"),
        (["--t-end", "inf"], "--t-end (or analysis.t_end) must be a positive time in s, got inf"),
        (["--points-per-period", "0"], "--points-per-period must be at least 1"),
        (["--dof", "driving:0:ux"], "--dof driving:0:ux is given twice"),
    ] {
        let model = example("reference-gearbox.toml");
        let mut args = vec!["simulate", model.as_str()];
        args.extend(bad);
        if bad[0] == "--dof" {
            args.extend(bad);
        }
        args.push("--no-cache");
        let out = gearvib(&args);
        assert_eq!(out.status.code(), Some(1), "{bad:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says) && !err.contains("panicked"), "{bad:?}: {err}");
    }
}

#[test]
fn every_command_has_complete_help() {
    for cmd in ["check", "modes", "campbell", "demo", "simulate", "condense", "stiffness", "housing"] {
        let out = gearvib(&[cmd, "--help"]);
        assert!(out.status.success());
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(help.contains("Usage:") && help.len() > 200, "{cmd}: {help}");
    }
}

/// `gearvib stiffness` draws Cai's law per mesh (Fig. 2) and reports the mesh data.
#[test]
fn stiffness_draws_each_mesh_and_reports_its_data() {
    let dir = scratch("stiffness");
    let out = gearvib(&["stiffness", &example("reference-gearbox.toml"), "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["stiffness.png", "stiffness.svg", "stiffness.csv", "summary.json"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let s = json(&dir.join("summary.json"));
    let g1 = &s["results"]["meshes"][0];
    assert_eq!(g1["mesh"], "G1");
    // Mean of Cai's law = 0.85 ε_γ k_m; mesh frequency = 23 teeth × 2300 rpm / 60.
    let (eps, km, mean) = (
        g1["contact_ratio"].as_f64().unwrap(),
        g1["single_pair_stiffness"].as_f64().unwrap(),
        g1["mean_stiffness"].as_f64().unwrap(),
    );
    assert!((mean - 0.85 * eps * km).abs() < 1e-9 * mean);
    assert!((g1["mesh_frequency_hz"].as_f64().unwrap() - 23.0 * 2300.0 / 60.0).abs() < 1e-9);
    assert!((1.4..2.0).contains(&eps), "{eps}");
}

/// `gearvib condense` exports the condensed model with an index that rebuilds it.
#[test]
fn condense_exports_matrices_rows_and_index() {
    let dir = scratch("condense");
    let cache = dir.join("cache");
    let out = gearvib(&[
        "condense",
        &example("reference-gearbox.toml"),
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let index = json(&dir.join("index.json"));
    assert_eq!(index["size"], 160);
    assert_eq!(index["meshes"].as_array().unwrap().len(), 2);
    assert_eq!(index["bearings"].as_array().unwrap().len(), 4);
    assert!(index["static_residual"].as_f64().unwrap() < 1e-2);
    for f in [
        "stiffness.npy",
        "stiffness.mtx",
        "damping.npy",
        "gyroscopic.npy",
        "static_load.npy",
        "static_state.npy",
        "mesh_G1_row.npy",
        "bearing_B1_inner.npy",
        "bearing_B1_outer.npy",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    // The NPY header states the shape (160, 160).
    let npy = std::fs::read(dir.join("stiffness.npy")).unwrap();
    assert!(String::from_utf8_lossy(&npy[..128]).contains("(160, 160,"));
}

/// `--continue DIR` starts where an earlier run ended (time, state, excitation phase): two runs
/// of 4 ms end where one run of 8 ms ends, to the integrators' tolerance; a state of another
/// size is refused by name.
#[test]
fn simulate_continues_from_an_earlier_run() {
    let dir = scratch("simulate-continue");
    let cache = dir.join("cache");
    let run = |t_end: &str, out: &str, from: Option<&str>| {
        let model = example("reference-gearbox.toml");
        let (out, cache) = (dir.join(out), cache.to_str().unwrap().to_string());
        let mut args = vec!["simulate", model.as_str(), "--t-end", t_end, "--rtol", "1e-10", "--atol", "1e-15"];
        let from = from.map(|f| dir.join(f).to_str().unwrap().to_string());
        if let Some(f) = &from {
            args.extend(["--continue", f.as_str()]);
        }
        let out_s = out.to_str().unwrap().to_string();
        args.extend(["--cache", cache.as_str(), "--out", out_s.as_str()]);
        let o = gearvib(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let whole = run("0.008", "whole", None);
    run("0.004", "first", None);
    let second = run("0.004", "second", Some("first"));
    let s = json(&second.join("summary.json"));
    assert_eq!(s["settings"]["t_start"], 0.004);
    assert!((s["results"]["t_reached"].as_f64().unwrap() - 0.008).abs() < 1e-15);
    let last = |d: &Path| -> Vec<f64> {
        let csv = std::fs::read_to_string(d.join("time_courses.csv")).unwrap();
        csv.lines().last().unwrap().split(',').map(|v| v.parse().unwrap()).collect()
    };
    let header = std::fs::read_to_string(whole.join("time_courses.csv")).unwrap();
    let column = |name: &str| header.lines().next().unwrap().split(',').position(|c| c == name).unwrap();
    let (a, b) = (last(&whole), last(&second));
    assert!((a[0] - b[0]).abs() < 1e-12, "same final time {} {}", a[0], b[0]);
    // GD of G1 and G2, µm-sized: agreement to 1e-12 m is ~1e-6 relative, far above rtol 1e-10
    // but below anything a wrong phase or state would give (µm).
    for col in [column("gd_G1_m"), column("gd_G2_m")] {
        assert!((a[col] - b[col]).abs() < 1e-12, "column {col}: {} vs {}", a[col], b[col]);
    }
    // A state of the wrong size.
    let bad = dir.join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::copy(dir.join("first/summary.json"), bad.join("summary.json")).unwrap();
    gearvib_output::write_npy_vector(bad.join("final_state.npy"), &[1.0, 2.0, 3.0]).unwrap();
    let model = example("reference-gearbox.toml");
    let o = gearvib(&["simulate", &model, "--continue", bad.to_str().unwrap(), "--cache", cache.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("holds 3 values") && !err.contains("panicked"), "{err}");
    let o = gearvib(&["simulate", &model, "--continue", "/nonexistent/run", "--no-cache"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/run/summary.json"));
}

/// A run that fails (here: a step limit) names the time, the couplings' state and the last
/// switches, exits 1 and keeps what it computed.
#[test]
fn failed_simulation_reports_the_couplings_and_keeps_its_results() {
    let dir = scratch("simulate-fail");
    let cache = dir.join("cache");
    let model = example("reference-gearbox.toml");
    let o = gearvib(&[
        "simulate",
        &model,
        "--max-steps",
        "300",
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    for says in ["too many steps", "state at t =", "mesh G1 GD =", "bearing B4 |F| =", "last located switches"] {
        assert!(err.contains(says), "{says}: {err}");
    }
    assert!(!err.contains("panicked"));
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["results"]["completed"], false);
    let reached = s["results"]["t_reached"].as_f64().unwrap();
    assert!(reached > 0.0 && reached < 0.01);
    let rows = std::fs::read_to_string(dir.join("time_courses.csv")).unwrap().lines().count();
    assert!(rows > 10, "the computed part is kept: {rows} rows");
}

/// A rotor without meshes simulates too (its DOFs on request); there is no gearing
/// deformation to plot, so none is drawn.
#[test]
fn simulate_runs_a_model_without_meshes() {
    let dir = scratch("simulate-rotor");
    let model = example("friswell-5.9.1.toml");
    let out = gearvib(&["simulate", &model, "--t-end", "0.01", "--dof", "rotor:2:uy", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!dir.join("gearing_deformation.png").exists());
    assert!(dir.join("dofs.png").exists() && dir.join("final_state.npy").exists());
    let csv = std::fs::read_to_string(dir.join("time_courses.csv")).unwrap();
    assert!(csv.starts_with("t_s,dof_rotor_2_uy_m"), "{}", csv.lines().next().unwrap());
}

/// `modes` analyses the coupled drive by default: the Kahraman–Singh pair's two torsional
/// modes, the mesh mode with the model's damping ratio ζ = 0.05 (tests/drive_modes.rs has the
/// closed form to 1e-8; the JSON carries every digit, 1e-9 absolute is that bound), files.
#[test]
fn modes_of_the_coupled_drive_report_damping_and_shapes() {
    let dir = scratch("modes-drive");
    let out = gearvib(&["modes", &example("kahraman-singh.toml"), "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = json(&dir.join("summary.json"));
    let modes = s["results"]["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 2);
    let mesh_mode = &modes[1]["damped"];
    let zeta = mesh_mode["damping_ratio"].as_f64().unwrap();
    // ζ = 0.05/√(1 + ε²), ε² = 4.73e-5 of the motor and brake springs.
    assert!((zeta - 0.05 / (1.0f64 + 4.7299026979959285e-5).sqrt()).abs() < 1e-9, "{zeta}");
    assert_eq!(mesh_mode["kind"], "torsional");
    assert_eq!(mesh_mode["dominant"], "wheel-shaft");
    for f in ["modes.csv", "mode_shapes.csv", "modal_coordinates.npy", "mode_shapes.png", "mode_shapes.svg"] {
        assert!(dir.join(f).metadata().map(|m| m.len() > 0).unwrap_or(false), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("modes.csv")).unwrap();
    assert!(csv.starts_with("mode,frequency_hz,damped_frequency_hz,damping_ratio,log_decrement"), "{csv}");
    let bad =
        gearvib(&["modes", &example("kahraman-singh.toml"), "--subsystem", "nope", "--out", dir.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && err.contains("no subsystem named `nope`") && err.contains("wheel-shaft"), "{err}");
}

/// `campbell` of the reference gearbox: the coupled drive with its excitation lines; G2's
/// line is its own tooth-passing frequency (30·n/60, the free idler's mesh), and every listed
/// crossing with it lies on that line.
#[test]
fn campbell_of_the_drive_lists_interference_points() {
    let dir = scratch("campbell-drive");
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gearbox-cache");
    let out = gearvib(&[
        "campbell",
        &example("reference-gearbox.toml"),
        "--rpm",
        "0:3000:16",
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["campbell.csv", "campbell.npy", "campbell.png", "campbell.svg", "interference.csv", "summary.json"] {
        assert!(dir.join(f).metadata().map(|m| m.len() > 0).unwrap_or(false), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("interference.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "speed_rpm,frequency_hz,branch,log_decrement,type,dominant,whirl,excitation");
    let g2: Vec<(f64, f64)> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| r[7] == "mesh G2")
        .map(|r| (r[0].parse().unwrap(), r[1].parse().unwrap()))
        .collect();
    assert!(g2.len() > 10, "{g2:?}");
    for (rpm, f) in g2 {
        // On the line f = 30·n/60 to the CSV's shortest round-trip digits.
        assert!((f - 30.0 * rpm / 60.0).abs() < 1e-9 * f, "{rpm} rpm, {f} Hz");
    }
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["command"], "campbell");
    let blocks = s["results"]["blocks"].as_array().unwrap();
    assert_eq!(blocks.len(), 3, "driving, driven, housing");
}

/// `response` of the Kahraman–Singh example: its only source is the excitation torque of the
/// mesh order; the requested DOF's columns, one row per speed, and a speed of 0 is refused.
#[test]
fn response_writes_amplitude_and_phase_per_dof() {
    let dir = scratch("response");
    let out = gearvib(&[
        "response",
        &example("kahraman-singh.toml"),
        "--rpm",
        "500:1500:11",
        "--dof",
        "pinion-shaft:1:rz",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(dir.join("response.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "rpm,source,frequency_hz,pinion-shaft:1:rz_amp_rad,pinion-shaft:1:rz_phase_rad,G_force_amp_N"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 11);
    assert!(rows.iter().all(|r| r[1] == "excitation mesh-order-torque"));
    // Order 30 at 1000 rpm: 500 Hz (through rad/s and back: a few ulp).
    assert_eq!(rows[5][0], "1000");
    assert!((rows[5][2].parse::<f64>().unwrap() - 500.0).abs() < 1e-9, "{}", rows[5][2]);
    for f in ["response.png", "forces.png", "summary.json"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let bad =
        gearvib(&["response", &example("kahraman-singh.toml"), "--rpm", "0:1000:3", "--out", dir.to_str().unwrap()]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("above 0 rpm"));
}

/// `check` lists every `[[unbalance]]` with its force m·e·Ω² at the operating speed of its
/// shaft: 1e-4 kg m on the pinion shaft of examples/kahraman-singh.toml at 800 rpm is
/// 1e-4·(800·2π/60)² = 0.70184 N.
#[test]
fn check_lists_the_unbalances_with_their_force() {
    let dir = scratch("check-unbalance");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(example("kahraman-singh.toml")).unwrap()
        + "\n[[unbalance]]\nname = \"U1\"\nnode = \"pinion-shaft:1\"\nmagnitude = 1e-4\nphase = 0.5\n";
    let path = dir.join("ks-unbalance.toml");
    std::fs::write(&path, text).unwrap();
    let out = gearvib(&["check", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    let line = text.lines().find(|l| l.contains("U1")).unwrap_or_else(|| panic!("no unbalance listed:\n{text}"));
    let omega = 800.0 * 2.0 * std::f64::consts::PI / 60.0;
    let expected = gearvib::model::short(1e-4 * omega * omega);
    assert!(line.contains("pinion-shaft:1") && line.contains(&expected), "{line} (expected {expected} N)");
}

/// The 1-based line of the first line of `text` that is exactly `line`.
fn line_of(text: &str, line: &str) -> usize {
    text.lines().position(|l| l.trim() == line).unwrap_or_else(|| panic!("no line `{line}`")) + 1
}

/// `check` refuses a mesh that `simulate` would refuse: with the driven shaft at 159 mm
/// instead of 150 mm from the driving one, the tip circles of both stages (radii 50 + 108 mm
/// for G1, 64 + 94 mm for G2: 158 mm each) no longer overlap, so there is no path of contact.
/// Plausibility refuses that as a contact ratio below 1; with plausibility off that is only
/// a warning, and `check` still refuses both meshes, each at its `[[mesh]]` table's name,
/// exactly as `simulate` does.
#[test]
fn check_refuses_meshes_without_a_path_of_contact() {
    let dir = scratch("check-no-mesh");
    std::fs::create_dir_all(&dir).unwrap();
    let original = std::fs::read_to_string(example("reference-gearbox.toml")).unwrap();
    let text = original.replace("axis = [0.15, 0.0]", "axis = [0.159, 0.0]");
    assert_ne!(text, original, "the driven shaft's axis was moved");
    let path = dir.join("no-path-of-contact.toml");
    std::fs::write(&path, &text).unwrap();
    let p = path.to_str().unwrap();
    let out = gearvib(&["check", "--no-plausibility", p]);
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert_eq!(out.status.code(), Some(1), "{stdout}\n{stderr}");
    assert!(!stdout.contains("is valid"), "{stdout}");
    for (i, mesh) in ["G1", "G2"].iter().enumerate() {
        let says = format!("mesh `{mesh}`: the gears cannot mesh: the tip circles leave no path of contact");
        assert!(stderr.contains(&says), "{says}: {stderr}");
        let at = format!("{p}:{}:8 (mesh[{i}])", line_of(&text, &format!("name = \"{mesh}\"")));
        assert!(stderr.contains(&at), "{at}: {stderr}");
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
    // `simulate` refuses the model for the same reason (the housing is the reference gearbox's,
    // from the shared test cache).
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gearbox-cache");
    let sim = gearvib(&[
        "simulate",
        "--no-plausibility",
        p,
        "--t-end",
        "0.001",
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&sim.stderr);
    assert_eq!(sim.status.code(), Some(1), "{err}");
    assert!(err.contains("the tip circles leave no path of contact"), "{err}");
}

/// `check` refuses a generated housing whose bores overlap, which the generator would find
/// only while meshing: a 40 mm bore 50 mm from B1's 72 mm bore in the same front wall (the
/// mesh blocks around them, r + max(0.3 r, h/2), need 76 mm) — and it also touches B3's block
/// at 150 mm (0.0553 + 0.029 > 0.1). The error names the seat's `ring` with its line, and the
/// seats whose bores it overlaps.
#[test]
fn check_refuses_overlapping_bores_of_a_generated_housing() {
    let dir = scratch("check-bores");
    std::fs::create_dir_all(&dir).unwrap();
    let ring = "ring = { center = [0.05, 0.0, 0.01], radius = 0.02 }";
    let text = std::fs::read_to_string(example("reference-gearbox.toml")).unwrap()
        + &format!("\n[[housing.seat]]\nname = \"oil-gauge\"\n{ring}\n");
    let path = dir.join("overlapping-bores.toml");
    std::fs::write(&path, &text).unwrap();
    let p = path.to_str().unwrap();
    let out = gearvib(&["check", p]);
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert_eq!(out.status.code(), Some(1), "{stdout}\n{stderr}");
    assert!(!stdout.contains("is valid"), "{stdout}");
    assert!(stderr.contains("seat `oil-gauge`: the generated housing cannot mesh its bore"), "{stderr}");
    let at = format!("{p}:{}:8 (housing.seat[4].ring)", line_of(&text, ring));
    assert!(stderr.contains(&at), "{at}: {stderr}");
    for other in ["B1", "B3"] {
        assert!(
            stderr.contains(&format!("a bore farther from the bore of seat `{other}` in the same wall")),
            "{stderr}"
        );
    }
    assert!(stderr.contains("due to 2 errors"), "{stderr}");
}

/// `check` lists the housing with its size, retained modes and damping, the shafts' damping,
/// and every housing support with its stiffness and damping.
#[test]
fn check_lists_the_housing_damping_and_supports() {
    let dir = scratch("check-housing");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(example("reference-gearbox.toml")).unwrap()
        + "\n[[housing.support]]\nnode = 12\nstiffness = [1e6, 0, 0, 0, 0, 0]\ndamping = [0, 250, 0, 0, 0, 0]\n";
    let path = dir.join("supported.toml");
    std::fs::write(&path, &text).unwrap();
    let out = gearvib(&["check", path.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let housing = stdout.lines().find(|l| l.trim_start().starts_with("housing ")).unwrap();
    assert!(housing.contains("generated 0.5 x 0.4 x 0.3 m, walls 0.02 m"), "{housing}");
    assert!(housing.contains("reduced to 100 modes, damping modal ratio 0.02"), "{housing}");
    assert!(stdout.contains("14 beam elements, damping modal ratio 0.01"), "{stdout}");
    assert!(
        stdout.contains("support[0]       node 12: stiffness [1e6, 0, 0, 0, 0, 0], damping [0, 250, 0, 0, 0, 0]"),
        "{stdout}"
    );
}
