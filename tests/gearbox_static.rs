//! The condensed reference gearbox: its static state under the couplings' torque (16).

mod common;

/// Torque balance of the driving shaft at the static state: the motor coupling's torque
/// k_t(Δφ − rz₀) leaves through G1 as F·r_b (spur; G2 carries no static load: its gear turns
/// freely, and sits in the middle of its backlash). The shafts' elastic wind-up turns both
/// coupling ends by the same few mrad, so the coupling torque is below k_t Δφ; the balance holds
/// exactly only for the virtual rotation of the whole shaft, which 30 modes represent to
/// ~1e-3, the tolerance used. The Newton residual is below 1e-6 of the load (1 mN per kN: the 10/9 Hertz law is
/// not twice differentiable where rollers enter the load zone, which caps the last digits).
#[test]
fn static_state_balances_the_coupling_torque_through_g1() {
    let model = common::reference_model();
    let (gearbox, state) = common::reference_gearbox();
    assert_eq!(gearbox.size(), 30 + 30 + 100);
    let scale = gearbox.static_load.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    eprintln!(
        "static state: residual {:e} (load scale {scale:e}) after {} iterations",
        state.residual, state.iterations
    );
    assert!(state.residual < 1e-6 * scale);
    let g1 = &gearbox.meshes[0];
    // Static mesh force: mean stiffness, no transmission error (eq. 16).
    let d1 = g1.row.value(&state.x);
    let e_force = g1.mesh.law().force_at(g1.mesh.mean_stiffness(), d1, 0.0);
    let rb = g1.mesh.geometry().base_radii()[0];
    let mesh_torque = e_force * rb;
    let torque_in = gearbox.couplings[0].torque(&state.x);
    eprintln!(
        "G1: d {d1:e} m, force {e_force:.1} N, torque {mesh_torque:.2} N m; motor coupling torque {torque_in:.2} N m"
    );
    assert!(d1 > 0.0, "G1 must be in normal mesh under load");
    assert!((mesh_torque - torque_in).abs() < 1e-3 * torque_in, "{mesh_torque} vs {torque_in}");
    assert!(torque_in < model.couplings[0].torsional_stiffness * model.operating.load_twist);
    let g2 = &gearbox.meshes[1];
    let e2 = g2.mesh.evaluate(0.0, g2.row.value(&state.x), 0.0);
    eprintln!("G2: GD {:e} m, force {:.3} N", e2.gearing_deformation, e2.force);
    assert!(e2.force.abs() < 1e-3 * e_force, "the free gear carries no static load");
    // The right-hand side at rest in the static state at t = 0, where Δ(0) = 0 but Δ̇(0) ≠ 0:
    // the accelerations are the static residual plus the kinematic excitation of eq. (7),
    // f_G = c·(k̄Δ + bΔ̇), whatever the split between the linear operator (now with the
    // bearings' tangent K_B) and the coupling corrections.
    let m = gearbox.size();
    let mut y = vec![0.0; 2 * m];
    y[..m].copy_from_slice(&state.x);
    let mut dy = vec![0.0; 2 * m];
    gearbox.rhs(0.0, &y, &mut dy);
    let mut expected = vec![0.0; m];
    for mc in &gearbox.meshes {
        let (te, te_rate) = mc.mesh.transmission_error().value_and_rate(0.0);
        let f_g = mc.mesh.mean_stiffness() * te + mc.mesh.law().damping() * te_rate;
        for (o, c) in &mc.row.pieces {
            for (j, cj) in c.iter().enumerate() {
                expected[o + j] += cj * f_g;
            }
        }
    }
    let excitation = expected.iter().map(|a| a * a).sum::<f64>().sqrt();
    assert!(excitation > 1.0, "the TE rate at t = 0 excites the mesh: {excitation}");
    let acc = dy[m..].iter().zip(&expected).map(|(a, e)| (a - e).powi(2)).sum::<f64>().sqrt();
    assert!(acc < 10.0 * state.residual.max(1e-9 * scale), "‖ẍ − f_G‖ = {acc:e} at the static state");
    for b in &gearbox.bearings {
        let delta = b.relative_displacement(&state.x);
        let f = b.bearing.force(0.0, &delta);
        eprintln!("bearing {}: Δ = {:?} µm, force {:?} N", b.name, delta.map(|d| d * 1e6), f);
    }
}

