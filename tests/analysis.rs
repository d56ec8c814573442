//! The generic analysis layer (src/analysis) on systems with known answers: saltation
//! matrices against finite differences of the period map, the driven pendulum's
//! period-doubling cascade against Feigenbaum's δ and brute-force simulation, Lyapunov
//! exponents against Floquet multipliers, the Lorenz system's published value and
//! two-trajectory divergence, and the 0–1 test.

use gearvib::analysis::cascade::FEIGENBAUM_DELTA;
use gearvib::analysis::{
    cascade, lyapunov_spectrum, lyapunov_two_trajectory, period_map, shoot, zero_one_test, AnalysisError,
    CascadeOptions, DMat, ForcedSystem, LyapunovOptions, Propagator, ShootingOptions,
};
use gearvib_ode::{Options, SwitchAction, SwitchEvent, System};
use std::f64::consts::PI;

// ---------------------------------------------------------------------------------------
// A bilinear oscillator with a damping jump at contact:
// x'' + 2ζx' + x + H(x − g)[k_c (x − g) + f₀ + c_c x'] = F cos ωt: a preloaded stop
// (the contact force jumps by f₀ + c_c x' at x = g, its spring part is continuous), so f
// jumps and the saltation matrix is S = [[1, 0], [−c_c − f₀/ẋ, 1]]; the f₀ terms of
// entry and exit add up (ẋ changes sign, and so does the jump).

#[derive(Debug, Clone)]
struct Bilinear {
    contact: bool,
    analytic: bool,
}

const ZETA: f64 = 0.05;
const GAP: f64 = 0.5;
const KC: f64 = 4.0;
const CC: f64 = 0.8;
const F0: f64 = 0.3;
const FORCE: f64 = 1.0;
const W: f64 = 1.2;

impl System for Bilinear {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        let mut a = -2.0 * ZETA * y[1] - y[0] + FORCE * (W * t).cos();
        if self.contact {
            a -= KC * (y[0] - GAP) + F0 + CC * y[1];
        }
        dy[1] = a;
    }
    fn switching_count(&self) -> usize {
        1
    }
    fn switching(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0] - GAP;
    }
    fn on_switch(&mut self, _t: f64, y: &mut [f64], _e: &[SwitchEvent]) -> SwitchAction {
        self.contact = y[0] > GAP;
        SwitchAction::Continue
    }
}

impl ForcedSystem for Bilinear {
    fn period(&self) -> Option<f64> {
        Some(2.0 * PI / W)
    }
    fn start(&self) -> (f64, Vec<f64>) {
        (0.0, vec![0.0, 0.0])
    }
    fn sync_branch(&mut self, _t: f64, y: &[f64]) {
        self.contact = y[0] > GAP;
    }
    fn jvp(&mut self, _t: f64, _y: &[f64], v: &[f64], out: &mut [f64]) -> bool {
        if !self.analytic {
            return false;
        }
        let (k, c) = if self.contact { (1.0 + KC, 2.0 * ZETA + CC) } else { (1.0, 2.0 * ZETA) };
        out[0] = v[1];
        out[1] = -k * v[0] - c * v[1];
        true
    }
    fn switching_gradient(&mut self, _t: f64, _y: &[f64], _i: usize, grad: &mut [f64]) -> Option<f64> {
        if !self.analytic {
            return None;
        }
        grad[0] = 1.0;
        grad[1] = 0.0;
        Some(0.0)
    }
}

fn opts(rtol: f64) -> Options {
    Options::default().with_tol(rtol, rtol)
}

/// Central differences of the period map, column by column.
fn fd_monodromy<S: ForcedSystem>(sys: &mut S, o: &Options, t0: f64, x: &[f64], duration: f64, h: f64) -> DMat {
    let n = x.len();
    let mut m = DMat::zeros(n, n);
    for j in 0..n {
        let mut xp = x.to_vec();
        let mut xm = x.to_vec();
        xp[j] += h;
        xm[j] -= h;
        let (yp, _) = period_map(sys, o, t0, &xp, duration, false).unwrap();
        let (ym, _) = period_map(sys, o, t0, &xm, duration, false).unwrap();
        for i in 0..n {
            m.set(i, j, (yp[i] - ym[i]) / (2.0 * h));
        }
    }
    m
}

