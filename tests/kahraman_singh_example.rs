//! examples/kahraman-singh.toml is the Kahraman–Singh backlash oscillator
//!
//!   x'' + 2ζx' + f(x) = F_m + F_a cos(Ωτ),   ζ = 0.05, F_m = 0.1, F_a = 0.05,
//!
//! built as a gear drive (docs/kahraman-singh.md derives its numbers): a 30/60 spur pair at
//! constant mesh stiffness without transmission error, loaded by the motor and brake twist and
//! excited by an `[[excitation]]` torque of the mesh order on the pinion, with Ω = rpm / 1000.
//! These tests load the file through the library, check the mapping on the condensed model, and
//! sweep the speed up and down through the jump region with `Gearbox::set_driving_speed`, each
//! speed continuing from the last state, against the exact piecewise solution
//! (tests/common/kahraman_singh.rs).

mod common;

use common::kahraman_singh::{Oscillator, Response};
use gearvib::condensed::gearbox::{Gearbox, GearboxOptions, StaticState};
use gearvib::model::{ExcitationFrequency, Model, NodeDof};
use gearvib::simulate::{simulate, SimulationOptions};
use std::f64::consts::PI;
use std::path::Path;

const ZETA: f64 = 0.05;
const FM: f64 = 0.1;
const FA: f64 = 0.05;
/// ε² = (ω_t/ω_n)² of the motor and brake springs, as derived in docs/kahraman-singh.md:
/// AB/(1 − AB) with AB = F_m b/(3 r_b1 Δφ).
const EPS2: f64 = 4.7299026979959285e-5;

fn example() -> Model {
    Model::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/kahraman-singh.toml"))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn condense(model: &Model, shaft_modes: Option<usize>) -> (Gearbox, StaticState) {
    Gearbox::from_model(model, &GearboxOptions { shaft_modes, housing_modes: None, cache: None }).unwrap()
}

/// ω_n = z₁ · 2π · 1000/60 rad/s: the speed at which the mesh order meets ω_n is 1000 rpm.
fn omega_n() -> f64 {
    30.0 * 2.0 * PI * 1000.0 / 60.0
}

/// The mesh row c (d = c·x) as a dense vector.
fn mesh_row(gearbox: &Gearbox) -> Vec<f64> {
    let mut c = vec![0.0; gearbox.size()];
    for (o, piece) in &gearbox.meshes[0].row.pieces {
        for (j, v) in piece.iter().enumerate() {
            c[o + j] += v;
        }
    }
    c
}

fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * 2.0 * PI / 60.0
}

