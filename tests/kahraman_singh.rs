//! The nonlinear reference (issue "Dynamics", Must show): a single spur gear pair on torsional
//! supports is the classic non-dimensional backlash oscillator of Kahraman & Singh (1990),
//!
//!   x'' + 2ζx' + f(x) = F_m + F_a sin(Ω̄τ),   f(x) = x − 1 (x > 1), 0 (|x| ≤ 1), x + 1 (x < −1),
//!
//! with x = (GD + b)/b (b = half the backlash), τ = ω_n t, ω_n² = k̄/m_e. gearvib's full
//! pipeline (model file → FE shafts → modal condensation → mesh law → DOP853 with event location)
//! is swept in mesh frequency up and down, each step continuing from the last state, and compared
//! with an independent reference: the exact piecewise solution of the oscillator (closed form in
//! each of the three regions, switches found by bracketing and bisection on that closed form, no
//! Runge–Kutta anywhere; tests/common/kahraman_singh.rs, shared with the example's test).
//!
//! Why the reduction is exact up to ~1e-4: each shaft keeps one mode, its rigid rotation, so the
//! condensed model is the two-inertia torsional pair; the transmission error Δ = A sin(Ωt) with
//! damping on dGD/dt gives m_e GD'' + b GD' + k̄ f = F + m_e Ω² A sin(Ωt), so F_a = Ω̄²A/b — the
//! sweep scales A ∝ 1/Ω̄² to keep F_a fixed, as in the paper. The only terms outside the
//! oscillator are the motor and brake springs (they make the load); they are tuned 10⁴ times
//! softer than the mesh (ω_t = ω_n/100), which perturbs the relative coordinate by ~(ω_t/ω_n)².

mod common;

use common::kahraman_singh::{Oscillator, Response};
use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::model::Model;
use gearvib::simulate::{simulate, SimulationOptions};
use gearvib_output::{Color, Figure, Legend, MarkerShape, Series};
use std::f64::consts::PI;

use common::ks_pair::{Variant, FM, HALF_BACKLASH, ZETA};