fn max_diff(a: &DMat, b: &DMat) -> f64 {
    a.data.iter().zip(&b.data).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn saltation_makes_the_monodromy_match_finite_differences_through_contact() {
    let o = opts(1e-12);
    for analytic in [true, false] {
        let mut sys = Bilinear { contact: false, analytic };
        let t_per = sys.period().unwrap();
        // A state on the steady motion (which crosses into contact twice per period).
        let (x0, _) = period_map(&mut sys, &o, 0.0, &[0.0, 0.0], 40.0 * t_per, false).unwrap();
        let t0 = 40.0 * t_per;
        let duration = 3.0 * t_per;
        let mut prop = Propagator::new(&sys, 2, o.clone()).unwrap();
        prop.start(&mut sys, t0, &x0, &DMat::identity(2).data).unwrap();
        prop.advance(&mut sys, t0 + duration).unwrap();
        let m = DMat { rows: 2, cols: 2, data: prop.tangent().to_vec() };
        assert!(prop.stats.switches >= 4, "the orbit must switch: {:?}", prop.stats);
        // FD with h = 1e-5: truncation ~h²·|P'''| and rounding ~rtol/h, both well below 1e-5
        // relative to |M| (checked by the agreement of h = 1e-5 and 1e-4 below).
        let fd = fd_monodromy(&mut sys, &o, t0, &x0, duration, 1e-5);
        let fd2 = fd_monodromy(&mut sys, &o, t0, &x0, duration, 1e-4);
        let scale = fd.max_abs();
        assert!(max_diff(&fd, &fd2) < 1e-5 * scale, "FD not converged: {fd:?} {fd2:?}");
        let err = max_diff(&m, &fd) / scale;
        assert!(err < 1e-5, "analytic {analytic}: monodromy {m:?} vs finite differences {fd:?}: rel. error {err:e}");
        // Without the saltation matrices the variational equations miss the damping jump.
        let mut bare = Propagator::new(&sys, 2, o.clone()).unwrap();
        bare.saltation = false;
        bare.start(&mut sys, t0, &x0, &DMat::identity(2).data).unwrap();
        bare.advance(&mut sys, t0 + duration).unwrap();
        let mb = DMat { rows: 2, cols: 2, data: bare.tangent().to_vec() };
        assert!(max_diff(&mb, &fd) / scale > 0.05, "saltation should matter here: {mb:?} vs {fd:?}");
    }
}

#[test]
fn a_state_jump_at_a_switch_is_refused() {
    #[derive(Clone)]
    struct Bouncer;
    impl System for Bouncer {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = -1.0;
        }
        fn switching_count(&self) -> usize {
            1
        }
        fn switching(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
            g[0] = y[0];
        }
        fn on_switch(&mut self, _t: f64, y: &mut [f64], _e: &[SwitchEvent]) -> SwitchAction {
            y[1] *= -0.8;
            SwitchAction::Continue
        }
    }
    impl ForcedSystem for Bouncer {
        fn period(&self) -> Option<f64> {
            Some(1.0)
        }
        fn start(&self) -> (f64, Vec<f64>) {
            (0.0, vec![1.0, 0.0])
        }
        fn sync_branch(&mut self, _t: f64, _y: &[f64]) {}
    }
    let r = period_map(&mut Bouncer, &opts(1e-10), 0.0, &[1.0, 0.0], 3.0, true);
    assert!(matches!(r, Err(AnalysisError::StateJump { .. })), "{r:?}");
}

