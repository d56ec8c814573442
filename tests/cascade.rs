//! `gearvib cascade` as a user runs it (issue 14, item 2): the period-doubling cascade of the
//! Kahraman–Singh pair of examples/ks-cascade.toml, followed upwards in speed from 2800 rpm,
//! and bad requests.
//!
//! The doubling points are checked against independent runs: for each p_k a plain
//! `gearvib sweep` chain from 2800 rpm (other steps, so other warm starts) to just below and
//! just above p_k must show the claimed periods m and 2m at its last point. "Just" is a fifth
//! of the distance to the neighbouring doubling points, far outside the bracket (below the
//! tolerance, 7e-4 rpm) and inside the interval where the period is m (resp. 2m).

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

fn model() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/ks-cascade.toml").display().to_string()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// `gearvib cascade MODEL --param rpm --from A --to B EXTRA… --out OUT`.
fn cascade_rpm(model: &str, (from, to): (&str, &str), out: &Path, extra: &[&str]) -> Output {
    let out = out.to_str().unwrap();
    let mut args = vec!["cascade", model, "--param", "rpm", "--from", from, "--to", to];
    args.extend(extra);
    args.extend(["--out", out]);
    gearvib(&args)
}

/// The cascade's point lengths, given to the independent sweeps too.
const LENGTHS: [&str; 8] = ["--transient", "300", "--record", "128", "--max-transient", "2000", "--max-period", "64"];

/// The period of the last point of a sweep chain from 2800 rpm to `to`.
fn period_at(to: f64, name: &str) -> usize {
    let out = scratch(name);
    let to = to.to_string();
    let m = model();
    let mut args = vec!["sweep", &m, "--param", "rpm", "--from", "2800", "--to", &to, "--steps", "40"];
    args.extend(LENGTHS);
    args.extend(["--threads", "1", "--out", out.to_str().unwrap()]);
    let o = gearvib(&args);
    assert!(o.status.success(), "{}", text(&o));
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "period_G").unwrap();
    let last: Vec<&str> = lines.last().unwrap().split(',').collect();
    last[col].parse().unwrap()
}