#[test]
fn the_condensed_example_is_the_oscillator_with_omega_equal_to_rpm_over_1000() {
    let model = example();
    let pinion = &model.shafts[0].gears[0];
    assert_eq!(model.excitations.len(), 1);
    let e = &model.excitations[0];
    // The excitation is the mesh order: order = teeth of the driving gear, torque on its node.
    assert_eq!(e.frequency, ExcitationFrequency::Order(pinion.teeth as f64));
    assert_eq!((e.component, e.phase), (NodeDof::Rz, 0.0));

    let (mut gearbox, state) = condense(&model, None);
    assert_eq!(gearbox.size(), 2, "one mode per shaft: its rotation on the coupling spring");
    let mesh = &gearbox.meshes[0].mesh;
    let c = mesh_row(&gearbox);
    // In mass-normalised coordinates the relative coordinate d = c·x has the effective mass
    // m_e = 1/|c|² (the two-inertia pair's 1/(r_b1²/J₁ + r_b2²/J₂)).
    let me = 1.0 / c.iter().map(|v| v * v).sum::<f64>();
    let k_bar = mesh.mean_stiffness();
    let wn = (k_bar / me).sqrt();
    let b = 0.5 * mesh.law().backlash();
    let zeta = mesh.law().damping() / (2.0 * (k_bar * me).sqrt());
    // The static state (16): the mesh compressed by F_m half-backlashes.
    let (gd, _) = gearbox.meshes[0].gearing_deformation(0.0, &common::at_rest(&state.x), 2);
    let fm = gd / b;
    // F_a: the excitation's generalised force projected on d, per k̄ b (that is, c·f_a / (ω_n² b)).
    let load = &gearbox.excitations[0];
    let fa: f64 = load.row.pieces.iter().map(|(o, p)| (0..p.len()).map(|j| c[o + j] * p[j]).sum::<f64>()).sum::<f64>()
        * load.amplitude
        / (wn * wn * b);
    eprintln!(
        "m_e = {me} kg, k̄ = {k_bar} N/m, ω_n = {wn} rad/s ({} Hz), b = {b} m, ζ = {zeta}, F_m = {fm}, F_a = {fa}",
        wn / (2.0 * PI)
    );
    // The mode kept is the rotation on the coupling spring at ω_t, not quite rigid: the shaft
    // halves' inertia (ρI_p·30 mm = 3e-4 kg m² each) lags the gear by ω_t²·3e-4/(GI_p/30 mm)
    // ≈ 4e-8, which changes m_e by that times J_s/J ≈ 6e-3: 2.4e-10 at most (measured 8e-11 on
    // m_e, so 4e-11 on ω_n). 1e-9 is that bound with a margin; any wrong factor in the
    // mapping is ≥ 1e-5 (the ε² of the couplings) or far more.
    assert!((wn / omega_n() - 1.0).abs() < 1e-9, "ω_n = {wn} rad/s, expected {}", omega_n());
    assert!((zeta / ZETA - 1.0).abs() < 1e-9, "ζ = {zeta}");
    assert!((fa / FA - 1.0).abs() < 1e-9, "F_a = {fa}");
    assert_eq!(b, 20e-6);
    // The static state is converged to a residual of 1e-13 of the load (linear in contact:
    // Newton's first step is exact); 1e-10 of F_m is far above its round-off.
    assert!((fm / FM - 1.0).abs() < 1e-10, "F_m = {fm}");

    // Motor and brake springs: K = ω_t² I + k̄ c cᵀ, so c is an eigenvector (the relative motion
    // decouples from the rigid rotation) and the eigenvalues are ω_t² and ω_n²(1 + ε²).
    let k = &gearbox.stiffness;
    let kc: Vec<f64> = (0..2).map(|i| (0..2).map(|j| k[(i, j)] * c[j]).sum()).collect();
    let lambda = (kc[0] * c[0] + kc[1] * c[1]) / (c[0] * c[0] + c[1] * c[1]);
    let off = ((kc[0] - lambda * c[0]).powi(2) + (kc[1] - lambda * c[1]).powi(2)).sqrt() / lambda.abs();
    let trace = k[(0, 0)] + k[(1, 1)];
    let wt2 = trace - lambda;
    eprintln!("ε² = {}, decoupling residual {off:e}", wt2 / (wn * wn));
    // The two ω_t² agree to round-off of J and k_t (1e-16 relative, times ε² against k̄).
    assert!(off < 1e-12, "the relative coordinate is not decoupled: {off:e}");
    // ω_t² is a difference of a trace and λ ≈ ω_n² (round-off 1e-16·ω_n² = 2e-12 of ω_t²) and
    // carries the 2.4e-10 of m_e above twice over.
    assert!((wt2 / (wn * wn) / EPS2 - 1.0).abs() < 1e-8, "ε² = {}", wt2 / (wn * wn));
    assert!((lambda / (wn * wn) - (1.0 + EPS2)).abs() < 1e-12);

    // Ω = rpm/1000: the excitation by order follows the speed, and so does the mesh period
    // (same order), at the file's speed and after speed changes.
    for rpm in [800.0, 437.5, 1234.0, 1000.0] {
        if rpm != model.operating.speed_rpm {
            gearbox.set_driving_speed(rpm_to_rad_s(rpm)).unwrap();
        }
        let load = &gearbox.excitations[0];
        let omega = load.angular_frequency() / omega_n();
        // ω = 30 · rpm · 2π/60 against ω_n = 30 · 1000 · 2π/60: rpm/1000 to a few ulp (the
        // condensed ω_n is the same to 4e-11, checked above).
        assert!((omega - rpm / 1000.0).abs() < 1e-14, "rpm {rpm}: Ω = {omega}");
        assert!((load.frequency_hz() * gearbox.meshes[0].mesh.period() - 1.0).abs() < 1e-14);
    }
}

