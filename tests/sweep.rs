//! `gearvib sweep` as a user runs it (issue "Analysis I", Must show): results that do not
//! depend on the thread count, an interrupted (`kill -9`) and resumed sweep that gives the same
//! table byte for byte, and bad requests refused before any work.
//!
//! The model is a torsional spur pair with backlash and transmission error on short shafts
//! (one mode per shaft, as in tests/kahraman_singh.rs), swept in speed through its
//! impact region: cheap per point, and it has impacts, jumps and more than one regime.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gearvib(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearvib")).args(args).output().expect("run gearvib")
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 20/40-tooth pair: ω_n = √(k̄/m_e) ≈ 2π·1 kHz of the relative torsion (m_e = 0.148 kg), mesh
/// frequency 20·rpm/60, so 2000–4000 rpm crosses the primary resonance (ζ ≈ 0.08) where the
/// 6 µm transmission error lifts the teeth off their 12 µm static deflection; the motor and
/// brake springs (50 Hz against the gears, ζ ≈ 0.3) make the load and settle within the
/// transient.
fn model_file(dir: &Path) -> PathBuf {
    let text = format!(
        r#"{}
[[mesh]]
name = "G"
driving = "pinion"
driven = "wheel"
backlash = 2e-5
mean_stiffness = 6e6
damping = 150.0
transmission_error = {{ amplitudes = [6e-6] }}
[[coupling]]
name = "motor"
node = "pinion-shaft:0"
side = "drive"
torsional_stiffness = 20.0
torsional_damping = 0.04
[[coupling]]
name = "brake"
node = "wheel-shaft:0"
side = "brake"
torsional_stiffness = 40.0
torsional_damping = 0.08
[operating]
driving_shaft = "pinion-shaft"
speed_rpm = 3000.0
load_twist = 0.1
[analysis]
modes = 1
"#,
        common::gear_pair("sweep-pair", 20.0, 0.003, 2e-4, 1.6e-3, 1e9)
    );
    let path = dir.join("pair.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn sweep_args<'a>(model: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "sweep",
        model,
        "--param",
        "rpm",
        "--from",
        "2000",
        "--to",
        "4000",
        "--steps",
        "9",
        "--direction",
        "both",
        "--transient",
        "1500",
        "--record",
        "16",
        "--max-period",
        "8",
        "--out",
        out,
        "--no-cache",
    ];
    args.extend_from_slice(extra);
    args
}

#[test]
fn threads_do_not_change_the_table_and_a_resumed_sweep_equals_an_uninterrupted_one() {
    let dir = scratch("sweep-threads-resume");
    let model = model_file(&dir);
    let model = model.to_str().unwrap();
    let run = |name: &str, extra: &[&str]| -> PathBuf {
        let out = dir.join(name);
        let out_s = out.to_str().unwrap().to_string();
        let o = gearvib(&sweep_args(model, &out_s, extra));
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let one = run("one", &["--threads", "1"]);
    let two = run("two", &["--threads", "2"]);
    let csv = |d: &Path| std::fs::read(d.join("sweep.csv")).unwrap();
    assert_eq!(csv(&one), csv(&two), "--threads 1 and 2 give the same sweep.csv");
    assert_eq!(std::fs::read(one.join("extrema.npy")).unwrap(), std::fs::read(two.join("extrema.npy")).unwrap());
    let table = String::from_utf8(csv(&one)).unwrap();
    assert_eq!(table.lines().count(), 1 + 18, "one row per point and direction");
    let header = table.lines().next().unwrap();
    for column in ["direction", "param", "ok", "gd_max_G_m", "gd_min_G_m", "regime_G", "period_G", "f_mesh_G_hz"] {
        assert!(header.split(',').any(|c| c == column), "column {column} in {header}");
    }
    // On a one-mesh drive the drive period is the mesh period, so its reading is the mesh's
    // cluster period, point by point (docs/sweeps.md, "Drive period").
    let index = |name: &str| header.split(',').position(|c| c == name).unwrap_or_else(|| panic!("{name}"));
    let (drive, cluster) = (index("drive_period"), index("cluster_period_G"));
    for line in table.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[drive], cells[cluster], "{line}");
    }
    assert!(table.lines().skip(1).any(|l| l.split(',').nth(drive) != Some("0")), "some point has a period");
    // The subharmonics follow the strict period: a period-P point has a component at 1/m of
    // the drive frequency exactly where m divides P; elsewhere only the integration's noise
    // (below 1e-4 of GD's range: the period test's tolerance) — docs/sweeps.md, "Subharmonics".
    let (strict, lo, hi) = (index("period_G"), index("gd_min_G_m"), index("gd_max_G_m"));
    let mut periodic = 0;
    for line in table.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let Ok(p) = cells[strict].parse::<usize>() else { continue };
        if p == 0 {
            continue;
        }
        periodic += 1;
        let range = cells[hi].parse::<f64>().unwrap() - cells[lo].parse::<f64>().unwrap();
        for m in [2, 4, 8, 16] {
            let a: f64 = cells[index(&format!("subharmonic_{m}_G_m"))].parse().unwrap();
            if p % m == 0 {
                assert!(a > 1e-3 * range, "period {p}, subharmonic {m}: {a} m of {range} m: {line}");
            } else {
                assert!(a < 1e-4 * range, "period {p}, subharmonic {m}: {a} m of {range} m: {line}");
            }
        }
    }
    assert!(periodic > 0, "some point has a strict period");
    // The sweep crosses regimes: some points keep contact, some lose it.
    assert!(table.contains(",interruption,") || table.contains(",inverse,"), "{table}");
    for f in ["bifurcation.png", "bifurcation.svg", "summary.json", "poincare.npy", "extrema.csv"] {
        assert!(one.join(f).exists(), "{f}");
    }

    // kill -9 part-way, then --resume: the same bytes as the uninterrupted run.
    let out = dir.join("killed");
    let out_s = out.to_str().unwrap().to_string();
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearvib"))
        .args(sweep_args(model, &out_s, &["--threads", "1"]))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let finished = |d: &Path| std::fs::read_dir(d.join("points")).map_or(0, |r| r.count());
    let start = std::time::Instant::now();
    while finished(&out) < 4 && start.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let at_kill = finished(&out);
    assert!((4..18).contains(&at_kill), "killed after {at_kill} of 18 points");
    // The table is rewritten after each point's own file: at most the point being written
    // when the process died is missing from it.
    let partial = String::from_utf8(std::fs::read(out.join("sweep.csv")).unwrap()).unwrap();
    assert!(partial.lines().count() >= at_kill, "finished rows are in the table at once");
    // Without --resume the folder is refused; with it the sweep goes on.
    let o = gearvib(&sweep_args(model, &out_s, &[]));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"), "{}", String::from_utf8_lossy(&o.stderr));
    let resumed = run("killed", &["--resume", "--threads", "2"]);
    assert_eq!(csv(&one), csv(&resumed), "the resumed sweep.csv equals the uninterrupted one");
}

