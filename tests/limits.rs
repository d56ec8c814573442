//! Resource limits decided before the work (issue 9, item 1): requests whose length or memory
//! cannot fit are refused quickly, with the estimate, before any large allocation — never an
//! allocation abort or a panic. Every case must finish in seconds: a refusal that came after
//! the work (or an abort) would take minutes or kill the test with a signal.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// Runs gearvib and checks it ended by itself within `limit` (a refusal is immediate).
fn gearvib_within(args: &[&str], limit: Duration) -> Output {
    let start = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_gearvib")).args(args).output().expect("run gearvib");
    assert!(start.elapsed() < limit, "gearvib {args:?} took {:?}", start.elapsed());
    out
}

/// A refusal: exit status 1 (not a signal, not a panic's 101) and its message.
fn refused(args: &[&str]) -> String {
    let out = gearvib_within(args, Duration::from_secs(20));
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "gearvib {args:?}: {stderr}");
    assert!(!stderr.contains("panicked") && !stderr.contains("memory allocation"), "{stderr}");
    stderr
}

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name).display().to_string()
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("limits").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.parent().unwrap()).unwrap();
    dir
}

/// `examples/<name>` with `from` replaced by `to` (which must occur), written to a scratch file.
fn edited_example(name: &str, from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(example(name)).unwrap();
    assert!(text.contains(from), "{name} has no `{from}`");
    let tag: String = to.chars().filter(|c| c.is_ascii_alphanumeric()).collect();
    let path = scratch(&format!("{name}-{tag}.toml"));
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path.display().to_string()
}

#[test]
fn absurd_simulation_lengths_are_refused_with_the_estimate() {
    let model = example("kahraman-singh.toml");
    let out = scratch("simulate").display().to_string();
    // 1e12 rpm: the default 0.3 s are 1.5e11 mesh periods of 2e-12 s.
    let e = refused(&["simulate", &model, "--rpm", "1e12", "--out", &out]);
    assert!(e.contains("1.5e11 mesh periods") && e.contains("--max-steps"), "{e}");
    // Allowed by an explicit --max-steps, it is still refused for its time courses.
    let e = refused(&["simulate", &model, "--rpm", "1e12", "--max-steps", "1000000000000", "--out", &out]);
    assert!(e.contains("the time courses of this run") && e.contains("--max-memory"), "{e}");
    let e = refused(&["simulate", &model, "--t-end", "1e300", "--out", &out]);
    assert!(e.contains("4e302 mesh periods"), "{e}");
    // 1e9 points per mesh period: 1.2e11 samples of 4 columns, 7 TiB.
    let e = refused(&["simulate", &model, "--points-per-period", "1000000000", "--out", &out]);
    assert!(e.contains("1.2e11 samples × 4 columns") && e.contains("TiB of memory"), "{e}");
    assert!(e.contains("available") || e.contains("limit"), "{e}");
    assert!(!Path::new(&out).exists(), "a refused run wrote its folder");
}

#[test]
fn a_run_needing_more_steps_than_allowed_is_refused() {
    // Cai's stiffness jumps at least once per mesh period, and every jump ends a step: 1 s at
    // 2300 rpm are hundreds of mesh periods of G1, more than 100 steps.
    let model = edited_example("reference-gearbox.toml", "stiffness_model = \"constant\"", "stiffness_model = \"cai\"");
    let e = refused(&[
        "simulate",
        &model,
        "--t-end",
        "1",
        "--max-steps",
        "100",
        "--out",
        &scratch("steps").display().to_string(),
    ]);
    assert!(e.contains("integration steps") && e.contains("Cai's stiffness of `G1`"), "{e}");
    assert!(e.contains("raise --max-steps"), "{e}");
}