#[test]
fn the_reference_with_a_cosine_forcing_has_the_linear_steady_state_phase() {
    // Far from resonance and with F_a < F_m the oscillator never leaves the flank: its steady
    // state is the linear one, x − 1 − F_m = F_a/|D| cos(Ωτ − ψ), D = 1 − Ω² + 2iζΩ. The phase
    // φ = π/2 of the shared reference must turn its sin into exactly this cosine.
    for w in [0.3, 2.5] {
        let osc = Oscillator { zeta: ZETA, fm: FM, fa: 0.02, omega: w, phase: PI / 2.0 };
        let period = 2.0 * PI / w;
        let samples: Vec<f64> = (0..8).map(|i| 200.0 * period + i as f64 * period / 8.0).collect();
        let (xs, _, switches) = osc.run(1.0 + FM, 0.0, 201.0 * period, &samples);
        assert_eq!(switches, 0);
        let (re, im) = (1.0 - w * w, 2.0 * ZETA * w);
        let (gain, psi) = (0.02 / re.hypot(im), im.atan2(re));
        for (tau, x) in samples.iter().zip(&xs) {
            let exact = 1.0 + FM + gain * (w * tau - psi).cos();
            // After 200 periods (τ = 200·2π/Ω ≥ 500) the transient has decayed by e^{−ζτ} ≤ 1.3e-11
            // from its start (an offset ≤ F_a = 0.02): ≤ 3e-13; the closed form is exact to the
            // round-off of τ ≤ 4.2e3 (1e-12). 1e-10 is far above both, far below a phase error.
            assert!((x - exact).abs() < 1e-10, "Ω = {w}, τ = {tau}: {x} vs {exact}");
        }
    }
}

/// Forcing periods to settle at each speed and to record, and samples per period (as in
/// tests/kahraman_singh.rs: ζ = 0.05 damps the free response to 1e-20 in 150 periods near
/// resonance).
const SETTLE: usize = 150;
const RECORD: usize = 20;
const POINTS: usize = 40;

/// A response and its record of x.
type Recorded = (Response, Vec<f64>);

/// The exact solution stepped through Ω = rpm/1000 from (x, x') = `start`, each step from the
/// previous end state; returns the responses with their records of x (`POINTS` per period over
/// the last `RECORD` periods) and the final state. The example's forcing is
/// F_a cos(Ωτ) = F_a sin(Ωτ + π/2), τ from 0 at each step: a step lasts a whole number of
/// periods, so that is also the forcing's phase where the last one ended.
fn reference_sweep(rpms: &[f64], start: (f64, f64)) -> (Vec<Recorded>, (f64, f64)) {
    let (mut x, mut v) = start;
    let responses = rpms
        .iter()
        .map(|&rpm| {
            let w = rpm / 1000.0;
            let osc = Oscillator { zeta: ZETA, fm: FM, fa: FA, omega: w, phase: PI / 2.0 };
            let period = 2.0 * PI / w;
            let n = (SETTLE + RECORD) * POINTS;
            let samples: Vec<f64> = (SETTLE * POINTS..=n).map(|i| i as f64 * period / POINTS as f64).collect();
            let (xs, end, _) = osc.run(x, v, (SETTLE + RECORD) as f64 * period, &samples);
            (x, v) = end;
            (Response::of(&xs, POINTS), xs)
        })
        .collect();
    (responses, (x, v))
}