#[test]
fn structured_right_hand_side_equals_the_dense_form() {
    // The structured evaluation (blocks, springs, full coupling laws) and the textbook form
    // (dense K, D plus the corrections of eq. 6) are the same function; they may differ only by
    // rounding of the cancelling linear parts, ~1e-13 of the largest term (k̄·GD, K_B·Δ).
    let (gearbox, state) = common::reference_gearbox();
    let m = gearbox.size();
    let (mut fast, mut dense) = (vec![0.0; 2 * m], vec![0.0; 2 * m]);
    // Static state plus perturbations that open and close contacts: GD from −2c to 3× static.
    for k in 0..50 {
        let mut y = vec![0.0; 2 * m];
        for i in 0..m {
            let s = ((i * 31 + k * 17) as f64 * 0.61).sin();
            y[i] = state.x[i] * (1.0 + 0.5 * s) + 2e-6 * s;
            y[m + i] = 1e-3 * ((i * 13 + k * 7) as f64 * 0.43).cos();
        }
        let t = 1e-4 * k as f64;
        gearbox.rhs(t, &y, &mut fast);
        gearbox.rhs_dense(t, &y, &mut dense);
        let scale = dense[m..].iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let diff = fast[m..].iter().zip(&dense[m..]).fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
        assert!(diff <= 1e-10 * scale, "state {k}: difference {diff:e} of {scale:e}");
        assert_eq!(fast[..m], dense[..m]);
    }
}

/// The variational equations' difference by structure (exact linear part, coupling laws
/// differenced on their own coordinates) is the central difference of two full right-hand
/// sides on the same branch: they differ only by the rounding of the full one, whose
/// cancelling terms are ~ε·max|f| each, divided by 2h.
#[test]
fn structured_difference_equals_the_difference_of_two_right_hand_sides() {
    use gearvib::simulate::GearboxSystem;
    use gearvib_ode::System;
    let (gearbox, state) = common::reference_gearbox();
    let m = gearbox.size();
    let (mut fp, mut fm, mut structured) = (vec![0.0; 2 * m], vec![0.0; 2 * m], vec![0.0; 2 * m]);
    let mut worst = 0.0f64;
    for k in 0..20 {
        let mut y = vec![0.0; 2 * m];
        let mut w = vec![0.0; 2 * m];
        for i in 0..m {
            let s = ((i * 31 + k * 17) as f64 * 0.61).sin();
            y[i] = state.x[i] * (1.0 + 0.5 * s) + 2e-6 * s;
            y[m + i] = 1e-3 * ((i * 13 + k * 7) as f64 * 0.43).cos();
            w[i] = ((i * 7 + k * 3) as f64 * 0.29).sin();
            w[m + i] = 1e3 * ((i * 5 + k) as f64 * 0.37).cos();
        }
        let t = 1e-4 * k as f64;
        // On the branch of y (some rollers and flanks in contact, some not); a step that
        // moves the relative translations by ~1e-9 m, well inside each branch's smooth law.
        let mut sys = GearboxSystem::new(&gearbox, t, &y);
        let h = 1e-9 / w.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let shifted = |sign: f64| -> Vec<f64> { y.iter().zip(&w).map(|(a, b)| a + sign * h * b).collect() };
        sys.rhs(t, &shifted(1.0), &mut fp);
        sys.rhs(t, &shifted(-1.0), &mut fm);
        sys.rhs_difference(t, &y, &w, h, &mut structured);
        let f_scale = fp.iter().chain(&fm).fold(0.0f64, |a, b| a.max(b.abs()));
        let j_scale = structured.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let tol = 100.0 * f64::EPSILON * f_scale / h + 1e-9 * j_scale;
        for i in 0..2 * m {
            let full = (fp[i] - fm[i]) / (2.0 * h);
            let diff = (full - structured[i]).abs();
            worst = worst.max(diff / tol);
            assert!(diff <= tol, "state {k}, component {i}: {full:e} vs {:e} (tolerance {tol:e})", structured[i]);
        }
    }
    eprintln!("worst difference: {worst:.2e} of the tolerance");
}