#[test]
fn a_shaft_of_1e5_elements_is_refused_at_validation() {
    let n = 100_001;
    let nodes: Vec<String> = (0..n).map(|i| format!("{:.6}", i as f64 * 1e-3)).collect();
    let text = format!(
        r#"name = "long"
[[material]]
name = "steel"
density = 7850.0
youngs_modulus = 2.1e11
poisson_ratio = 0.3
[[shaft]]
name = "rotor"
nodes = [{}]
material = "steel"
[[shaft.section]]
from = 0
to = {}
outer_diameter = 0.02
"#,
        nodes.join(", "),
        n - 1
    );
    let path = scratch("long-shaft.toml");
    std::fs::write(&path, text).unwrap();
    let e = refused(&["check", &path.display().to_string()]);
    let head: String = e.chars().take(400).collect();
    assert!(e.contains("long-shaft.toml:9:9 (shaft[0].nodes)"), "{head}");
    assert!(e.contains("has 100001 nodes (100000 elements), more than the 1001 nodes a shaft may have"), "{head}");
}

#[test]
fn a_billion_rolling_elements_are_refused_at_validation() {
    let model = edited_example("reference-gearbox.toml", "elements = 20", "elements = 1000000000");
    let e = refused(&["check", &model]);
    // The line of the edited key in the edited file (the example's line numbers move when it
    // gains a key above its first bearing).
    let line = std::fs::read_to_string(&model).unwrap().lines().position(|l| l == "elements = 1000000000").unwrap() + 1;
    assert!(
        e.contains("elements must be at most 10000, found 1000000000")
            && e.contains(&format!(".toml:{line}:12 (bearing[0].elements)")),
        "{e}"
    );
}

#[test]
fn housing_requests_beyond_the_budget_are_refused_before_the_work() {
    // 3000 housing modes of the ~14 800-DOF housing: a Krylov subspace as large as the
    // housing, ~12 GiB.
    let model = edited_example("reference-gearbox.toml", "modes = 100 ", "modes = 3000 ");
    let e = refused(&["check", &model, "--max-memory", "8G"]);
    assert!(e.contains("generated housing") && e.contains("3000 modes"), "{e}");
    assert!(e.contains("the limit is 8.0 GiB") && e.contains("--max-memory SIZE overrides"), "{e}");
    // The element size at its lower bound wall/8: ~7e5 DOF.
    let model = edited_example("reference-gearbox.toml", "element_size = 0.0185", "element_size = 0.0025");
    let e = refused(&["check", &model, "--max-memory", "8G"]);
    assert!(e.contains("element_size = 0.0025 m") && e.contains("e5 DOF"), "{e}");
    // `housing modes`: more modes than DOF, and a count beyond the budget.
    // `housing modes` writes gearvib-out/housing-modes by default: into the scratch folder.
    let out = scratch("housing-modes").display().to_string();
    let e = refused(&["housing", "modes", "--count", "100000", "--no-cache", "--out", &out]);
    assert!(e.contains("more modes than the housing"), "{e}");
    let e = refused(&["housing", "modes", "--count", "3000", "--no-cache", "--max-memory", "2G", "--out", &out]);
    assert!(e.contains("3000 modes of the housing") && e.contains("block Lanczos"), "{e}");
}

#[test]
fn a_small_budget_refuses_a_normal_run_clearly() {
    let out = scratch("small-budget").display().to_string();
    let e = refused(&["simulate", &example("reference-gearbox.toml"), "--max-memory", "1M", "--out", &out]);
    assert!(e.contains("would need about") && e.contains("MiB of memory"), "{e}");
    assert!(e.contains("the limit is 1.0 MiB; --max-memory SIZE overrides the limit"), "{e}");
    let e = refused(&["simulate", &example("kahraman-singh.toml"), "--max-memory", "100K", "--out", &out]);
    assert!(e.contains("the time courses of this run (4801 samples × 4 columns"), "{e}");
    // A malformed size is a usage error of the option (clap's exit status 2).
    let bad =
        gearvib_within(&["check", &example("kahraman-singh.toml"), "--max-memory", "12X"], Duration::from_secs(20));
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown unit `X`"));
}

#[test]
fn the_examples_still_fit() {
    for name in ["kahraman-singh.toml", "reference-gearbox.toml", "friswell-5.9.1.toml", "shafts-in-housing.toml"] {
        let out = gearvib_within(&["check", &example(name)], Duration::from_secs(20));
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let out = scratch("kahraman").display().to_string();
    let run = gearvib_within(
        &["simulate", &example("kahraman-singh.toml"), "--t-end", "0.02", "--max-memory", "512M", "--out", &out],
        Duration::from_secs(60),
    );
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(Path::new(&out).join("time_courses.npy").exists());
}
