//! `gearvib map` as a user runs it (issue 14, item 4 and its Must show): every row of a map
//! is the `gearvib sweep` chain over x with y set for the whole sweep (the same point engine
//! reached through another command), the table does not depend on the thread count, an
//! interrupted map resumes to the same table byte for byte, and bad requests are refused
//! before any work.
//!
//! The model is the Kahraman–Singh pair (tests/common/ks_pair.rs) with damped motor and brake
//! springs, as in tests/sweep_lyapunov.rs: four states, and between Ω̄ = 0.35 and 0.95 at
//! F_a = 0.15 it goes from contact loss through period-1 back-flank impacts to aperiodic
//! motion, so the points differ in regime and period.

mod common;

use common::ks_pair::Variant;
use common::{gearvib, gearvib_ok as run, scratch};
use std::path::{Path, PathBuf};

const FA: f64 = 0.15;

/// The pair's model file and the speeds (rpm) of Ω̄ = 0.35 and 0.95.
fn model_file(dir: &Path) -> (PathBuf, f64, f64) {
    let variant =
        Variant { damping_mode: Some("always"), support_zeta: Some(0.7), analysis: "rtol = 1e-10\natol = 1e-16\n" };
    let (text, rpm) = common::ks_pair::text(0.5, FA, variant);
    let path = dir.join("ks-pair.toml");
    std::fs::write(&path, text).unwrap();
    (path, rpm * 0.35 / 0.5, rpm * 0.95 / 0.5)
}

/// The mesh damping of the pair (ζ = 0.05), N s/m: the y axis runs from 0.8 to 1.2 times it.
fn damping() -> f64 {
    2.0 * common::ks_pair::ZETA * (common::ks_pair::K_MESH * common::ks_pair::equivalent_mass()).sqrt()
}

/// The point options of every run here: short transients (the damped supports settle fast),
/// 16 recorded periods.
const POINT: [&str; 7] = ["--transient", "200", "--record", "16", "--max-period", "8", "--no-cache"];

fn map_args(model: &str, out: &str, x: &str, y: &str, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = ["map", model, "--x", x, "--y", y, "--out", out].iter().map(|s| s.to_string()).collect();
    a.extend(POINT.iter().chain(extra).map(|s| s.to_string()));
    a
}

/// A CSV as its header and rows of cells.
fn cells(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines().map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>());
    (lines.next().unwrap(), lines.collect())
}

struct Map {
    dir: PathBuf,
    model: PathBuf,
    x: String,
    y: String,
    y_values: Vec<f64>,
}

/// A 4 × 3 map of rpm (Ω̄ 0.35 … 0.95) by `mesh.G.damping` (0.8 … 1.2 of ζ = 0.05).
fn small_map(name: &str) -> Map {
    let dir = scratch(name);
    let (model, from, to) = model_file(&dir);
    let b = damping();
    let x = format!("rpm:{from}:{to}:4");
    let y = format!("mesh.G.damping:{}:{}:3", 0.8 * b, 1.2 * b);
    // The map's own spacing (both ends exact, the middle from + (to − from)/2).
    let y_values = vec![0.8 * b, 0.8 * b + (1.2 * b - 0.8 * b) * 0.5, 1.2 * b];
    Map { dir, model, x, y, y_values }
}

