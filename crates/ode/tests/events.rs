//! Event location against analytic switching times.

mod common;

use std::cell::Cell;
use std::f64::consts::PI;
use std::rc::Rc;

use common::Backlash;
use gearvib_ode::{
    Crossing, Direction, EventOptions, Method, Options, Output, Sampling, Solver, SwitchAction, SwitchEvent, System,
};

const G: f64 = 9.81;

/// x'' = −g with the floor x = 0 as switching function.
struct Ball {
    restitution: f64,
    stop_at_impact: bool,
    impacts: usize,
}

impl System for Ball {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -G;
    }
    fn switching_count(&self) -> usize {
        1
    }
    fn switching(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0];
    }
    fn switching_direction(&self, _i: usize) -> Direction {
        Direction::Falling
    }
    fn on_switch(&mut self, _t: f64, y: &mut [f64], ev: &[SwitchEvent]) -> SwitchAction {
        assert_eq!(ev.len(), 1);
        self.impacts += 1;
        y[1] *= -self.restitution;
        if self.stop_at_impact {
            SwitchAction::Stop
        } else {
            SwitchAction::Continue
        }
    }
}

/// Free fall from x₀ = 1 m with v₀ = 2 m/s upwards: the first crossing of x = 0 is at
/// t* = (v₀ + √(v₀² + 2 g x₀))/g. The solution is a quadratic polynomial, which DOP853's
/// step and its dense output reproduce up to rounding (they are exact for polynomials of
/// degree ≤ 7), so the located time is limited only by the bracket width 1e-14 s and
/// rounding (~1e-16): 1e-12 s is a safe bound with two orders of margin.
#[test]
fn free_fall_crossing_time() {
    for method in [Method::Dop853, Method::Dopri5] {
        let mut sys = Ball { restitution: 1.0, stop_at_impact: true, impacts: 0 };
        let (x0, v0) = (1.0, 2.0);
        let t_star = (v0 + (v0 * v0 + 2.0 * G * x0).sqrt()) / G;
        let mut s = Solver::new(&sys, Options::new(method)).unwrap();
        s.init(0.0, &[x0, v0]).unwrap();
        let mut out = Output::steps();
        let r = s.integrate(&mut sys, 10.0, &mut out).unwrap();
        let ev = out.events[0];
        eprintln!("{method:?}: crossing at {:.17}, exact {t_star:.17}, error {:.2e} s", ev.t, ev.t - t_star);
        assert!(matches!(r, gearvib_ode::Outcome::Stopped { .. }));
        assert_eq!(out.events.len(), 1);
        assert_eq!(ev.direction, Crossing::Falling);
        assert!((ev.t - t_star).abs() <= 1e-12);
        // The event time is the right end of the bracket: the recorded pre-switch state lies
        // on the new side (x ≤ 0), at most |v|·1e-14 m beyond the floor.
        let (tl, yl) = out.steps.last().unwrap();
        assert_eq!(tl, s.t());
        let (_, ypre) = (out.steps.t[out.steps.len() - 2], out.steps.state(out.steps.len() - 2));
        assert!(ypre[0] <= 0.0 && ypre[0] > -20.0 * 1e-14, "x = {}", ypre[0]);
        assert_eq!(yl[1], -ypre[1]); // the post-impact state is stored too
    }
}

/// Bouncing ball with restitution e = 0.8 dropped from rest at x₀ = 1 m. Impact k (k ≥ 1)
/// is at t_k = t₁ (1 + 2 Σ_{j=1}^{k−1} eʲ), t₁ = √(2x₀/g). Every flight is a parabola
/// (integrated exactly), so the only error is the location: each impact is found at most
/// 1e-14 s late, which delays the following flight by at most (1 + 2e)·1e-14 s (the state
/// at the bracket end is slightly past the floor); over 15 impacts the accumulated error is
/// below 15 · 2.6 · 1e-14 s ≈ 4e-13 s < 1e-12 s.
#[test]
fn bouncing_ball_impact_times() {
    let e = 0.8;
    let mut sys = Ball { restitution: e, stop_at_impact: false, impacts: 0 };
    let x0 = 1.0f64;
    let t1 = (2.0 * x0 / G).sqrt();
    let exact: Vec<f64> = (1..=15).map(|k| t1 * (1.0 + 2.0 * (1..k).map(|j| e.powi(j)).sum::<f64>())).collect();
    // Stop before the impacts accumulate (at 9 t₁).
    let t_end = exact[14] + 0.5 * (exact[14] - exact[13]);
    let mut s = Solver::new(&sys, Options::default()).unwrap();
    s.init(0.0, &[x0, 0.0]).unwrap();
    let mut out = Output::none();
    s.integrate(&mut sys, t_end, &mut out).unwrap();
    assert_eq!(out.events.len(), 15);
    let worst = out.events.iter().zip(&exact).map(|(ev, te)| (ev.t - te).abs()).fold(0.0, f64::max);
    eprintln!("bouncing ball: worst impact-time error over 15 impacts {worst:.2e} s");
    assert!(worst <= 1e-12);
}

