//! The state with its variational equations as one system for the integrator, with the
//! saltation matrix applied at every located switch (see the module docs of
//! [`crate::analysis`] for why).

use super::{AnalysisError, ForcedSystem};
use gearvib_ode::{Direction, Options, Outcome, Output, Solver, SwitchAction, SwitchEvent, System, Tolerance};

/// `∛ε`: the step of a central difference that balances truncation (∝ h²) and rounding
/// (∝ ε/h) error, relative to the scale of the quantity differenced.
const CBRT_EPS: f64 = 6.055454452393343e-6;

/// What the saltation did in a propagation (cumulative over a [`Propagator`]'s runs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SaltationStats {
    /// Located switches at which a saltation matrix was applied.
    pub switches: u64,
    /// Switches with more than one switching function changing sign at once (a corner:
    /// the first one's surface is used, the derivative is not defined there).
    pub simultaneous: u64,
    /// The smallest `|dh/dt|` along `f⁻` met at a switch (units of h per s): the
    /// saltation's denominator; near 0 the orbit grazes the switching surface.
    pub min_crossing_rate: f64,
}

impl Default for SaltationStats {
    fn default() -> Self {
        SaltationStats { switches: 0, simultaneous: 0, min_crossing_rate: f64::INFINITY }
    }
}

/// Work buffers of the variational system.
#[derive(Debug, Clone)]
struct Scratch {
    f_minus: Vec<f64>,
    f_plus: Vec<f64>,
    xp: Vec<f64>,
    fp: Vec<f64>,
    fm: Vec<f64>,
    grad: Vec<f64>,
    g1: Vec<f64>,
    /// `∇h·vⱼ` per tangent vector at a switch.
    dirs: Vec<f64>,
    ysave: Vec<f64>,
    /// atol/rtol per component: the scale below which a component counts as small.
    floor: Vec<f64>,
    /// Relative difference step: `max(∛ε, 10ε/rtol)`. ∛ε balances truncation and rounding
    /// for a smooth function of unit scale, but its rounding error (ε^{2/3} ≈ 4e-11 of `Jv`)
    /// would exceed a tight rtol, and the step control would then chase that noise in the
    /// tangent components; at rtol 1e-12 the step is 2e-3 of each component (truncation
    /// ∝ its square, zero on a piecewise-linear branch).
    fd_rel: f64,
    jump: Option<f64>,
}

/// `[y; v₁; …; v_k]` with `ẏ = f(t, y)`, `v̇ⱼ = J(t, y) vⱼ`.
struct Variational<'a, S: ForcedSystem + ?Sized> {
    sys: &'a mut S,
    n: usize,
    cols: usize,
    saltation: bool,
    s: &'a mut Scratch,
    stats: &'a mut SaltationStats,
}

/// The difference step for direction `v` at state `x`: every component moves by at most `rel`
/// of its own scale `max(|xᵢ|, floorᵢ)` (floor = atol/rtol, the size below which the
/// integrator treats a component as absolute), so that a state mixing µm displacements and
/// m/s velocities is perturbed relative to each, not to the largest. `None` for `v = 0`.
///
/// Called for every tangent at every stage, so the common case is one branch-free pass (a
/// zero `vᵢ` gives a zero ratio, a NaN ratio loses every comparison as `f64::max` skipped
/// it); ‖x‖, the scale of a zero component without a floor, is formed only when such a
/// component moves. Measured 2.2× faster than the pass with the norm and `f64::max`.
fn fd_step(x: &[f64], v: &[f64], floor: &[f64], rel: f64) -> Option<f64> {
    let mut worst = 0.0f64;
    let mut zero_scale = false;
    for ((xi, vi), fl) in x.iter().zip(v).zip(floor) {
        let s = xi.abs().max(*fl);
        zero_scale |= s == 0.0 && *vi != 0.0;
        let r = vi.abs() / s;
        worst = if r > worst { r } else { worst };
    }
    if zero_scale {
        let norm = x.iter().map(|a| a * a).sum::<f64>().sqrt();
        let fallback = if norm > 0.0 { norm } else { 1.0 };
        worst = 0.0;
        for ((xi, vi), fl) in x.iter().zip(v).zip(floor) {
            if *vi != 0.0 {
                let s = xi.abs().max(*fl);
                worst = worst.max(vi.abs() / if s == 0.0 { fallback } else { s });
            }
        }
    }
    (worst > 0.0 && worst.is_finite()).then(|| rel / worst)
}