/// The example stepped through the same speeds: one condensed gearbox moved by
/// `set_driving_speed`, each run from t = 0 (as the reference's τ) and the previous final state
/// `y`, which it leaves at the last final state.
fn gearvib_sweep(gearbox: &mut Gearbox, y: &mut Vec<f64>, rpms: &[f64]) -> Vec<Recorded> {
    let b = 0.5 * gearbox.meshes[0].mesh.law().backlash();
    rpms.iter()
        .map(|&rpm| {
            gearbox.set_driving_speed(rpm_to_rad_s(rpm)).unwrap();
            let period = 2.0 * PI / gearbox.excitations[0].angular_frequency();
            let options = SimulationOptions {
                t_end: (SETTLE + RECORD) as f64 * period,
                rtol: 1e-10,
                atol: 1e-16,
                points_per_mesh_period: POINTS,
                ..Default::default()
            };
            let sim = simulate(gearbox, y, &options);
            assert!(sim.error.is_none(), "{rpm} rpm: {:?}", sim.error);
            y.clone_from(&sim.final_state);
            let xs: Vec<f64> = sim.gearing_deformation[0][SETTLE * POINTS..].iter().map(|gd| (gd + b) / b).collect();
            (Response::of(&xs, POINTS), xs)
        })
        .collect()
}

/// Where the response jumps between neighbouring speeds: away from the jumps the amplitude moves
/// by < 0.06 per 20 rpm, a jump by ≥ 0.2 (tests/kahraman_singh.rs, same oscillator).
fn jumps(r: &[Response]) -> Vec<usize> {
    (0..r.len() - 1).filter(|&i| (r[i + 1].amplitude() - r[i].amplitude()).abs() > 0.12).collect()
}