/// A particle flying freely between walls at x = 0 and x = L with speed v and elastic
/// impacts (two switching functions x and L − x). Impact k is at t_k = (L − x₀)/v +
/// (k−1)·L/v. Each reflection happens at the right end of the bracket, up to
/// tol_k = max(1e-14, 1e-15·t_k) s late, which delays the particle by up to 2·tol_k; so
/// |t_k − t_k^exact| ≤ 2 Σ_{j<k} tol_j + rounding — the documented one-sided bias.
#[test]
fn particle_between_walls_many_impacts() {
    struct Gap {
        l: f64,
    }
    impl System for Gap {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = 0.0;
        }
        fn switching_count(&self) -> usize {
            2
        }
        fn switching(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
            g[0] = y[0];
            g[1] = self.l - y[0];
        }
        fn switching_direction(&self, _i: usize) -> Direction {
            Direction::Falling
        }
        fn on_switch(&mut self, _t: f64, y: &mut [f64], _ev: &[SwitchEvent]) -> SwitchAction {
            y[1] = -y[1];
            SwitchAction::Continue
        }
    }
    let (l, x0, v) = (1.0, 0.3, 7.0);
    let mut sys = Gap { l };
    let n_imp = 200;
    let exact: Vec<f64> = (1..=n_imp).map(|k| (l - x0) / v + (k - 1) as f64 * l / v).collect();
    let mut s = Solver::new(&sys, Options::default()).unwrap();
    s.init(0.0, &[x0, v]).unwrap();
    let mut out = Output::none();
    s.integrate(&mut sys, exact[n_imp - 1] + 0.5 * l / v, &mut out).unwrap();
    assert_eq!(out.events.len(), n_imp);
    let mut bias_bound = 0.0;
    let mut worst = 0.0f64;
    for (k, (ev, te)) in out.events.iter().zip(&exact).enumerate() {
        assert_eq!(ev.index, if k % 2 == 0 { 1 } else { 0 });
        let err = ev.t - te;
        // Rounding of t itself: a few ulps of t per impact.
        let bound = bias_bound + 1e-14 + 8.0 * f64::EPSILON * te * (k + 1) as f64;
        assert!(err.abs() <= bound, "impact {k}: error {err:e} > {bound:e}");
        worst = worst.max(err.abs());
        bias_bound += 2.0 * 1e-14f64.max(1e-15 * te);
    }
    eprintln!("walls: worst impact-time error over {n_imp} impacts {worst:.2e} s (bias bound {bias_bound:.2e} s)");
}

fn backlash_energy(b: f64, y: &[f64]) -> f64 {
    let x = y[0];
    let u = if x > b {
        x - b
    } else if x < -b {
        x + b
    } else {
        0.0
    };
    0.5 * (y[1] * y[1] + u * u)
}

/// Time from a state just after a switch to the next switch, in regime `r`, from the
/// analytic arc: a straight line in the gap, u = u₀ cos τ + v₀ sin τ = R sin(τ + φ) in
/// contact (u the spring deflection).
fn backlash_next_switch(b: f64, r: i32, y: &[f64]) -> f64 {
    if r == 0 {
        let target = if y[1] > 0.0 { b } else { -b };
        return (target - y[0]) / y[1];
    }
    let u0 = if r == 1 { y[0] - b } else { y[0] + b };
    let phi = u0.atan2(y[1]);
    (0..3).map(|m| m as f64 * PI - phi).filter(|&tau| tau > 1e-6).fold(f64::INFINITY, f64::min)
}