/// The gear pair at mesh frequency Ω̄ ω_n with TE amplitude A = F_a b / Ω̄² (tests/common/ks_pair.rs).
fn model(omega_bar: f64, fa: f64) -> Model {
    let (text, _) = common::ks_pair::text(omega_bar, fa, Variant::default());
    Model::from_toml_str(&text, "kahraman-singh.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// Forcing periods to settle at each frequency (ζ = 0.05: the free response decays by e^{−2πζ}
/// = 0.73 per period near resonance, to 1e-20 in 150) and to record.
const SETTLE: usize = 150;
const RECORD: usize = 20;
const POINTS: usize = 40;

/// The reference sweep: each frequency continues from the last state.
fn reference_sweep(grid: &[f64], fa: f64) -> Vec<Response> {
    let (mut x, mut v) = (1.0 + FM, 0.0);
    grid.iter()
        .map(|&w| {
            let osc = Oscillator { zeta: ZETA, fm: FM, fa, omega: w, phase: 0.0 };
            let period = 2.0 * PI / w;
            let n = (SETTLE + RECORD) * POINTS;
            let samples: Vec<f64> = (SETTLE * POINTS..=n).map(|i| i as f64 * period / POINTS as f64).collect();
            let (xs, end, _) = osc.run(x, v, (SETTLE + RECORD) as f64 * period, &samples);
            (x, v) = end;
            Response::of(&xs, POINTS)
        })
        .collect()
}

/// The same sweep through gearvib: the model is rebuilt at each frequency (new speed and TE
/// amplitude) and continues from the previous final state; x is sampled at the same instants.
fn gearvib_sweep(grid: &[f64], fa: f64) -> Vec<Response> {
    let mut state: Option<Vec<f64>> = None;
    let opts = GearboxOptions { shaft_modes: None, housing_modes: None, cache: None };
    grid.iter()
        .map(|&w| {
            let (gearbox, st) = Gearbox::from_model(&model(w, fa), &opts).unwrap();
            let m = gearbox.size();
            assert_eq!(m, 2, "one rigid rotation per shaft");
            let y0 = state.take().unwrap_or_else(|| {
                let mut y = vec![0.0; 2 * m];
                y[..m].copy_from_slice(&st.x);
                y
            });
            let period = gearbox.meshes[0].mesh.period();
            let options = SimulationOptions {
                t_end: (SETTLE + RECORD) as f64 * period,
                rtol: 1e-10,
                atol: 1e-16,
                points_per_mesh_period: POINTS,
                ..Default::default()
            };
            let sim = simulate(&gearbox, &y0, &options);
            assert!(sim.error.is_none(), "Ω̄ = {w}: {:?}", sim.error);
            state = Some(sim.final_state.clone());
            let xs: Vec<f64> = sim.gearing_deformation[0][SETTLE * POINTS..]
                .iter()
                .map(|gd| (gd + HALF_BACKLASH) / HALF_BACKLASH)
                .collect();
            Response::of(&xs, POINTS)
        })
        .collect()
}

/// Indices i where the amplitude jumps between grid points i and i + 1. Away from jumps it
/// changes by < 0.06 per step of 0.02 in Ω̄ in these sweeps; the jumps are ≥ 0.2.
/// Only pairs of periodic responses (of the reference) count.
fn jumps(r: &[Response], reference: &[Response]) -> Vec<usize> {
    (0..r.len() - 1)
        .filter(|&i| reference[i].period.is_some() && reference[i + 1].period.is_some())
        .filter(|&i| (r[i + 1].amplitude() - r[i].amplitude()).abs() > 0.12)
        .collect()
}

struct Sweep {
    grid: Vec<f64>,
    reference: Vec<Response>,
    gearvib: Vec<Response>,
}

/// Up and down sweeps through both solvers, compared point by point.
fn sweep_both_ways(fa: f64, from: f64, to: f64) -> [Sweep; 2] {
    let n = ((to - from) / 0.02).round() as usize;
    let up: Vec<f64> = (0..=n).map(|i| from + 0.02 * i as f64).collect();
    let down: Vec<f64> = up.iter().rev().copied().collect();
    [up, down].map(|grid| {
        let reference = reference_sweep(&grid, fa);
        let gearvib = gearvib_sweep(&grid, fa);
        for ((w, a), b) in grid.iter().zip(&reference).zip(&gearvib) {
            eprintln!(
                "F_a = {fa} Ω̄ = {w:.2}: reference [{:.5}, {:.5}] {} period {:?}  gearvib [{:.5}, {:.5}] {}",
                a.min,
                a.max,
                a.impacts(),
                a.period,
                b.min,
                b.max,
                b.impacts()
            );
            // The motor and brake springs are (ω_t/ω_n)² J₁/(m_e r₁²) = 1.5e-4 of the mesh
            // stiffness on the pinion, amplified at most 1/(2ζ) = 10 near resonance: 1.5e-3 of
            // amplitudes up to 2.5 half-backlashes. 5e-3 is that bound with margin; the
            // integrator (rtol 1e-10) and event location add < 1e-8.
            assert_eq!(a.impacts(), b.impacts(), "F_a = {fa}, Ω̄ = {w}: impact regime");
            if a.period.is_none() {
                // Irregular motion: sensitive to the last bit, only its regime is comparable.
                continue;
            }
            assert!(
                (a.min - b.min).abs() < 5e-3 && (a.max - b.max).abs() < 5e-3,
                "F_a = {fa}, Ω̄ = {w}: reference [{}, {}], gearvib [{}, {}]",
                a.min,
                a.max,
                b.min,
                b.max
            );
        }
        assert_eq!(jumps(&reference, &reference), jumps(&gearvib, &reference), "F_a = {fa}: jump frequencies");
        Sweep { grid, reference, gearvib }
    })
}

/// Writes the amplitude–frequency diagram of both sweeps (the form of Kahraman & Singh's
/// frequency-response figures) for a person to look at.
fn plot(fa: f64, sweeps: &[Sweep; 2]) {
    let mut fig = Figure::new(
        format!("Backlash oscillator ζ = {ZETA}, F_m = {FM}, F_a = {fa}"),
        "Ω / ω_n",
        "max and min of x [half backlash]",
    )
    .with_legend(Legend::Outside);
    for (s, (name, color)) in sweeps.iter().zip([("up", Color::Blue), ("down", Color::Red)]) {
        // Maxima and minima share a legend entry.
        for pick in [true, false] {
            let value = |r: &Response| if pick { r.max } else { r.min };
            let label = |who: &str| if pick { format!("{who}, sweep {name}") } else { String::new() };
            fig.add_series(Series::line(
                label("exact piecewise"),
                s.grid.clone(),
                s.reference.iter().map(value).collect(),
                color,
            ));
            fig.add_series(Series::markers(
                label("gearvib"),
                s.grid.clone(),
                s.gearvib.iter().map(value).collect(),
                if name == "up" { MarkerShape::TriangleUp } else { MarkerShape::TriangleDown },
                4.0,
                color,
            ));
        }
    }
    let (lo, hi) = (sweeps[0].grid[0], *sweeps[0].grid.last().unwrap());
    fig.add_series(Series::dashed("x = ±1 (flank contact)", vec![lo, hi], vec![1.0, 1.0], Color::Black));
    fig.add_series(Series::dashed("", vec![lo, hi], vec![-1.0, -1.0], Color::Black));
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("kahraman-singh");
    fig.write_all(&dir, &format!("sweep-fa-{fa}")).unwrap();
}

#[test]
fn reference_solution_matches_the_linear_steady_state_in_permanent_contact() {
    // With F_a = 0.02 < F_m and far from resonance the reference never loses contact: its
    // steady state must be the linear oscillator's F_a / √((1 − Ω²)² + (2ζΩ)²) about 1 + F_m.
    let fa = 0.02;
    for w in [0.3, 2.5] {
        let osc = Oscillator { zeta: ZETA, fm: FM, fa, omega: w, phase: 0.0 };
        let period = 2.0 * PI / w;
        let samples: Vec<f64> = (0..=2000).map(|i| 200.0 * period + i as f64 * period / 2000.0).collect();
        let (xs, _, switches) = osc.run(1.0 + FM, 0.0, 201.0 * period, &samples);
        let r = Response::of(&xs, 2000);
        let exact = fa / ((1.0 - w * w).powi(2) + (2.0 * ZETA * w).powi(2)).sqrt();
        assert_eq!(switches, 0);
        // 2000 samples per period resolve the peak to (π/2000)²/2 ≈ 1.2e-6.
        assert!((r.amplitude() - exact).abs() < 2e-6 * exact, "Ω = {w}: {} vs {exact}", r.amplitude());
        assert!((0.5 * (r.max + r.min) - 1.0 - FM).abs() < 1e-6);
    }
}

#[test]
fn reference_solution_conserves_energy_in_free_flight_and_impacts() {
    // Undamped and unforced the piecewise solution conserves ½v² + V(x), V = ½(|x| − 1)² outside
    // the gap, through many impacts on both flanks.
    let osc = Oscillator { zeta: 0.0, fm: 0.0, fa: 0.0, omega: 0.7, phase: 0.0 };
    let energy = |x: f64, v: f64| 0.5 * v * v + 0.5 * (x.abs() - 1.0).max(0.0).powi(2);
    let (x0, v0) = (0.0, 1.0);
    let (_, (x, v), switches) = osc.run(x0, v0, 1000.0, &[]);
    assert!(switches > 100, "{switches}");
    assert!((energy(x, v) - energy(x0, v0)).abs() < 1e-12, "{} vs {}", energy(x, v), energy(x0, v0));
}

#[test]
fn sweep_without_back_flank_contact_has_the_softening_jumps() {
    // F_a = 0.05: no impact far from resonance, single-sided impacts on the resonant branch;
    // sweeping up the response jumps onto the upper branch late, sweeping down it leaves it
    // late: a hysteresis loop between the two jump frequencies (softening: the loop lies
    // below ω_n).
    let fa = 0.05;
    let sweeps = sweep_both_ways(fa, 0.40, 1.30);
    plot(fa, &sweeps);
    let [up, down] = &sweeps;
    let (ju, jd) = (jumps(&up.reference, &up.reference), jumps(&down.reference, &down.reference));
    assert_eq!((ju.len(), jd.len()), (1, 1), "one jump each way: {ju:?} {jd:?}");
    let w_up = up.grid[ju[0]];
    let w_down = down.grid[jd[0]];
    eprintln!(
        "jump up between Ω̄ = {w_up:.2} and {:.2}, down between {w_down:.2} and {:.2}",
        w_up + 0.02,
        w_down - 0.02
    );
    assert!(w_up > w_down + 0.1 && w_up < 1.0, "hysteresis below resonance: {w_up} {w_down}");
    for s in &sweeps {
        let kinds: Vec<u8> = s.gearvib.iter().map(Response::impacts).collect();
        assert!(kinds.contains(&0) && kinds.contains(&1) && !kinds.contains(&2));
    }
}

#[test]
fn sweep_with_back_flank_contact_has_double_sided_impacts() {
    // F_a = 0.15: double-sided impacts (inverse mesh) on the large low-frequency branch,
    // single-sided above. Sweeping up, the large branch ends in a jump down; sweeping down, the
    // response grazes the back flank (single- to double-sided) and passes an irregular window
    // (Ω̄ ≈ 0.58–0.60, compared by regime only) before it lands on the large branch again.
    let fa = 0.15;
    let sweeps = sweep_both_ways(fa, 0.46, 1.10);
    plot(fa, &sweeps);
    let [up, down] = &sweeps;
    let ju = jumps(&up.reference, &up.reference);
    assert_eq!(ju.len(), 1, "one jump sweeping up: {ju:?}");
    let w_up = up.grid[ju[0]];
    eprintln!("jump up between Ω̄ = {w_up:.2} and {:.2}", w_up + 0.02);
    let n = up.grid.len();
    let on_same_branch = |i: usize| (up.reference[i].min - down.reference[n - 1 - i].min).abs() < 1e-3;
    // Hysteresis: just below the up-jump the two sweeps are on different branches; at the low
    // end and above the jump on the same one.
    assert!(!on_same_branch(ju[0]), "two coexisting responses at Ω̄ = {w_up}");
    assert!(on_same_branch(0) && on_same_branch(n - 1));
    for s in &sweeps {
        let kinds: Vec<u8> = s.gearvib.iter().map(Response::impacts).collect();
        assert!(kinds.contains(&1) && kinds.contains(&2));
        assert!(s.reference.iter().filter(|r| r.period.is_some()).count() >= s.grid.len() - 2);
    }
}