#[test]
fn the_kahraman_singh_pair_doubles_its_period_four_times_where_independent_sweeps_say() {
    let out = scratch("cascade-ks");
    let m = model();
    let o = cascade_rpm(&m, ("2800", "2870"), &out, &["--doublings", "4"]);
    assert!(o.status.success(), "{}", text(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let results = &summary["results"];
    let tol = summary["settings"]["tol"].as_f64().unwrap();
    // The default: 1e-5 of the range.
    assert!((tol - 7e-4).abs() < 1e-12, "tol {tol}");
    let points: Vec<f64> = serde_json::from_value(results["doubling_points"].clone()).unwrap();
    let brackets: Vec<(f64, f64)> = serde_json::from_value(results["brackets"].clone()).unwrap();
    let before: Vec<usize> = serde_json::from_value(results["periods_before"].clone()).unwrap();
    let delta: Vec<f64> = serde_json::from_value(results["delta"].clone()).unwrap();
    assert_eq!(points.len(), 4, "{results}");
    assert_eq!(before, [2, 4, 8, 16], "the cascade 2 → 4 → 8 → 16 → 32");
    assert!(points.windows(2).all(|w| w[1] > w[0]), "ascending in the direction followed: {points:?}");
    for (p, (lo, hi)) in points.iter().zip(&brackets) {
        assert!(hi - lo <= tol && hi > lo, "bracket [{lo}, {hi}] wider than {tol}");
        assert!(lo <= p && p <= hi);
    }
    // δ_k from the points, as printed.
    assert_eq!(delta.len(), 2);
    for (k, d) in delta.iter().enumerate() {
        let expected = (points[k + 1] - points[k]) / (points[k + 2] - points[k + 1]);
        assert!((d - expected).abs() <= 1e-12 * expected.abs(), "δ{} = {d}, expected {expected}", k + 2);
    }
    assert_eq!(results["feigenbaum_delta"].as_f64(), Some(4.66920160910299));
    // Every evaluated point is in the table, the doubling rows last.
    let table = std::fs::read_to_string(out.join("cascade.csv")).unwrap();
    let evaluations = results["evaluations"].as_u64().unwrap() as usize;
    assert_eq!(table.lines().count(), 1 + evaluations + points.len());
    assert_eq!(table.lines().filter(|l| l.contains(",doubling,")).count(), 4);
    assert!(table.lines().any(|l| l.contains(",bisection,")));
    assert!(out.join("cascade.png").is_file() && out.join("cascade.svg").is_file());

    // Independent chains just below and above each point.
    for (k, &p) in points.iter().enumerate() {
        let left = if k == 0 { points[1] - points[0] } else { p - points[k - 1] };
        let right = if k + 1 < points.len() { points[k + 1] - p } else { left / 4.0 };
        let d = 0.2 * left.min(right);
        assert!(d > 10.0 * tol, "p{} lies {d} from its neighbours: too close to check", k + 1);
        let m = before[k];
        assert_eq!(period_at(p - d, &format!("below-{k}")), m, "below p{} = {p}", k + 1);
        assert_eq!(period_at(p + d, &format!("above-{k}")), 2 * m, "above p{} = {p}", k + 1);
    }
}

#[test]
fn bad_requests_are_refused_with_the_reason() {
    let out = scratch("cascade-bad");
    let o_dir = out.join("run");
    let o_str = o_dir.to_str().unwrap();
    let m = model();
    let refused = |args: &[&str], expected: &str| {
        let o = gearvib(args);
        assert!(!o.status.success(), "{args:?} was accepted");
        let t = text(&o);
        assert!(t.contains(expected), "{args:?}: expected `{expected}` in\n{t}");
    };
    refused(
        &["cascade", &m, "--param", "speed", "--from", "2800", "--to", "2870", "--out", o_str],
        "unknown parameter `speed`",
    );
    refused(&["cascade", &m, "--param", "rpm", "--from", "2800", "--to", "2800", "--out", o_str], "range is empty");
    refused(&["cascade", &m, "--param", "rpm", "--from", "-1", "--to", "2800", "--out", o_str], "positive speed");
    // Upwards from a cold start at 2600 rpm the pair sits on its period-1 orbit with inverse
    // mesh up to 2900 rpm (another attractor than the cascade's): no doubling there.
    let o =
        gearvib(&["cascade", &m, "--param", "rpm", "--from", "2600", "--to", "2650", "--step", "10", "--out", o_str]);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(t.contains("no period doubling") && t.contains("between rpm = 2600 and 2650"), "{t}");
    assert!(t.contains("periods seen were 1"), "{t}");
    // The table of what was computed stays; no summary claims doubling points.
    assert!(o_dir.join("cascade.csv").is_file());
    assert!(!o_dir.join("summary.json").exists());
}

/// `--refine floquet` on the first doubling (2 → 4): the period-2 orbit by shooting from the
/// bracket's attractor state, and the parameter where its multiplier crosses −1. The crossing
/// must be smooth (both ends of its bracket next to −1, on either side) and lie just before
/// the observed boundary: a warm start from the period-2 state lingers near the slowly
/// repelling orbit past p*, so bisection on the observed period finds the boundary late, by
/// a few hundredths of an rpm here (docs/sweeps.md).
#[test]
fn the_floquet_refinement_finds_the_multiplier_crossing_next_to_the_observed_boundary() {
    let out = scratch("cascade-floquet");
    let m = model();
    let o = cascade_rpm(&m, ("2800", "2870"), &out, &["--doublings", "1", "--refine", "floquet"]);
    assert!(o.status.success(), "{}", text(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let r = &summary["results"];
    let tol = summary["settings"]["tol"].as_f64().unwrap();
    let crossing = &r["floquet"][0];
    let p = crossing["point"].as_f64().unwrap_or_else(|| panic!("no crossing: {crossing}"));
    let bisected = r["bisection_points"][0].as_f64().unwrap();
    assert_eq!(r["doubling_points"][0].as_f64(), Some(p));
    let (lo, hi) = (crossing["bracket"][0].as_f64().unwrap(), crossing["bracket"][1].as_f64().unwrap());
    assert!(hi - lo <= tol && lo <= p && p <= hi, "{crossing}");
    let (ma, mb) = (crossing["multipliers"][0][0].as_f64().unwrap(), crossing["multipliers"][1][0].as_f64().unwrap());
    assert!((ma + 1.0) * (mb + 1.0) <= 0.0 && (ma + 1.0).abs() < 0.01 && (mb + 1.0).abs() < 0.01, "{crossing}");
    assert!(p < bisected && bisected - p < 0.1, "Floquet {p}, bisection {bisected}");

    // The subharmonic amplitude of the doubled orbit grows as √(p − p*) past the doubling
    // (docs/sweeps.md, "Subharmonics"): A₄² of the period-4 points evaluated between 0.05 and 1
    // rpm past the bisected boundary (clear of its blur, well inside the interval of period 4,
    // which ends at 2857.58), fitted by a straight line, is zero at the Floquet crossing to
    // within 0.003 rpm (measured 7e-4 rpm from four points; the curvature of A₄²(p) over the
    // fitted rpm is what is left), a tenth of the bisection's lag behind it here, 0.03 rpm.
    let table = std::fs::read_to_string(out.join("evaluations/sweep.csv")).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("{name}"));
    let (param, period, a4) = (col("param"), col("period_G"), col("subharmonic_4_G_m"));
    let fit: Vec<(f64, f64)> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|c| c[period] == "4")
        .map(|c| (c[param].parse::<f64>().unwrap(), c[a4].parse::<f64>().unwrap().powi(2)))
        .filter(|(x, _)| (0.05..=1.0).contains(&(x - bisected)))
        .collect();
    assert!(fit.len() >= 3, "points to fit: {fit:?}");
    let n = fit.len() as f64;
    let (mx, my) = (fit.iter().map(|f| f.0).sum::<f64>() / n, fit.iter().map(|f| f.1).sum::<f64>() / n);
    let slope =
        fit.iter().map(|f| (f.0 - mx) * (f.1 - my)).sum::<f64>() / fit.iter().map(|f| (f.0 - mx).powi(2)).sum::<f64>();
    let onset = mx - my / slope;
    assert!((onset - p).abs() < 0.003, "A₄² extrapolates to zero at {onset}, the Floquet crossing is {p} ({fit:?})");

    // `--refine subharmonic` does this fit itself, from the points the follow evaluated, over
    // the window its gap to the next doubling gives (hence two doublings: for the last one
    // the window is a guess from the chain step — here it would take a point 0.044 rpm past
    // the boundary, not yet converged to the 4-cycle, and land 0.008 rpm late).
    let sub = out.join("subharmonic");
    let o = cascade_rpm(&m, ("2800", "2870"), &sub, &["--doublings", "2", "--refine", "subharmonic"]);
    assert!(o.status.success(), "{}", text(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sub.join("summary.json")).unwrap()).unwrap();
    let fitted = &s["results"]["subharmonic"][0];
    let q = s["results"]["doubling_points"][0].as_f64().unwrap();
    assert_eq!(fitted["point"].as_f64(), Some(q), "{fitted}");
    assert_eq!(fitted["order"].as_u64(), Some(4), "{fitted}");
    assert!((q - p).abs() < 0.003, "the onset {q}, the Floquet crossing {p}");
}

/// The reference gearbox's two meshes (23 and 30 teeth on one shaft) and rolling bearings make
/// its first mesh's stroboscopic map no exact Poincaré map: Floquet refinement is refused, with
/// the reasons, before any work.
#[test]
fn floquet_refinement_is_refused_where_the_drive_is_not_periodic_with_the_first_mesh() {
    let out = scratch("cascade-floquet-refused");
    let m = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/reference-gearbox.toml").display().to_string();
    let o = cascade_rpm(&m, ("2200", "2400"), &out.join("run"), &["--refine", "floquet"]);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(t.contains("exactly periodic") && t.contains("mesh G2") && t.contains("rolling bearings"), "{t}");
    assert!(!out.join("run").join("cascade.csv").exists(), "refused before any work");
    // The subharmonics are of the drive period (23 G1 periods here): following G1's cluster
    // period, their orders would not be the periods' — refused, naming --period drive.
    let sub = out.join("sub");
    let o = cascade_rpm(&m, ("2200", "2400"), &sub, &["--refine", "subharmonic"]);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(t.contains("23 periods of the first mesh") && t.contains("--period drive"), "{t}");
    assert!(!sub.join("cascade.csv").exists(), "refused before any work");
}

/// `--period drive` on the reference gearbox: one drive period (a revolution of the driving
/// shaft) is 23 G1 periods, so a record window of 64 cannot show a drive period of 2 twice.
/// Refused before any work, with the record lengths that would.
#[test]
fn a_drive_period_cascade_needs_a_record_of_several_drive_periods() {
    let out = scratch("cascade-drive-record");
    let m = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/reference-gearbox.toml").display().to_string();
    let run = out.join("run");
    let o = cascade_rpm(&m, ("2200", "2400"), &run, &["--period", "drive", "--record", "64", "--max-period", "16"]);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(t.contains("23 periods of the first mesh") && t.contains("--record 92 or more"), "{t}");
    assert!(!run.join("cascade.csv").exists(), "refused before any work");
}

/// The doubling points and periods of a cascade of the pair with extra options.
fn cascade_points(name: &str, extra: &[&str]) -> (Vec<f64>, Vec<usize>, serde_json::Value) {
    let out = scratch(name);
    let m = model();
    let o = cascade_rpm(&m, ("2800", "2870"), &out, &[&["--doublings", "3"], extra].concat());
    assert!(o.status.success(), "{}", text(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let r = &summary["results"];
    (
        serde_json::from_value(r["doubling_points"].clone()).unwrap(),
        serde_json::from_value(r["periods_before"].clone()).unwrap(),
        summary["settings"].clone(),
    )
}

/// `--period cluster` (issue 14, item 4) on a drive whose Poincaré points are not blurred: the
/// cluster period is the strict one wherever the orbit has settled, so the same doublings
/// appear at nearly the same speeds. "Nearly": both readings are blurred next to p* (the
/// period-m orbit converges as |μ|ⁿ with μ → −1, an alternation that the cluster reading takes
/// for two clusters while it decays slowly); the strict boundary itself moves by up to 0.06 rpm
/// with the transient and period tolerance (docs/sweeps.md). 0.1 rpm is that blur with a
/// margin and a seventeenth of the smallest gap p₃ − p₂ (1.7 rpm); measured: 0.079, 0.028 and
/// 0.042 rpm.
#[test]
fn the_cluster_period_follows_the_same_cascade_on_a_clean_single_mesh_pair() {
    let (strict, strict_periods, s) = cascade_points("cascade-strict", &["--period", "strict"]);
    assert_eq!(s["cascade"]["reading"], "strict");
    assert_eq!(s["cascade"]["point"]["settle"], "strict", "strict reading, strict settling by default");
    let (cluster, cluster_periods, c) = cascade_points("cascade-cluster", &["--period", "cluster"]);
    assert_eq!(c["cascade"]["reading"], "cluster");
    assert_eq!(c["cascade"]["point"]["settle"], "stationary");
    assert_eq!(strict_periods, [2, 4, 8]);
    assert_eq!(cluster_periods, strict_periods);
    for (k, (a, b)) in strict.iter().zip(&cluster).enumerate() {
        assert!((a - b).abs() <= 0.1, "p{}: strict {a}, cluster {b}", k + 1);
    }
}

/// An interrupted cascade loses nothing computed: every evaluation is in --out/evaluations/ as
/// it finishes, and `--resume` takes those instead of computing them again. Killed part-way
/// (SIGKILL, no chance to clean up) and resumed, the cascade writes the same cascade.csv, the
/// same table of evaluations and the same doubling points as an uninterrupted run, byte for
/// byte: the follow is deterministic and the stored points round-trip exactly.
#[test]
fn an_interrupted_cascade_resumes_to_the_same_results() {
    let dir = scratch("cascade-resume");
    let m = model();
    let args = |out: &Path, extra: &[&str]| -> Vec<String> {
        let mut a: Vec<String> =
            ["cascade", &m, "--param", "rpm", "--from", "2800", "--to", "2870", "--doublings", "3"]
                .iter()
                .map(|s| s.to_string())
                .collect();
        a.extend(["--out".to_string(), out.display().to_string()]);
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let run = |a: Vec<String>| {
        let a: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
        let o = gearvib(&a);
        assert!(o.status.success(), "{}", text(&o));
        text(&o)
    };
    let whole = dir.join("whole");
    run(args(&whole, &[]));
    // Finished points only, not the temporary file of one being written.
    let finished = |d: &Path| {
        std::fs::read_dir(d.join("evaluations/points"))
            .map_or(0, |r| r.flatten().filter(|e| e.file_name().to_string_lossy().starts_with("row-")).count())
    };
    let evaluated = finished(&whole);
    let killed = dir.join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearvib"))
        .args(args(&killed, &[]))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while finished(&killed) < 10 && start.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let at_kill = finished(&killed);
    assert!((10..evaluated).contains(&at_kill), "killed after {at_kill} of {evaluated} evaluations");
    assert!(!killed.join("summary.json").exists(), "a killed cascade claims no result");
    // Without --resume the folder is refused, before any work.
    let a = args(&killed, &[]);
    let o = gearvib(&a.iter().map(|s| s.as_str()).collect::<Vec<_>>());
    assert!(!o.status.success());
    assert!(text(&o).contains("already holds a cascade") && text(&o).contains("--resume"), "{}", text(&o));
    // A resume of another request is refused too.
    let a = args(&killed, &["--resume", "--transient", "301"]);
    let o = gearvib(&a.iter().map(|s| s.as_str()).collect::<Vec<_>>());
    assert!(!o.status.success());
    assert!(text(&o).contains("another model or other settings"), "{}", text(&o));
    let said = run(args(&killed, &["--resume"]));
    assert!(said.contains(&format!("resuming: {at_kill} evaluations stored")), "{said}");
    assert_eq!(said.matches("(stored)").count(), at_kill, "each stored evaluation is taken, not computed: {said}");
    for f in ["cascade.csv", "evaluations/sweep.csv"] {
        assert_eq!(std::fs::read(whole.join(f)).unwrap(), std::fs::read(killed.join(f)).unwrap(), "{f} differs");
    }
    let results = |d: &Path| {
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
        (s["results"]["doubling_points"].clone(), s["results"]["brackets"].clone(), s["results"]["evaluations"].clone())
    };
    assert_eq!(results(&whole), results(&killed));
}