/// A speed sweep moves the condensed drive to another speed without condensing again
/// (`set_driving_speed`): the result must be the gearbox condensed at that speed — the same
/// right-hand side (gyroscopic term, mesh periods of Cai's law and the transmission error, cage
/// speeds) at any state and time, to rounding.
#[test]
fn changing_the_speed_equals_condensing_at_that_speed() {
    let (mut moved, state) = common::reference_gearbox();
    let mut model = common::reference_model();
    model.operating.speed_rpm = 1700.0;
    let (direct, _) = common::condense(&model);
    moved.set_driving_speed(model.operating.driving_speed()).unwrap();
    assert!(moved.set_driving_speed(-model.operating.driving_speed()).is_err(), "the sense must stay");
    assert_eq!(moved.meshes[0].mesh.period(), direct.meshes[0].mesh.period());
    let m = moved.size();
    let (mut a, mut b) = (vec![0.0; 2 * m], vec![0.0; 2 * m]);
    for k in 0..20 {
        let mut y = common::at_rest(&state.x);
        for i in 0..m {
            y[i] *= 1.0 + 0.3 * ((i * 7 + k) as f64).sin();
            y[m + i] = 1e-3 * ((i * 3 + k * 11) as f64).cos();
        }
        let t = 3.7e-4 * k as f64;
        moved.rhs(t, &y, &mut a);
        direct.rhs(t, &y, &mut b);
        let scale = b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        let diff = a.iter().zip(&b).fold(0.0f64, |s, (p, q)| s.max((p - q).abs()));
        assert!(diff <= 1e-12 * scale, "state {k}: {diff:e} of {scale:e}");
    }
    let dd = (0..m)
        .flat_map(|i| (0..m).map(move |j| (i, j)))
        .fold(0.0f64, |s, (i, j)| s.max((moved.damping[(i, j)] - direct.damping[(i, j)]).abs()));
    assert!(dd < 1e-9, "damping matrices differ by {dd:e}");
}

/// A load sweep moves the condensed drive to another twist Δφ without condensing again
/// (`set_load`): static state, bearing tangent stiffness and damping, linear operator and
/// right-hand side must be those of the gearbox condensed at that load. Both static states are
/// Newton solutions to ~1e-6 of the load on the kinked Hertz laws, so states may differ by ~1e-9
/// of their size and the right-hand sides by ~1e-8 of their largest term (measured: identical,
/// both take the same Newton path). The other load is 0.06 rad, twice the model's (120 N m on
/// the calibrated gearbox's motor coupling, the order of the 84 N m that 0.012 rad gave with the
/// stiffer couplings before): on the soft couplings 0.012 rad is a light load (24 N m), where
/// the static Newton once stalled (with 1.54·10³ N m/rad, at 1.2e-6 of the load, until the free
/// gear was held mid-backlash: `light_loads_on_soft_couplings_have_a_static_state`), which is not
/// what this test is about.
#[test]
fn changing_the_load_equals_condensing_at_that_load() {
    let load = 0.06;
    let (mut moved, _) = common::reference_gearbox();
    let mut model = common::reference_model();
    model.operating.load_twist = load;
    let (direct, direct_state) = common::condense(&model);
    let state = moved.set_load(load).unwrap();
    let size = direct_state.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let dx = state.x.iter().zip(&direct_state.x).fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    eprintln!("set_load: static states differ by {dx:e} of {size:e}");
    assert!(dx < 1e-8 * size, "static states differ by {dx:e} of {size:e}");
    for (p, q) in moved.static_load.iter().zip(&direct.static_load) {
        assert!((p - q).abs() <= 1e-12 * q.abs().max(1.0));
    }
    let m = moved.size();
    let rel = |a: &faer::Mat<f64>, b: &faer::Mat<f64>| {
        let scale = (0..m).map(|i| b[(i, i)].abs()).fold(0.0f64, f64::max);
        (0..m).flat_map(|i| (0..m).map(move |j| (i, j))).fold(0.0f64, |s, (i, j)| s.max((a[(i, j)] - b[(i, j)]).abs()))
            / scale
    };
    assert!(rel(&moved.stiffness, &direct.stiffness) < 1e-6, "K: {:e}", rel(&moved.stiffness, &direct.stiffness));
    assert!(rel(&moved.damping, &direct.damping) < 1e-6, "D: {:e}", rel(&moved.damping, &direct.damping));
    let (mut a, mut b) = (vec![0.0; 2 * m], vec![0.0; 2 * m]);
    let mut y = common::at_rest(&direct_state.x);
    for i in 0..m {
        y[m + i] = 1e-3 * (i as f64).cos();
    }
    moved.rhs(1e-4, &y, &mut a);
    direct.rhs(1e-4, &y, &mut b);
    let scale = b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    let diff = a.iter().zip(&b).fold(0.0f64, |s, (p, q)| s.max((p - q).abs()));
    eprintln!("set_load: right-hand sides differ by {diff:e} of {scale:e}");
    assert!(diff <= 1e-8 * scale, "right-hand sides differ by {diff:e} of {scale:e}");
}