// ---------------------------------------------------------------------------------------
// The damped driven pendulum θ'' + 0.5θ' + sin θ = A cos(2t/3) (Baker & Gollub), optionally
// with a damping zone |θ mod 2π| > π/2 (extra damping c_z there), a contact-like switch.

#[derive(Debug, Clone)]
struct Pendulum {
    amplitude: f64,
    zone_damping: f64,
    /// Extra gravity-like stiffness in the zone: the torque −k_z sin θ jumps by k_z at its edge.
    zone_stiffness: f64,
    in_zone: bool,
}

impl Pendulum {
    fn new(amplitude: f64) -> Self {
        Pendulum { amplitude, zone_damping: 0.0, zone_stiffness: 0.0, in_zone: false }
    }
}

impl Pendulum {
    fn has_zone(&self) -> bool {
        self.zone_damping != 0.0 || self.zone_stiffness != 0.0
    }
    /// Damping and gravity factor on the current branch.
    fn coefficients(&self) -> (f64, f64) {
        if self.in_zone {
            (0.5 + self.zone_damping, 1.0 + self.zone_stiffness)
        } else {
            (0.5, 1.0)
        }
    }
}

impl System for Pendulum {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (c, k) = self.coefficients();
        dy[0] = y[1];
        dy[1] = -c * y[1] - k * y[0].sin() + self.amplitude * (2.0 * t / 3.0).cos();
    }
    fn switching_count(&self) -> usize {
        usize::from(self.has_zone())
    }
    fn switching(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        if self.has_zone() {
            g[0] = -y[0].cos(); // > 0 where |θ mod 2π| > π/2
        }
    }
    fn on_switch(&mut self, _t: f64, y: &mut [f64], _e: &[SwitchEvent]) -> SwitchAction {
        self.in_zone = -y[0].cos() > 0.0;
        SwitchAction::Continue
    }
}

impl ForcedSystem for Pendulum {
    fn period(&self) -> Option<f64> {
        Some(3.0 * PI)
    }
    fn start(&self) -> (f64, Vec<f64>) {
        (0.0, vec![0.0, 0.0])
    }
    fn sync_branch(&mut self, _t: f64, y: &[f64]) {
        self.in_zone = self.has_zone() && -y[0].cos() > 0.0;
    }
    fn jvp(&mut self, _t: f64, y: &[f64], v: &[f64], out: &mut [f64]) -> bool {
        let (c, k) = self.coefficients();
        out[0] = v[1];
        out[1] = -k * y[0].cos() * v[0] - c * v[1];
        true
    }
}

fn pendulum_cascade(rtol: f64, doublings: usize) -> gearvib::analysis::Cascade {
    let mut p = Pendulum::new(1.06);
    let mut o = opts(rtol);
    o.h_max = 3.0 * PI / 8.0;
    let mut sh = ShootingOptions::new(o);
    sh.tol = (100.0 * rtol).max(1e-11);
    let mut c = CascadeOptions::new(sh);
    c.tol_param = 1e-10;
    c.doublings = doublings;
    cascade(
        &mut p,
        |s: &mut Pendulum, a| {
            s.amplitude = a;
            Ok(())
        },
        1.06,
        1.09,
        0.0,
        &[0.0, 0.0],
        &c,
    )
    .unwrap()
}

/// The first four doubling points of the pendulum: δ₂ and δ₃ within 1 % of Feigenbaum's δ
/// (the universal limit; the pendulum's stroboscopic map has a quadratic extremum), each
/// point refined to a bracket of 1e-10 and changing by less than 1e-9 from rtol 1e-10 to
/// 1e-12 (the integration error is not what limits them).
#[test]
fn pendulum_cascade_converges_to_feigenbaum() {
    let fine = pendulum_cascade(1e-12, 4);
    let coarse = pendulum_cascade(1e-10, 4);
    println!("p = {:?}, δ = {:?}; at rtol 1e-10 {:?}", fine.doubling_points, fine.delta, coarse.doubling_points);
    assert_eq!(fine.doubling_points.len(), 4);
    assert_eq!(fine.periods, vec![1, 2, 4, 8]);
    for (a, b) in fine.doubling_points.iter().zip(&coarse.doubling_points) {
        assert!((a - b).abs() < 1e-9, "p changes with rtol: {a} vs {b}");
    }
    for &(lo, hi) in &fine.brackets {
        assert!(hi - lo <= 1e-10);
    }
    assert!(fine.doubling_points.windows(2).all(|w| w[1] > w[0]));
    assert_eq!(fine.delta.len(), 2);
    for d in &fine.delta {
        assert!((d / FEIGENBAUM_DELTA - 1.0).abs() < 0.01, "δ = {:?}", fine.delta);
    }
}