/// `out = J v` by central differences of `rhs` on the system's current branch.
fn fd_jvp<S: ForcedSystem + ?Sized>(sys: &mut S, t: f64, x: &[f64], v: &[f64], out: &mut [f64], s: &mut Scratch) {
    let Some(h) = fd_step(x, v, &s.floor, s.fd_rel) else {
        out.fill(0.0);
        return;
    };
    if sys.rhs_difference(t, x, v, h, out) {
        return;
    }
    for i in 0..x.len() {
        s.xp[i] = x[i] + h * v[i];
    }
    sys.rhs(t, &s.xp, &mut s.fp);
    for i in 0..x.len() {
        s.xp[i] = x[i] - h * v[i];
    }
    sys.rhs(t, &s.xp, &mut s.fm);
    for i in 0..x.len() {
        out[i] = (s.fp[i] - s.fm[i]) / (2.0 * h);
    }
}

impl<S: ForcedSystem + ?Sized> Variational<'_, S> {
    /// `dh/dt` along `f⁻` and the directional derivatives `∇h·vⱼ` of switching function
    /// `index` (analytic gradient if the system has one, else central differences).
    fn surface_rates(&mut self, t: f64, y: &[f64], index: usize) -> f64 {
        let n = self.n;
        let x = &y[..n];
        if let Some(ht) = self.sys.switching_gradient(t, x, index, &mut self.s.grad) {
            let rate = ht + dot(&self.s.grad, &self.s.f_minus);
            for j in 0..self.cols {
                self.s.dirs[j] = dot(&self.s.grad, &y[n * (1 + j)..n * (2 + j)]);
            }
            return rate;
        }
        // dh/dt along the old branch's flow: a central difference in time along f⁻ over the
        // time in which no component moves by more than ∛ε of its scale.
        let dt = fd_step(x, &self.s.f_minus, &self.s.floor, self.s.fd_rel).unwrap_or(CBRT_EPS * (1.0 + t.abs()));
        let eval = |sys: &mut S, s: &mut Scratch, tt: f64, dir: &[f64], h: f64| -> f64 {
            for i in 0..n {
                s.xp[i] = x[i] + h * dir[i];
            }
            sys.switching(tt, &s.xp, &mut s.g1);
            s.g1[index]
        };
        let fm = self.s.f_minus.clone();
        let hp = eval(self.sys, self.s, t + dt, &fm, dt);
        let hm = eval(self.sys, self.s, t - dt, &fm, -dt);
        let rate = (hp - hm) / (2.0 * dt);
        for j in 0..self.cols {
            let v = y[n * (1 + j)..n * (2 + j)].to_vec();
            let Some(h) = fd_step(x, &v, &self.s.floor, self.s.fd_rel) else {
                self.s.dirs[j] = 0.0;
                continue;
            };
            let a = eval(self.sys, self.s, t, &v, h);
            let b = eval(self.sys, self.s, t, &v, -h);
            self.s.dirs[j] = (a - b) / (2.0 * h);
        }
        rate
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl<S: ForcedSystem + ?Sized> System for Variational<'_, S> {
    fn dim(&self) -> usize {
        self.n * (1 + self.cols)
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.n;
        let (x, tangents) = y.split_at(n);
        let (dx, dtan) = dy.split_at_mut(n);
        self.sys.rhs(t, x, dx);
        for (v, dv) in tangents.chunks_exact(n).zip(dtan.chunks_exact_mut(n)) {
            if !self.sys.jvp(t, x, v, dv) {
                fd_jvp(self.sys, t, x, v, dv, self.s);
            }
        }
    }

    fn switching_count(&self) -> usize {
        self.sys.switching_count()
    }

    fn switching(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        self.sys.switching(t, &y[..self.n], g)
    }

    fn switching_direction(&self, index: usize) -> Direction {
        self.sys.switching_direction(index)
    }

    fn on_switch(&mut self, t: f64, y: &mut [f64], events: &[SwitchEvent]) -> SwitchAction {
        let n = self.n;
        // f⁻: the old branch's field at the switch point (the system is still on it).
        self.sys.rhs(t, &y[..n], &mut self.s.f_minus);
        self.s.ysave.copy_from_slice(&y[..n]);
        let action = self.sys.on_switch(t, &mut y[..n], events);
        if y[..n] != self.s.ysave[..] {
            self.s.jump = Some(t);
            return SwitchAction::Stop;
        }
        if self.saltation && self.cols > 0 && !events.is_empty() {
            self.sys.rhs(t, &y[..n], &mut self.s.f_plus);
            let rate = self.surface_rates(t, y, events[0].index);
            self.stats.switches += 1;
            if events.len() > 1 {
                self.stats.simultaneous += 1;
            }
            self.stats.min_crossing_rate = self.stats.min_crossing_rate.min(rate.abs());
            // vⱼ ← vⱼ + (f⁺ − f⁻)(∇h·vⱼ)/(dh/dt).
            for j in 0..self.cols {
                let c = self.s.dirs[j] / rate;
                let v = &mut y[n * (1 + j)..n * (2 + j)];
                for i in 0..n {
                    v[i] += (self.s.f_plus[i] - self.s.f_minus[i]) * c;
                }
            }
        }
        action
    }

    fn next_time_event(&self, t: f64) -> Option<f64> {
        self.sys.next_time_event(t)
    }

    fn on_time_event(&mut self, t: f64, y: &mut [f64]) -> SwitchAction {
        let n = self.n;
        self.s.ysave.copy_from_slice(&y[..n]);
        let action = self.sys.on_time_event(t, &mut y[..n]);
        if y[..n] != self.s.ysave[..] {
            self.s.jump = Some(t);
            return SwitchAction::Stop;
        }
        action
    }
}