#[test]
fn speed_sweeps_up_and_down_match_the_exact_solution_through_the_jumps() {
    let model = example();
    let (mut gearbox, state) = condense(&model, None);
    // 400–1300 rpm in steps of 20: no impact at both ends, single-sided impacts on the resonant
    // branch, the jump up near 750 rpm sweeping up and the jump down near 450 rpm sweeping down
    // (F_a = 0.05 reaches no back flank: double-sided impacts need a larger F_a).
    let up: Vec<f64> = (0..=45).map(|i| 400.0 + 20.0 * i as f64).collect();
    let down: Vec<f64> = up.iter().rev().copied().collect();
    // Both start from the static state x = 1 + F_m at rest; the down sweep continues from where
    // the up sweep ended.
    let mut y = common::at_rest(&state.x);
    let mut exact_state = (1.0 + FM, 0.0);
    let mut results = Vec::new();
    for rpms in [&up, &down] {
        let (reference, end) = reference_sweep(rpms, exact_state);
        exact_state = end;
        let gv = gearvib_sweep(&mut gearbox, &mut y, rpms);
        let (mut worst, mut worst_pointwise): (f64, f64) = (0.0, 0.0);
        for ((rpm, (a, xa)), (g, xg)) in rpms.iter().zip(&reference).zip(&gv) {
            eprintln!(
                "{rpm:6.0} rpm: exact [{:.5}, {:.5}] impacts {} period {:?}   gearvib [{:.5}, {:.5}] impacts {}",
                a.min,
                a.max,
                a.impacts(),
                a.period,
                g.min,
                g.max,
                g.impacts()
            );
            assert_eq!(a.period, Some(1), "{rpm} rpm: the exact response is period-1 here");
            assert_eq!(a.impacts(), g.impacts(), "{rpm} rpm: impact type");
            worst = worst.max((a.min - g.min).abs()).max((a.max - g.max).abs());
            // The same instants (both start each speed at t = τ = 0): the waveform, and with it
            // the phase of the cosine forcing, must agree too, not only its extremes.
            // (Either record may lack the last instant, t_end, to rounding.)
            assert!(xa.len().abs_diff(xg.len()) <= 1 && xa.len().min(xg.len()) >= RECORD * POINTS);
            worst_pointwise = xa.iter().zip(xg).fold(worst_pointwise, |w, (p, q)| w.max((p - q).abs()));
        }
        eprintln!("largest difference of the extremes of x: {worst:e}, of x at the same instants {worst_pointwise:e}");
        // The only term outside the oscillator is ε²(x − 1 − F_m) of the motor and brake
        // springs (ε² = 4.7e-5, |x − 1 − F_m| ≤ 1.5 here): a force of ≤ 7e-5, amplified at most
        // 1/(2ζ) = 10 near resonance, 7e-4; 1e-3 is that bound with a margin (measured 6e-5
        // sweeping up, 2.8e-4 sweeping down next to the lower fold). The integrator (rtol
        // 1e-10, located switches) adds < 1e-8.
        assert!(worst < 1e-3, "extremes differ by {worst:e}");
        // At the same instants the ε² term also shifts the response's phase: the resonance
        // moves by ε²/2, the phase by ≤ Ωε²/(2ζ) = 4.7e-4 rad, times |dx/dθ| ≤ 1.2: 6e-4, as
        // measured on the branches (1e-4 to 8e-4); next to the lower fold (460 rpm sweeping
        // down, the last speed before the jump) the response's sensitivity grows like
        // 1/√(distance to the fold): measured 2.4e-3. 5e-3 is twice that; a forcing of the wrong
        // phase (sin for cos) or a 1 % error of Ω would differ by ≥ 0.06.
        assert!(worst_pointwise < 5e-3, "x differs by {worst_pointwise:e} at the same instants");
        let only = |r: Vec<Recorded>| r.into_iter().map(|(r, _)| r).collect::<Vec<_>>();
        results.push((only(reference), only(gv)));
    }
    let [(up_ref, up_gv), (down_ref, down_gv)] = [results.remove(0), results.remove(0)];
    // One jump each way, at the same speeds in both solutions, and a hysteresis loop: the jump
    // up (sweeping up) lies above the jump down (sweeping down), both below ω_n (softening).
    let (ju, jd) = (jumps(&up_ref), jumps(&down_ref));
    assert_eq!((ju.len(), jd.len()), (1, 1), "one jump each way: {ju:?} {jd:?}");
    assert_eq!(jumps(&up_gv), ju, "jump speed sweeping up");
    assert_eq!(jumps(&down_gv), jd, "jump speed sweeping down");
    let (rpm_up, rpm_down) = (up[ju[0]], down[jd[0]]);
    eprintln!(
        "jump up between {rpm_up} and {} rpm, down between {rpm_down} and {} rpm",
        rpm_up + 20.0,
        rpm_down - 20.0
    );
    assert!(rpm_up > rpm_down + 100.0 && rpm_up < 1000.0, "hysteresis below resonance: {rpm_up} {rpm_down}");
    // Inside the loop the two sweeps are on different branches: the down sweep on the resonant
    // one, its minimum at least 0.3 half-backlashes deeper (0.38 at the loop's upper end).
    let n = up.len();
    let inside = (0..n).filter(|&i| up[i] > rpm_down && up[i] <= rpm_up).collect::<Vec<_>>();
    assert!(inside.len() >= 5);
    for &i in &inside {
        assert!(down_gv[n - 1 - i].min < up_gv[i].min - 0.3, "{} rpm: one branch", up[i]);
    }
    for s in [&up_gv, &down_gv] {
        let kinds: Vec<u8> = s.iter().map(Response::impacts).collect();
        assert!(kinds.contains(&0) && kinds.contains(&1) && !kinds.contains(&2));
    }
}

