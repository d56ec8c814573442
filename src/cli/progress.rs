//! Progress of the long steps (condensing the drive with its housing reduction, a simulation,
//! a sweep's points: src/cli/sweep.rs) on stderr.
//!
//! On a terminal: one line rewritten in place, with the elapsed time and, where the step
//! knows how far it is (a simulation: its time reached), the time left at the rate so far.
//! Otherwise (a log file, a test, the Python package in a notebook): nothing while it runs
//! and one line when a stage that took at least [`QUIET_BELOW_S`] ends, so short runs add no
//! output and long ones leave one line per stage in a log.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Stages shorter than this print nothing when stderr is not a terminal, s.
pub const QUIET_BELOW_S: f64 = 2.0;

/// The stage name of building a condensed drive (`Gearbox::from_model`).
pub const CONDENSING: &str = "condensing the drive (modal bases, housing reduction, static state)";

/// The shortest interval between two terminal updates.
const REDRAW: Duration = Duration::from_millis(200);

/// A stage with a known fraction done (see the module docs).
pub struct Stage {
    name: String,
    start: Instant,
    terminal: bool,
    drawn: Option<Instant>,
}

impl Stage {
    pub fn start(name: impl Into<String>) -> Self {
        Self { name: name.into(), start: Instant::now(), terminal: std::io::stderr().is_terminal(), drawn: None }
    }

    /// `fraction` (0 to 1) of the stage is done; `detail` is shown beside it.
    pub fn update(&mut self, fraction: f64, detail: &str) {
        if !self.terminal || self.drawn.is_some_and(|t| t.elapsed() < REDRAW) {
            return;
        }
        self.drawn = Some(Instant::now());
        let elapsed = self.start.elapsed().as_secs_f64();
        let left = if fraction > 0.0 { clock(elapsed * (1.0 - fraction) / fraction) } else { "?".into() };
        let _ = write!(
            std::io::stderr(),
            "\r  {}: {:3.0}% ({detail}), {} elapsed, {left} left   ",
            self.name,
            100.0 * fraction.clamp(0.0, 1.0),
            clock(elapsed)
        );
    }

    /// Ends the stage (see the module docs).
    pub fn finish(self) {
        finish(&self.name, self.start, self.terminal && self.drawn.is_some());
    }
}

/// Runs `step` (one call with no progress of its own: condensing a drive, reducing a housing)
/// as a stage: on a terminal the elapsed time ticks beside `name` while it runs.
pub fn timed<T>(name: &str, step: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    if !std::io::stderr().is_terminal() {
        let value = step();
        finish(name, start, false);
        return value;
    }
    let done = std::sync::atomic::AtomicBool::new(false);
    let drew = std::sync::atomic::AtomicBool::new(false);
    let value = std::thread::scope(|s| {
        s.spawn(|| {
            // Quiet for the first second: most of these steps take less (a cached housing).
            let mut next = Duration::from_secs(1);
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                std::thread::sleep(REDRAW);
                if start.elapsed() >= next {
                    next += Duration::from_secs(1);
                    drew.store(true, std::sync::atomic::Ordering::Relaxed);
                    let _ =
                        write!(std::io::stderr(), "\r  {name}: {} elapsed   ", clock(start.elapsed().as_secs_f64()));
                }
            }
        });
        let value = step();
        done.store(true, std::sync::atomic::Ordering::Relaxed);
        value
    });
    finish(name, start, drew.load(std::sync::atomic::Ordering::Relaxed));
    value
}

fn finish(name: &str, start: Instant, drawn: bool) {
    let elapsed = start.elapsed().as_secs_f64();
    if drawn {
        let _ = writeln!(std::io::stderr(), "\r  {name}: done in {}{:20}", clock(elapsed), "");
    } else if elapsed >= QUIET_BELOW_S {
        let _ = writeln!(std::io::stderr(), "{name}: done in {}", clock(elapsed));
    }
}

/// `h:mm:ss`.
pub fn clock(seconds: f64) -> String {
    let s = if seconds.is_finite() { seconds.max(0.0).round() as u64 } else { 0 };
    format!("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60)
}
