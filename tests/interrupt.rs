//! Ctrl-C in the binary (src/interrupt.rs): `simulate` and `sweep` stop cleanly, write what they
//! finished with `completed: false` in summary.json, and exit with 130 (128 + SIGINT).

use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;

/// Runs gearvib `args`, waits for the line starting with `started` on stdout (or stderr, with
/// `on_stderr`) and `into` more, sends SIGINT and returns the exit code and the time the run
/// took to stop.
fn interrupt(args: &[&str], started: &str, on_stderr: bool, into: Duration) -> (Option<i32>, Duration) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearvib"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run gearvib");
    let (out, err) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let (watched, other): (Box<dyn std::io::Read + Send>, Box<dyn std::io::Read + Send>) =
        if on_stderr { (Box::new(err), Box::new(out)) } else { (Box::new(out), Box::new(err)) };
    let drain = std::thread::spawn(move || std::io::copy(&mut BufReader::new(other), &mut std::io::sink()));
    let mut lines = BufReader::new(watched).lines();
    for line in lines.by_ref() {
        if line.expect("output").starts_with(started) {
            break;
        }
    }
    std::thread::sleep(into);
    let pid = i32::try_from(child.id()).unwrap();
    // SAFETY: a signal to our own child process.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let sent = Instant::now();
    for _ in lines {}
    let status = child.wait().expect("wait");
    let _ = drain.join();
    (status.code(), sent.elapsed())
}

fn summary(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json of the interrupted run");
    serde_json::from_str(&text).unwrap()
}

/// 10 s of simulated time take minutes (the reference gearbox simulates about 0.02–0.1 s per
/// wall second); Ctrl-C after a second keeps what was computed, says so, and can be continued.
#[test]
fn ctrl_c_stops_simulate_with_completed_false() {
    let out = common::scratch("interrupt-simulate");
    let model = format!("{}/examples/reference-gearbox.toml", env!("CARGO_MANIFEST_DIR"));
    let out_arg = out.display().to_string();
    let (code, waited) = interrupt(
        &["simulate", &model, "--t-end", "10", "--out", &out_arg],
        "condensed model",
        false,
        Duration::from_secs(1),
    );
    assert_eq!(code, Some(130));
    // The stop comes after the integrator's step in progress.
    assert!(waited < Duration::from_secs(15), "{waited:?}");
    let s = summary(&out);
    let r = &s["results"];
    assert_eq!(r["completed"], false, "{r}");
    assert_eq!(r["interrupted"], true, "{r}");
    let t = r["t_reached"].as_f64().unwrap();
    assert!(t > 0.0 && t < 10.0, "{t}");
    assert!(r["error"].as_str().unwrap().contains("final_state.npy"), "{r}");
    // What was kept reaches t_reached: the last output sample lies within one output interval
    // of it (40 points per mesh period of about 0.5 ms at 2300 rpm, far below 1 ms).
    let table = std::fs::read_to_string(out.join("time_courses.csv")).unwrap();
    let last: f64 = table.lines().last().unwrap().split(',').next().unwrap().parse().unwrap();
    assert!(last <= t && t - last < 1e-3, "last sample {last}, t_reached {t}");
    assert!(out.join("final_state.npy").is_file());
}

/// An interrupted sweep keeps its finished points (fewer than planned) and says so: Ctrl-C
/// once the first point is reported (stderr, one line per point off a terminal).
#[test]
fn ctrl_c_stops_sweep_with_completed_false() {
    let out = common::scratch("interrupt-sweep");
    let model = format!("{}/examples/reference-gearbox.toml", env!("CARGO_MANIFEST_DIR"));
    let out_arg = out.display().to_string();
    let args = ["sweep", &model, "--param", "rpm", "--from", "1500", "--to", "3000", "--steps", "60", "--threads", "1"];
    let (code, waited) = interrupt(&[&args[..], &["--out", &out_arg]].concat(), "point 1/", true, Duration::ZERO);
    assert_eq!(code, Some(130));
    assert!(waited < Duration::from_secs(15), "{waited:?}");
    let r = summary(&out)["results"].clone();
    assert_eq!(r["completed"], false, "{r}");
    assert_eq!(r["planned_points"], 60, "{r}");
    let points = r["points"].as_u64().unwrap();
    assert!(points > 0 && points < 60, "{r}");
    let rows = std::fs::read_to_string(out.join("sweep.csv")).unwrap().lines().count() as u64;
    assert_eq!(rows, points + 1, "sweep.csv holds the finished points and its header");
}