/// Brute force, independent of the multipliers: simulating the pendulum on either side of
/// the first doubling point gives a period-1 attractor just below and a period-2 one just
/// above it (stroboscopic samples after a long transient).
#[test]
fn first_doubling_point_separates_period_one_from_period_two_in_simulation() {
    let c = pendulum_cascade(1e-11, 1);
    let p1 = c.doubling_points[0];
    let o = opts(1e-11);
    let t = 3.0 * PI;
    let strobe = |a: f64| -> Vec<Vec<f64>> {
        let mut sys = Pendulum::new(a);
        let (mut x, _) = period_map(&mut sys, &o, 0.0, &[0.0, 0.0], 3000.0 * t, false).unwrap();
        let mut out = vec![x.clone()];
        for k in 0..3 {
            x = period_map(&mut sys, &o, (3000 + k) as f64 * t, &x, t, false).unwrap().0;
            out.push(x.clone());
        }
        out
    };
    let d = |a: &[f64], b: &[f64]| (a[0] - b[0]).hypot(a[1] - b[1]);
    let below = strobe(p1 - 1e-3);
    assert!(d(&below[0], &below[1]) < 1e-6 && d(&below[1], &below[2]) < 1e-6, "{below:?}");
    let above = strobe(p1 + 1e-3);
    assert!(d(&above[0], &above[1]) > 1e-3, "{above:?}");
    assert!(d(&above[0], &above[2]) < 1e-6 && d(&above[1], &above[3]) < 1e-6, "{above:?}");
}

// ---------------------------------------------------------------------------------------
// Lyapunov exponents.

/// On the stable period-1 orbit at A = 1.06 the variational exponents equal the Floquet
/// exponents ln|μ|/T of the orbit found by shooting, and their sum is the trace of the
/// Jacobian, −0.5, exactly (volume contraction, independent of the orbit).
#[test]
fn lyapunov_on_a_periodic_orbit_matches_floquet() {
    let o = opts(1e-11);
    let mut p = Pendulum::new(1.06);
    let t = 3.0 * PI;
    let (x, _) = period_map(&mut p, &o, 0.0, &[0.0, 0.0], 300.0 * t, false).unwrap();
    let orbit = shoot(&mut p, 0.0, &x, 1, &ShootingOptions::new(o.clone())).unwrap();
    assert!(orbit.is_stable());
    let floquet = orbit.floquet_exponents();
    let mut lo = LyapunovOptions::new(o, 50.0 * t, 200.0 * t);
    lo.exponents = 2;
    let l = lyapunov_spectrum(&mut p, 0.0, &orbit.state, &lo).unwrap();
    println!("A = 1.06: Lyapunov {:?}, Floquet {floquet:?}, multipliers {:?}", l.exponents, orbit.multipliers);
    assert!(l.exponents[0] < 0.0);
    // After the transient the tangent vectors lie in the eigen-directions, and every period
    // multiplies them by |μ|: agreement to the integration error.
    for (a, b) in l.exponents.iter().zip(&floquet) {
        assert!((a - b).abs() < 1e-6, "Lyapunov {:?} vs Floquet {floquet:?}", l.exponents);
    }
    assert!((l.exponents.iter().sum::<f64>() + 0.5).abs() < 1e-8, "{:?}", l.exponents);
}

