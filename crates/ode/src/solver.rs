//! The integrator: adaptive embedded Runge–Kutta steps with dense output, event location and
//! time events, working in preallocated buffers.

use crate::events::{Candidate, RootFinder};
use crate::options::{Controller, Options, Sampling};
use crate::output::{DenseRef, Observer, Output, Step};
use crate::system::{Crossing, SwitchAction, SwitchEvent, System};
use crate::tableau::{Method, Tableau};
use crate::SolveError;

const EPS: f64 = f64::EPSILON;

/// The probe sample after a restart lies this many location tolerances after the start:
/// the restart state is at most one tolerance past the switch surface (times the old
/// speed), so a trajectory that leaves with at least 1/1000 of its old speed (an impact
/// with restitution ≥ 0.001) has cleared that residual by then.
const PROBE_FACTOR: f64 = 1000.0;

/// Smallest step reduction factor for a rejection right after a restart.
const RESTART_FAC_MIN: f64 = 0.01;

/// Overshoot past the predicted switch of a step cut there, relative to its length (the
/// prediction on the rejected trial is far better than that).
const SWITCH_OVERSHOOT: f64 = 0.005;

/// Lowest local-error order the restart controller trusts from two rejections: a jump of
/// `f` at the start point gives `err ∝ h` (the lowest order a consistent method can have).
const MIN_MEASURED_ORDER: f64 = 1.0;

/// The near-end sample lies this fraction of the sample spacing before the step end: with
/// the end value it gives the slope of each `g` there, so that a graze between the last
/// interior sample and the end (`g` falls, touches zero and rises again before `t₁`) shows
/// as an interior minimum of the samples, and the next step knows the slope at its start.
const NEAR_END_FRACTION: f64 = 0.01;

/// A sampled minimum of `side · g` is searched on the dense output when the parabola
/// through it and its neighbours dips below this fraction of the sampled value: below it,
/// the curvature seen between samples could carry `g` through zero and back (two sign
/// changes between samples, which the sign test cannot see).
const GRAZE_TRIGGER: f64 = 0.5;

/// Evaluations of one graze search (successive parabolic interpolation of the minimum).
const GRAZE_MAX_EVALS: usize = 8;

/// Growth bound of the remembered restart step per restart (see `Solver::restart_h`): a
/// step accepted well inside the tolerance is tried this much longer the next time.
const RESTART_MEMORY_GROWTH: f64 = 6.0;

/// Counters of one solver (cumulative over all `integrate` calls).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Evaluations of the switching functions.
    pub switching_evals: u64,
    /// Step attempts (accepted + rejected).
    pub steps: u64,
    /// Accepted steps (including steps truncated at a switch).
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Of those, rejected first steps after a restart (a switch, a time event, a resume).
    pub restart_rejected: u64,
    /// Restarts (callbacks at a switch or a time event).
    pub restarts: u64,
    /// Retries after a rejection cut just after a switch predicted on the rejected trial.
    pub switch_cuts: u64,
    /// Steps whose dense output was built.
    pub dense_outputs: u64,
    /// Graze searches: sampled minima of a switching function close enough to zero to be
    /// searched on the dense output for two sign changes between samples.
    pub graze_searches: u64,
    /// Double sign changes the graze search found (each then located as an event).
    pub grazes_found: u64,
    /// Located switch events (each switching function counted).
    pub switch_events: u64,
    /// Scheduled time events passed.
    pub time_events: u64,
}

/// How an `integrate` call ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// The final time was reached.
    Reached,
    /// A callback returned [`SwitchAction::Stop`] at time `t`.
    Stopped {
        /// Time of the stop.
        t: f64,
    },
}

/// Everything needed to continue an integration: time, state, next step size, the FSAL
/// derivative and the controller's memory. Taken with [`Solver::state`], given back with
/// [`Solver::resume`]; resuming a state in a fresh solver continues bit for bit like the
/// original solver would have, provided the system is in the same regime.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverState {
    /// Time.
    pub t: f64,
    /// State.
    pub y: Vec<f64>,
    /// Step size to try next (0: choose it anew).
    pub h: f64,
    /// `f(t, y)` in the system's current regime, if known.
    pub fsal: Option<Vec<f64>>,
    /// Side (±1, 0 = not yet known) of each switching function.
    sides: Vec<i8>,
    err_old: f64,
    last_rejected: bool,
    /// The remembered restart steps (see `Solver::restart_h`).
    restart_h: Vec<[f64; 2]>,
}

impl SolverState {
    /// A fresh state: no step size, no FSAL, no history.
    pub fn new(t: f64, y: Vec<f64>) -> Self {
        SolverState {
            t,
            y,
            h: 0.0,
            fsal: None,
            sides: Vec::new(),
            err_old: 1e-4,
            last_rejected: false,
            restart_h: Vec::new(),
        }
    }
}

/// The step-size controller with its memory.
#[derive(Debug, Clone, Copy)]
struct Control {
    c: Controller,
    expo: f64,
    err_old: f64,
    last_rejected: bool,
    /// `(h, err)` of the previous rejected attempt from the same start point (`None` once a
    /// step is accepted): with the current one it measures the order the error actually
    /// has there.
    prev_rejection: Option<(f64, f64)>,
}

impl Control {
    fn new(c: Controller, method: Method) -> Self {
        // Exponents as in Hairer's codes: DOP853 1/8 − 0.2β, DOPRI5 1/5 − 0.75β.
        let expo = match method {
            Method::Dop853 => 1.0 / 8.0 - 0.2 * c.beta,
            Method::Dopri5 => 0.2 - 0.75 * c.beta,
        };
        Control { c, expo, err_old: 1e-4, last_rejected: false, prev_rejection: None }
    }

    fn accept(&mut self, h: f64, err: f64) -> f64 {
        let fac11 = err.powf(self.expo);
        let fac = fac11 / self.err_old.powf(self.c.beta) / self.c.safety;
        let fac = fac.clamp(1.0 / self.c.fac_max, 1.0 / self.c.fac_min);
        let mut hnew = h / fac;
        self.err_old = err.max(1e-4);
        if self.last_rejected {
            // No increase right after a rejection (HNW93 §II.4).
            hnew = hnew.min(h);
        }
        self.last_rejected = false;
        self.prev_rejection = None;
        hnew
    }