/// A damping sweep changes a mesh's damping in place (`set_mesh_damping`): the same operator and
/// right-hand side as condensing with that damping.
#[test]
fn changing_a_mesh_damping_equals_condensing_with_it() {
    let (mut moved, state) = common::reference_gearbox();
    let mut model = common::reference_model();
    model.meshes[0].damping *= 1.7;
    let (direct, _) = common::condense(&model);
    moved.set_mesh_damping(0, model.meshes[0].damping).unwrap();
    assert!(moved.set_mesh_damping(0, -1.0).is_err());
    let m = moved.size();
    let dd = (0..m)
        .flat_map(|i| (0..m).map(move |j| (i, j)))
        .fold(0.0f64, |s, (i, j)| s.max((moved.damping[(i, j)] - direct.damping[(i, j)]).abs()));
    assert!(dd < 1e-9, "damping matrices differ by {dd:e}");
    let (mut a, mut b) = (vec![0.0; 2 * m], vec![0.0; 2 * m]);
    let mut y = common::at_rest(&state.x);
    for i in 0..m {
        y[m + i] = 1e-3 * (i as f64).sin();
    }
    moved.rhs(2e-4, &y, &mut a);
    direct.rhs(2e-4, &y, &mut b);
    let scale = b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    let diff = a.iter().zip(&b).fold(0.0f64, |s, (p, q)| s.max((p - q).abs()));
    assert!(diff <= 1e-12 * scale, "right-hand sides differ by {diff:e} of {scale:e}");
}

/// The static state at `load`, which must have converged to Newton's target rather than merely
/// stalled below its acceptance: residual at most 1e-10 of the load (the target is 1e-13, a stall
/// 5e-7 and more).
fn converged_static_state(
    gearbox: &mut gearvib::condensed::gearbox::Gearbox,
    load: f64,
) -> gearvib::condensed::gearbox::StaticState {
    let state = gearbox.set_load(load).unwrap_or_else(|e| panic!("Δφ = {load} rad: {e}"));
    let scale = gearbox.static_load.iter().fold(0.0f64, |a, f| a.max(f.abs()));
    eprintln!(
        "Δφ = {load} rad: residual {:e} N ({:e} of the load), {} iterations",
        state.residual,
        state.residual / scale,
        state.iterations
    );
    assert!(state.residual <= 1e-10 * scale, "Δφ = {load} rad: residual {:e} of a load {scale:e}", state.residual);
    state
}