/// Integrates a [`ForcedSystem`] together with `cols` tangent vectors, applying the
/// saltation matrix at every located switch. Reusable: one solver, allocated once.
pub struct Propagator {
    n: usize,
    cols: usize,
    solver: Solver,
    out: Output,
    scratch: Scratch,
    /// Apply saltation matrices at switches (default true; off only to show what they do).
    pub saltation: bool,
    /// Cumulative saltation counters.
    pub stats: SaltationStats,
}

impl Propagator {
    /// A propagator for `sys` with `cols` tangent vectors (0: the state only).
    pub fn new<S: ForcedSystem + ?Sized>(sys: &S, cols: usize, opts: Options) -> Result<Self, AnalysisError> {
        let n = sys.dim();
        let ng = sys.switching_count();
        // Tolerances: scalars apply to the tangents as they are; per-component vectors of the
        // state's length are extended to the tangents, entry (i, j) of V (units xᵢ/xⱼ) with
        // rtolᵢ and atolᵢ/floorⱼ — so each column is controlled relative to its direction's scale.
        let mut opts = opts;
        let first_n = |t: &Tolerance| match t {
            Tolerance::Scalar(v) => vec![*v; n],
            Tolerance::Vector(v) => v.iter().copied().take(n).collect(),
        };
        let (atol, rtol) = (first_n(&opts.atol), first_n(&opts.rtol));
        let rtol_min = rtol.iter().copied().filter(|r| *r > 0.0).fold(f64::INFINITY, f64::min);
        let fd_rel =
            if rtol_min.is_finite() { CBRT_EPS.max(10.0 * f64::EPSILON / rtol_min).min(1e-2) } else { CBRT_EPS };
        let floor: Vec<f64> = atol.iter().zip(&rtol).map(|(a, r)| if *r > 0.0 { a / r } else { *a }).collect();
        if let (Tolerance::Vector(a), Tolerance::Vector(r)) = (&opts.atol, &opts.rtol) {
            if a.len() == n && r.len() == n && cols == n {
                let mut aa = a.clone();
                let mut rr = r.clone();
                for fj in &floor {
                    let fj = if *fj > 0.0 { *fj } else { 1.0 };
                    aa.extend(a.iter().map(|ai| ai / fj));
                    rr.extend_from_slice(r);
                }
                opts.atol = Tolerance::Vector(aa);
                opts.rtol = Tolerance::Vector(rr);
            } else if a.len() == n && r.len() == n && cols > 0 {
                // Fewer columns than the dimension (Lyapunov vectors): a column is no
                // coordinate direction but a direction of unit norm after each
                // renormalisation, so its entries are controlled to rtolᵢ of that unit norm.
                let mut aa = a.clone();
                let mut rr = r.clone();
                for _ in 0..cols {
                    aa.extend_from_slice(r);
                    rr.extend_from_slice(r);
                }
                opts.atol = Tolerance::Vector(aa);
                opts.rtol = Tolerance::Vector(rr);
            }
        }
        let solver = Solver::with_dims(n * (1 + cols), ng, opts)?;
        let scratch = Scratch {
            f_minus: vec![0.0; n],
            f_plus: vec![0.0; n],
            xp: vec![0.0; n],
            fp: vec![0.0; n],
            fm: vec![0.0; n],
            grad: vec![0.0; n],
            g1: vec![0.0; ng],
            dirs: vec![0.0; cols],
            ysave: vec![0.0; n],
            floor,
            fd_rel,
            jump: None,
        };
        Ok(Propagator {
            n,
            cols,
            solver,
            out: Output::none().without_events(),
            scratch,
            saltation: true,
            stats: SaltationStats::default(),
        })
    }