    /// Rejection: a shorter step from the same point, from the error model `err ∝ h^q`
    /// with the method's order `q`, by at most `fac_min`.
    ///
    /// The first step after a restart (`after_restart`) was proposed in another regime
    /// (after free flight, with zero local error, it may be far too long), so its error
    /// model is trusted down to [`RESTART_FAC_MIN`] instead of `fac_min` (on the backlash
    /// oscillator this halved the rejections at contact entry and saved 11 % of the
    /// right-hand-side evaluations); and from its second rejection on the model uses the
    /// order the last two attempts measured, `q = ln(err₁/err₂) / ln(h₁/h₂)`, where that is
    /// lower than the method's: a restart where a rolling element enters contact puts the
    /// start of the step on the singular point of the Hertz law (`δ^(10/9)`, every
    /// derivative from the second unbounded at δ = 0), and there the local error of the
    /// reference gearbox behaves like `h^2.8`, not `h^8`; with the method's exponent the
    /// controller needed five or six rejections to get down to an acceptable step, with the
    /// measured one one or two. (The same measured order on ordinary rejections, tried too,
    /// cost 5 % more right-hand sides on the reference gearbox: it cut too far.) Acceptance
    /// (`err ≤ 1`) is unchanged, so is the accuracy.
    fn reject(&mut self, h: f64, err: f64, after_restart: bool) -> f64 {
        let mut expo = self.expo;
        let mut lim = 1.0 / self.c.fac_min;
        if after_restart {
            lim = lim.max(1.0 / RESTART_FAC_MIN);
        }
        if let (true, Some((h0, e0))) = (after_restart, self.prev_rejection) {
            if h < h0 && err < e0 {
                let q = (e0 / err).ln() / (h0 / h).ln();
                if q.is_finite() && 1.0 / q > expo {
                    expo = 1.0 / q.max(MIN_MEASURED_ORDER);
                    lim = lim.max(1.0 / RESTART_FAC_MIN);
                }
            }
        }
        self.prev_rejection = Some((h, err));
        let fac11 = err.powf(expo);
        self.last_rejected = true;
        h / lim.min(fac11 / self.c.safety)
    }
}

/// An explicit Runge–Kutta integrator with all its buffers.
///
/// Everything a step needs — stage derivatives, trial state, error vectors, dense-output
/// coefficients, switching-function samples, event lists — is allocated in
/// [`Solver::new`]; stepping allocates nothing (tested with a counting allocator in
/// `tests/alloc.rs`).
///
/// ```
/// use gearvib_ode::{Options, Output, Solver, System};
///
/// /// x'' = −x
/// struct Osc;
/// impl System for Osc {
///     fn dim(&self) -> usize { 2 }
///     fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
///         dy[0] = y[1];
///         dy[1] = -y[0];
///     }
/// }
///
/// let mut sys = Osc;
/// let mut solver = Solver::new(&sys, Options::default().with_tol(1e-10, 1e-12))?;
/// solver.init(0.0, &[1.0, 0.0])?;
/// let mut out = Output::grid(vec![1.0, 2.0]);
/// solver.integrate(&mut sys, 2.0, &mut out)?;
/// assert!((out.grid_values.state(1)[0] - 2f64.cos()).abs() < 1e-9);
/// # Ok::<(), gearvib_ode::SolveError>(())
/// ```
#[derive(Debug)]
pub struct Solver {
    tab: &'static Tableau,
    method: Method,
    opts: Options,
    n: usize,
    ng: usize,
    atol: Vec<f64>,
    rtol: Vec<f64>,
    // State.
    t: f64,
    y: Vec<f64>,
    h: f64,
    initialized: bool,
    fsal_valid: bool,
    sides_valid: bool,
    ctrl: Control,
    tstop_cursor: usize,
    // Buffers of the current trial step.
    k: Vec<f64>,
    y1: Vec<f64>,
    ystage: Vec<f64>,
    ytmp: Vec<f64>,
    inc: Vec<f64>,
    err_a: Vec<f64>,
    err_b: Vec<f64>,
    rcont: Vec<f64>,
    dense_ready: bool,
    step_t0: f64,
    step_h: f64,
    step_t1: f64,
    // Events.
    sides: Vec<i8>,
    /// Sample times of the current step: t₀, [probe], interior samples, t₁.
    taus: Vec<f64>,
    /// Whether the next accepted step starts at a restart point after a callback and gets
    /// a probe sample just after its start.
    probe_next: bool,
    /// No step accepted since a restart (start, switch, time event): the step size is a
    /// guess carried over from another regime, so a rejection may cut it by more than the
    /// controller's usual factor.
    restart_pending: bool,
    /// Switching values at `taus` (row k for `taus[k]`; row 0: g at the step start).
    gs: Vec<f64>,
    /// Row of `taus` that is the near-end sample of the current step, if it has one.
    near_end: Option<usize>,
    /// The previous step's near-end sample (time and all `g`), valid while no callback
    /// has intervened: it gives the slope of each `g` at the current step's start.
    tprev: f64,
    gprev: Vec<f64>,
    prev_valid: bool,
    /// The first accepted step after the last restart at each switching function and
    /// direction (`[falling, rising]`; the last entry for time events), grown by the
    /// error it left: the next restart at the same switch starts from it instead of the
    /// step proposed in the old regime. A roller that keeps entering and leaving contact at
    /// the edge of its load zone restarts at the same singular point of the Hertz law
    /// again and again; remembering the step it allowed replaces the chain of rejections
    /// that each restart otherwise pays. NaN: not known yet.
    restart_h: Vec<[f64; 2]>,
    /// The `restart_h` entry of the current restart, until its first step is accepted.
    restart_key: Option<(usize, usize)>,
    /// The controller's proposal that a cut at a predicted switch shortened, until a step
    /// is accepted: like a step clipped at a stop, a cut step says little about the step
    /// size the solution allows.
    cut_from: Option<f64>,
    gtmp: Vec<f64>,
    candidates: Vec<Candidate>,
    events: Vec<SwitchEvent>,
    ysave: Vec<f64>,
    stats: Stats,
}

/// Components per block of the fused linear combinations: 16 accumulators stay in
/// registers, and each stage derivative is read once per stage.
const BLK: usize = 16;

/// `out = base + scale · Σ_j coef[j] k_j` (`base = None`: 0), fused over the non-zero
/// coefficients in blocks of [`BLK`] components, so that `out` is written once.
#[inline]
fn lincomb(out: &mut [f64], base: Option<&[f64]>, scale: f64, coef: &[f64], k: &[f64], n: usize) {
    debug_assert!(out.len() == n && k.len() >= coef.len() * n);
    let nb = n / BLK * BLK;
    let mut i0 = 0;
    while i0 < nb {
        let mut acc = [0.0f64; BLK];
        for (j, &a) in coef.iter().enumerate() {
            if a != 0.0 {
                let kj: &[f64; BLK] = k[j * n + i0..j * n + i0 + BLK].try_into().unwrap();
                for (c, &kv) in acc.iter_mut().zip(kj) {
                    *c += a * kv;
                }
            }
        }
        let o: &mut [f64; BLK] = (&mut out[i0..i0 + BLK]).try_into().unwrap();
        match base {
            Some(y) => {
                let yb: &[f64; BLK] = y[i0..i0 + BLK].try_into().unwrap();
                for ((o, &c), &yv) in o.iter_mut().zip(&acc).zip(yb) {
                    *o = yv + scale * c;
                }
            }
            None => {
                for (o, &c) in o.iter_mut().zip(&acc) {
                    *o = scale * c;
                }
            }
        }
        i0 += BLK;
    }
    for i in nb..n {
        let mut c = 0.0;
        for (j, &a) in coef.iter().enumerate() {
            if a != 0.0 {
                c += a * k[j * n + i];
            }
        }
        out[i] = base.map_or(0.0, |y| y[i]) + scale * c;
    }
}

/// `out = y + h Σ_j row[j] k_j`.
fn stage_input(out: &mut [f64], y: &[f64], h: f64, row: &[f64], k: &[f64], n: usize) {
    lincomb(out, Some(y), h, row, k, n);
}

/// `out = Σ_j coef[j] k_j`.
fn combo(out: &mut [f64], coef: &[f64], k: &[f64], n: usize) {
    lincomb(out, None, 1.0, coef, k, n);
}