/// A free gear (G2's idler, held by nothing but its mesh) is kept in the middle of its
/// backlash throughout the static Newton, so its mesh never sits on the law's kink at GD = 0.
/// Left free, Newton pushed it onto that kink and stalled above its acceptance (5e-7 … 1e-6 of
/// the load) at 16 of 128 combinations of coupling stiffness (0.5, 0.77, 1 and 1.5 times the
/// model's), light load and speed; these four loads failed with the couplings at 0.77 times
/// (1.54·10³ N m/rad on the motor side, the calibration's first choice) at both 2300 and
/// 3500 rpm. Held, every one converges to Newton's target, 1e-13 of the load (measured 3e-14
/// … 7e-14); the bound here is 1e-10, a thousand times that and far below the 5e-7 of a stall.
#[test]
fn light_loads_on_soft_couplings_have_a_static_state() {
    let mut model = common::reference_model();
    for c in &mut model.couplings {
        c.torsional_stiffness *= 0.77;
    }
    let (mut gearbox, _) = common::condense(&model);
    for load in [0.003, 0.005, 0.006, 0.012] {
        let state = converged_static_state(&mut gearbox, load);
        let g2 = &gearbox.meshes[1];
        let (gd, _) = g2.mesh.gearing_deformation(0.0, g2.row.value(&state.x), 0.0);
        let half = 0.5 * g2.mesh.law().backlash();
        assert!((gd + half).abs() < 1e-3 * half, "Δφ = {load} rad: G2's GD {gd:e} m, not mid-backlash");
    }
}

/// A large radial clearance at light load: with 50 µm in every bearing (a C4 class for a 35 mm
/// cylindrical roller bearing) Newton overshot back from deep contact into the clearance, where
/// the residual is flat along the shafts' radial motion, and stalled. The static state then
/// follows a radial penalty spring on every bearing down to zero from the first guess
/// (`STATIC_PENALTIES`). These two loads failed without that fallback and converge with it, to
/// about 1e-13 of the load (measured 1.5e-13 and 8e-14); the bound is the same as above. (At 0.0005
/// rad with 30–100 µm, and 0.001 rad with 100 µm, the fallback still stalls: docs/reference-
/// gearbox.md, "What still differs".)
#[test]
fn a_large_bearing_clearance_at_light_load_has_a_static_state() {
    let mut model = common::reference_model();
    for b in &mut model.bearings {
        if let gearvib::model::BearingModel::Rolling(r) = &mut b.model {
            r.clearance = 5e-5;
        }
    }
    let (mut gearbox, _) = common::condense(&model);
    for load in [0.001, 0.003] {
        converged_static_state(&mut gearbox, load);
    }
}

/// An unloaded drive (Δφ = 0) has a static state too: no load, so the residual is judged
/// against an absolute floor (1 nN) instead of a fraction of a zero load.
#[test]
fn the_unloaded_drive_has_a_static_state() {
    let (mut gearbox, _) = common::reference_gearbox();
    let state = gearbox.set_load(0.0).unwrap();
    assert!(gearbox.static_load.iter().all(|&f| f == 0.0));
    assert!(state.residual <= 1e-9, "residual {:e} N", state.residual);
    // Without load the gears sit at the contact point of G1 and mid-backlash in G2; the
    // shafts carry no elastic deformation worth a micron.
    let g1 = &gearbox.meshes[0];
    assert!(g1.row.value(&state.x).abs() < 1e-9, "G1 deformation {:e} m", g1.row.value(&state.x));
}

