//! A short simulation of the condensed reference gearbox from its static state.

mod common;

use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::model::Model;
use gearvib::simulate::{simulate, SimulationOptions};

#[test]
fn reference_gearbox_runs_from_its_static_state_and_stays_bounded() {
    let (gearbox, state) = common::reference_gearbox();
    let m = gearbox.size();
    let mut y0 = vec![0.0; 2 * m];
    y0[..m].copy_from_slice(&state.x);
    let t_end = 20.0 * gearbox.meshes[0].mesh.period();
    let options =
        SimulationOptions { t_end, rtol: 1e-8, atol: 1e-12, points_per_mesh_period: 20, ..Default::default() };
    let start = std::time::Instant::now();
    let sim = simulate(&gearbox, &y0, &options);
    let wall = start.elapsed().as_secs_f64();
    eprintln!(
        "simulated {t_end:.4} s in {wall:.2} s: {} steps, {} RHS, {} mesh switches, {} bearing switches, regimes {:?}, error {:?}",
        sim.steps, sim.rhs_evaluations, sim.mesh_switches, sim.bearing_switches, sim.regime_entries, sim.error
    );
    assert!(sim.error.is_none(), "{:?}", sim.error);
    assert!((sim.t.last().unwrap() - t_end).abs() < 2.0 * t_end / sim.t.len() as f64);
    for (k, gd) in sim.gearing_deformation.iter().enumerate() {
        let (lo, hi) = gd.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        eprintln!("mesh {k}: GD in [{:.3}, {:.3}] µm", lo * 1e6, hi * 1e6);
        assert!(lo.is_finite() && hi.is_finite());
        // Bounded: a few times the static deformation and the backlash, never metres.
        assert!(lo > -1e-4 && hi < 1e-4, "mesh {k}: GD out of bounds [{lo}, {hi}]");
    }
}

/// A pinion shaft and a wheel shaft on linear bearings with two meshes: G1 (23/52) carries the
/// load, G2's 45-tooth gear turns freely on the wheel shaft (as in the reference gearbox).
const FREE_GEAR_PAIR: &str = r#"
name = "free-gear-pair"
[[material]]
name = "steel"
density = 7850.0
youngs_modulus = 2.1e11
poisson_ratio = 0.3
[[shaft]]
name = "pinion-shaft"
axis = [0.0, 0.0]
nodes = [0.0, 0.05, 0.10, 0.15, 0.20]
material = "steel"
damping = { modal_ratio = 0.02 }
[[shaft.section]]
from = 0
to = 4
outer_diameter = 0.04
[[shaft.gear]]
name = "G1-pinion"
node = 1
teeth = 23
normal_module = 0.004
face_width = 0.03
bore_diameter = 0.04
[[shaft.gear]]
name = "G2-pinion"
node = 3
teeth = 30
normal_module = 0.004
face_width = 0.02
bore_diameter = 0.04
[[shaft]]
name = "wheel-shaft"
axis = [0.15, 0.0]
nodes = [0.0, 0.05, 0.10, 0.15, 0.20]
material = "steel"
damping = { modal_ratio = 0.02 }
[[shaft.section]]
from = 0
to = 4
outer_diameter = 0.05
[[shaft.gear]]
name = "G1-wheel"
node = 1
teeth = 52
normal_module = 0.004
face_width = 0.03
bore_diameter = 0.05
[[shaft.gear]]
name = "G2-idler"
node = 3
teeth = 45
normal_module = 0.004
face_width = 0.02
bore_diameter = 0.05
free_rotating = true
[[bearing]]
name = "B1"
inner = "pinion-shaft:0"
kind = "linear"
kxx = 2e8
kyy = 2e8
kzz = 1e8
[[bearing]]
name = "B2"
inner = "pinion-shaft:4"
kind = "linear"
kxx = 2e8
kyy = 2e8
[[bearing]]
name = "B3"
inner = "wheel-shaft:0"
kind = "linear"
kxx = 2e8
kyy = 2e8
kzz = 1e8
[[bearing]]
name = "B4"
inner = "wheel-shaft:4"
kind = "linear"
kxx = 2e8
kyy = 2e8
[[mesh]]
name = "G1"
driving = "G1-pinion"
driven = "G1-wheel"
backlash = 12e-6
mean_stiffness = 5e8
damping = 1e3
[[mesh]]
name = "G2"
driving = "G2-pinion"
driven = "G2-idler"
backlash = 12e-6
mean_stiffness = 3e8
damping = 1e3
damping_mode = "contact"
[[coupling]]
name = "motor"
node = "pinion-shaft:0"
side = "drive"
torsional_stiffness = 2e4
[[coupling]]
name = "brake"
node = "wheel-shaft:4"
side = "brake"
torsional_stiffness = 4.5217391e4
[operating]
speed_rpm = 3000.0
load_twist = 0.01
[analysis]
modes = 20
"#;