fn sign(v: f64) -> i8 {
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

impl Solver {
    /// A solver for `sys` (its `dim()` and `switching_count()` size the buffers).
    pub fn new<S: System + ?Sized>(sys: &S, opts: Options) -> Result<Self, SolveError> {
        Self::with_dims(sys.dim(), sys.switching_count(), opts)
    }

    /// A solver for systems of dimension `n` with `ng` switching functions.
    pub fn with_dims(n: usize, ng: usize, opts: Options) -> Result<Self, SolveError> {
        if n == 0 {
            return Err(SolveError::InvalidInput("the system has dimension 0".to_string()));
        }
        opts.validate()?;
        let atol = opts.atol.expand(n, "atol")?;
        let rtol = opts.rtol.expand(n, "rtol")?;
        if opts.fixed_step.is_none() && atol.iter().zip(&rtol).any(|(a, r)| *a == 0.0 && *r == 0.0) {
            return Err(SolveError::InvalidInput("atol and rtol are both zero for some component".to_string()));
        }
        let method = opts.method;
        let tab = method.tableau();
        let ctrl = Control::new(opts.controller.unwrap_or(Controller::for_method(method)), method);
        let samples = opts.events.samples;
        Ok(Solver {
            tab,
            method,
            n,
            ng,
            atol,
            rtol,
            t: 0.0,
            y: vec![0.0; n],
            h: 0.0,
            initialized: false,
            fsal_valid: false,
            sides_valid: false,
            ctrl,
            tstop_cursor: 0,
            k: vec![0.0; tab.stages() * n],
            y1: vec![0.0; n],
            ystage: vec![0.0; n],
            ytmp: vec![0.0; n],
            inc: vec![0.0; n],
            err_a: vec![0.0; n],
            err_b: vec![0.0; n],
            rcont: vec![0.0; tab.dense_rows() * n],
            dense_ready: false,
            step_t0: 0.0,
            step_h: 0.0,
            step_t1: 0.0,
            sides: vec![0; ng],
            gs: vec![0.0; (samples + 4) * ng],
            taus: Vec::with_capacity(samples + 4),
            near_end: None,
            tprev: 0.0,
            gprev: vec![0.0; ng],
            prev_valid: false,
            restart_h: vec![[f64::NAN; 2]; ng + 1],
            restart_key: None,
            cut_from: None,
            probe_next: false,
            restart_pending: false,
            gtmp: vec![0.0; ng],
            candidates: Vec::with_capacity(ng),
            events: Vec::with_capacity(ng),
            ysave: vec![0.0; n],
            stats: Stats::default(),
            opts,
        })
    }

    /// Starts a new integration at `(t0, y0)`: forgets the step size, the FSAL stage, the
    /// sides of the switching functions and the controller history.
    pub fn init(&mut self, t0: f64, y0: &[f64]) -> Result<(), SolveError> {
        self.resume(SolverState::new(t0, y0.to_vec()))
    }

    /// Continues from a saved state (see [`SolverState`]).
    pub fn resume(&mut self, state: SolverState) -> Result<(), SolveError> {
        if state.y.len() != self.n {
            return Err(SolveError::InvalidInput(format!(
                "state has {} components, the solver {}",
                state.y.len(),
                self.n
            )));
        }
        if !state.t.is_finite() {
            return Err(SolveError::InvalidInput("initial time is not finite".into()));
        }
        if let Some(i) = state.y.iter().position(|v| !v.is_finite()) {
            return Err(SolveError::InvalidInput(format!("initial state component {i} is not finite")));
        }
        self.t = state.t;
        self.y.copy_from_slice(&state.y);
        self.h = if state.h.is_finite() && state.h > 0.0 { state.h } else { 0.0 };
        self.fsal_valid = false;
        if let Some(f) = &state.fsal {
            if f.len() == self.n {
                self.k[..self.n].copy_from_slice(f);
                self.fsal_valid = true;
            }
        }
        self.sides_valid = state.sides.len() == self.ng && self.ng > 0;
        if self.sides_valid {
            self.sides.copy_from_slice(&state.sides);
        }
        self.ctrl.err_old = state.err_old;
        self.ctrl.last_rejected = state.last_rejected;
        self.ctrl.prev_rejection = None;
        if state.restart_h.len() == self.ng + 1 {
            self.restart_h.copy_from_slice(&state.restart_h);
        } else {
            self.restart_h.fill([f64::NAN; 2]);
        }
        self.restart_key = None;
        self.cut_from = None;
        self.prev_valid = false;
        self.tstop_cursor = 0;
        self.probe_next = false;
        self.restart_pending = true;
        self.initialized = true;
        Ok(())
    }

    /// The state to continue from later (allocates a copy).
    pub fn state(&self) -> SolverState {
        SolverState {
            t: self.t,
            y: self.y.clone(),
            h: self.h,
            fsal: self.fsal_valid.then(|| self.k[..self.n].to_vec()),
            sides: if self.sides_valid { self.sides.clone() } else { Vec::new() },
            err_old: self.ctrl.err_old,
            last_rejected: self.ctrl.last_rejected,
            restart_h: self.restart_h.clone(),
        }
    }

    /// Declares that the system changed outside a callback (a parameter of a sweep): the
    /// FSAL stage and the switching sides are recomputed at the next `integrate`.
    pub fn invalidate(&mut self) {
        self.fsal_valid = false;
        self.sides_valid = false;
        self.prev_valid = false;
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.t
    }
    /// Current state.
    pub fn y(&self) -> &[f64] {
        &self.y
    }
    /// Step size to try next (0 before the first step).
    pub fn h(&self) -> f64 {
        self.h
    }
    /// Counters.
    pub fn stats(&self) -> Stats {
        self.stats
    }
    /// The options in use.
    pub fn options(&self) -> &Options {
        &self.opts
    }
    /// The tableau in use.
    pub fn tableau(&self) -> &'static Tableau {
        self.tab
    }

    /// Integrates to `t_end` (≥ the current time), filling `out`.
    pub fn integrate<S: System + ?Sized>(
        &mut self,
        sys: &mut S,
        t_end: f64,
        out: &mut Output,
    ) -> Result<Outcome, SolveError> {
        self.integrate_observed(sys, t_end, out, &mut |_: f64, _: &[f64]| {})
    }

    /// Integrates to `t_end`, filling `out` and calling `obs` after every accepted step.
    ///
    /// On error the solver stays at the last accepted step, `out` holds everything output
    /// up to there, and the error says the time reached.
    pub fn integrate_observed<S, O>(
        &mut self,
        sys: &mut S,
        t_end: f64,
        out: &mut Output,
        obs: &mut O,
    ) -> Result<Outcome, SolveError>
    where
        S: System + ?Sized,
        O: Observer + ?Sized,
    {
        if !self.initialized {
            return Err(SolveError::InvalidInput("solver not initialised: call init or resume first".to_string()));
        }
        if sys.dim() != self.n || sys.switching_count() != self.ng {
            return Err(SolveError::InvalidInput(format!(
                "system has dimension {} and {} switching functions, the solver was built for {} and {}",
                sys.dim(),
                sys.switching_count(),
                self.n,
                self.ng
            )));
        }
        if !(t_end.is_finite() && t_end >= self.t) {
            return Err(SolveError::InvalidInput(format!(
                "final time {t_end} must be finite and not before the current time {} \
                 (integration runs forward only)",
                self.t
            )));
        }
        out.begin(self.t, &self.y)?;
        self.ensure_fsal(sys)?;
        // Sides (kept if known) and g(t₀), needed as the first sample of the first step.
        self.refresh_sides(sys);
        if let Some(h) = self.opts.fixed_step {
            self.h = h;
        } else if self.h.is_nan() || self.h <= 0.0 {
            self.h = match self.opts.h0 {
                Some(h0) => h0,
                None => self.initial_step(sys),
            };
        }
        let n = self.n;
        let fixed = self.opts.fixed_step.is_some();
        let mut steps = 0u64;
        loop {
            if self.t >= t_end {
                return Ok(Outcome::Reached);
            }
            if steps >= self.opts.max_steps {
                return Err(SolveError::TooManySteps { t: self.t, steps });
            }
            let (stop, at_tstop) = self.next_stop(sys, t_end);
            let mut h = if fixed { self.h } else { self.h.min(self.opts.h_max) };
            // Stretch by up to 1 % to land on the stop, as Hairer's codes do at x_end.
            let stretch = if fixed { 1.0 + 1e-6 } else { 1.01 };
            let clipped = self.t + stretch * h >= stop;
            let t1 = if clipped {
                h = stop - self.t;
                stop
            } else {
                if h < self.opts.h_min || 0.1 * h <= self.t.abs() * EPS || h <= 0.0 {
                    return Err(SolveError::StepSizeUnderflow { t: self.t, h });
                }
                self.t + h
            };
            steps += 1;
            self.stats.steps += 1;
            let err = self.trial(sys, h, t1);
            if !err.is_finite() {
                // A non-finite trial step is rejected with a much smaller step: an overlong
                // step may overflow, and a right-hand side that breaks down at some time is
                // approached up to the time resolution, so that the error reports where the
                // solution actually ends. Fixed steps cannot shrink.
                let e = self.nonfinite_error();
                let hn = 0.1 * h;
                if fixed || hn < self.opts.h_min || 0.1 * hn <= self.t.abs() * EPS {
                    return Err(e);
                }
                self.stats.rejected += 1;
                self.ctrl.last_rejected = true;
                self.h = hn;
                continue;
            }
            if !fixed && err > 1.0 {
                self.stats.rejected += 1;
                self.stats.restart_rejected += u64::from(self.restart_pending);
                let h_model = self.ctrl.reject(h, err, self.restart_pending);
                self.h = match self.ng > 0 {
                    true => self.cut_at_predicted_switch(sys, h_model),
                    false => h_model,
                };
                continue;
            }
            self.restart_pending = false;
            // A step clipped to a stop (the end of an integrate call, a time event, a tstop)
            // measured the stop's distance, not what the restart allows: learning from it
            // shrank every later restart of the same kind, one ulp at a time, to a step-size
            // underflow (a Lyapunov interval ending one ulp after a Cai stiffness jump).
            if let Some((i, d)) = self.restart_key.take().filter(|_| !clipped) {
                // Aim the next restart here at err ≈ 1/2, assuming the low order (3) that
                // steps starting on a contact singularity show, within [h/2, 2h].
                let grow = (0.5 / err.max(1e-12)).powf(1.0 / 3.0).clamp(0.5, RESTART_MEMORY_GROWTH);
                self.restart_h[i][d] = h * grow;
            }
            self.stats.accepted += 1;
            let h_next = if fixed {
                self.h
            } else {
                let hn = self.ctrl.accept(h, err);
                let hn = match self.cut_from.take() {
                    Some(hc) => hn.max(hc),
                    None => hn,
                };
                if clipped {
                    // A step shortened to hit a stop says little about the step size the
                    // solution allows; keep the longer of the two proposals.
                    hn.max(self.h)
                } else {
                    hn
                }
            };
            if self.tab.e.len() <= self.tab.fsal {
                // DOP853: the FSAL stage is not part of the error estimate; evaluate it now.
                let f = self.tab.fsal;
                let (_, kf) = self.k.split_at_mut(f * n);
                sys.rhs(t1, &self.y1, &mut kf[..n]);
                self.stats.rhs_evals += 1;
            }

            // Switching functions: locate the earliest sign change in the step.
            let event_t = if self.ng > 0 { self.detect_events(sys) } else { None };
            let t_acc = match event_t {
                Some(tb) if tb < t1 => {
                    // Truncate the step at the switch: the new state is the dense output there.
                    self.ensure_dense(sys);
                    self.interp_into_ytmp(tb, true);
                    self.y1.copy_from_slice(&self.ytmp);
                    tb
                }
                _ => t1,
            };
            let needs_dense_obs = obs.needs_dense_for(self.t, t_acc, &self.y1);
            if needs_dense_obs {
                self.ensure_dense(sys);
            }
            // Grid output within (t, t_acc].
            while let Some(tg) = out.next_grid_time() {
                if tg > t_acc {
                    break;
                }
                if tg == t_acc {
                    out.push_grid(&self.y1);
                } else {
                    self.ensure_dense(sys);
                    let d =
                        DenseRef { rcont: &self.rcont, rows: self.tab.dense_rows(), t0: self.step_t0, h: self.step_h };
                    d.eval(tg, &mut self.ytmp);
                    out.push_grid(&self.ytmp);
                }
            }
            // Commit.
            let t_start = self.t;
            std::mem::swap(&mut self.y, &mut self.y1);
            self.t = t_acc;
            {
                let dense = (needs_dense_obs && self.dense_ready).then_some(DenseRef {
                    rcont: &self.rcont,
                    rows: self.tab.dense_rows(),
                    t0: self.step_t0,
                    h: self.step_h,
                });
                obs.observe_step(&Step { t_start, t: self.t, y: &self.y, dense });
            }
            out.record_step(self.t, &self.y);

            let mut callback = false;
            let mut stopped = false;
            if event_t.is_some() {
                callback = true;
                out.record_events(&self.events);
                self.stats.switch_events += self.events.len() as u64;
                self.ysave.copy_from_slice(&self.y);
                let action = sys.on_switch(self.t, &mut self.y, &self.events);
                stopped |= action == SwitchAction::Stop;
            }
            if !stopped && at_tstop && clipped && self.t == stop {
                if !callback {
                    self.ysave.copy_from_slice(&self.y);
                }
                callback = true;
                self.stats.time_events += 1;
                let action = sys.on_time_event(self.t, &mut self.y);
                stopped |= action == SwitchAction::Stop;
            }
            if callback {
                if self.ysave != self.y {
                    out.record_step(self.t, &self.y);
                }
                // Restart: the law may have changed, so the FSAL stage is stale.
                self.stats.restarts += 1;
                self.fsal_valid = false;
                self.refresh_sides(sys);
                self.probe_next = self.ng > 0;
                self.prev_valid = false;
                self.h = h_next;
                if !fixed {
                    self.restart_key = self.restart_slot(event_t.is_some());
                    if let Some((i, d)) = self.restart_key {
                        let hm = self.restart_h[i][d];
                        if hm.is_finite() {
                            self.h = self.h.min(hm);
                        }
                    }
                }
                if stopped {
                    return Ok(Outcome::Stopped { t: self.t });
                }
                self.ensure_fsal(sys)?;
                self.restart_pending = true;
            } else {
                let f = self.tab.fsal;
                self.k.copy_within(f * n..(f + 1) * n, 0);
                self.h = h_next;
            }
        }
    }

    /// The retry step after a rejection whose trial step ended past a switch: where the
    /// controller's proposal `h_model` would still straddle the switch, the retry ends just
    /// after the switch time predicted on the rejected trial (cubic Hermite interpolant, one
    /// extra right-hand side for its end slope), so that the step that will locate the
    /// switch straddles it by [`SWITCH_OVERSHOOT`] of its length only. A law that is
    /// singular at its switch (a roller leaving contact: `δ^(10/9)` and its odd extension
    /// past δ = 0) makes the error of a straddling step grow steeply with the overshoot; the
    /// controller's error model, blind to where the trouble sits, shrank such steps by
    /// rejection after rejection towards the switch.
    fn cut_at_predicted_switch<S: System + ?Sized>(&mut self, sys: &mut S, h_model: f64) -> f64 {
        let (t0, t1) = (self.step_t0, self.step_t1);
        if t0 + h_model >= t1 {
            return h_model;
        }
        sys.switching(t1, &self.y1, &mut self.gtmp);
        self.stats.switching_evals += 1;
        let ng = self.ng;
        // g at the trial's start (row 0 of gs) and end (row 1, borrowed: the next trial's
        // detection rewrites it), as side · g, for a function whose crossing counts.
        self.gs[ng..2 * ng].copy_from_slice(&self.gtmp);
        let crossing = |s: &Self, sys: &S, i: usize| {
            let side = s.sides[i];
            let sd = side as f64;
            let (fa, fb) = (sd * s.gs[i], sd * s.gs[ng + i]);
            (side != 0 && fa >= 0.0 && fb < 0.0 && sys.switching_direction(i).accepts(crossing_from(side)))
                .then_some((side, fa, fb))
        };
        if !(0..ng).any(|i| crossing(self, sys, i).is_some()) {
            return h_model;
        }
        let n = self.n;
        if self.tab.e.len() <= self.tab.fsal {
            let f = self.tab.fsal;
            let (_, kf) = self.k.split_at_mut(f * n);
            sys.rhs(t1, &self.y1, &mut kf[..n]);
            self.stats.rhs_evals += 1;
        }
        // The crossing functions' zeros on the Hermite interpolant; the earliest one.
        let tol = 1e-4 * (t1 - t0);
        let mut t_star = f64::INFINITY;
        for i in 0..ng {
            let Some((side, fa, mut fb)) = crossing(self, sys, i) else { continue };
            let mut tb = t1;
            if t_star < t1 {
                fb = self.phi_on(sys, i, side, t_star, false);
                if fb >= 0.0 {
                    continue;
                }
                tb = t_star;
            }
            let mut rf = RootFinder::new(t0, fa, tb, fb, tol);
            while let Some(tc) = rf.next_point() {
                let fc = self.phi_on(sys, i, side, tc, false);
                rf.update(tc, fc);
            }
            t_star = t_star.min(rf.bracket().1);
        }
        if !(t_star < t0 + h_model && t_star > t0) {
            return h_model;
        }
        self.stats.switch_cuts += 1;
        self.cut_from = Some(h_model);
        (t_star - t0) * (1.0 + SWITCH_OVERSHOOT)
    }

    /// `k₀ = f(t, y)` if not known.
    fn ensure_fsal<S: System + ?Sized>(&mut self, sys: &mut S) -> Result<(), SolveError> {
        if self.fsal_valid {
            return Ok(());
        }
        let n = self.n;
        sys.rhs(self.t, &self.y, &mut self.k[..n]);
        self.stats.rhs_evals += 1;
        if let Some(j) = self.k[..n].iter().position(|v| !v.is_finite()) {
            return Err(SolveError::NonFinite { t: self.t, t_eval: self.t, component: j, origin: "right-hand side" });
        }
        self.fsal_valid = true;
        Ok(())
    }

    /// Sides of the switching functions at the current state; a zero keeps the old side.
    fn refresh_sides<S: System + ?Sized>(&mut self, sys: &mut S) {
        if self.ng == 0 {
            self.sides_valid = true;
            return;
        }
        sys.switching(self.t, &self.y, &mut self.gtmp);
        self.stats.switching_evals += 1;
        if !self.sides_valid {
            self.sides.fill(0);
        }
        for (s, &g) in self.sides.iter_mut().zip(&self.gtmp) {
            let sg = sign(g);
            if sg != 0 {
                *s = sg;
            }
        }
        self.gs[..self.ng].copy_from_slice(&self.gtmp);
        self.sides_valid = true;
    }

    /// The next point where a step must end, and whether it is a time event.
    fn next_stop<S: System + ?Sized>(&mut self, sys: &S, t_end: f64) -> (f64, bool) {
        let ts = &self.opts.tstops;
        while self.tstop_cursor < ts.len() && ts[self.tstop_cursor] <= self.t {
            self.tstop_cursor += 1;
        }
        let mut stop = t_end;
        let mut is_t = false;
        if let Some(&ts) = ts.get(self.tstop_cursor) {
            if ts <= stop {
                stop = ts;
                is_t = true;
            }
        }
        if let Some(te) = sys.next_time_event(self.t) {
            if te > self.t && te <= stop {
                stop = te;
                is_t = true;
            }
        }
        (stop, is_t)
    }

    /// Hairer's starting step (HNW93 §II.4, "Starting step size", and the function `hinit`
    /// of DOPRI5/DOP853): a step for which the explicit Euler step's error estimate is about
    /// 0.01 in the weighted norm, limited by 100 times the first guess.
    fn initial_step<S: System + ?Sized>(&mut self, sys: &mut S) -> f64 {
        let n = self.n;
        let p = self.tab.order as f64;
        let (f0, rest) = self.k.split_at_mut(n);
        let f1 = &mut rest[..n];
        let mut dnf = 0.0;
        let mut dny = 0.0;
        for i in 0..n {
            let sk = self.atol[i] + self.rtol[i] * self.y[i].abs();
            dnf += (f0[i] / sk).powi(2);
            dny += (self.y[i] / sk).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 { 1e-6 } else { (dny / dnf).sqrt() * 0.01 };
        h = h.min(self.opts.h_max);
        for i in 0..n {
            self.ystage[i] = self.y[i] + h * f0[i];
        }
        sys.rhs(self.t + h, &self.ystage, f1);
        self.stats.rhs_evals += 1;
        let mut der2 = 0.0;
        for i in 0..n {
            let sk = self.atol[i] + self.rtol[i] * self.y[i].abs();
            der2 += ((f1[i] - f0[i]) / sk).powi(2);
        }
        let der2 = der2.sqrt() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 { (h * 1e-3).max(1e-6) } else { (0.01 / der12).powf(1.0 / p) };
        let h = (100.0 * h).min(h1).min(self.opts.h_max);
        if h.is_finite() && h > 0.0 {
            h
        } else {
            1e-6
        }
    }

    /// One trial step of size `h` from `(t, y)` to `t1`; returns the scaled error norm
    /// (≤ 1: accept). Leaves `y₁` in `self.y1` and the stages in `self.k`.
    fn trial<S: System + ?Sized>(&mut self, sys: &mut S, h: f64, t1: f64) -> f64 {
        let n = self.n;
        let tab = self.tab;
        let t = self.t;
        self.dense_ready = false;
        self.step_t0 = t;
        self.step_h = h;
        self.step_t1 = t1;
        let fsal = tab.fsal;
        for i in 1..fsal {
            let ti = if tab.c[i] == 1.0 { t1 } else { t + tab.c[i] * h };
            let (prev, rest) = self.k.split_at_mut(i * n);
            stage_input(&mut self.ystage, &self.y, h, tab.a[i], prev, n);
            sys.rhs(ti, &self.ystage, &mut rest[..n]);
        }
        self.stats.rhs_evals += (fsal - 1) as u64;
        combo(&mut self.inc, tab.b, &self.k, n);
        for i in 0..n {
            self.y1[i] = self.y[i] + h * self.inc[i];
        }
        match self.method {
            Method::Dopri5 => {
                let (_, kf) = self.k.split_at_mut(fsal * n);
                sys.rhs(t1, &self.y1, &mut kf[..n]);
                self.stats.rhs_evals += 1;
                combo(&mut self.err_a, tab.e, &self.k, n);
                let mut s = 0.0;
                for i in 0..n {
                    let sk = self.atol[i] + self.rtol[i] * self.y[i].abs().max(self.y1[i].abs());
                    s += (h * self.err_a[i] / sk).powi(2);
                }
                (s / n as f64).sqrt()
            }
            Method::Dop853 => {
                // HNW93 §II.10: err = h·E₅ / sqrt(n (E₅ + 0.01 E₃)) with E₅, E₃ the squared
                // weighted norms of the 5th- and 3rd-order estimates; it behaves like
                // O(h⁸) and guards against an accidentally small 5th-order estimate.
                combo(&mut self.err_a, tab.e, &self.k, n);
                combo(&mut self.err_b, tab.bhat3, &self.k, n);
                let mut e5 = 0.0;
                let mut e3 = 0.0;
                for i in 0..n {
                    let sk = self.atol[i] + self.rtol[i] * self.y[i].abs().max(self.y1[i].abs());
                    e5 += (self.err_a[i] / sk).powi(2);
                    e3 += ((self.inc[i] - self.err_b[i]) / sk).powi(2);
                }
                let mut deno = e5 + 0.01 * e3;
                if deno <= 0.0 {
                    deno = 1.0;
                }
                h.abs() * e5 * (1.0 / (n as f64 * deno)).sqrt()
            }
        }
    }

    fn nonfinite_error(&self) -> SolveError {
        let n = self.n;
        let computed = if self.method == Method::Dopri5 { self.tab.fsal + 1 } else { self.tab.fsal };
        for s in 0..computed {
            if let Some(j) = self.k[s * n..(s + 1) * n].iter().position(|v| !v.is_finite()) {
                return SolveError::NonFinite {
                    t: self.t,
                    t_eval: self.step_t0 + self.tab.c[s] * self.step_h,
                    component: j,
                    origin: "right-hand side",
                };
            }
        }
        let j = self.y1.iter().position(|v| !v.is_finite()).unwrap_or(0);
        SolveError::NonFinite { t: self.t, t_eval: self.step_t1, component: j, origin: "state" }
    }

    /// Builds the dense output of the current trial step (needs the FSAL stage).
    fn ensure_dense<S: System + ?Sized>(&mut self, sys: &mut S) {
        if self.dense_ready {
            return;
        }
        let n = self.n;
        let tab = self.tab;
        let h = self.step_h;
        let t0 = self.step_t0;
        let f = tab.fsal;
        for i in f + 1..tab.stages() {
            let (prev, rest) = self.k.split_at_mut(i * n);
            stage_input(&mut self.ystage, &self.y, h, tab.a[i], prev, n);
            sys.rhs(t0 + tab.c[i] * h, &self.ystage, &mut rest[..n]);
            self.stats.rhs_evals += 1;
        }
        let (r, rest) = self.rcont.split_at_mut(4 * n);
        let k0 = &self.k[..n];
        let kf = &self.k[f * n..(f + 1) * n];
        for i in 0..n {
            let ydiff = self.y1[i] - self.y[i];
            let bspl = h * k0[i] - ydiff;
            r[i] = self.y[i];
            r[n + i] = ydiff;
            r[2 * n + i] = bspl;
            r[3 * n + i] = ydiff - h * kf[i] - bspl;
        }
        for (m, d) in tab.d.iter().enumerate() {
            lincomb(&mut rest[m * n..(m + 1) * n], None, h, d, &self.k, n);
        }
        self.dense_ready = true;
        self.stats.dense_outputs += 1;
    }

    /// The interpolated state at `t` of the current trial step into `self.ytmp`: the step
    /// ends exactly, the dense output (`dense`) or the cubic Hermite interpolant inside.
    fn interp_into_ytmp(&mut self, t: f64, dense: bool) {
        if t == self.step_t1 {
            self.ytmp.copy_from_slice(&self.y1);
            return;
        }
        if t == self.step_t0 {
            self.ytmp.copy_from_slice(&self.y);
            return;
        }
        if dense {
            let d = DenseRef { rcont: &self.rcont, rows: self.tab.dense_rows(), t0: self.step_t0, h: self.step_h };
            d.eval(t, &mut self.ytmp);
        } else {
            let n = self.n;
            let h = self.step_h;
            let th = (t - self.step_t0) / h;
            let th1 = 1.0 - th;
            let k0 = &self.k[..n];
            let kf = &self.k[self.tab.fsal * n..(self.tab.fsal + 1) * n];
            for i in 0..n {
                let ydiff = self.y1[i] - self.y[i];
                let bspl = h * k0[i] - ydiff;
                let r4 = ydiff - h * kf[i] - bspl;
                self.ytmp[i] = self.y[i] + th * (ydiff + th1 * (bspl + th * r4));
            }
        }
    }

    fn sample_time(&self, k: usize) -> f64 {
        self.taus[k]
    }

    /// Scans the sampled switching values (rows `1..taus.len()` of `gs`) for the first sign
    /// change of each function that passes its direction filter.
    fn scan<S: System + ?Sized>(&mut self, sys: &S) {
        let ng = self.ng;
        let last = self.taus.len() - 1;
        self.candidates.clear();
        for i in 0..ng {
            let mut s = self.sides[i];
            for k in 1..=last {
                let sg = sign(self.gs[k * ng + i]);
                if sg == 0 {
                    continue;
                }
                if s == 0 {
                    s = sg;
                    continue;
                }
                if sg != s {
                    let dir = if sg > 0 { Crossing::Rising } else { Crossing::Falling };
                    if sys.switching_direction(i).accepts(dir) {
                        let sd = s as f64;
                        self.candidates.push(Candidate {
                            index: i,
                            side: s,
                            ta: self.taus[k - 1],
                            fa: sd * self.gs[(k - 1) * ng + i],
                            tb: self.taus[k],
                            fb: sd * self.gs[k * ng + i],
                        });
                        break;
                    }
                    s = sg;
                }
            }
        }
    }

    /// Switching values at the interior sample times.
    fn sample_switching<S: System + ?Sized>(&mut self, sys: &mut S, dense: bool) {
        let ng = self.ng;
        for k in 1..self.taus.len() - 1 {
            let tk = self.sample_time(k);
            self.interp_into_ytmp(tk, dense);
            sys.switching(tk, &self.ytmp, &mut self.gs[k * ng..(k + 1) * ng]);
            self.stats.switching_evals += 1;
        }
    }

    /// `side · g_index(t)` on the dense output; also leaves all `g(t)` in `gtmp`.
    fn phi<S: System + ?Sized>(&mut self, sys: &mut S, index: usize, side: i8, t: f64) -> f64 {
        self.phi_on(sys, index, side, t, true)
    }

    /// [`Self::phi`] on the dense output (`dense`) or on the cubic Hermite interpolant.
    fn phi_on<S: System + ?Sized>(&mut self, sys: &mut S, index: usize, side: i8, t: f64, dense: bool) -> f64 {
        self.interp_into_ytmp(t, dense);
        sys.switching(t, &self.ytmp, &mut self.gtmp);
        self.stats.switching_evals += 1;
        side as f64 * self.gtmp[index]
    }

    /// Sides from the switching values at the step end (no event in this step).
    fn sides_from_end(&mut self) {
        let ng = self.ng;
        let last = self.taus.len() - 1;
        let (g0, rest) = self.gs.split_at_mut(ng);
        let g1 = &rest[(last - 1) * ng..last * ng];
        for (s, &g) in self.sides.iter_mut().zip(g1) {
            let sg = sign(g);
            if sg != 0 {
                *s = sg;
            }
        }
        // The step end is the next step's start, the near-end sample its slope there.
        g0.copy_from_slice(g1);
        match self.near_end {
            Some(r) => {
                self.gprev.copy_from_slice(&self.gs[r * ng..(r + 1) * ng]);
                self.tprev = self.taus[r];
                self.prev_valid = true;
            }
            None => self.prev_valid = false,
        }
        self.events.clear();
    }

    /// The `restart_h` entry of the restart that follows the current callback: a time
    /// event has its own; of several switches at once, the one with the shortest
    /// remembered step (the strictest).
    fn restart_slot(&self, switched: bool) -> Option<(usize, usize)> {
        if !switched {
            return Some((self.ng, 0));
        }
        let key = |e: &SwitchEvent| (e.index, usize::from(e.direction == Crossing::Rising));
        self.events.iter().map(key).min_by(|&(i, d), &(j, e)| {
            let (a, b) = (self.restart_h[i][d], self.restart_h[j][e]);
            // Known entries before unknown ones (NaN), then the shortest.
            match (a.is_nan(), b.is_nan()) {
                (false, true) => std::cmp::Ordering::Less,
                (true, false) => std::cmp::Ordering::Greater,
                _ => a.partial_cmp(&b).unwrap_or(std::cmp::Ordering::Equal),
            }
        })
    }

    /// Whether some switching function without a candidate has a sampled minimum that the
    /// graze search must look at (see [`GRAZE_TRIGGER`]).
    fn graze_suspected(&self) -> bool {
        (0..self.ng).any(|i| !self.has_candidate(i) && self.graze_triplet(i).is_some())
    }

    fn has_candidate(&self, i: usize) -> bool {
        self.candidates.iter().any(|c| c.index == i)
    }

    /// Sample `j` of function `i` as `(t, side · g)` for the graze check: the previous
    /// step's near-end sample first (if valid), then this step's rows.
    #[inline]
    fn graze_sample(&self, i: usize, sd: f64, j: usize) -> (f64, f64) {
        let off = usize::from(self.prev_valid);
        if j < off {
            (self.tprev, sd * self.gprev[i])
        } else {
            let k = j - off;
            (self.taus[k], sd * self.gs[k * self.ng + i])
        }
    }

    /// The first sampled interior minimum `j` of function `i`'s samples ([`Self::graze_sample`])
    /// whose parabola through `j − 1, j, j + 1` dips below [`GRAZE_TRIGGER`] times the
    /// sampled value, with the parabola's vertex inside the step. `None` also when a
    /// sample is not strictly on the side (a sign change the scan has dealt with, or a
    /// filtered one). Runs for every function on every step, so it reads the samples in
    /// place and computes a parabola only at a sampled minimum.
    fn graze_triplet(&self, i: usize) -> Option<usize> {
        let side = self.sides[i];
        if side == 0 {
            return None;
        }
        let sd = side as f64;
        let len = self.taus.len() + usize::from(self.prev_valid);
        let (t0, t1) = (self.step_t0, self.step_t1);
        let mut a = self.graze_sample(i, sd, 0);
        let mut b = self.graze_sample(i, sd, 1);
        if !(a.1 > 0.0 && b.1 > 0.0) {
            return None;
        }
        let mut found = None;
        for j in 1..len - 1 {
            let c = self.graze_sample(i, sd, j + 1);
            if c.1 <= 0.0 || c.1.is_nan() {
                return None;
            }
            if found.is_none() && b.1 < a.1 && b.1 <= c.1 {
                let (tv, pv) = parabola_vertex(a, b, c);
                if pv < GRAZE_TRIGGER * b.1 && tv > t0 && tv < t1 {
                    found = Some(j);
                }
            }
            (a, b) = (b, c);
        }
        found
    }

    /// Graze search for every function without a candidate whose samples suggest one
    /// (dense output ready, samples on it): the minimum of `side · g` between the samples is
    /// followed by successive parabolic interpolation on the dense output; where it is
    /// negative, `g` changed sign twice between two samples, and the crossing that passes
    /// the direction filter becomes a candidate with a bracket from the search's points.
    fn graze_search<S: System + ?Sized>(&mut self, sys: &mut S) {
        for i in 0..self.ng {
            if self.has_candidate(i) {
                continue;
            }
            let Some(j) = self.graze_triplet(i) else { continue };
            self.stats.graze_searches += 1;
            let side = self.sides[i];
            let sd = side as f64;
            let (t0, t1) = (self.step_t0, self.step_t1);
            let mut a = self.graze_sample(i, sd, j - 1);
            let mut b = self.graze_sample(i, sd, j);
            let mut c = self.graze_sample(i, sd, j + 1);
            for _ in 0..GRAZE_MAX_EVALS {
                let (tv, pv) = parabola_vertex(a, b, c);
                let w = c.0 - a.0;
                let promising = pv < GRAZE_TRIGGER * b.1 && tv > t0 && tv < t1 && (tv - b.0).abs() > 1e-9 * w;
                if !promising {
                    break;
                }
                let tv = tv.clamp(a.0 + 1e-3 * w, c.0 - 1e-3 * w);
                let fv = self.phi(sys, i, side, tv);
                if fv < 0.0 {
                    // Two sign changes around tv: the last point before it and the first
                    // after it with side · g > 0 bracket them (points before t₀ are not
                    // in this step, but then b or c is t₀ or later and lies before tv).
                    let left = if b.0 < tv { b } else { a };
                    let right = if b.0 > tv { b } else { c };
                    let filter = sys.switching_direction(i);
                    if filter.accepts(crossing_from(side)) && left.0 >= t0 {
                        self.candidates.push(Candidate { index: i, side, ta: left.0, fa: left.1, tb: tv, fb: fv });
                        self.stats.grazes_found += 1;
                    } else if filter.accepts(crossing_from(-side)) {
                        self.candidates.push(Candidate {
                            index: i,
                            side: -side,
                            ta: tv,
                            fa: -fv,
                            tb: right.0,
                            fb: -right.1,
                        });
                        self.stats.grazes_found += 1;
                    }
                    break;
                }
                // Keep the three points around the smallest value.
                if tv < b.0 {
                    if fv < b.1 {
                        (b, c) = ((tv, fv), b);
                    } else {
                        a = (tv, fv);
                    }
                } else if fv < b.1 {
                    (a, b) = (b, (tv, fv));
                } else {
                    c = (tv, fv);
                }
            }
        }
    }

    /// Event detection and location for the accepted trial step (Shampine & Thompson 2000):
    /// sign changes at the step end and at interior samples, the earliest zero located on
    /// the dense output. Returns the event time and fills `self.events`; updates the sides.
    fn detect_events<S: System + ?Sized>(&mut self, sys: &mut S) -> Option<f64> {
        let ng = self.ng;
        let ev = self.opts.events;
        let (t0, h, t1) = (self.step_t0, self.step_h, self.step_t1);
        let ns = if ev.samples > 0 && h >= ev.sample_min_step { ev.samples } else { 0 };
        self.taus.clear();
        self.taus.push(t0);
        if std::mem::take(&mut self.probe_next) {
            // Right after a switch the restart state sits within the location tolerance of
            // the switch surface, and a callback may have changed y (an impact). A sample
            // just after the start shows on which side the trajectory actually goes, so a
            // prompt return (or a filtered crossing followed by a return later in the step,
            // like a bouncing ball's whole flight within one long step) is not missed.
            let tol = ev.tol.max(1e-15 * t0.abs());
            let dt = (PROBE_FACTOR * tol).min(0.5 * h / (ns + 1) as f64);
            let tp = t0 + dt;
            if tp > t0 && tp < t1 {
                self.taus.push(tp);
            }
        }
        for k in 1..=ns {
            self.taus.push(t0 + h * (k as f64) / ((ns + 1) as f64));
        }
        self.near_end = None;
        if ns > 0 {
            let tn = t1 - NEAR_END_FRACTION * h / (ns + 1) as f64;
            if tn > *self.taus.last().unwrap() && tn < t1 {
                self.near_end = Some(self.taus.len());
                self.taus.push(tn);
            }
        }
        self.taus.push(t1);
        let last = self.taus.len() - 1;
        sys.switching(t1, &self.y1, &mut self.gs[last * ng..(last + 1) * ng]);
        self.stats.switching_evals += 1;
        let dense_samples = ev.sampling == Sampling::Dense;
        let interior = last > 1;
        if interior {
            if dense_samples {
                self.ensure_dense(sys);
            }
            self.sample_switching(sys, dense_samples);
        }
        self.scan(sys);
        let mut graze = interior && self.graze_suspected();
        if !dense_samples && interior && (graze || !self.candidates.is_empty()) {
            // Confirm the Hermite samples' verdict on the accurate interpolant.
            self.ensure_dense(sys);
            self.sample_switching(sys, true);
            self.scan(sys);
            graze = self.graze_suspected();
        }
        if graze {
            self.ensure_dense(sys);
            self.graze_search(sys);
        }
        if self.candidates.is_empty() {
            self.sides_from_end();
            return None;
        }
        self.ensure_dense(sys);
        // Locate: the earliest zero over all candidates.
        let mut best: Option<(f64, f64)> = None;
        for c in 0..self.candidates.len() {
            // The brackets hold g on the same interpolant (row 0: g(t₀, y₀) exactly, the
            // last row g(t₁, y₁), rows between and graze points on the dense output).
            let Candidate { index, side, ta, fa, mut tb, mut fb } = self.candidates[c];
            if let Some((_, bb)) = best {
                if ta >= bb {
                    continue;
                }
                if tb > bb {
                    tb = bb;
                    fb = self.phi(sys, index, side, tb);
                    if fb >= 0.0 {
                        // Not crossed yet at the current earliest event.
                        continue;
                    }
                }
            }
            let tol = ev.tol.max(1e-15 * tb.abs());
            if !(fa >= 0.0 && fb < 0.0) {
                continue; // cannot happen: the same interpolant gave these signs in `scan`
            }
            let mut rf = RootFinder::new(ta, fa, tb, fb, tol);
            while let Some(tc) = rf.next_point() {
                let fc = self.phi(sys, index, side, tc);
                rf.update(tc, fc);
            }
            let (a, b) = rf.bracket();
            if best.is_none_or(|(_, bb)| b < bb) {
                best = Some((a, b));
            }
        }
        let Some((_, tb)) = best else {
            self.sides_from_end();
            return None;
        };
        // All switching functions at the event point; those that crossed by then switch
        // together.
        self.interp_into_ytmp(tb, true);
        sys.switching(tb, &self.ytmp, &mut self.gtmp);
        self.stats.switching_evals += 1;
        self.events.clear();
        for c in 0..self.candidates.len() {
            let Candidate { index, side, ta, .. } = self.candidates[c];
            if ta < tb && side as f64 * self.gtmp[index] < 0.0 {
                self.events.push(SwitchEvent { t: tb, index, direction: crossing_from(side) });
            }
        }
        if self.events.is_empty() {
            self.sides_from_end();
            return None;
        }
        for (s, &g) in self.sides.iter_mut().zip(&self.gtmp) {
            let sg = sign(g);
            if sg != 0 {
                *s = sg;
            }
        }
        Some(tb)
    }
}

/// The crossing a switching function on `side` makes when it changes sign.
fn crossing_from(side: i8) -> Crossing {
    if side > 0 {
        Crossing::Falling
    } else {
        Crossing::Rising
    }
}

/// Vertex `(t, p(t))` of the parabola through three points with `t₀ < t₁ < t₂` (its
/// minimum when `f₁` lies below the chord, as at a sampled minimum).
fn parabola_vertex((x0, f0): (f64, f64), (x1, f1): (f64, f64), (x2, f2): (f64, f64)) -> (f64, f64) {
    let d1 = (f1 - f0) / (x1 - x0);
    let d2 = (f2 - f1) / (x2 - x1);
    let a = (d2 - d1) / (x2 - x0);
    if a <= 0.0 || a.is_nan() {
        return (x1, f1);
    }
    let tv = 0.5 * (x0 + x1) - d1 / (2.0 * a);
    (tv, f0 + d1 * (tv - x0) + a * (tv - x0) * (tv - x1))
}

/// Outcome of [`solve`]: the output (complete, or partial up to an error), the end state,
/// the counters and how it ended.
#[derive(Debug)]
pub struct Solution {
    /// What was output.
    pub output: Output,
    /// The state reached (to continue from).
    pub state: SolverState,
    /// Counters.
    pub stats: Stats,
    /// How the integration ended.
    pub result: Result<Outcome, SolveError>,
}

/// One-call integration of `sys` from `(t0, y0)` to `t_end`.
pub fn solve<S: System + ?Sized>(
    sys: &mut S,
    opts: Options,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    mut output: Output,
) -> Solution {
    let mut solver = match Solver::new(sys, opts) {
        Ok(s) => s,
        Err(e) => {
            return Solution {
                output,
                state: SolverState::new(t0, y0.to_vec()),
                stats: Stats::default(),
                result: Err(e),
            }
        }
    };
    let result = solver.init(t0, y0).and_then(|()| solver.integrate(sys, t_end, &mut output));
    Solution { output, state: solver.state(), stats: solver.stats(), result }
}
