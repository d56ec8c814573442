//! Progress of the long steps (condensing the drive with its housing reduction, a simulation,
//! a sweep's points: src/cli/sweep.rs) on stderr.
//!
//! On a terminal: one line rewritten in place, with the elapsed time and, where the step
//! knows how far it is (a simulation: its time reached; a housing reduction: its converged
//! modes, [`housing_observer`]), the time left at the rate so far.
//! Otherwise (a log file, a test, the Python package in a notebook): nothing while it runs
//! and one line when a stage that took at least [`QUIET_BELOW_S`] ends, so short runs add no
//! output and long ones leave one line per stage in a log.
//!
//! In-process (the Python package, [`super::run_from`]) every stage also publishes how far it
//! is ([`latest`]), which the package polls to draw its own progress bars.

use gearvib::modal::sparse::{LanczosPhase, LanczosProgress};
use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Stages shorter than this print nothing when stderr is not a terminal, s.
pub const QUIET_BELOW_S: f64 = 2.0;

/// The stage name of building a condensed drive (`Gearbox::from_model`).
pub const CONDENSING: &str = "condensing the drive (modal bases, housing reduction, static state)";

/// The shortest interval between two terminal updates.
const REDRAW: Duration = Duration::from_millis(200);

/// The shortest interval between two published states ([`latest`]) of one stage.
const PUBLISH: Duration = Duration::from_millis(50);

/// How far the stage in progress is, as published for a caller that runs the commands
/// in-process ([`latest`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// The stage's name (`simulating`, `sweep`, the condensation, a housing reduction).
    pub stage: String,
    /// Share done, 0 to 1; `None` for a stage that does not know (it shows elapsed time only).
    pub fraction: Option<f64>,
    /// What the share is made of (`t = 0.0123 s`, `12/60 points`, `18/40 modes`).
    pub detail: String,
}

/// The latest [`Snapshot`] with a counter that grows with every publication.
static LATEST: Mutex<(u64, Option<Snapshot>)> = Mutex::new((0, None));

/// The latest progress of the run in this process and its serial number (a new number: a new
/// state); `None` before the first stage of the run.
pub fn latest() -> (u64, Option<Snapshot>) {
    LATEST.lock().map(|l| l.clone()).unwrap_or((0, None))
}

/// Forgets the previous run's progress (at the start of an in-process run).
pub fn clear_latest() {
    if let Ok(mut l) = LATEST.lock() {
        l.1 = None;
    }
}

/// Publishes a stage's state for [`latest`]: only in-process (the binary has no reader).
pub(super) fn publish(stage: &str, fraction: Option<f64>, detail: &str) {
    if !super::in_process() {
        return;
    }
    if let Ok(mut l) = LATEST.lock() {
        l.0 += 1;
        l.1 = Some(Snapshot {
            stage: stage.to_string(),
            fraction: fraction.map(|f| f.clamp(0.0, 1.0)),
            detail: detail.to_string(),
        });
    }
}

/// A stage with a known fraction done (see the module docs).
pub struct Stage {
    name: String,
    start: Instant,
    terminal: bool,
    drawn: Option<Instant>,
    published: Option<Instant>,
    last: (f64, String),
}

impl Stage {
    pub fn start(name: impl Into<String>) -> Self {
        let name = name.into();
        publish(&name, Some(0.0), "");
        Self {
            name,
            start: Instant::now(),
            terminal: std::io::stderr().is_terminal(),
            drawn: None,
            published: None,
            last: (0.0, String::new()),
        }
    }

    /// `fraction` (0 to 1) of the stage is done; `detail` is shown beside it.
    pub fn update(&mut self, fraction: f64, detail: &str) {
        if super::in_process() {
            self.last = (fraction, detail.to_string());
            if self.published.is_none_or(|t| t.elapsed() >= PUBLISH) {
                self.published = Some(Instant::now());
                publish(&self.name, Some(fraction), detail);
            }
        }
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
        if self.published.is_some() {
            publish(&self.name, Some(self.last.0), &self.last.1);
        }
        finish(&self.name, self.start, self.terminal && self.drawn.is_some());
    }
}

/// Runs `step` (one call with no progress of its own: condensing a drive, reducing a housing)
/// as a stage: on a terminal the elapsed time ticks beside `name` while it runs.
///
/// A housing reduction inside the step ([`housing_observer`]) shows its own progress and time
/// left beside the elapsed time.
pub fn timed<T>(name: &str, step: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    publish(name, None, "");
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
                    let housing = reduction_line().map(|l| format!("; {l}")).unwrap_or_default();
                    let _ = write!(
                        std::io::stderr(),
                        "\r  {name}: {} elapsed{housing}{:10}",
                        clock(start.elapsed().as_secs_f64()),
                        ""
                    );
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
        let _ = writeln!(std::io::stderr(), "\r  {name}: done in {}{:60}", clock(elapsed), "");
    } else if elapsed >= QUIET_BELOW_S {
        let _ = writeln!(std::io::stderr(), "{name}: done in {}", clock(elapsed));
    }
}