/// Free flight across the backlash with an analytic crossing time: without transmission error
/// and with linear bearings the drive rests in its static state (Newton residual ~1e-10 of the
/// load); give G2's free gear (held by nothing but its mesh, in the middle of its backlash,
/// damped only in contact) a rotation rate alone: its gearing deformation then moves linearly,
/// GD(t) = −c/2 + v t, and the back flanks' approach GD_b(t) = GD_b(0) − v t, until the back
/// flanks meet at GD_b = c. The located switch must be within 1e-12 s of that instant (the
/// integrator locates to 1e-14 s).
#[test]
fn free_flight_across_the_backlash_is_located_at_the_analytic_time() {
    let model = Model::from_toml_str(FREE_GEAR_PAIR, "free-gear-pair.toml").unwrap_or_else(|e| panic!("{e}"));
    let (gearbox, state) =
        Gearbox::from_model(&model, &GearboxOptions { shaft_modes: None, housing_modes: None, cache: None }).unwrap();
    let m = gearbox.size();
    let (k, dir) = &gearbox.free_gear_directions[0];
    let g2 = &gearbox.meshes[*k];
    let slope = g2.row.value(dir);
    let v = -1e-3; // m/s of GD: towards the back flank
    let mut y0 = vec![0.0; 2 * m];
    y0[..m].copy_from_slice(&state.x);
    for i in 0..m {
        y0[m + i] = dir[i] * v / slope;
    }
    let c = g2.mesh.law().backlash();
    // The back flanks' gap is not c/2: G1's separating force has pushed the shafts apart,
    // which opens both gaps of G2 (SPEC §5). A rotation of the free gear alone moves the back
    // approach at −dGD/dt, so they meet at t* = (c − GD_b(0))/|v|.
    let at_rest = vec![0.0; m];
    let gd_b0 = g2.evaluate(0.0, &state.x, &at_rest).back_gearing_deformation;
    assert!(c - gd_b0 > 0.5 * c, "the shafts' deflection widens G2's back gap ({gd_b0:e} m)");
    let t_star = (c - gd_b0) / v.abs();
    let sim = simulate(
        &gearbox,
        &y0,
        &SimulationOptions {
            t_end: 1.5 * t_star,
            rtol: 1e-10,
            atol: 1e-16,
            points_per_mesh_period: 4,
            ..Default::default()
        },
    );
    assert!(sim.error.is_none(), "{:?}", sim.error);
    let first = sim.mesh_events.iter().find(|e| e.1 == *k).expect("a G2 switch");
    eprintln!(
        "free flight: static residual {:e} N; located {:.15e} s, analytic {t_star:.15e} s, difference {:e} s",
        state.residual,
        first.0,
        first.0 - t_star
    );
    assert_eq!(first.2, 1, "the back flank (GD = −c) is met first");
    assert!((first.0 - t_star).abs() < 1e-12, "{} vs {t_star}", first.0);
}