#[test]
fn every_row_is_the_sweep_with_y_set_and_threads_do_not_change_the_map() {
    let m = small_map("map-rows");
    let model = m.model.to_str().unwrap();
    let out = |n: &str| m.dir.join(n).to_str().unwrap().to_string();
    let said = run(&map_args(model, &out("one"), &m.x, &m.y, &["--threads", "1"]));
    assert!(said.contains("12 of 12 points"), "{said}");
    run(&map_args(model, &out("two"), &m.x, &m.y, &["--threads", "2"]));
    let table = std::fs::read_to_string(m.dir.join("one/map.csv")).unwrap();
    assert_eq!(table, std::fs::read_to_string(m.dir.join("two/map.csv")).unwrap(), "--threads 1 and 2 differ");
    let (header, rows) = cells(&table);
    assert_eq!(&header[..5], ["row", "col", "x", "y", "ok"]);
    assert_eq!(rows.len(), 12);

    // Each row against `gearvib sweep --param rpm` of the model with mesh.G.damping = y: the
    // per-point columns (ok … error) of sweep.csv must be the same text, cell for cell (the same
    // point engine from the same model, so bit for bit, not to a tolerance).
    let (from, to) = m.x.strip_prefix("rpm:").unwrap().rsplit_once(':').unwrap().0.split_once(':').unwrap();
    let mut regimes = std::collections::BTreeSet::new();
    for (r, y) in m.y_values.iter().enumerate() {
        let sweep_out = out(&format!("sweep-{r}"));
        let set = format!("mesh.G.damping={y}");
        let mut a: Vec<String> = ["sweep", model, "--param", "rpm", "--from", from, "--to", to, "--steps", "4"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        a.extend(["--set", &set, "--out", &sweep_out].iter().map(|s| s.to_string()));
        a.extend(POINT.iter().map(|s| s.to_string()));
        run(&a);
        let (sweep_header, sweep_rows) =
            cells(&std::fs::read_to_string(Path::new(&sweep_out).join("sweep.csv")).unwrap());
        let ok = sweep_header.iter().position(|h| h == "ok").unwrap();
        assert_eq!(header[4..], sweep_header[ok..], "the map's point columns are the sweep's");
        let row: Vec<&Vec<String>> = rows.iter().filter(|c| c[0] == r.to_string()).collect();
        assert_eq!(row.len(), 4);
        for (c, (map_row, sweep_row)) in row.iter().zip(&sweep_rows).enumerate() {
            assert_eq!(map_row[1], c.to_string());
            assert_eq!(map_row[2], sweep_row[ok - 1], "x of row {r} col {c} is the sweep's parameter value");
            assert_eq!(map_row[3].parse::<f64>().unwrap(), *y, "y of row {r}");
            assert_eq!(map_row[4..], sweep_row[ok..], "row {r} col {c}: map and sweep differ");
            let column = |name: &str| map_row[header.iter().position(|h| h == name).unwrap()].clone();
            regimes.insert((column("regime_G"), column("period_G")));
        }
        // The row's own folder is that sweep's folder, table and all.
        assert_eq!(
            std::fs::read_to_string(m.dir.join(format!("one/rows/row-{r:04}/sweep.csv"))).unwrap(),
            std::fs::read_to_string(Path::new(&sweep_out).join("sweep.csv")).unwrap()
        );
    }
    // Not a map of one kind of point: the plane crosses regimes or periods.
    assert!(regimes.len() >= 2, "{regimes:?}");
    for f in ["regime_G.png", "regime_G.svg", "motion_G.png", "motion_G.svg", "summary.json", "map.json"] {
        assert!(m.dir.join("one").join(f).exists(), "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(m.dir.join("one/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["results"]["points"], 12);
    assert_eq!(summary["settings"]["map"]["x"]["parameter"], "rpm");
    assert_eq!(summary["settings"]["map"]["y"]["parameter"], "mesh.G.damping");
}

#[test]
fn an_interrupted_map_resumes_to_the_same_table() {
    let m = small_map("map-resume");
    let model = m.model.to_str().unwrap();
    let out = m.dir.join("map");
    let out_s = out.to_str().unwrap().to_string();
    run(&map_args(model, &out_s, &m.x, &m.y, &["--threads", "2"]));
    let full = std::fs::read(out.join("map.csv")).unwrap();
    // Interrupt it after the fact: row 0 lost its last two points, row 1 its second (so its
    // later points are redone from there), row 2 everything; the table is gone too.
    let points = |r: usize| out.join(format!("rows/row-{r:04}/points"));
    for (r, c) in [(0, 2), (0, 3), (1, 1), (2, 0), (2, 1), (2, 2), (2, 3)] {
        std::fs::remove_file(points(r).join(format!("row-{c:06}.json"))).unwrap();
    }
    std::fs::remove_file(out.join("map.csv")).unwrap();
    // Without --resume the folder is refused, before anything is run.
    let a = map_args(model, &out_s, &m.x, &m.y, &[]);
    let o = gearvib(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("already holds a map") && err.contains("--resume"), "{err}");
    let said = run(&map_args(model, &out_s, &m.x, &m.y, &["--resume", "--threads", "1"]));
    assert!(said.contains("5 finished before"), "{said}");
    assert_eq!(std::fs::read(out.join("map.csv")).unwrap(), full, "the resumed map.csv differs");
    // A resume with nothing left to run rewrites the same table.
    let said = run(&map_args(model, &out_s, &m.x, &m.y, &["--resume"]));
    assert!(said.contains("nothing computed"), "{said}");
    assert_eq!(std::fs::read(out.join("map.csv")).unwrap(), full);
}

#[test]
fn bad_map_requests_are_refused_before_any_work() {
    let m = small_map("map-bad");
    let model = m.model.to_str().unwrap();
    let out = m.dir.join("out");
    let out_s = out.to_str().unwrap().to_string();
    let refused = |x: &str, y: &str, extra: &[&str], expected: &[&str]| {
        let a = map_args(model, &out_s, x, y, extra);
        let o = gearvib(&a.iter().map(String::as_str).collect::<Vec<_>>());
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(1), "{a:?}: {err}");
        for e in expected {
            assert!(err.contains(e) && !err.contains("panicked"), "{a:?}: expected `{e}` in: {err}");
        }
        assert!(!out.join("map.csv").exists(), "{a:?} wrote a table");
    };
    let y = m.y.as_str();
    refused("rpm:1000:2000:0", y, &[], &["--x rpm:1000:2000:0", "at least 1 point"]);
    refused(&m.x, "mesh.G.damping:100:200:0", &[], &["--y", "at least 1 point"]);
    refused("speed:1000:2000:4", y, &[], &["--x", "unknown parameter `speed`"]);
    refused("damping:G9:0.5:1:4", y, &[], &["--x", "its meshes: G"]);
    refused("mesh.G.no_such_key:1:2:4", y, &[], &["numeric keys are"]);
    refused(&m.x, "rpm:500:900:3", &[], &["--x and --y are both `rpm`"]);
    refused("rpm:2000:1000:4", y, &[], &["--x", "must lie below TO"]);
    refused("rpm:nan:1000:4", y, &[], &["--x", "must be finite"]);
    refused("rpm:1000:2000", y, &[], &["--x", "PARAMETER:FROM:TO:POINTS"]);
    refused("rpm:1000:2000:four", y, &[], &["--x", "POINTS `four`"]);
    refused("rpm:-5:2000:4", y, &[], &["a positive speed"]);
    refused(&m.x, y, &["--rtol", "2"], &["--rtol must lie in (0, 1)"]);
    // A --resume of another request (here another transient) into a finished map's folder.
    let one_point = |axis: &str| format!("{}:1", axis.rsplit_once(':').unwrap().0);
    let (x, y1) = (one_point(&m.x), one_point(&m.y));
    run(&map_args(model, &out_s, &x, &y1, &[]));
    let a = map_args(model, &out_s, &x, &y1, &["--resume", "--period-tolerance", "2e-4"]);
    let o = gearvib(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("holds a map of another model or other settings"), "{err}");
}

/// The other order of gearbox set-up: x a model key (condensed per point), y an operating
/// point (the speed, applied to each condensed drive). A row is again the sweep of x with y
/// set for the whole sweep, here through `--set operating.speed_rpm`: the sweep condenses the
/// model at that speed, the map changes the speed of a drive condensed at the model's speed
/// (`Gearbox::set_driving_speed`). Measured: the same cells on this pair; a drive whose
/// condensation depended on the speed beyond what that update changes would show here.
#[test]
fn a_row_over_a_key_at_an_operating_y_is_the_sweep_at_that_speed() {
    let dir = scratch("map-key-x");
    let (model, from, to) = model_file(&dir);
    let model = model.to_str().unwrap();
    let b = damping();
    let (b0, b1) = (format!("{}", 0.8 * b), format!("{}", 1.2 * b));
    let x = format!("mesh.G.damping:{b0}:{b1}:3");
    let y = format!("rpm:{from}:{to}:2");
    let out = dir.join("map");
    run(&map_args(model, out.to_str().unwrap(), &x, &y, &["--threads", "2"]));
    let (header, rows) = cells(&std::fs::read_to_string(out.join("map.csv")).unwrap());
    for (r, speed) in [from, to].iter().enumerate() {
        let sweep_out = dir.join(format!("sweep-{r}"));
        let set = format!("operating.speed_rpm={speed}");
        let mut a: Vec<String> = ["sweep", model, "--param", "mesh.G.damping", "--from", &b0, "--to", &b1]
            .iter()
            .map(|s| s.to_string())
            .collect();
        a.extend(["--steps", "3", "--set", &set, "--out", sweep_out.to_str().unwrap()].iter().map(|s| s.to_string()));
        a.extend(POINT.iter().map(|s| s.to_string()));
        run(&a);
        let (sweep_header, sweep_rows) = cells(&std::fs::read_to_string(sweep_out.join("sweep.csv")).unwrap());
        let ok = sweep_header.iter().position(|h| h == "ok").unwrap();
        assert_eq!(header[4..], sweep_header[ok..]);
        let row: Vec<&Vec<String>> = rows.iter().filter(|c| c[0] == r.to_string()).collect();
        assert_eq!(row.len(), 3);
        for (c, (map_row, sweep_row)) in row.iter().zip(&sweep_rows).enumerate() {
            assert_eq!(map_row[4..], sweep_row[ok..], "row {r} col {c}: map and sweep differ");
        }
    }
}