/// `h:mm:ss`.
pub fn clock(seconds: f64) -> String {
    let s = if seconds.is_finite() { seconds.max(0.0).round() as u64 } else { 0 };
    format!("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60)
}

/// The housing reduction in progress as its observer last saw it ([`housing_observer`]): one at
/// a time per process (a drive has one housing, condensed on one thread).
struct Reduction {
    name: String,
    start: Instant,
    /// When the current phase began, and when `last` was reported.
    phase_start: Instant,
    observed: Instant,
    last: LanczosProgress,
    /// The first and the latest Rayleigh–Ritz check: (subspace size, converged modes, seconds
    /// since the iteration began).
    first_check: Option<(f64, f64, f64)>,
    latest_check: Option<(f64, f64, f64)>,
}

static REDUCTION: Mutex<Option<Reduction>> = Mutex::new(None);

/// The observer of a housing reduction (`Gearbox::from_model_observed`,
/// `HousingSubsystem::reduce_observed`): on a terminal its progress and time left appear in the
/// line of the enclosing [`timed`] stage; otherwise one line when it ends, if it took at least
/// [`QUIET_BELOW_S`]; in-process it is published ([`latest`]).
///
/// The time left is [`lanczos_time_left`] plus one more factorisation's time for the Sturm
/// check at the end; unknown (`?`) until the first Rayleigh–Ritz check has counted converged
/// modes.
pub fn housing_observer(name: &str, p: &LanczosProgress) {
    let Ok(mut guard) = REDUCTION.lock() else { return };
    let now = Instant::now();
    if p.phase == LanczosPhase::Factorising {
        // A retry keeps the reduction's start: its elapsed time is the whole reduction's.
        let start = guard.as_ref().filter(|r| r.name == name && p.attempt > 0).map_or(now, |r| r.start);
        *guard = Some(Reduction {
            name: name.to_string(),
            start,
            phase_start: now,
            observed: now,
            last: p.clone(),
            first_check: None,
            latest_check: None,
        });
    }
    let Some(r) = guard.as_mut() else { return };
    if r.last.phase != p.phase {
        r.phase_start = now;
    }
    if p.phase == LanczosPhase::Iterating && p.checks > r.last.checks {
        let check = (p.subspace as f64, p.converged as f64, r.phase_start.elapsed().as_secs_f64());
        r.first_check.get_or_insert(check);
        r.latest_check = Some(check);
    }
    r.observed = now;
    r.last = p.clone();
    let stage = format!("reducing housing `{name}`");
    publish(&stage, Some(p.fraction()), &format!("{}/{} modes", p.converged, p.wanted));
    if p.phase == LanczosPhase::Done {
        let elapsed = r.start.elapsed().as_secs_f64();
        if !std::io::stderr().is_terminal() && elapsed >= QUIET_BELOW_S {
            let _ = writeln!(
                std::io::stderr(),
                "{stage}: {} modes in {} (factorisation {}, {} Krylov vectors, Sturm check passed)",
                p.wanted,
                clock(elapsed),
                clock(p.factorisation_seconds),
                p.subspace
            );
        }
        *guard = None;
    }
}

/// The reduction in progress for the terminal line: `housing `h`: 45% (18/40 modes), 0:00:12
/// left` (see [`housing_observer`] for the estimate).
fn reduction_line() -> Option<String> {
    let guard = REDUCTION.lock().ok()?;
    let r = guard.as_ref()?;
    let p = &r.last;
    let in_phase = r.phase_start.elapsed().as_secs_f64();
    let left = match p.phase {
        LanczosPhase::Iterating => r.latest_check.and_then(|latest| {
            let first = r.first_check.unwrap_or(latest);
            let at_check =
                lanczos_time_left(first, latest, p.wanted as f64, p.next_check as f64, p.max_subspace as f64)?;
            // Counted from the latest check, when `converged` was counted.
            let since = in_phase - latest.2;
            Some((at_check - since).max(0.0) + p.factorisation_seconds)
        }),
        LanczosPhase::SturmCheck => Some((p.factorisation_seconds - in_phase).max(0.0)),
        LanczosPhase::Done => Some(0.0),
        _ => None,
    };
    let what = match p.phase {
        LanczosPhase::Factorising => "factorising".to_string(),
        LanczosPhase::SturmCheck => "Sturm check".to_string(),
        _ => format!("{}/{} modes, {} vectors", p.converged, p.wanted, p.subspace),
    };
    Some(format!(
        "housing `{}`: {:3.0}% ({what}), {} left",
        r.name,
        100.0 * p.fraction(),
        left.map_or_else(|| "?".to_string(), clock)
    ))
}

/// The Lanczos iteration's time left at the `latest` of its Rayleigh–Ritz checks, from that one
/// and the `first`, each (subspace size s, converged modes c, seconds since the iteration
/// began t); `None` before any mode has converged.
///
/// Two extrapolations, both from what the run has shown so far: the subspace size S at which
/// all `wanted` modes will have converged, at the vectors per converged mode between the two
/// checks (s/c at a single check), but at least `next_check` (the iteration ends only at a
/// check); and the time's growth with the subspace size, t ∝ s^p with p
/// measured between the checks (2 at a single check: each vector is orthogonalised against all
/// earlier ones), clamped to 1..3 against the noise of two close checks. The time left is then
/// t·((S/s)^p − 1). Measured on the generated housing (`gearvib housing modes --modes 200
/// --no-cache`, 14 856 DOF, 24 s): from the first check on it stayed between 0.6 and 1.6 times
/// the actual time left, where a time left proportional to the modes still to converge was low
/// by up to a factor of three.
fn lanczos_time_left(
    first: (f64, f64, f64),
    latest: (f64, f64, f64),
    wanted: f64,
    next_check: f64,
    max_subspace: f64,
) -> Option<f64> {
    let ((s1, c1, t1), (s, c, t)) = (first, latest);
    if c <= 0.0 {
        return None;
    }
    let per_mode = if c > c1 && s > s1 { (s - s1) / (c - c1) } else { s / c };
    let total = (s + (wanted - c).max(0.0) * per_mode).max(next_check).min(max_subspace.max(s));
    let p = if s > s1 && t > t1 && t1 > 0.0 { ((t / t1).ln() / (s / s1).ln()).clamp(1.0, 3.0) } else { 2.0 };
    Some(t * ((total / s).powf(p) - 1.0))
}
