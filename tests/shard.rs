//! Sharded sweeps and maps (`--shard K/N`, `gearvib merge`; issue 11's Must show, without
//! Slurm: the shards run here as plain processes one after another, as array tasks would on
//! a cluster). The merged folder must be the single-machine run's, byte for byte in every
//! deterministic file; an incomplete folder, shards of different models or settings and
//! out-of-range shards must be refused with the shard named, writing nothing; and the rerun
//! command that merge prints must complete the result.
//!
//! The model is the Kahraman–Singh pair of examples/kahraman-singh.toml: between 700 and 900
//! rpm at these lengths its points have periods 1 and 4, so rows and chains differ and a row
//! or chain in the wrong place would show.

mod common;

use common::{gearvib, gearvib_ok as run, scratch};
use std::path::{Path, PathBuf};

fn model() -> String {
    format!("{}/examples/kahraman-singh.toml", env!("CARGO_MANIFEST_DIR"))
}

const POINT: [&str; 7] = ["--transient", "100", "--record", "32", "--max-period", "8", "--no-cache"];

fn sweep_args(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = ["sweep", &model(), "--param", "rpm", "--from", "700", "--to", "900", "--steps", "5"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    // Both directions, each split in two: four chains of 2 or 3 points.
    a.extend(["--direction", "both", "--chains", "2", "--out", out.to_str().unwrap()].iter().map(|s| s.to_string()));
    a.extend(POINT.iter().chain(extra).map(|s| s.to_string()));
    a
}

fn map_args(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = ["map", &model(), "--x", "rpm:700:900:3", "--y", "mesh.G.damping:300:400:4"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    a.extend(["--out", out.to_str().unwrap()].iter().map(|s| s.to_string()));
    a.extend(POINT.iter().chain(extra).map(|s| s.to_string()));
    a
}

/// Runs `args`, which must fail with exit status 1 (2: refused by the argument parser); its
/// stderr.
fn refused(args: &[String]) -> String {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = gearvib(&a);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(matches!(o.status.code(), Some(1 | 2)), "{args:?} did not fail: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

fn merge(dir: &Path) -> Vec<String> {
    vec!["merge".into(), dir.to_str().unwrap().into()]
}

/// Every file of `dir` and below (relative paths), sorted.
fn tree(dir: &Path) -> Vec<PathBuf> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push(p.strip_prefix(root).unwrap().to_path_buf());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// The contents of every file of `dir` (to see that a refusal changed nothing).
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    tree(dir).into_iter().map(|f| (f.clone(), std::fs::read(dir.join(&f)).unwrap())).collect()
}

/// summary.json without what differs between any two runs (wall times, threads, the --out
/// and --shard options) and the merge's own note.
fn summary(dir: &Path) -> serde_json::Value {
    let mut s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in ["options", "threads", "merged"] {
        s["settings"].as_object_mut().unwrap().remove(key);
    }
    for key in ["wall_seconds", "points_per_minute"] {
        s["results"].as_object_mut().unwrap().remove(key);
    }
    s["units"].as_object_mut().unwrap().remove("shards");
    s
}

/// The deterministic files of a single run and a merged one are the same bytes, and the
/// merged folder has every file the single run has (the points' files differ only in their
/// wall times, so those are compared through the tables they make).
fn assert_same_run(single: &Path, merged: &Path, files: &[&str]) {
    for f in files {
        let (a, b) = (std::fs::read(single.join(f)).unwrap(), std::fs::read(merged.join(f)));
        assert!(b.as_ref().is_ok_and(|b| *b == a), "{f} of the merged folder differs from the single run's");
    }
    let single_files = tree(single);
    let merged_files: Vec<PathBuf> = tree(merged).into_iter().filter(|f| !f.starts_with("shards")).collect();
    assert_eq!(single_files, merged_files, "the merged folder has other files than the single run");
    assert_eq!(summary(single), summary(merged), "summary.json differs beyond wall times and options");
}

#[test]
fn a_merged_sharded_sweep_is_the_single_run() {
    let dir = scratch("shard-sweep");
    let (single, sharded) = (dir.join("single"), dir.join("sharded"));
    run(&sweep_args(&single, &["--threads", "2"]));
    // Four chains in three shards: 1, 1 and 2 chains.
    for k in 1..=3 {
        let said = run(&sweep_args(&sharded, &["--shard", &format!("{k}/3"), "--threads", "1"]));
        assert!(said.contains(&format!("shards/{k}")), "{said}");
    }
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sharded.join("shards/3/shard.json")).unwrap()).unwrap();
    let chains: Vec<u64> = record["units"].as_array().unwrap().iter().map(|u| u["index"].as_u64().unwrap()).collect();
    assert_eq!(chains, [2, 3], "shard 3 of 3 has the last two of four chains");
    // A shard's own folder is a sweep folder of its points: the single run's rows.
    let table = |d: &Path| std::fs::read_to_string(d.join("sweep.csv")).unwrap();
    let single_table = table(&single);
    let lines: Vec<&str> = single_table.lines().collect();
    let shard1 = table(&sharded.join("shards/1"));
    assert_eq!(shard1.lines().collect::<Vec<_>>(), lines[..3], "shard 1 holds the first chain (up, 3 points)");
    let said = run(&merge(&sharded));
    assert!(said.contains("merged 3 shards: 10 points"), "{said}");
    let files = ["sweep.csv", "sweep.json", "extrema.npy", "extrema.csv", "poincare.npy", "poincare.csv"];
    let plots = ["bifurcation.png", "bifurcation.svg", "model.toml"];
    assert_same_run(&single, &sharded, &[&files[..], &plots[..]].concat());
    // Merging again writes the same files.
    run(&merge(&sharded));
    assert_eq!(table(&sharded), single_table);
}

#[test]
fn a_merged_sharded_map_is_the_single_run_and_a_shard_resumes() {
    let dir = scratch("shard-map");
    let (single, sharded) = (dir.join("single"), dir.join("sharded"));
    run(&map_args(&single, &["--threads", "2"]));
    for k in 1..=3 {
        run(&map_args(&sharded, &["--shard", &format!("{k}/3"), "--threads", "2"]));
    }
    // Four rows in three shards: 1, 1 and 2 rows. Shard 3 interrupted after the fact (its
    // second row lost its last point): --resume finishes it.
    std::fs::remove_file(sharded.join("shards/3/rows/row-0003/points/row-000002.json")).unwrap();
    let said = run(&map_args(&sharded, &["--shard", "3/3", "--resume"]));
    assert!(said.contains("5 finished before"), "{said}");
    run(&merge(&sharded));
    let mut files = vec!["map.csv".to_string(), "map.json".into(), "model.toml".into()];
    for plot in ["regime_G", "motion_G"] {
        files.extend([format!("{plot}.png"), format!("{plot}.svg")]);
    }
    for r in 0..4 {
        files.extend([format!("rows/row-{r:04}/sweep.csv"), format!("rows/row-{r:04}/sweep.json")]);
    }
    let files: Vec<&str> = files.iter().map(String::as_str).collect();
    assert_same_run(&single, &sharded, &files);
    let table = std::fs::read_to_string(single.join("map.csv")).unwrap();
    let periods: std::collections::BTreeSet<&str> =
        table.lines().skip(1).map(|l| l.split(',').nth(8).unwrap_or_default()).collect();
    assert!(periods.len() >= 2, "the map has one kind of point only: {periods:?}");
}

#[test]
fn bad_shards_and_incomplete_or_mixed_folders_are_refused_and_nothing_is_written() {
    let dir = scratch("shard-bad");
    let out = dir.join("map");
    // Out of range, or more shards than rows (a chain is never split): before any work.
    for (shard, expected) in [
        ("0/4", "between 1 and N = 4"),
        ("5/4", "between 1 and N = 4"),
        ("1/0", "at least 1"),
        ("2", "expected K/N"),
        ("1/5", "4 rows but 5 shards"),
    ] {
        let err = refused(&map_args(&out, &["--shard", shard]));
        assert!(err.contains(expected), "--shard {shard}: {err}");
        assert!(!out.exists(), "--shard {shard} wrote {}", out.display());
    }
    let err = refused(&sweep_args(&out, &["--shard", "1/5"]));
    assert!(err.contains("4 chains but 5 shards") && err.contains("--chains"), "{err}");
    assert!(!out.exists());
    let err = refused(&merge(&out));
    assert!(err.contains("no shards/ folder"), "{err}");

    // Shards 1 and 3 of 4 run, shard 2 killed after its first point, shard 4 never started.
    for k in [1, 2, 3] {
        run(&map_args(&out, &["--shard", &format!("{k}/4")]));
    }
    for c in [1, 2] {
        std::fs::remove_file(out.join(format!("shards/2/rows/row-0001/points/row-{c:06}.json"))).unwrap();
    }
    let before = snapshot(&out);
    let err = refused(&merge(&out));
    assert!(err.contains("nothing was written"), "{err}");
    assert!(err.contains("shard 2/4 is incomplete: 2 of its 3 points missing (row:col 1:1, 1:2)"), "{err}");
    assert!(err.contains("shard 4/4 has not run"), "{err}");
    assert!(!err.contains("shard 1/4") && !err.contains("shard 3/4"), "{err}");
    assert_eq!(snapshot(&out), before, "a refused merge changed the folder");
    let err = refused(&["merge".into(), "--check".into(), out.to_str().unwrap().into()]);
    assert!(err.contains("shard 2/4 is incomplete"), "{err}");

    // The rerun commands merge names complete the map.
    for line in err.lines().filter(|l| l.contains("rerun it with: ")) {
        let command = line.split("rerun it with: ").nth(1).unwrap();
        let o = std::process::Command::new("sh").arg("-c").arg(command).output().unwrap();
        assert!(o.status.success(), "{command}: {}", String::from_utf8_lossy(&o.stderr));
    }
    run(&merge(&out));
    let single = dir.join("single");
    run(&map_args(&single, &[]));
    assert_eq!(std::fs::read(out.join("map.csv")).unwrap(), std::fs::read(single.join("map.csv")).unwrap());

    // Shards that disagree: shard 3 rerun with another setting (a different request hash),
    // then with the same model in another text (a different model.toml, same request).
    let mixed = dir.join("mixed");
    for k in [1, 2] {
        run(&map_args(&mixed, &["--shard", &format!("{k}/3")]));
    }
    run(&map_args(&mixed, &["--shard", "3/3", "--set", "mesh.G.backlash=1.2e-4"]));
    let before = snapshot(&mixed);
    let err = refused(&merge(&mixed));
    assert!(err.contains("not of one run") && err.contains("shard 3"), "{err}");
    assert_eq!(snapshot(&mixed), before, "a refused merge changed the folder");
    std::fs::remove_dir_all(mixed.join("shards/3")).unwrap();
    let text = std::fs::read_to_string(model()).unwrap() + "\n# the same drive, another file\n";
    let copy = dir.join("copy.toml");
    std::fs::write(&copy, text).unwrap();
    let mut args = map_args(&mixed, &["--shard", "3/3"]);
    args[1] = copy.to_str().unwrap().into();
    run(&args);
    let before = snapshot(&mixed);
    let err = refused(&merge(&mixed));
    assert!(err.contains("disagree on the model") && err.contains("shard 3/3"), "{err}");
    assert_eq!(snapshot(&mixed), before);

    // A merge into a folder that holds another run.
    let other = dir.join("other");
    run(&map_args(&other, &["--set", "mesh.G.backlash=1.2e-4"]));
    for k in 1..=2 {
        run(&map_args(&other, &["--shard", &format!("{k}/2")]));
    }
    let before = snapshot(&other);
    let err = refused(&merge(&other));
    assert!(err.contains("already holds a map of another model or other settings"), "{err}");
    assert_eq!(snapshot(&other), before);
}

/// `gearvib slurm` checks the request as the command would and writes the job scripts: one
/// array task per shard with `--shard "$SLURM_ARRAY_TASK_ID/N" --resume`, every option given
/// passed on, the model copied; the merge and report jobs and submit.sh with their
/// dependencies. (Submitting them is scripts/ci-slurm.sh's part, on a real Slurm.)
#[test]
fn slurm_writes_the_job_scripts_of_the_request() {
    let dir = scratch("shard-slurm");
    let out = dir.join("run");
    let mut args = map_args(&out, &["--shards", "4", "--time", "0:30:00", "--mem", "2G", "--cpus-per-task", "2"]);
    args.insert(0, "slurm".into());
    args.extend(["--set".into(), "mesh.G.backlash=1.2e-4".into(), "--sbatch=--qos=short".into()]);
    let said = run(&args);
    assert!(said.contains("submit with: bash ") && said.contains("submit.sh"), "{said}");
    let slurm = out.join("slurm");
    let array = std::fs::read_to_string(slurm.join("array.sbatch")).unwrap();
    for expected in [
        "#SBATCH --array=1-4",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --time=0:30:00",
        "#SBATCH --mem=2G",
        "#SBATCH --qos=short",
        "--x=rpm:700:900:3",
        "--y=mesh.G.damping:300:400:4",
        "--transient=100",
        "--no-cache",
        "--set=mesh.G.backlash=1.2e-4",
        "--shard \"${SLURM_ARRAY_TASK_ID}/4\" --resume",
        &format!("{} --x", slurm.join("model.toml").display()),
        &format!("--out {}", out.display()),
        concat!("'gearvib ", env!("CARGO_PKG_VERSION"), "'"),
    ] {
        assert!(array.contains(expected), "`{expected}` not in array.sbatch:\n{array}");
    }
    assert!(!array.contains("--shards") && !array.contains("--mem=2G --"), "{array}");
    assert_eq!(std::fs::read(slurm.join("model.toml")).unwrap(), std::fs::read(model()).unwrap());
    let submit = std::fs::read_to_string(slurm.join("submit.sh")).unwrap();
    assert!(submit.contains("--dependency=afterok:") && submit.contains("--dependency=afterany:"), "{submit}");
    let report = std::fs::read_to_string(slurm.join("report.sbatch")).unwrap();
    assert!(report.contains("merge --check") && report.contains("scancel"), "{report}");
    let version = std::fs::read_to_string(slurm.join("version.txt")).unwrap();
    assert!(version.starts_with(concat!("gearvib ", env!("CARGO_PKG_VERSION"), "\nbinary /")), "{version}");
    // The scripts run without Slurm too (array tasks as plain processes, as `sbatch` would run
    // them with SLURM_ARRAY_TASK_ID set): the merge job's result is the single run's.
    let bash = |script: &str, task: Option<usize>| {
        let mut c = std::process::Command::new("bash");
        c.arg(slurm.join(script)).env_remove("SLURM_CPUS_PER_TASK");
        if let Some(k) = task {
            c.env("SLURM_ARRAY_TASK_ID", k.to_string());
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{script}: {}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    for k in 1..=4 {
        assert!(bash("array.sbatch", Some(k)).contains(&format!("shard {k}/4")));
    }
    bash("merge.sbatch", None);
    bash("report.sbatch", None);
    assert!(std::fs::read_to_string(slurm.join("report.txt"))
        .unwrap()
        .contains("all 4 shards of the map are complete"));
    let single = dir.join("single");
    run(&map_args(&single, &["--set", "mesh.G.backlash=1.2e-4"]));
    assert_eq!(std::fs::read(out.join("map.csv")).unwrap(), std::fs::read(single.join("map.csv")).unwrap());
    // The same command again is fine; another request into the same folder is not.
    run(&args);
    let other: Vec<String> = args.iter().map(|a| if a == "32" { "64".to_string() } else { a.clone() }).collect();
    let err = refused(&other);
    assert!(err.contains("holds job scripts of another request"), "{err}");
    // Bad requests are refused before anything is written.
    let fresh = dir.join("fresh");
    for (extra, expected) in
        [(&["--shards", "5"][..], "4 rows but 5 shards"), (&["--shards", "2", "--shard", "1/2"][..], "its --shard")]
    {
        let mut a = map_args(&fresh, extra);
        a.insert(0, "slurm".into());
        let err = refused(&a);
        assert!(err.contains(expected), "{extra:?}: {err}");
        assert!(!fresh.exists());
    }
}

/// Inside a Slurm job (SLURM_CPUS_PER_TASK set) a run without --threads uses that many
/// threads; --threads still wins; the table is the same either way.
#[test]
fn threads_follow_slurm_cpus_per_task() {
    let dir = scratch("shard-threads");
    let threads = |name: &str, env: Option<&str>, extra: &[&str]| {
        let out = dir.join(name);
        let args = map_args(&out, extra);
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_gearvib"));
        c.args(&args).env_remove("SLURM_CPUS_PER_TASK");
        if let Some(n) = env {
            c.env("SLURM_CPUS_PER_TASK", n);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        (s["settings"]["threads"].as_u64().unwrap(), std::fs::read(out.join("map.csv")).unwrap())
    };
    let (three, table) = threads("env", Some("3"), &[]);
    assert_eq!(three, 3);
    let (one, same) = threads("given", Some("3"), &["--threads", "1"]);
    assert_eq!(one, 1);
    assert_eq!(table, same);
}