/// 100 periods of the backlash oscillator at rtol = atol = 1e-12: all 400 switches found,
/// with the right index and direction, and the solution piecewise exact:
///
/// * **per arc**: from the computed state at each switch, the analytic arc (sine/cosine in
///   contact, straight line in the gap) predicts the next switch time; the computed one
///   must agree to (m + 2)·tol·(1 + |y|ₘₐₓ)/|v|, m the steps in the arc (each step's local
///   error is below tol·(1 + |y|) in the weighted norm, plus the interpolated end points;
///   the crossing speed is |v| = A);
/// * **energy** E = v²/2 + u²/2, a first integral, drifts by at most N·tol·(1 + |y|)·|y|
///   over N steps;
/// * **globally** the switch times and the grid values (left limits, interpolated) agree
///   with the analytic solution from the initial state up to the phase drift that the
///   energy drift causes: the period P = 2π + 4b/A depends on the amplitude, |dP/dA| =
///   4b/A², δA = δE/A, so after n periods the times are off by at most n·(4b/A²)·δE/A
///   plus the per-arc bound (measured: the energy drift explains the global error).
///
/// The observer checks that every accepted step ends inside the closure of its regime's
/// region, up to the location tolerance × speed: no accepted step straddles a switch.
#[test]
fn backlash_oscillator_is_piecewise_exact() {
    for method in [Method::Dop853, Method::Dopri5] {
        let (a, b) = (1.0, 0.5);
        let tol = 1e-12;
        let regime = Rc::new(Cell::new(1));
        let mut sys = Backlash { b, regime: regime.clone() };
        let periods = 100;
        let exact = sys.switch_times(a, periods);
        let p = 2.0 * PI + 4.0 * b / a;
        let t_end = periods as f64 * p - 0.1;
        let grid: Vec<f64> = (0..2000).map(|i| i as f64 * t_end / 2000.0).collect();
        let mut s = Solver::new(&sys, Options::new(method).with_tol(tol, tol)).unwrap();
        let y0 = [b + a, 0.0];
        s.init(0.0, &y0).unwrap();
        let mut out = Output::grid(grid).with_steps();
        let mut bad = 0usize;
        let mut obs = |t: f64, y: &[f64]| {
            // The observer sees each step end before the switch callback: the state must lie
            // in the closure of the current regime's region, up to the location tolerance
            // times the speed (the event point is the bracket's right end), plus rounding.
            let x = y[0];
            let slack = 1e-14f64.max(1e-15 * t) * y[1].abs() + 4.0 * f64::EPSILON;
            let ok = match regime.get() {
                1 => x - b >= -slack,
                -1 => x + b <= slack,
                _ => x.abs() <= b + slack,
            };
            bad += usize::from(!ok);
        };
        s.integrate_observed(&mut sys, t_end, &mut out, &mut obs).unwrap();
        assert_eq!(bad, 0, "{method:?}: steps ending outside their regime");
        assert_eq!(out.events.len(), exact.len(), "{method:?}");
        for (ev, &(_, idx, dir)) in out.events.iter().zip(&exact) {
            assert_eq!((ev.index, ev.direction), (idx, dir));
        }
        // Per arc.
        let ymax = 1.5; // |x| ≤ b + A, |v| ≤ A
        let mut step_idx = Vec::new(); // index in out.steps of each event's (pre-switch) state
        let mut i = 0;
        for ev in &out.events {
            while out.steps.t[i] != ev.t {
                i += 1;
            }
            step_idx.push(i);
        }
        let e0 = backlash_energy(b, &y0);
        let mut worst_arc = 0.0f64;
        let mut worst_ratio = 0.0f64;
        let mut de = 0.0f64;
        for k in 0..out.events.len() {
            let ev = out.events[k];
            let yk = out.steps.state(step_idx[k]);
            de = de.max((backlash_energy(b, yk) - e0).abs());
            if k + 1 == out.events.len() {
                break;
            }
            let r = match (ev.index, ev.direction) {
                (0, Crossing::Falling) | (1, Crossing::Rising) => 0,
                (0, Crossing::Rising) => 1,
                _ => -1,
            };
            let pred = ev.t + backlash_next_switch(b, r, yk);
            let err = (pred - out.events[k + 1].t).abs();
            let m = (step_idx[k + 1] - step_idx[k]) as f64;
            let bound = (m + 2.0) * tol * (1.0 + ymax) / a;
            assert!(err <= bound, "{method:?} arc {k}: {err:e} > {bound:e}");
            worst_arc = worst_arc.max(err);
            worst_ratio = worst_ratio.max(err / bound);
        }
        let st = s.stats();
        let de_bound = st.accepted as f64 * tol * (1.0 + ymax) * ymax;
        assert!(de <= de_bound, "{method:?}: energy drift {de:e} > {de_bound:e}");
        // Global.
        let drift_bound = periods as f64 * 4.0 * b / (a * a) * de_bound / a + 1e-10;
        let mut worst_t = 0.0f64;
        for (ev, &(te, _, _)) in out.events.iter().zip(&exact) {
            worst_t = worst_t.max((ev.t - te).abs());
        }
        let mut worst_y = 0.0f64;
        for (t, y) in out.grid_values.iter() {
            let ye = sys.exact(a, t);
            worst_y = worst_y.max((y[0] - ye[0]).abs().max((y[1] - ye[1]).abs()));
        }
        eprintln!(
            "{method:?} backlash, {periods} periods: {} steps, {} events; worst per-arc switch \
             error {worst_arc:.2e} s ({worst_ratio:.2} × bound); energy drift {de:.2e} (bound \
             {de_bound:.1e}); global switch-time error {worst_t:.2e} s, grid error {worst_y:.2e} \
             (bound {drift_bound:.1e})",
            st.accepted,
            out.events.len()
        );
        assert!(worst_t <= drift_bound);
        assert!(worst_y <= ymax * drift_bound);
    }
}