    /// State dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of tangent vectors.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Starts at `(t0, y0)` with the tangent vectors `tangent` (`cols` columns of length
    /// `n`, contiguous), putting the system on the branch of `y0` first.
    pub fn start<S: ForcedSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y0: &[f64],
        tangent: &[f64],
    ) -> Result<(), AnalysisError> {
        let n = self.n;
        if y0.len() != n || tangent.len() != n * self.cols {
            return Err(AnalysisError::InvalidInput(format!(
                "state of {} and tangents of {} values for a system of dimension {n} with {} tangent vectors",
                y0.len(),
                tangent.len(),
                self.cols
            )));
        }
        sys.sync_branch(t0, y0);
        let mut y = Vec::with_capacity(n * (1 + self.cols));
        y.extend_from_slice(y0);
        y.extend_from_slice(tangent);
        self.solver.init(t0, &y)?;
        Ok(())
    }

    /// Integrates on to `t1`.
    pub fn advance<S: ForcedSystem + ?Sized>(&mut self, sys: &mut S, t1: f64) -> Result<(), AnalysisError> {
        self.scratch.jump = None;
        let mut v = Variational {
            sys,
            n: self.n,
            cols: self.cols,
            saltation: self.saltation,
            s: &mut self.scratch,
            stats: &mut self.stats,
        };
        let outcome = self.solver.integrate(&mut v, t1, &mut self.out)?;
        if let Some(t) = self.scratch.jump {
            return Err(AnalysisError::StateJump { t });
        }
        match outcome {
            Outcome::Reached => Ok(()),
            Outcome::Stopped { t } => Err(AnalysisError::Stopped { t }),
        }
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.solver.t()
    }

    /// Current state.
    pub fn state(&self) -> &[f64] {
        &self.solver.y()[..self.n]
    }

    /// Current tangent vectors (`cols` columns of length `n`).
    pub fn tangent(&self) -> &[f64] {
        &self.solver.y()[self.n..]
    }

    /// Replaces the tangent vectors (after a renormalisation) without restarting the
    /// branch bookkeeping: the state, its switching sides and the step size carry on.
    pub fn set_tangent(&mut self, tangent: &[f64]) -> Result<(), AnalysisError> {
        let mut st = self.solver.state();
        st.y[self.n..].copy_from_slice(tangent);
        st.fsal = None;
        self.solver.resume(st)?;
        Ok(())
    }
}