#[derive(Debug, Clone)]
struct Lorenz;

impl System for Lorenz {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = 10.0 * (y[1] - y[0]);
        dy[1] = y[0] * (28.0 - y[2]) - y[1];
        dy[2] = y[0] * y[1] - 8.0 / 3.0 * y[2];
    }
}

impl ForcedSystem for Lorenz {
    fn period(&self) -> Option<f64> {
        None
    }
    fn start(&self) -> (f64, Vec<f64>) {
        (0.0, vec![1.0, 1.0, 1.0])
    }
    fn sync_branch(&mut self, _t: f64, _y: &[f64]) {}
    // No analytic Jacobian: the finite-difference path.
}

/// The Lorenz system at σ = 10, ρ = 28, β = 8/3: λ₁ = 0.9056 s⁻¹ (Sprott, *Chaos and
/// Time-Series Analysis*, 2003, Table A.1) within 2 %; λ₂ = 0 (the flow direction) within
/// 0.02; the sum −(σ + 1 + β) = −13.667 exactly up to the integration (the divergence of
/// the field is constant). Averaged over 1500 time units: the running estimate's spread
/// over the last half of the run is asserted below 1 %, so the 2 % is not luck.
#[test]
fn lyapunov_spectrum_of_lorenz() {
    let mut sys = Lorenz;
    let (t0, y0) = sys.start();
    let mut lo = LyapunovOptions::new(opts(1e-10), 50.0, 1500.0);
    lo.exponents = 3;
    lo.interval = Some(0.5);
    let l = lyapunov_spectrum(&mut sys, t0, &y0, &lo).unwrap();
    let [l1, l2, l3] = [l.exponents[0], l.exponents[1], l.exponents[2]];
    println!("Lorenz: λ = {:?}, sum {}", l.exponents, l1 + l2 + l3);
    assert!((l1 / 0.9056 - 1.0).abs() < 0.02, "λ₁ = {l1}");
    assert!(l2.abs() < 0.02, "λ₂ = {l2}");
    assert!(((l1 + l2 + l3) / (-(10.0 + 1.0 + 8.0 / 3.0)) - 1.0).abs() < 1e-4, "{:?}", l.exponents);
    let tail: Vec<f64> = l.running[l.running.len() / 2..].iter().map(|r| r.1).collect();
    let spread = tail.iter().fold(f64::MIN, |a, &b| a.max(b)) - tail.iter().fold(f64::MAX, |a, &b| a.min(b));
    assert!(spread < 0.01 * l1, "running λ₁ {:?}", l.running);
    // The two-trajectory estimate agrees with the variational one on the same reference
    // trajectory. d₀ = 1e-6·|y₀|: far above the restarted neighbour's integration error
    // (rtol·|y| ≈ 2e-9), and small enough to grow linearly over an interval.
    let two = lyapunov_two_trajectory(&sys, t0, &y0, 1e-6, &LyapunovOptions { exponents: 1, ..lo }).unwrap();
    println!("Lorenz: {two:?}");
    assert!((two.two_trajectory / two.variational - 1.0).abs() < 0.005, "{two:?}");
    assert!((two.variational / 0.9056 - 1.0).abs() < 0.02, "{two:?}");
}