/// x' = 1 with the switching function g = (x − c)² − w2: a dip to the other side on
/// (c − √w2, c + √w2) when w2 > 0, a minimum that stays positive when w2 < 0.
struct Dip {
    c: f64,
    w2: f64,
}

impl System for Dip {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, _y: &[f64], dy: &mut [f64]) {
        dy[0] = 1.0;
    }
    fn switching_count(&self) -> usize {
        1
    }
    fn switching(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = (y[0] - self.c).powi(2) - self.w2;
    }
}

/// A sign change that starts and ends inside one step: x' = 1, g = (x − ½)² − 0.01 < 0 on
/// (0.4, 0.6), integrated with one step of length 1 (the solution is linear, so the error
/// estimate is zero and the step is accepted). Both ends have g > 0; the interior samples
/// at ¼, ½, ¾ see the dip, so both zeros are found. Without samples the dip is missed —
/// the documented limitation.
#[test]
fn double_crossing_within_one_step() {
    const DIP: Dip = Dip { c: 0.5, w2: 0.01 };
    for sampling in [Sampling::Hermite, Sampling::Dense] {
        for samples in [0, 3] {
            let opts = Options {
                h0: Some(1.0),
                events: EventOptions { samples, sampling, ..EventOptions::default() },
                ..Options::default()
            };
            let mut s = Solver::new(&DIP, opts).unwrap();
            s.init(0.0, &[0.0]).unwrap();
            let mut out = Output::none();
            s.integrate(&mut { DIP }, 1.0, &mut out).unwrap();
            if samples == 0 {
                assert!(out.events.is_empty());
                continue;
            }
            assert_eq!(out.events.len(), 2, "{sampling:?}");
            assert_eq!(out.events[0].direction, Crossing::Falling);
            assert_eq!(out.events[1].direction, Crossing::Rising);
            // Linear solution, exact interpolation: only the 1e-14 bracket and rounding.
            assert!((out.events[0].t - 0.4).abs() <= 2e-14);
            assert!((out.events[1].t - 0.6).abs() <= 2e-14);
        }
    }
}