/// Results converge at the method's order as the tolerance tightens (SPEC §8): the free-gear pair with transmission
/// error, its free gear rattling with impacts at both flanks, integrated for 10 mesh periods at
/// rtol = 1e-4, 1e-6, 1e-8 (atol = rtol·1e-6) against a 1e-11 reference. Why 10: with the back
/// flanks on their own line of action the rattling is chaotic — two runs at rtol 1e-10 and
/// 1e-12 separate by a factor ~10 every two mesh periods, smoothly, from round-off (1e-19 m)
/// to 1e-10 m after 20 periods (measured), so over 20 periods the reference's own error would
/// exceed the 1e-8 run's bound; after 10 periods it is ~2e-13 m. The GD error at the
/// end must fall with the tolerance — by at least a factor 10 per two decades (DOP853's
/// measured tolerance proportionality is 0.79 per decade on smooth problems) — and stay within
/// 1000 × rtol of the GD scale. Tighter than 1e-8 the error reaches the floor set by the event
/// location (1e-14 s per switch × GD rates of ~mm/s: ~1e-14 m, measured).
#[test]
fn gearing_deformation_converges_as_the_tolerance_tightens() {
    let text = FREE_GEAR_PAIR.replace(
        "name = \"G1\"\ndriving = \"G1-pinion\"\ndriven = \"G1-wheel\"\nbacklash = 12e-6\nmean_stiffness = 5e8\ndamping = 1e3",
        "name = \"G1\"\ndriving = \"G1-pinion\"\ndriven = \"G1-wheel\"\nbacklash = 12e-6\nmean_stiffness = 5e8\ndamping = 1e3\ntransmission_error = { amplitudes = [5e-6, 2.5e-6] }",
    );
    assert_ne!(text, FREE_GEAR_PAIR, "the TE was added");
    let model = Model::from_toml_str(&text, "free-gear-pair-te.toml").unwrap_or_else(|e| panic!("{e}"));
    let (gearbox, state) =
        Gearbox::from_model(&model, &GearboxOptions { shaft_modes: None, housing_modes: None, cache: None }).unwrap();
    let m = gearbox.size();
    let mut y0 = vec![0.0; 2 * m];
    y0[..m].copy_from_slice(&state.x);
    let t_end = 10.0 * gearbox.meshes[0].mesh.period();
    let run = |rtol: f64| {
        let sim = simulate(
            &gearbox,
            &y0,
            &SimulationOptions { t_end, rtol, atol: rtol * 1e-6, points_per_mesh_period: 8, ..Default::default() },
        );
        assert!(sim.error.is_none(), "{:?}", sim.error);
        (
            sim.gearing_deformation.iter().map(|g| *g.last().unwrap()).collect::<Vec<f64>>(),
            sim.mesh_switches,
            sim.rhs_evaluations,
        )
    };
    let (reference, switches, _) = run(1e-11);
    assert!(switches > 10, "the free gear must switch between regimes ({switches} switches)");
    let scale = 12e-6;
    let tolerances = [1e-4, 1e-6, 1e-8];
    let (errors, work): (Vec<f64>, Vec<f64>) = tolerances
        .iter()
        .map(|&tol| {
            let (gd, _, nfev) = run(tol);
            (gd.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max), nfev as f64)
        })
        .unzip();
    // Work–precision: error ∝ N^(−p) for p the method's effective order.
    let order = -(errors[2] / errors[0]).ln() / (work[2] / work[0]).ln();
    eprintln!(
        "GD error at t_end vs tolerance {tolerances:?}: {errors:?} m with {work:?} RHS evaluations \
         ({switches} mesh switches): effective order {order:.2}"
    );
    for (e, tol) in errors.iter().zip(tolerances) {
        assert!(*e < 1e3 * tol * scale, "tol {tol}: error {e:e}");
    }
    assert!(errors[1] < errors[0] / 10.0 && errors[2] < errors[1] / 10.0, "{errors:?}");
    // The method's order through every located switch: DOP853 is of order 8 (measured 9.1 here:
    // the error at the loosest tolerance sits a little above the asymptote); a 5th-order
    // method would show ~5, so 6 separates them.
    assert!(order > 6.0, "effective order {order}");
}

