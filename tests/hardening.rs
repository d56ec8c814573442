//! Whole-run consistency of output folders, trustworthy restarts, early checks and regime
//! labels from located events (issue 9, items 3, 4, 5 and 7), through the `gearvib` binary on
//! the small Kahraman–Singh drive (m = 2: each run takes milliseconds).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn gearvib(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearvib")).args(args).output().expect("run gearvib")
}

fn model() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/kahraman-singh.toml").display().to_string()
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("hardening").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A refused request: exit code 1, the message, no panic.
fn refused(o: &Output, says: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains(says), "expected `{says}` in: {err}");
    assert!(!err.contains("panicked") && !err.contains("RUST_BACKTRACE"), "{err}");
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}\n{}", stdout(o), stderr(o));
}

/// `simulate` of the Kahraman–Singh drive for `t_end` s into `out`, plus `extra` options.
fn simulate(out: &Path, t_end: &str, extra: &[&str]) -> Output {
    let model = model();
    let mut args = vec!["simulate", model.as_str(), "--t-end", t_end, "--out", s(out)];
    args.extend(extra);
    gearvib(&args)
}

/// Every file under `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files.insert(p.strip_prefix(dir).unwrap().to_path_buf(), std::fs::read(&p).unwrap());
            }
        }
    }
    files
}

/// Names in `dir` that start with `prefix`.
fn beside(dir: &Path, prefix: &str) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(prefix))
        .collect()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A rerun replaces the folder as a whole: the plot of a `--dof` of the first run does not
/// survive a rerun without it, a file the user added is carried over, and nothing of the
/// staging is left beside the folder.
#[test]
fn a_rerun_removes_the_files_of_the_earlier_run() {
    let dir = scratch("stale");
    let out = dir.join("run");
    ok(&simulate(&out, "0.01", &["--dof", "pinion-shaft:1:rz"]));
    assert!(out.join("dofs.png").exists() && out.join("dofs.svg").exists());
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    ok(&simulate(&out, "0.01", &[]));
    assert!(!out.join("dofs.png").exists() && !out.join("dofs.svg").exists(), "stale plots of the first run");
    let header = std::fs::read_to_string(out.join("time_courses.csv")).unwrap();
    assert!(!header.lines().next().unwrap().contains("dof_"), "{header}");
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    let manifest = json(&out.join(".gearvib-run.json"));
    assert_eq!(manifest["complete"], true);
    assert!(!manifest["files"].as_array().unwrap().iter().any(|f| f == "notes.txt" || f == "dofs.png"));
    assert_eq!(beside(&dir, ".run.gearvib-"), Vec::<String>::new(), "no staging folder or lock left");
}

/// A rerun killed (SIGKILL) in the middle of its integration leaves the earlier folder byte for
/// byte; while it runs, a second run into the same folder is refused with its pid; the next
/// run takes the dead run's lock over and removes its staging folder.
#[test]
fn a_killed_rerun_leaves_the_previous_folder_and_concurrent_runs_are_refused() {
    let dir = scratch("killed");
    let out = dir.join("run");
    ok(&simulate(&out, "0.01", &[]));
    let before = snapshot(&out);
    // 100 s of simulated time: several seconds of work at ~20 simulated s per s.
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearvib"))
        .args(["simulate", &model(), "--t-end", "100", "--out", s(&out)])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while beside(&dir, ".run.gearvib-tmp-").is_empty() {
        assert!(started.elapsed() < Duration::from_secs(30), "the rerun never started");
        assert!(child.try_wait().unwrap().is_none(), "the rerun ended before it could be killed");
        std::thread::sleep(Duration::from_millis(10));
    }
    let second = simulate(&out, "0.01", &[]);
    refused(&second, &format!("is being written by another gearvib run (pid {}", child.id()));
    std::thread::sleep(Duration::from_millis(300));
    assert!(child.try_wait().unwrap().is_none(), "still integrating when killed");
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert_eq!(snapshot(&out), before, "the killed rerun changed the earlier folder");
    assert!(!beside(&dir, ".run.gearvib-tmp-").is_empty(), "the killed run left its staging folder");
    ok(&simulate(&out, "0.02", &[]));
    assert_eq!(json(&out.join("summary.json"))["settings"]["t_end"], 0.02);
    assert_eq!(beside(&dir, ".run.gearvib-"), Vec::<String>::new(), "the killed run's staging folder is removed");
}