/// The standard error of λ₁ ([`gearvib::analysis::LyapunovResult::stderr`]) says how far a
/// finite average may be from the exponent: on Lorenz, 40 consecutive estimates over 100
/// time units each scatter with a sample σ (itself uncertain by about 11 % with 40 values)
/// that the median of the runs' own standard errors matches within a factor of 1.5 (on 100
/// chunks of a 20 000-unit run the estimator's median was 0.99 of the scatter at 200
/// intervals, 0.8 at 800; batch means over ten blocks gave 2.5 times it), and the published
/// 0.9056 lies within three standard errors of their mean.
#[test]
fn lyapunov_standard_error_matches_the_scatter_of_independent_estimates() {
    let mut sys = Lorenz;
    let (mut t, mut y) = sys.start();
    let mut lo = LyapunovOptions::new(opts(1e-10), 50.0, 100.0);
    lo.interval = Some(0.5);
    let mut estimates = Vec::new();
    let mut errors = Vec::new();
    for _ in 0..40 {
        let l = lyapunov_spectrum(&mut sys, t, &y, &lo).unwrap();
        estimates.push(l.exponents[0]);
        errors.push(l.stderr.unwrap());
        (t, y) = l.end.clone();
        lo.transient = 0.0;
    }
    let n = estimates.len() as f64;
    let mean = estimates.iter().sum::<f64>() / n;
    let scatter = (estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    errors.sort_by(f64::total_cmp);
    let median = errors[errors.len() / 2];
    println!("Lorenz, 40 × 100 time units: mean λ₁ {mean}, scatter {scatter}, median standard error {median}");
    assert!(median > scatter / 1.5 && median < 1.5 * scatter, "median standard error {median}, scatter {scatter}");
    assert!((mean - 0.9056).abs() < 3.0 * scatter / n.sqrt(), "mean {mean}, scatter {scatter}");
}

/// Two forced linear oscillators with close decay rates, in coordinates (x, v/ω) where free
/// motion turns without changing the norm: λ₁ = −ζ₁ω₁ = −0.010 and λ₂ = −ζ₂ω₂ = −0.012
/// exactly, so a random tangent vector aligns with the first only as e^{−0.002 t}.
#[derive(Debug, Clone)]
struct TwoModes;

const TWO_MODES: [(f64, f64); 2] = [(1.3, 0.010), (2.1, 0.012)];

impl System for TwoModes {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        for (i, &(w, rate)) in TWO_MODES.iter().enumerate() {
            let (x, u) = (y[2 * i], y[2 * i + 1]);
            dy[2 * i] = w * u;
            dy[2 * i + 1] = -w * x - 2.0 * rate * u + t.cos() / w;
        }
    }
}

impl ForcedSystem for TwoModes {
    fn period(&self) -> Option<f64> {
        Some(2.0 * PI)
    }
    fn start(&self) -> (f64, Vec<f64>) {
        (0.0, vec![0.0; 4])
    }
    fn sync_branch(&mut self, _t: f64, _y: &[f64]) {}
}

/// A start vector carried over from a neighbouring run ([`LyapunovOptions::start`], what a
/// sweep's chain passes from point to point) removes the alignment bias that a random start
/// leaves where the two leading exponents are close: 50 periods of alignment and 200 of
/// averaging on [`TwoModes`] from a random start, then the same lengths again from where
/// that run ended, once with its final tangent and once with a random start.
#[test]
fn a_carried_tangent_vector_removes_the_alignment_bias() {
    let mut sys = TwoModes;
    let (t0, y0) = sys.start();
    let period = 2.0 * PI;
    let lo = LyapunovOptions::new(opts(1e-10), 50.0 * period, 200.0 * period);
    let first = lyapunov_spectrum(&mut sys, t0, &y0, &lo).unwrap();
    let (t1, y1) = first.end.clone();
    let random = lyapunov_spectrum(&mut sys, t1, &y1, &lo).unwrap();
    let carried =
        lyapunov_spectrum(&mut sys, t1, &y1, &LyapunovOptions { start: Some(first.tangent.clone()), ..lo.clone() })
            .unwrap();
    let exact = -TWO_MODES[0].1;
    let (e_random, e_carried) = (random.exponents[0] - exact, carried.exponents[0] - exact);
    println!(
        "two modes: λ₁ random start {} (error {e_random}), carried {} (error {e_carried})",
        random.exponents[0], carried.exponents[0]
    );
    assert!(e_carried.abs() < 0.2 * e_random.abs(), "carried {e_carried}, random {e_random}");
    // A start vector of the wrong length is ignored (pseudo-random start instead).
    let wrong = lyapunov_spectrum(&mut sys, t1, &y1, &LyapunovOptions { start: Some(vec![1.0; 3]), ..lo }).unwrap();
    assert_eq!(wrong.exponents, random.exponents);
}