/// The cage speed follows both races (ω_c = ½[ω_i(1 − γ) + ω_o(1 + γ)], γ = D cos α/d_m): on
/// a loaded 20/40 pair, an intershaft bearing with its inner race on the pinion shaft and its
/// outer race on the wheel shaft (turning at −ω₀/2; the bearing's place is immaterial here,
/// only the race speeds are checked) and one from the wheel shaft to the ground (ω_o = 0), at
/// the model's speed and after `set_driving_speed`. A few products of numbers of order 100:
/// 1e-12 relative is round-off.
#[test]
fn cage_speeds_follow_the_speeds_of_both_races() {
    let pair = common::gear_pair("intershaft", 20.0, 0.003, 2e-3, 16e-3, 1e9);
    let rolling = |name: &str, inner: &str, outer: &str| {
        format!(
            "[[bearing]]\nname = \"{name}\"\ninner = \"{inner}\"\nouter = \"{outer}\"\nkind = \"rolling\"\n\
             elements = 12\nelement = \"ball\"\ncontact_stiffness = 1e9\nclearance = 5e-6\ncontact_angle = 0.25\n\
             pitch_diameter = 0.05\nelement_diameter = 0.008\ndamping_factor = 1e-5\n"
        )
    };
    let text = format!(
        "{pair}\n{}\n{}\n[[mesh]]\nname = \"G\"\ndriving = \"pinion\"\ndriven = \"wheel\"\nbacklash = 20e-6\n\
         mean_stiffness = 2e8\ndamping = 500.0\n[[coupling]]\nname = \"motor\"\nnode = \"pinion-shaft:0\"\n\
         side = \"drive\"\ntorsional_stiffness = 800.0\n[[coupling]]\nname = \"brake\"\nnode = \"wheel-shaft:0\"\n\
         side = \"brake\"\ntorsional_stiffness = 1600.0\n[operating]\nspeed_rpm = 1500.0\nload_twist = 0.02\n",
        rolling("intershaft", "pinion-shaft:1", "wheel-shaft:1"),
        rolling("wheel-to-ground", "wheel-shaft:1", "ground"),
    );
    // The intershaft bearing joins two parallel shafts 0.09 m apart: not a gear drive (the
    // plausibility check refuses a seat off its shaft's axis), but enough to test the cage
    // speed of a bearing whose outer race turns with another shaft.
    let options = gearvib::model::ValidateOptions { plausibility: false };
    let model =
        gearvib::model::Model::from_toml_str_with(&text, "intershaft.toml", options).unwrap_or_else(|e| panic!("{e}"));
    let options = gearvib::condensed::gearbox::GearboxOptions { shaft_modes: None, housing_modes: None, cache: None };
    let (mut gearbox, _) = gearvib::condensed::gearbox::Gearbox::from_model(&model, &options).unwrap();
    let gamma = 0.008 * 0.25f64.cos() / 0.05;
    let cage = |wi: f64, wo: f64| 0.5 * (wi * (1.0 - gamma) + wo * (1.0 + gamma));
    for omega0 in [model.operating.driving_speed(), 2.0 * model.operating.driving_speed()] {
        gearbox.set_driving_speed(omega0).unwrap();
        let (wp, ww) = (omega0, -0.5 * omega0);
        let [inter, ground] = [&gearbox.bearings[0], &gearbox.bearings[1]];
        assert_eq!((inter.name.as_str(), ground.name.as_str()), ("intershaft", "wheel-to-ground"));
        assert!((inter.bearing.cage_speed() - cage(wp, ww)).abs() < 1e-12 * omega0.abs());
        assert!((ground.bearing.cage_speed() - cage(ww, 0.0)).abs() < 1e-12 * omega0.abs());
        assert_eq!(inter.bearing.race_speeds(), [wp, ww]);
    }
}

/// The drive period (docs/sweeps.md, "Drive period"): the driving shaft carries the pinions
/// of G1 (23 teeth) and G2 (30 teeth), so the gear excitation repeats once per revolution of
/// that shaft, 23 G1 periods = 30 G2 periods. An unbalance on the driving shaft turns once per
/// revolution too; one on the driven shaft (23/52 of the speed: a turn every 52 G1 periods)
/// makes the common period lcm(23, 52) = 1196 G1 periods, beyond the 1000 looked for.
#[test]
fn the_drive_period_is_one_revolution_of_the_driving_shaft() {
    let (gearbox, _) = common::reference_gearbox();
    assert_eq!(gearbox.drive_period(), Some(23));
    let revolution = gearbox.meshes[0].mesh.period() * 23.0;
    assert!((revolution * gearbox.omega0.abs() / (2.0 * std::f64::consts::PI) - 1.0).abs() < 1e-12);
    let with_unbalance = |node: &str| {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/reference-gearbox.toml");
        let text = std::fs::read_to_string(path).unwrap()
            + &format!("\n[[unbalance]]\nname = \"u\"\nnode = \"{node}\"\nmagnitude = 1e-4\n");
        let model = gearvib::model::Model::from_toml_str(&text, "reference-unbalance.toml").unwrap();
        common::condense(&model).0.drive_period()
    };
    assert_eq!(with_unbalance("driving:7"), Some(23));
    assert_eq!(with_unbalance("driven:7"), None);
}