/// A rerun that fails in the integration (a step limit) keeps the completed earlier results in
/// the folder and puts what it computed beside it, in run.failed; a first run that fails keeps
/// its partial results in its folder.
#[test]
fn a_failed_rerun_leaves_the_previous_results() {
    let dir = scratch("failed");
    let out = dir.join("run");
    ok(&simulate(&out, "0.01", &[]));
    let before = snapshot(&out);
    let o = simulate(&out, "0.05", &["--max-steps", "50"]);
    refused(&o, "the integration stopped early");
    assert!(stderr(&o).contains("keeps the earlier, completed run"), "{}", stderr(&o));
    assert_eq!(snapshot(&out), before);
    let failed = dir.join("run.failed");
    assert_eq!(json(&failed.join("summary.json"))["results"]["completed"], false);
    assert_eq!(json(&failed.join(".gearvib-run.json"))["complete"], false);
    // A failed run may replace a failed one.
    let fresh = dir.join("fresh");
    refused(&simulate(&fresh, "0.05", &["--max-steps", "50"]), "is in");
    refused(&simulate(&fresh, "0.05", &["--max-steps", "60"]), "is in");
    assert_eq!(json(&fresh.join("summary.json"))["results"]["completed"], false);
    assert!(!dir.join("fresh.failed").exists());
    ok(&simulate(&fresh, "0.01", &[]));
    assert_eq!(json(&fresh.join("summary.json"))["results"]["completed"], true);
}

/// `--continue` checks the state against its record: a flipped byte, a state of another model
/// of the same size and another speed are refused by name, and accepted with --force; a
/// continuation that does not reach beyond its start is refused.
#[test]
fn damaged_and_foreign_states_are_refused_unless_forced() {
    let dir = scratch("continue");
    let first = dir.join("first");
    ok(&simulate(&first, "0.01", &[]));
    let next = dir.join("next");
    ok(&simulate(&next, "0.01", &["--continue", s(&first)]));
    assert_eq!(json(&next.join("summary.json"))["settings"]["t_start"], 0.01);

    // One flipped bit in the last value of the state (its NPY data).
    let damaged = dir.join("damaged");
    std::fs::create_dir_all(&damaged).unwrap();
    for f in ["summary.json", "final_state.npy"] {
        std::fs::copy(first.join(f), damaged.join(f)).unwrap();
    }
    let mut bytes = std::fs::read(damaged.join("final_state.npy")).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0x01;
    std::fs::write(damaged.join("final_state.npy"), &bytes).unwrap();
    let o = simulate(&dir.join("x"), "0.01", &["--continue", s(&damaged)]);
    refused(&o, "checksum mismatch");
    assert!(!stdout(&o).contains("condensed model"), "refused before any work: {}", stdout(&o));
    let o = simulate(&dir.join("x"), "0.01", &["--continue", s(&damaged), "--force"]);
    ok(&o);
    assert!(stdout(&o).contains("warning") && stdout(&o).contains("checksum mismatch"), "{}", stdout(&o));

    // Another model of the same size: another mesh damping.
    let foreign = ["--set", "mesh.G.damping=3000"];
    let o = simulate(&dir.join("y"), "0.01", &[&foreign[..], &["--continue", s(&first)]].concat());
    refused(&o, "the model differs");
    let o = simulate(&dir.join("y"), "0.01", &[&foreign[..], &["--continue", s(&first), "--force"]].concat());
    ok(&o);
    assert!(stdout(&o).contains("the model differs"), "{}", stdout(&o));
    // Another speed.
    refused(&simulate(&dir.join("z"), "0.01", &["--rpm", "900", "--continue", s(&first)]), "the speed differs");

    // Nothing to simulate: 1e-30 s after t = 0.01 s is t = 0.01 s in floating point.
    let o = simulate(&dir.join("w"), "1e-30", &["--continue", s(&first)]);
    refused(&o, "does not reach beyond the start");
    assert!(!dir.join("w").exists());
    // A record that was removed: refused, unless forced.
    let bare = dir.join("bare");
    std::fs::create_dir_all(&bare).unwrap();
    let mut summary = json(&first.join("summary.json"));
    summary["results"].as_object_mut().unwrap().remove("restart");
    std::fs::write(bare.join("summary.json"), summary.to_string()).unwrap();
    std::fs::copy(first.join("final_state.npy"), bare.join("final_state.npy")).unwrap();
    refused(&simulate(&dir.join("v"), "0.01", &["--continue", s(&bare)]), "has no restart record");
    ok(&simulate(&dir.join("v"), "0.01", &["--continue", s(&bare), "--force"]));
}