/// The pendulum with 20 % more gravity where |θ mod 2π| > π/2 (the torque jumps by 0.2 at
/// the zone's edge, a force discontinuity like a contact's): at A = 1.2 chaotic, at
/// A = 1.15 periodic. On the same reference trajectory the variational estimate with
/// saltation agrees with two-trajectory divergence — which uses neither Jacobians nor
/// saltation — to their method errors (measured 2e-5 relative; 0.5 % asserted); without
/// saltation the variational estimate is off by 40 % in the chaotic case and has the wrong
/// sign in the periodic one.
#[test]
fn lyapunov_through_switches_agrees_with_two_trajectory_divergence() {
    let t = 3.0 * PI;
    for (a, chaotic) in [(1.2, true), (1.15, false)] {
        let p = Pendulum { amplitude: a, zone_damping: 0.0, zone_stiffness: 0.2, in_zone: false };
        let lo = LyapunovOptions::new(opts(1e-11), 20.0 * t, 1500.0 * t);
        let d = lyapunov_two_trajectory(&p, 0.0, &[0.0, 0.0], 1e-7, &lo).unwrap();
        let bare =
            lyapunov_two_trajectory(&p, 0.0, &[0.0, 0.0], 1e-7, &LyapunovOptions { saltation: false, ..lo }).unwrap();
        println!("A = {a}: {d:?}; without saltation {bare:?}");
        let l1 = d.variational;
        assert_eq!(l1 > 0.05, chaotic, "A = {a}: λ₁ = {l1}");
        assert!(chaotic || l1 < -0.05, "A = {a}: λ₁ = {l1}");
        assert!((d.two_trajectory / l1 - 1.0).abs() < 5e-3, "A = {a}: {d:?}");
        assert!((bare.variational / d.two_trajectory - 1.0).abs() > 0.2, "saltation should matter: {bare:?}");
    }
    // Switches were crossed, and the saltation counted them.
    let mut p = Pendulum { amplitude: 1.2, zone_damping: 0.0, zone_stiffness: 0.2, in_zone: false };
    let l = lyapunov_spectrum(&mut p, 0.0, &[0.0, 0.0], &LyapunovOptions::new(opts(1e-11), 0.0, 100.0 * t)).unwrap();
    assert!(l.saltation.switches > 100, "{:?}", l.saltation);
}

// ---------------------------------------------------------------------------------------
// The 0–1 test on the pendulum: θ' sampled once per excitation period.

fn strobe_velocity(a: f64, samples: usize) -> Vec<f64> {
    let o = opts(1e-10);
    let t = 3.0 * PI;
    let mut p = Pendulum::new(a);
    let (mut x, _) = period_map(&mut p, &o, 0.0, &[0.0, 0.0], 200.0 * t, false).unwrap();
    let mut prop = Propagator::new(&p, 0, o).unwrap();
    prop.start(&mut p, 200.0 * t, &x, &[]).unwrap();
    (0..samples)
        .map(|k| {
            prop.advance(&mut p, (201 + k) as f64 * t).unwrap();
            x.copy_from_slice(prop.state());
            x[1]
        })
        .collect()
}

#[test]
fn zero_one_test_tells_the_pendulum_regimes_apart() {
    let chaotic = zero_one_test(&strobe_velocity(1.5, 2000)).unwrap();
    assert!(chaotic > 0.9, "A = 1.5: K = {chaotic}");
    // Period 2 at A = 1.07 (between the first two doubling points).
    let periodic = zero_one_test(&strobe_velocity(1.07, 2000)).unwrap();
    println!("0–1 test: K = {chaotic} at A = 1.5, {periodic} at A = 1.07");
    assert!(periodic.abs() < 0.1, "A = 1.07: K = {periodic}");
}