/// Bearing forces in the simulation output: at the static state (t = 0, at rest) the rolling
/// bearings of the driving shaft carry exactly the G1 mesh force on the pinion (G2's free gear
/// sits inside its backlash and carries none). The shafts are free-free subsystems, so a rigid
/// translation lies in their modal basis and the balance holds to the static residual
/// (≤ 1e-6 of the load), checked at 1e-5 of the mesh force.
#[test]
fn bearing_forces_balance_the_static_mesh_force_on_the_driving_shaft() {
    let (gearbox, state) = common::reference_gearbox();
    let m = gearbox.size();
    let mut y0 = vec![0.0; 2 * m];
    y0[..m].copy_from_slice(&state.x);
    let t_end = gearbox.meshes[0].mesh.period();
    let sim = simulate(&gearbox, &y0, &SimulationOptions { t_end, ..Default::default() });
    assert!(sim.error.is_none());
    assert_eq!(sim.mesh_force[1][0], 0.0, "G2 carries no static load");
    // The static mesh force k̄·GD: the simulated force at t = 0 also holds −bΔ̇(0), the mesh
    // damping acting on the transmission error's rate (3.5 % here), which the bearings do not
    // feel yet.
    let g1 = &gearbox.meshes[0].mesh;
    let f_mesh = g1.mean_stiffness() * sim.gearing_deformation[0][0];
    let rate = g1.transmission_error().rate(0.0);
    assert!((sim.mesh_force[0][0] - (f_mesh - g1.law().damping() * rate)).abs() < 1e-9 * f_mesh);
    let delta = gearbox.meshes[0].mesh.geometry().delta_driving();
    let driving = gearbox.bearings[0].inner.block;
    let mut sum = [0.0; 3];
    let mut count = 0;
    for (b, f) in gearbox.bearings.iter().zip(&sim.bearing_force) {
        if b.inner.block == driving {
            count += 1;
            for c in 0..3 {
                sum[c] += f[c][0];
            }
        }
    }
    assert_eq!(count, 2, "B1 and B2 carry the driving shaft");
    for c in 0..3 {
        // The mesh pushes the pinion with −F·δ (translations); the bearings hold it.
        let balance = sum[c] - f_mesh * delta[c];
        assert!(balance.abs() < 1e-5 * f_mesh, "component {c}: bearings {sum:?}, mesh {f_mesh} N × {delta:?}");
    }
}

/// Cai's time-varying stiffness jumps where a tooth pair enters or leaves (eq. 9): the jumps
/// are scheduled step boundaries, so no step straddles a discontinuity of the force law and
/// the integration keeps its order. Both meshes get Cai's law (G1 with its transmission error
/// and load, G2 with the rattling free gear); every jump of G1 and G2 in the run is passed as a
/// time event, and the work–precision order stays that of DOP853 (a straddled jump would drop
/// it to ~1: the error would stop falling with the tolerance).
#[test]
fn cai_stiffness_jumps_are_step_boundaries() {
    let text = FREE_GEAR_PAIR
        .replace(
            "backlash = 12e-6\nmean_stiffness = 5e8\ndamping = 1e3",
            "backlash = 12e-6\nstiffness_model = \"cai\"\nsingle_pair_stiffness = 4e8\ndamping = 1e3\ntransmission_error = { amplitudes = [5e-6] }",
        )
        .replace(
            "backlash = 12e-6\nmean_stiffness = 3e8",
            "backlash = 12e-6\nstiffness_model = \"cai\"\nsingle_pair_stiffness = 2.5e8",
        );
    assert_eq!(text.matches("\"cai\"").count(), 2);
    let model = Model::from_toml_str(&text, "cai-pair.toml").unwrap_or_else(|e| panic!("{e}"));
    let (gearbox, state) =
        Gearbox::from_model(&model, &GearboxOptions { shaft_modes: None, housing_modes: None, cache: None }).unwrap();
    let y0 = common::at_rest(&state.x);
    let t_end = 20.0 * gearbox.meshes[0].mesh.period();
    // Every jump in (0, t_end], of both meshes (t_end is a whole number of G1 periods, and a
    // jump falls on it).
    let mut jumps = 0;
    for mc in &gearbox.meshes {
        let mut t = mc.mesh.next_jump_after(0.0);
        while t <= t_end {
            jumps += 1;
            t = mc.mesh.next_jump_after(t);
        }
    }
    let run = |rtol: f64| {
        let options =
            SimulationOptions { t_end, rtol, atol: rtol * 1e-6, points_per_mesh_period: 8, ..Default::default() };
        let sim = simulate(&gearbox, &y0, &options);
        assert!(sim.error.is_none(), "{:?}", sim.error);
        (sim.gearing_deformation.iter().map(|g| *g.last().unwrap()).collect::<Vec<f64>>(), sim)
    };
    let (reference, sim) = run(1e-11);
    assert!(jumps >= 60, "{jumps} jumps");
    assert_eq!(sim.solver_stats.time_events, jumps, "every Cai jump is a step boundary");
    let tolerances = [1e-5, 1e-7, 1e-9];
    let (errors, work): (Vec<f64>, Vec<f64>) = tolerances
        .iter()
        .map(|&tol| {
            let (gd, sim) = run(tol);
            (gd.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max), sim.rhs_evaluations as f64)
        })
        .unzip();
    let order = -(errors[2] / errors[0]).ln() / (work[2] / work[0]).ln();
    eprintln!("Cai: {jumps} jumps; GD errors {errors:?} m with {work:?} RHS: effective order {order:.2}");
    assert!(errors[2] < errors[0] / 100.0, "{errors:?}");
    assert!(order > 6.0, "effective order {order}");
}