/// A bad `--out` (a file, /dev/null, below a file, an unwritable folder, a folder of other
/// things) is reported before any work, by what is wrong with it; so is a bad option of
/// `demo` before its first part.
#[test]
fn bad_output_folders_and_options_are_reported_before_any_work() {
    let dir = scratch("out");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let below = file.join("sub");
    for (out, says) in
        [(&file, "not a directory"), (&PathBuf::from("/dev/null"), "not a directory"), (&below, "not a directory")]
    {
        let o = simulate(out, "0.01", &[]);
        refused(&o, says);
        assert!(!stderr(&o).contains("File exists"), "{}", stderr(&o));
        assert!(stdout(&o).is_empty(), "no work before the check: {}", stdout(&o));
        let o = gearvib(&[
            "sweep",
            &model(),
            "--param",
            "rpm",
            "--from",
            "700",
            "--to",
            "800",
            "--steps",
            "2",
            "--out",
            s(out),
        ]);
        refused(&o, says);
        assert!(stdout(&o).is_empty(), "{}", stdout(&o));
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");

    let others = dir.join("others");
    std::fs::create_dir_all(&others).unwrap();
    std::fs::write(others.join("thesis.tex"), "keep").unwrap();
    refused(&simulate(&others, "0.01", &[]), "holds no gearvib results");
    assert_eq!(std::fs::read_to_string(others.join("thesis.tex")).unwrap(), "keep");

    let o = gearvib(&["demo", "--damping-t-end=-1", "--no-cache", "--out", s(&dir.join("demo"))]);
    refused(&o, "--damping-t-end must be a positive time in s, got -1");
    assert!(stdout(&o).is_empty(), "no part ran: {}", stdout(&o));
    let o = gearvib(&["demo", "--no-cache", "--out", "/dev/null"]);
    refused(&o, "/dev/null: not a directory");
    assert!(stdout(&o).is_empty(), "{}", stdout(&o));

    // Unwritable: read-only permission bits, which do not stop root (CAP_DAC_OVERRIDE).
    use std::os::unix::fs::PermissionsExt;
    let locked = dir.join("read-only");
    std::fs::create_dir_all(&locked).unwrap();
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
    let privileged = std::fs::write(locked.join("probe"), "").is_ok();
    if privileged {
        eprintln!("skipped the unwritable-folder case: this test runs with privileges that ignore permission bits");
        let _ = std::fs::remove_file(locked.join("probe"));
    } else {
        for out in [locked.clone(), locked.join("inside")] {
            let o = simulate(&out, "0.01", &[]);
            refused(&o, "not writable");
            assert!(stdout(&o).is_empty(), "{}", stdout(&o));
        }
    }
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// The drive with a free idler (no load, no coupling) meshing with the wheel at its own mesh F:
/// the idler is knocked off the wheel at the start and then floats inside the backlash. Its
/// regime over the second half is "no contact", not "mesh interruption", and every mesh's
/// label agrees with the located switches and the contact state in the same summary.
#[test]
fn a_mesh_that_never_touches_is_labelled_by_its_events() {
    let dir = scratch("idler");
    let text = std::fs::read_to_string(model()).unwrap();
    let at = text.find("[[coupling]]").unwrap();
    let idler = r#"
[[shaft]]
name = "idler-shaft"
axis = [0.36, 0.0]
nodes = [0.0, 0.03, 0.06]
material = "steel"

[[shaft.section]]
from = 0
to = 2
outer_diameter = 0.06

[[shaft.gear]]
name = "idler"
node = 1
teeth = 30
normal_module = 0.004
face_width = 0.02
mass = 20.0
polar_inertia = 0.09940072549336448
diametral_inertia = 0.05

[[bearing]]
name = "idler-0"
inner = "idler-shaft:0"
kind = "linear"
kxx = 1e10
kyy = 1e10
kzz = 1e10

[[bearing]]
name = "idler-2"
inner = "idler-shaft:2"
kind = "linear"
kxx = 1e10
kyy = 1e10

[[mesh]]
name = "F"
driving = "wheel"
driven = "idler"
backlash = 40e-6
mean_stiffness = 103491422.64462928
damping = 3294.2342963010524
damping_mode = "always"
"#;
    let file = dir.join("idler.toml");
    std::fs::write(&file, format!("{}{idler}{}", &text[..at], &text[at..])).unwrap();
    let out = dir.join("run");
    ok(&gearvib(&["simulate", s(&file), "--t-end", "0.05", "--out", s(&out)]));
    let summary = json(&out.join("summary.json"));
    let meshes = summary["results"]["meshes"].as_array().unwrap();
    let f = meshes.iter().find(|m| m["mesh"] == "F").unwrap();
    assert!(f["gd_max_second_half_m"].as_f64().unwrap() < 0.0, "F floats in the backlash: {f}");
    assert_eq!(f["regime"], "no contact (the flanks never touched)", "{f}");
    let g = meshes.iter().find(|m| m["mesh"] == "G").unwrap();
    assert_eq!(g["regime"], "mesh interruption (single-sided impacts)", "{g}");
    let mut total = 0;
    for m in meshes {
        let h = &m["second_half"];
        let n = |k: &str| h[k].as_u64().unwrap();
        let (fm, fl, bm, bl) =
            (n("front_contact_made"), n("front_contact_lost"), n("back_contact_made"), n("back_contact_lost"));
        let start = h["contact_at_start"].as_str().unwrap();
        // The flanks seen: the state at the half, and every state a located switch led to.
        let front = start == "front" || fm > 0;
        let back = start == "back" || bm > 0;
        // Free flight: at the half, or after a flank let go (when only one flank is ever
        // seen; with both, the label does not depend on it).
        let free = start == "none" || fl > 0 || bl > 0;
        let expected = match (front, back, free) {
            (true, true, _) => "inverse mesh (double-sided impacts)",
            (true, false, true) => "mesh interruption (single-sided impacts)",
            (true, false, false) => "constant mesh",
            (false, true, true) => "back-flank impacts only (single-sided impacts on the back flanks)",
            (false, true, false) => "constant back-flank mesh",
            (false, false, _) => "no contact (the flanks never touched)",
        };
        assert_eq!(m["regime"], expected, "{m}");
        // Whole-run entries are switches too: each counts a located change of regime.
        let entries: u64 =
            ["entries_normal", "entries_interruption", "entries_inverse"].iter().map(|k| m[k].as_u64().unwrap()).sum();
        assert!(entries >= fm + bm, "{m}");
        total += entries;
    }
    assert!(total <= summary["results"]["mesh_switches"].as_u64().unwrap(), "{summary}");
}

/// `sweep` keeps writing its folder in place, under the same lock: a folder being written by
/// another run is refused, and the temporary files a killed sweep left (in the folder and in
/// points/) are removed while its finished points stay.
#[test]
fn a_sweep_is_locked_and_removes_what_a_killed_sweep_left() {
    let dir = scratch("sweep");
    let out = dir.join("sweep");
    let model = model();
    let sweep = |extra: &[&str]| {
        let mut args = vec!["sweep", model.as_str(), "--param", "rpm", "--from", "700", "--to", "800", "--steps", "2"];
        args.extend(["--transient", "10", "--record", "8", "--max-period", "4", "--threads", "1", "--out", s(&out)]);
        args.extend(extra);
        gearvib(&args)
    };
    ok(&sweep(&[]));
    let table = std::fs::read(out.join("sweep.csv")).unwrap();
    // What `kill -9` during atomic writes leaves: temporaries of a dead process (pids above the
    // kernel's limit of 2^22 are never alive).
    let stale =
        [out.join(".sweep.csv.4999999.3.tmp.csv"), out.join("points").join(".row-000001.json.4999999.0.tmp.json")];
    for f in &stale {
        std::fs::write(f, "partial").unwrap();
    }
    ok(&sweep(&["--resume"]));
    for f in &stale {
        assert!(!f.exists(), "{} left", f.display());
    }
    assert_eq!(std::fs::read(out.join("sweep.csv")).unwrap(), table, "the finished points are kept");
    // A run that replaces its folder does not replace a sweep's.
    refused(&simulate(&out, "0.01", &[]), "holds results written in place (a sweep");
    assert_eq!(std::fs::read(out.join("sweep.csv")).unwrap(), table);
    // A second sweep into a folder that a sweep is writing is refused.
    let long = dir.join("long");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearvib"))
        .args(["sweep", &model, "--param", "rpm", "--from", "700", "--to", "900", "--steps", "400"])
        .args(["--threads", "1", "--out", s(&long)])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while !long.join("sweep.json").exists() {
        assert!(started.elapsed() < Duration::from_secs(30), "the sweep never started");
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended early");
        std::thread::sleep(Duration::from_millis(10));
    }
    let o = gearvib(&[
        "sweep",
        &model,
        "--param",
        "rpm",
        "--from",
        "700",
        "--to",
        "900",
        "--steps",
        "400",
        "--resume",
        "--out",
        s(&long),
    ]);
    assert!(child.try_wait().unwrap().is_none(), "the first sweep still runs");
    child.kill().unwrap();
    child.wait().unwrap();
    refused(&o, &format!("is being written by another gearvib run (pid {}", child.id()));
}

/// No number in `text` is written out in hundreds of digits (issue 9, item 6): a run of more
/// than 20 digits is what `{}` makes of 1e308.
fn short_numbers(text: &str) {
    let mut run = 0;
    for c in text.chars() {
        run = if c.is_ascii_digit() { run + 1 } else { 0 };
        assert!(run <= 20, "a number in long form: {text}");
    }
}

/// Options far outside their range are echoed in short form, as given (issue 9, item 6).
#[test]
fn huge_and_tiny_option_values_are_echoed_short() {
    let dir = scratch("short-options");
    let model = model();
    let cases: [(Vec<&str>, &str); 4] = [
        (vec!["campbell", &model, "--max-frequency=-1e308"], "--max-frequency must be positive, got -1e308"),
        (vec!["stiffness", &model, "--periods", "1e308", "--out", s(&dir)], "got 1e308"),
        (
            vec![
                "sweep",
                &model,
                "--param",
                "rpm",
                "--from",
                "700",
                "--to",
                "800",
                "--steps",
                "2",
                "--period-tolerance",
                "1e308",
                "--out",
                s(&dir),
            ],
            "--period-tolerance must lie in (0, 1), got 1e308",
        ),
        (vec!["simulate", &model, "--atol=-1e-300", "--out", s(&dir)], "got -1e-300"),
    ];
    for (args, says) in cases {
        let o = gearvib(&args);
        refused(&o, says);
        short_numbers(&stderr(&o));
    }
}

/// The Kahraman–Singh drive as helical gears (β = 0.3 rad, centre distance widened to their
/// transverse module) whose pinion shaft sits on two radial ball bearings (contact angle 0)
/// and nothing else axially, with 12 modes per shaft: the mesh's axial force has no support,
/// so there is no static state, and Newton drifts the pinion shaft along its axis.
fn helical_pinion_without_axial_support() -> String {
    let text = std::fs::read_to_string(model()).unwrap();
    let rolling = |name: &str, node: &str| {
        format!(
            "[[bearing]]\nname = \"{name}\"\ninner = \"{node}\"\nkind = \"rolling\"\nelements = 12\nelement = \"ball\"\n\
             contact_stiffness = 1e10\nclearance = 1e-5\ncontact_angle = 0.0\npitch_diameter = 0.09\n\
             element_diameter = 0.012\ndamping_factor = 1e-5\n\n"
        )
    };
    let (a, b) =
        (text.find("[[bearing]]\nname = \"pinion-0\"").unwrap(), text.find("[[bearing]]\nname = \"wheel-0\"").unwrap());
    let text = format!(
        "{}{}{}{}",
        &text[..a],
        rolling("pinion-0", "pinion-shaft:0"),
        rolling("pinion-2", "pinion-shaft:2"),
        &text[b..]
    );
    let replaced = [
        ("modes = 1\n", "modes = 12\n"),
        ("name = \"pinion\"\n", "name = \"pinion\"\nhelix_angle = 0.3\nhand = \"right\"\n"),
        ("name = \"wheel\"\n", "name = \"wheel\"\nhelix_angle = 0.3\nhand = \"left\"\n"),
        ("axis = [0.18, 0.0]", "axis = [0.18842, 0.0]"),
    ];
    replaced.iter().fold(text, |t, (from, to)| {
        assert!(t.contains(from), "{from}");
        t.replacen(from, to, 1)
    })
}

/// A static state that does not converge names the iterations, the residual in short form,
/// where it sits and the keys at fault; non-finite matrices name the element and the key
/// (issue 9, item 6).
#[test]
fn numerical_failures_name_the_keys_behind_them() {
    let dir = scratch("numerical-failures");
    // The helical pinion on radial ball bearings is refused before Newton: nothing holds it
    // axially (the check of `Gearbox::from_model`), and the message names the shaft, the mesh
    // and the bearings that could locate it.
    let file = dir.join("helical.toml");
    std::fs::write(&file, helical_pinion_without_axial_support()).unwrap();
    let o = gearvib(&["simulate", s(&file), "--t-end", "0.001", "--out", s(&dir.join("out"))]);
    refused(&o, "shaft `pinion-shaft` is axially free, but helical mesh `G` loads it axially");
    let err = stderr(&o);
    assert!(err.contains("pinion-0, pinion-2") && err.contains("axial = \"locating\""), "{err}");

    // A pinion whose linear bearings hold it only axially: a combined translation and rotation
    // meets no stiffness while the coupling torque loads it, so Newton cannot converge.
    let text = std::fs::read_to_string(model()).unwrap();
    let (a, b) =
        (text.find("[[bearing]]\nname = \"pinion-0\"").unwrap(), text.find("[[bearing]]\nname = \"wheel-0\"").unwrap());
    let radially_free = text[a..b].replace("kxx = 1e10\nkyy = 1e10\n", "kxx = 0.0\nkyy = 0.0\n");
    assert_eq!(radially_free.matches("kxx = 0.0").count(), 2, "both pinion bearings");
    let text = format!("{}{}{}", &text[..a], radially_free, &text[b..]).replacen("modes = 1\n", "modes = 12\n", 1);
    let file = dir.join("radially-free.toml");
    std::fs::write(&file, text).unwrap();
    let o = gearvib(&["simulate", s(&file), "--t-end", "0.001", "--out", s(&dir.join("out"))]);
    refused(&o, "the static state did not converge: residual ‖R‖ = ");
    let err = stderr(&o);
    for says in [
        "Newton iterations",
        "the residual is largest in mode",
        "of `pinion-shaft`",
        "a rigid-body mode: only the couplings hold it",
        "operating.load_twist = 0.25 rad",
    ] {
        assert!(err.contains(says), "expected `{says}` in: {err}");
    }
    short_numbers(&err);

    let rotor = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/friswell-5.9.1.toml");
    let text = std::fs::read_to_string(rotor).unwrap().replace("youngs_modulus = 211e9", "youngs_modulus = 1e-300");
    let file = dir.join("soft.toml");
    std::fs::write(&file, text).unwrap();
    // `modes` writes gearvib-out/modes by default: into the scratch folder, not the repository.
    let out = dir.join("out");
    for args in [vec!["modes", s(&file), "--out", s(&out)], vec!["modes", s(&file), "--uncoupled", "--out", s(&out)]] {
        let o = gearvib(&args);
        refused(&o, "matrices of `rotor` contain non-finite entries: beam element 0 of shaft `rotor`");
        let err = stderr(&o);
        assert!(err.contains("youngs_modulus = 1e-300") && err.contains("material `steel`"), "{err}");
        short_numbers(&err);
    }
}

/// A negative number is an option's value, not a flag (issue 10: `--rpm -100` was read as an
/// unknown flag): the value reaches the option's own check, which names it.
#[test]
fn negative_numbers_are_option_values() {
    let o = gearvib(&["simulate", &model(), "--rpm", "-800", "--t-end", "0.001"]);
    refused(&o, "--rpm must be positive, got -800");
    assert!(!stderr(&o).contains("unexpected argument"), "{}", stderr(&o));
    // A range that starts with a negative number, too (clap alone reads `-100:0:3` as a flag).
    let rotor = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/friswell-5.9.1.toml");
    let o = gearvib(&["campbell", s(&rotor), "--rpm", "-100:0:3"]);
    let err = stderr(&o);
    // A value refused by its parser: clap's usage error (exit status 2) naming the value.
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("invalid value '-100:0:3' for '--rpm <RPM>'") && err.contains("non-negative"), "{err}");
    assert!(!err.contains("unexpected argument"), "{err}");
}