/// Two sign changes between two samples: x' = 1 in one step of length 1, g = (x − c)² − w²
/// with a dip of width 2w = 0.04, once between the samples at ¼ and ½ (c = 0.375) and once
/// between the last interior sample and the step end (c = 0.9: only the near-end sample
/// shows the minimum). No sample has g < 0, so the sign test alone misses both; the graze
/// check sees a sampled minimum whose parabola dips below zero (here exactly: g is
/// quadratic in t), searches it on the dense output and locates both zeros of each dip. A
/// minimum that stays positive (g = (x − c)² + 10⁻⁴) is searched and gives no event.
#[test]
fn double_crossing_between_samples_is_found_by_the_graze_check() {
    for sampling in [Sampling::Hermite, Sampling::Dense] {
        for (c, w2) in [(0.375, 4e-4), (0.9, 4e-4), (0.375, -1e-4)] {
            let mut sys = Dip { c, w2 };
            let opts = Options {
                h0: Some(1.0),
                events: EventOptions { samples: 3, sampling, ..EventOptions::default() },
                ..Options::default()
            };
            let mut s = Solver::new(&sys, opts).unwrap();
            s.init(0.0, &[0.0]).unwrap();
            let mut out = Output::none();
            s.integrate(&mut sys, 1.0, &mut out).unwrap();
            let st = s.stats();
            assert!(st.graze_searches >= 1, "{sampling:?} c = {c}: no graze search");
            if w2 < 0.0 {
                assert!(out.events.is_empty(), "{sampling:?}: {:?}", out.events);
                assert_eq!(st.grazes_found, 0);
                continue;
            }
            assert_eq!(out.events.len(), 2, "{sampling:?} c = {c}: {:?}", out.events);
            assert_eq!(st.grazes_found, 1, "the second zero is a plain sign change after the restart");
            assert_eq!(out.events[0].direction, Crossing::Falling);
            assert_eq!(out.events[1].direction, Crossing::Rising);
            let w = w2.sqrt();
            assert!((out.events[0].t - (c - w)).abs() <= 2e-14, "{:?}", out.events[0]);
            assert!((out.events[1].t - (c + w)).abs() <= 2e-14, "{:?}", out.events[1]);
        }
    }
}

/// The direction filter: only rising crossings of g = (x − ½)² − 0.01 count.
#[test]
fn direction_filter_and_simultaneous_events() {
    struct Two;
    impl System for Two {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, _t: f64, _y: &[f64], dy: &mut [f64]) {
            dy[0] = 1.0;
        }
        fn switching_count(&self) -> usize {
            3
        }
        fn switching(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
            g[0] = (y[0] - 0.5).powi(2) - 0.01;
            // Two functions with the same zero at x = 0.25: one event with both.
            g[1] = y[0] - 0.25;
            g[2] = 2.0 * (y[0] - 0.25);
        }
        fn switching_direction(&self, i: usize) -> Direction {
            if i == 0 {
                Direction::Rising
            } else {
                Direction::Both
            }
        }
        fn on_switch(&mut self, t: f64, _y: &mut [f64], ev: &[SwitchEvent]) -> SwitchAction {
            if (t - 0.25).abs() < 1e-10 {
                assert_eq!(ev.len(), 2);
            } else {
                assert_eq!(ev.len(), 1);
            }
            SwitchAction::Continue
        }
    }
    let mut s = Solver::new(&Two, Options::default()).unwrap();
    s.init(0.0, &[0.0]).unwrap();
    let mut out = Output::none();
    s.integrate(&mut Two, 1.0, &mut out).unwrap();
    let evs: Vec<(usize, Crossing)> = out.events.iter().map(|e| (e.index, e.direction)).collect();
    assert_eq!(evs, [(1, Crossing::Rising), (2, Crossing::Rising), (0, Crossing::Rising)]);
    assert!((out.events[0].t - 0.25).abs() <= 2e-14);
    assert_eq!(out.events[0].t, out.events[1].t);
    assert!((out.events[2].t - 0.6).abs() <= 2e-14);
}

/// x'' + k(t) x = 0 with k alternating between k[0] and k[1] at the multiples of τ (time events
/// from `next_time_event` when `use_next`, else none: the caller lists them as `tstops`).
struct Mesh {
    k: [f64; 2],
    tau: f64,
    phase: usize,
    use_next: bool,
}

impl System for Mesh {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -self.k[self.phase % 2] * y[0];
    }
    fn next_time_event(&self, t: f64) -> Option<f64> {
        if !self.use_next {
            return None;
        }
        // Multiples of τ strictly after t.
        let m = (t / self.tau).floor() + 1.0;
        let te = m * self.tau;
        Some(if te > t { te } else { te + self.tau })
    }
    fn on_time_event(&mut self, _t: f64, _y: &mut [f64]) -> SwitchAction {
        self.phase += 1;
        SwitchAction::Continue
    }
}