/// One condensed gearbox serves several threads at once (what a parallel sweep does): it is
/// `Sync`, and concurrent runs give the results of a lone run, bit for bit.
#[test]
fn one_gearbox_simulates_on_several_threads() {
    fn shareable<T: Send + Sync>() {}
    shareable::<Gearbox>();
    let model = Model::from_toml_str(FREE_GEAR_PAIR, "free-gear-pair.toml").unwrap_or_else(|e| panic!("{e}"));
    let (gearbox, state) =
        Gearbox::from_model(&model, &GearboxOptions { shaft_modes: None, housing_modes: None, cache: None }).unwrap();
    let y0 = common::at_rest(&state.x);
    let options = SimulationOptions { t_end: 10.0 * gearbox.meshes[0].mesh.period(), ..Default::default() };
    let alone = simulate(&gearbox, &y0, &options);
    let together: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4).map(|_| s.spawn(|| simulate(&gearbox, &y0, &options))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for sim in together {
        assert_eq!(sim.gearing_deformation, alone.gearing_deformation);
        assert_eq!(sim.final_state, alone.final_state);
    }
}

/// Issue "Analysis I": reported extrema must not depend on the output grid (sampled minima of
/// G1 were 5.08 / 4.82 / 4.56 µm at 10 / 40 / 400 points per period). The extrema are located
/// where dGD/dt = 0 on the dense output and the output grid never cuts a step, so the step
/// sequence and every located extremum are the same bit for bit; 1e-9 relative is the issue's
/// bound.
#[test]
fn located_extrema_do_not_depend_on_the_output_grid() {
    let (gearbox, state) = common::reference_gearbox();
    let y0 = common::at_rest(&state.x);
    let t_end = 12.0 * gearbox.meshes[0].mesh.period();
    let run = |points| {
        simulate(&gearbox, &y0, &SimulationOptions { t_end, points_per_mesh_period: points, ..Default::default() })
    };
    let (coarse, fine) = (run(10), run(400));
    assert!(coarse.error.is_none() && fine.error.is_none());
    assert_eq!(coarse.steps, fine.steps);
    for k in 0..gearbox.meshes.len() {
        let (a, b) = (&coarse.extrema[k], &fine.extrema[k]);
        assert!(a.len() >= 12, "mesh {k}: {} extrema", a.len());
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x.kind, y.kind);
            assert!((x.value - y.value).abs() <= 1e-9 * x.value.abs(), "{x:?} vs {y:?}");
        }
        // The samples never exceed the located extremes (they lie on the same curve).
        let (lo, hi) = a.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), e| (l.min(e.value), h.max(e.value)));
        let gd = &fine.gearing_deformation[k];
        let scale = hi - lo;
        for &g in &gd[1..gd.len() - 1] {
            assert!(g >= lo - 1e-9 * scale && g <= hi + 1e-9 * scale, "sample {g:e} outside [{lo:e}, {hi:e}]");
        }
        // dGD/dt is recorded and consistent with GD (central differences at 400 points per
        // period: second-order error ~ (2π/400)² of the rate's scale).
        let (t, rate) = (&fine.t, &fine.gearing_deformation_rate[k]);
        let mid = gd.len() / 2;
        let fd = (gd[mid + 1] - gd[mid - 1]) / (t[mid + 1] - t[mid - 1]);
        let rate_scale = rate.iter().fold(0.0f64, |a, r| a.max(r.abs()));
        assert!((fd - rate[mid]).abs() < 2e-2 * rate_scale, "fd {fd:e} vs {:e}", rate[mid]);
    }
}