/// With all 18 modes per shaft the lateral DOF, the shafts' own torsion and bending join the
/// model. The gears sit mid-span, so their translation does not tilt the shafts (the modes that
/// share d are the torsional pair and the two lateral ones); the mesh resonance moves by the
/// lateral compliance in series with the mesh, as docs/kahraman-singh.md states.
#[test]
fn keeping_every_shaft_mode_moves_the_mesh_resonance_by_the_lateral_compliance() {
    let model = example();
    let (full, _) = condense(&model, Some(18));
    assert_eq!(full.size(), 36);
    let (values, vectors) = gearvib::modal::eigen::symmetric_eigen(full.stiffness.as_ref()).unwrap();
    // The mesh mode: the eigenvector with the largest share of d = c·x.
    let c = mesh_row(&full);
    let share = |k: usize| (0..36).map(|i| c[i] * vectors[(i, k)]).sum::<f64>().abs();
    let k = (0..36).max_by(|&a, &b| share(a).total_cmp(&share(b))).unwrap();
    let w = values[k].sqrt();
    let shift = w / (omega_n() * (1.0 + EPS2).sqrt()) - 1.0;
    // Static compliance of a gear centre along the line of action: the two bearings (1e10 N/m)
    // share the force, and the 60 mm shaft bends and shears as a simply supported Timoshenko
    // beam under a central load, L³/(48EI) + L/(4κGA) with Cowper's κ = 6(1+ν)/(7+6ν).
    let (e, nu, d, l): (f64, f64, f64, f64) = (2.1e11, 0.3, 0.06, 0.06);
    let g = e / (2.0 * (1.0 + nu));
    let (area, inertia) = (PI * d * d / 4.0, PI * d.powi(4) / 64.0);
    let kappa = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu);
    let per_gear = 1.0 / (2.0 * 1e10) + l.powi(3) / (48.0 * e * inertia) + l / (4.0 * kappa * g * area);
    let k_bar = full.meshes[0].mesh.mean_stiffness();
    let series = (1.0 / (1.0 + 2.0 * per_gear * k_bar)).sqrt() - 1.0;
    eprintln!(
        "mesh mode with every shaft mode: {w} rad/s ({:.2} Hz), shift {shift:e}; static series estimate {series:e}",
        w / (2.0 * PI)
    );
    // The series estimate is static: the gears' lateral inertia softens their supports by
    // (ω/ω_lat)² at the mesh mode, ω_lat ≥ 1.26e4 rad/s (the wheel, 40 kg) — 6 % of the shift.
    // 10 % of the shift covers it; the estimate then pins the effect to ±0.17 % of ω_n.
    assert!((shift - series).abs() < 0.1 * series.abs(), "shift {shift:e}, series estimate {series:e}");
}

/// The exact solution's extremes over each speed's record window, stepped like a sweep chain:
/// `SETTLE + RECORD` forcing periods per speed from the previous end state, τ from 0 at each
/// (a whole number of periods, so the forcing's phase continues). The extremes come from 4000
/// samples per period of the closed-form pieces: a sampled extreme misses the true one by
/// ≤ ½|x''|Δτ² ≤ ½·1.5·(2π/4000)² = 2e-6, far below the 1e-3 of the comparison.
fn exact_chain(rpms: &[f64]) -> Vec<Response> {
    const FINE: usize = 4000;
    let (mut x, mut v) = (1.0 + FM, 0.0);
    rpms.iter()
        .map(|&rpm| {
            let w = rpm / 1000.0;
            let osc = Oscillator { zeta: ZETA, fm: FM, fa: FA, omega: w, phase: PI / 2.0 };
            let period = 2.0 * PI / w;
            let n = (SETTLE + RECORD) * FINE;
            let samples: Vec<f64> = (SETTLE * FINE..=n).map(|i| i as f64 * period / FINE as f64).collect();
            let (xs, end, _) = osc.run(x, v, (SETTLE + RECORD) as f64 * period, &samples);
            (x, v) = end;
            Response::of(&xs, FINE)
        })
        .collect()
}