/// x'' + k(t) x = 0 with the stiffness alternating between k₁ and k₂ every half period τ
/// (a mesh stiffness jumping when a tooth pair enters or leaves mesh), given as time events
/// by `next_time_event` and, in a second run, as `tstops`. Steps end exactly on the jumps
/// (checked by the observer), and the state after N jumps matches the product of the
/// exact transfer matrices of the harmonic pieces. Error bound: N·steps-per-piece local
/// errors of tol·(1 + |y|) each, amplified by at most the norm of the transfer matrices
/// (the parameters are chosen outside parametric resonance, so |y| stays O(1)).
#[test]
fn time_events_on_a_jumping_stiffness() {
    let (k1, k2, tau) = (1.0f64, 2.25f64, 0.7f64);
    let pieces = 200;
    // Exact propagation.
    let mut ye = [1.0f64, 0.0];
    for p in 0..pieces {
        let w = if p % 2 == 0 { k1.sqrt() } else { k2.sqrt() };
        let (c, s) = ((w * tau).cos(), (w * tau).sin());
        ye = [c * ye[0] + s / w * ye[1], -w * s * ye[0] + c * ye[1]];
    }
    let t_end = pieces as f64 * tau;
    for use_next in [true, false] {
        let mut sys = Mesh { k: [k1, k2], tau, phase: 0, use_next };
        let tstops: Vec<f64> = if use_next { vec![] } else { (1..=pieces).map(|m| m as f64 * tau).collect() };
        let opts = Options { tstops: tstops.clone(), ..Options::default().with_tol(1e-11, 1e-11) };
        let mut s = Solver::new(&sys, opts).unwrap();
        s.init(0.0, &[1.0, 0.0]).unwrap();
        let mut ends = Vec::new();
        let mut obs = |t: f64, _y: &[f64]| ends.push(t);
        s.integrate_observed(&mut sys, t_end, &mut Output::none(), &mut obs).unwrap();
        // Every jump time is a step end, exactly (the solver lands on m·τ as computed by
        // the system or listed in tstops).
        for m in 1..=pieces {
            let tm = if use_next { m as f64 * tau } else { tstops[m - 1] };
            assert!(ends.contains(&tm), "jump {m} at {tm} is not a step end");
        }
        assert_eq!(sys.phase, pieces);
        assert_eq!(s.stats().time_events as usize, pieces);
        let err = common::max_abs_diff(s.y(), &ye);
        let st = s.stats();
        let norm = ye[0].abs().max(ye[1].abs()).max(1.0);
        let bound = st.accepted as f64 * 1e-11 * (1.0 + norm) * norm;
        eprintln!(
            "time events (next_time_event: {use_next}): {} steps, error {err:.2e}, bound {bound:.1e}",
            st.accepted
        );
        assert!(err <= bound);
    }
}

/// The same jumping stiffness integrated in segments that each end one rounding unit after a
/// jump, as the Lyapunov driver's renormalisation times fall next to a mesh's stiffness jumps
/// (both multiples of the mesh period). The step that ends such a segment is clipped to a
/// length of one ulp right after the restart at the jump; the restart memory must not learn
/// that length as the step the jump allows, or every later restart at a jump starts ever
/// shorter, down to a step-size underflow (it did, on the reference gearbox with Cai's law).
#[test]
fn a_segment_end_just_after_a_time_event_does_not_shrink_later_restarts() {
    let (k1, k2, tau) = (1.0f64, 2.25f64, 0.7f64);
    let mut sys = Mesh { k: [k1, k2], tau, phase: 0, use_next: true };
    let mut s = Solver::new(&sys, Options::default().with_tol(1e-11, 1e-11)).unwrap();
    s.init(0.0, &[1.0, 0.0]).unwrap();
    let pieces = 60;
    for m in 1..=pieces {
        let jump = m as f64 * tau;
        let end = f64::from_bits(jump.to_bits() + 1); // the next float after the jump
        s.integrate(&mut sys, end, &mut Output::none()).unwrap_or_else(|e| panic!("segment {m}: {e}"));
    }
    assert_eq!(sys.phase, pieces);
    // Steps per piece as for one run (about 30 at this tolerance), not growing with the jumps.
    let per_piece = s.stats().accepted as f64 / pieces as f64;
    eprintln!("{per_piece:.1} accepted steps per piece");
    assert!(per_piece < 60.0, "{per_piece} steps per piece");
}