// ---------------------------------------------------------------------------------------
// Shooting on a linear oscillator with a closed-form periodic solution and monodromy.

#[derive(Debug, Clone)]
struct Linear;

const LZ: f64 = 0.1;
const LW: f64 = 1.3;

impl System for Linear {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -2.0 * LZ * y[1] - y[0] + (LW * t).cos();
    }
}

impl ForcedSystem for Linear {
    fn period(&self) -> Option<f64> {
        Some(2.0 * PI / LW)
    }
    fn start(&self) -> (f64, Vec<f64>) {
        (0.0, vec![0.0, 0.0])
    }
    fn sync_branch(&mut self, _t: f64, _y: &[f64]) {}
}

/// x'' + 2ζx' + x = cos ωt: the periodic solution is Re(X e^{iωt}) with
/// X = 1/(1 − ω² + 2iζω), and the multipliers are e^{(−ζ ± i√(1−ζ²))T}. Shooting from rest
/// (one Newton step suffices for a linear map) with the differenced Jacobian and per-component
/// tolerance vectors must give both to the integration tolerance.
#[test]
fn shooting_a_linear_oscillator_gives_the_closed_form_orbit_and_multipliers() {
    let o = Options { rtol: vec![1e-12, 1e-12].into(), atol: vec![1e-14, 1e-13].into(), ..Default::default() };
    // No cap on the Newton correction: the first step lands on the orbit (a linear map), the
    // second confirms it.
    let sh = ShootingOptions { max_step: f64::INFINITY, ..ShootingOptions::new(o) };
    let orbit = shoot(&mut Linear, 0.0, &[0.0, 0.0], 1, &sh).unwrap();
    let (re, im) = (1.0 - LW * LW, 2.0 * LZ * LW);
    let d = re * re + im * im;
    let (xr, xi) = (re / d, -im / d);
    assert!((orbit.state[0] - xr).abs() < 1e-10 && (orbit.state[1] + LW * xi).abs() < 1e-10, "{:?}", orbit.state);
    assert!(orbit.newton_iterations <= 2, "{}", orbit.newton_iterations);
    let t = 2.0 * PI / LW;
    let modulus = (-LZ * t).exp();
    let angle = (1.0 - LZ * LZ).sqrt() * t;
    for (mr, mi) in &orbit.multipliers {
        assert!((mr.hypot(*mi) - modulus).abs() < 1e-9, "{:?}", orbit.multipliers);
        let (er, ei) = (modulus * angle.cos(), modulus * angle.sin());
        assert!(
            (mr - er).abs() < 1e-9 && (mi.abs() - ei.abs()).abs() < 1e-9,
            "{:?} vs {er} ± {ei}i",
            orbit.multipliers
        );
    }
    for l in orbit.floquet_exponents() {
        assert!((l + LZ).abs() < 1e-9);
    }
}

/// A cascade over a range without a doubling is an error that says so.
#[test]
fn a_cascade_range_without_doubling_is_an_error() {
    let mut p = Pendulum::new(1.06);
    let mut c = CascadeOptions::new(ShootingOptions::new(opts(1e-10)));
    c.first_step = 1e-3;
    let r = cascade(
        &mut p,
        |s: &mut Pendulum, a| {
            s.amplitude = a;
            Ok(())
        },
        1.06,
        1.065,
        0.0,
        &[0.0, 0.0],
        &c,
    );
    match r {
        Err(e @ AnalysisError::NoDoubling { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("no period doubling") && msg.contains("1.065"), "{msg}");
        }
        other => panic!("{other:?}"),
    }
    let autonomous = cascade(&mut Lorenz, |_: &mut Lorenz, _| Ok(()), 0.0, 1.0, 0.0, &[1.0, 1.0, 1.0], &c);
    assert!(matches!(autonomous, Err(AnalysisError::NotPeriodic(_))), "{autonomous:?}");
}