#[test]
fn bad_sweep_requests_are_refused_before_any_work() {
    let dir = scratch("sweep-bad");
    let model = model_file(&dir);
    let model = model.to_str().unwrap();
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    let refused = |args: Vec<&str>, expected: &str| {
        let o = gearvib(&args);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(expected) && !err.contains("panicked"), "{args:?}: expected `{expected}` in: {err}");
        assert!(!out.join("sweep.csv").exists(), "{args:?} wrote a table");
    };
    let with = |pairs: &[(&'static str, &'static str)]| {
        let mut a = sweep_args(model, out_s, &[]);
        for (key, value) in pairs {
            let i = a.iter().position(|x| x == key).unwrap();
            a[i + 1] = value;
        }
        a
    };
    refused(with(&[("--param", "speed")]), "expected rpm, load, damping:<mesh>");
    refused(with(&[("--param", "damping:G9")]), "its meshes: G");
    refused(with(&[("--param", "mesh.G.no_such_key")]), "numeric keys are");
    refused(with(&[("--from", "4000")]), "must lie below --to");
    refused(with(&[("--steps", "0")]), "--steps must be at least 1");
    refused(with(&[("--transient", "0")]), "at least one excitation period");
    refused(with(&[("--record", "0")]), "at least one excitation period");
    refused(with(&[("--from", "-5")]), "a positive speed");
    // Numbers in messages as given, in short form (not the 301 digits of `{}` for 1e300).
    refused(with(&[("--from", "-1e300")]), "= -1e300 is not a valid value");
    // A --resume into the folder of another model or other settings.
    let first = gearvib(&with(&[("--steps", "2"), ("--transient", "4"), ("--record", "16")]));
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let mut other = with(&[("--steps", "2"), ("--transient", "5"), ("--record", "16")]);
    other.push("--resume");
    let o = gearvib(&other);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another model or other settings"));
}

/// `damping:<mesh>` sweeps the ratio b/b_ref with b_ref from the mesh's `damping_reference`:
/// the ratio 0.5 of b_ref = 300 N s/m must be the same point as the key sweep of
/// `mesh.G.damping` at 150 N s/m (the paper's default b_ref = 1630 would give 815).
#[test]
fn a_damping_sweep_refers_to_the_models_damping_reference() {
    let dir = scratch("sweep-damping-reference");
    let text = std::fs::read_to_string(model_file(&dir)).unwrap();
    assert!(text.contains("damping = 150.0\n"));
    let path = dir.join("pair-bref.toml");
    std::fs::write(&path, text.replace("damping = 150.0\n", "damping = 150.0\ndamping_reference = 300.0\n")).unwrap();
    let model = path.to_str().unwrap();
    let run = |name: &str, param: &str, value: &str| -> Vec<String> {
        let out = dir.join(name);
        let mut args = sweep_args(model, out.to_str().unwrap(), &[]);
        for (key, v) in
            [("--param", param), ("--from", value), ("--to", value), ("--steps", "1"), ("--direction", "up")]
        {
            let i = args.iter().position(|x| *x == key).unwrap();
            args[i + 1] = v;
        }
        let o = gearvib(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
        table.lines().nth(1).unwrap().split(',').map(str::to_string).collect()
    };
    let ratio = run("ratio", "damping:G", "0.5");
    let key = run("key", "mesh.G.damping", "150");
    // gd_max_G_m, gd_min_G_m (columns 4 and 5): the same motion. The two paths build the same
    // damping matrix by different sums (an update of the condensed operator against a fresh
    // condensation), so the digits agree to round-off amplified over the transient, not bit
    // for bit (measured: identical); 1e-9 relative is far below the change from another b (1 % more
    // damping moves gd_max by 5e-4 relative; the default b_ref, 815 N s/m, removes the impacts).
    for c in [4, 5] {
        let (a, b): (f64, f64) = (ratio[c].parse().unwrap(), key[c].parse().unwrap());
        assert!((a - b).abs() <= 1e-9 * b.abs(), "column {c}: {a} vs {b}");
    }
    // A non-positive reference is refused where it is written.
    let zero = std::fs::read_to_string(&path).unwrap().replace("damping_reference = 300.0", "damping_reference = 0.0");
    std::fs::write(&path, zero).unwrap();
    let o = gearvib(&["check", model]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("damping_reference"), "{err}");
}