/// Issue "Analysis I" §3: `gearvib sweep --param rpm --direction both` on the example, as a user
/// runs it, against the exact piecewise solution of the oscillator: each direction is a
/// warm-started chain from the static state at its first speed, exactly as `exact_chain` steps
/// the closed form. The table must give the extremes (located, not sampled), the impact regime
/// and period 1 at every speed, and the jumps and the hysteresis loop where the exact solution
/// has them.
#[test]
fn the_sweep_command_shows_the_exact_jumps_hysteresis_and_impact_regions() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("kahraman-singh-sweep");
    let _ = std::fs::remove_dir_all(&out);
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/kahraman-singh.toml");
    let (settle, record) = (SETTLE.to_string(), RECORD.to_string());
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_gearvib"))
        .args(["sweep", model.to_str().unwrap(), "--param", "rpm", "--from", "400", "--to", "1300", "--steps", "46"])
        .args(["--direction", "both", "--transient", &settle, "--max-transient", &settle, "--record", &record])
        .args(["--max-period", "10", "--rtol", "1e-10", "--atol", "1e-16", "--out", out.to_str().unwrap()])
        .output()
        .expect("run gearvib sweep");
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let b = 20e-6;
    let up: Vec<f64> = (0..=45).map(|i| 400.0 + 20.0 * i as f64).collect();
    let down: Vec<f64> = up.iter().rev().copied().collect();
    let mut sweeps = Vec::new();
    for (direction, rpms) in [("up", &up), ("down", &down)] {
        let exact = exact_chain(rpms);
        let mine: Vec<&Vec<&str>> = rows.iter().filter(|r| r[col("direction")] == direction).collect();
        assert_eq!(mine.len(), rpms.len(), "{direction}: one row per speed");
        let mut worst: f64 = 0.0;
        let mut responses = Vec::new();
        for ((rpm, e), r) in rpms.iter().zip(&exact).zip(&mine) {
            let value = |name: &str| r[col(name)].parse::<f64>().unwrap();
            assert_eq!(value("param"), *rpm);
            assert_eq!(r[col("ok")], "1", "{direction} {rpm} rpm failed: {}", r[col("error")]);
            // x = (GD + b)/b, the scaling of docs/kahraman-singh.md.
            let (min, max) = ((value("gd_min_G_m") + b) / b, (value("gd_max_G_m") + b) / b);
            let regime = match r[col("regime_G")] {
                "constant" => 0,
                "interruption" => 1,
                "inverse" => 2,
                other => panic!("regime {other}"),
            };
            eprintln!(
                "{direction} {rpm:6.0} rpm: exact [{:.5}, {:.5}] impacts {}   sweep [{min:.5}, {max:.5}] {} period {}",
                e.min,
                e.max,
                e.impacts(),
                r[col("regime_G")],
                r[col("period_G")]
            );
            assert_eq!(e.period, Some(1), "{rpm} rpm: the exact response is period-1 here");
            assert_eq!(r[col("period_G")], "1", "{direction} {rpm} rpm: period");
            assert_eq!(regime, e.impacts(), "{direction} {rpm} rpm: impact regime");
            worst = worst.max((e.min - min).abs()).max((e.max - max).abs());
            responses.push(Response { min, max, period: Some(1) });
        }
        eprintln!("{direction}: largest difference of the extremes of x {worst:e}");
        // As in the test above: the motor and brake springs' ε² term, amplified ≤ 1/(2ζ), stays
        // below 7e-4; the located extrema add nothing measurable (the sampled reference < 2e-6).
        assert!(worst < 1e-3, "{direction}: extremes differ by {worst:e}");
        sweeps.push((jumps(&exact), jumps(&responses), responses));
    }
    let [(ju_exact, ju, up_r), (jd_exact, jd, down_r)] = [sweeps.remove(0), sweeps.remove(0)];
    assert_eq!((ju_exact.len(), jd_exact.len()), (1, 1), "one jump each way: {ju_exact:?} {jd_exact:?}");
    assert_eq!((ju, jd.clone()), (ju_exact.clone(), jd_exact), "jump speeds");
    // Hysteresis: between the two jumps the sweeps are on different branches.
    let (rpm_up, rpm_down) = (up[ju_exact[0]], down[jd[0]]);
    assert!(rpm_up > rpm_down + 100.0, "hysteresis loop {rpm_down}–{rpm_up} rpm");
    let n = up.len();
    for i in (0..n).filter(|&i| up[i] > rpm_down && up[i] <= rpm_up) {
        assert!(down_r[n - 1 - i].min < up_r[i].min - 0.3, "{} rpm: one branch", up[i]);
    }
    // The plot of the same run exists and is an image.
    let png = std::fs::read(out.join("bifurcation.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}
