//! Axial bearing forces (the paper's F^ax) on a helical copy of the reference gearbox: the
//! locating bearings take the helical mesh's axial force, a drive whose shafts nothing holds
//! axially is refused.
//!
//! The model is examples/reference-gearbox.toml without its housing (bearings to the ground, so
//! the condensation takes a fraction of a second) and with a 15° helix on G1 and G2 (the driven
//! shaft moved out to the helical centre distance 155.29 mm): on the driving
//! shaft B1 becomes a locating NUP roller bearing (ribs, k_a = 5e8 N/m, 20 µm axial play), on
//! the driven shaft B3 a locating deep-groove ball bearing at its free contact angle 0.2 rad;
//! B2 and B4 stay floating (axial = "free", the default).

mod common;

use common::{HELICAL_RIB_PLAY as RIB_PLAY, HELICAL_RIB_STIFFNESS as RIB_STIFFNESS};
use gearvib::condensed::gearbox::{axially_free_shafts, Gearbox, GearboxError, GearboxOptions};
use gearvib::model::Model;
use gearvib::simulate::{simulate, SimulationOptions};
use std::path::Path;

const HELIX: f64 = 0.2617993877991494; // 15°

fn helical_text(locating: bool) -> String {
    common::helical_reference_text(locating, HELIX)
}

fn drive_text(locating: bool, helix: f64) -> String {
    common::helical_reference_text(locating, helix)
}

fn model(locating: bool) -> Model {
    Model::from_toml_str(&helical_text(locating), "helical-reference.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn options() -> GearboxOptions {
    GearboxOptions { shaft_modes: None, housing_modes: None, cache: None }
}

/// Static state: per shaft, the locating bearing's axial force balances the mesh's, which is
/// F_t tan β (F_t = T/r, the pinion's torque over its pitch radius) and F_n sin β_b; the ribbed
/// bearing sits at c_a/2 + F_a/k_a; the shafts move microns axially; G1 carries the motor's
/// torque.
///
/// Tolerances: the balance holds exactly for the rigid axial translation of each shaft, which
/// its modal basis contains (a rigid mode), so it is off only by the Newton residual's
/// component along that translation (≤ ‖R‖·‖a‖, ‖a‖ = √(shaft mass) ≈ 2–3 √kg, ‖R‖ printed:
/// well below 1e-6 N here) — 1e-8 of F_a ≈ 1.2 kN is 1.2e-5 N. The analytic F_a uses the
/// coupling torque that G1 actually carries; the mesh torque equals it to 1e-3 (the
/// wind-up argument of tests/gearbox_static.rs), so F_a = F_t tan β to 1e-3 too, while
/// F_n sin β_b is the same force by geometry (to round-off).
#[test]
fn locating_bearings_balance_the_helical_mesh_s_axial_force() {
    let model = model(true);
    let (gearbox, state) = Gearbox::from_model(&model, &options()).unwrap_or_else(|e| panic!("{e}"));
    let scale = gearbox.static_load.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    eprintln!(
        "static state: residual {:e} N (load scale {scale:e}) after {} iterations",
        state.residual, state.iterations
    );
    let g1 = &gearbox.meshes[0];
    let geometry = g1.mesh.geometry();
    let d = g1.row.value(&state.x);
    let f_n = g1.mesh.law().force_at(g1.mesh.mean_stiffness(), d, 0.0);
    assert!(f_n > 0.0, "G1 in normal mesh");
    let nodal = geometry.nodal_forces(f_n);
    let (axial_pinion, axial_wheel) = (nodal.driving[2], nodal.driven[2]);
    let torque_pinion = -nodal.driving[5];
    let motor = gearbox.couplings[0].torque(&state.x);
    eprintln!(
        "G1: F_n {f_n:.2} N, axial on pinion {axial_pinion:.4} N, on wheel {axial_wheel:.4} N, \
         pinion torque {torque_pinion:.3} N m, motor coupling {motor:.3} N m"
    );
    // G1 carries the motor's torque (sign: the drive's sense of rotation).
    assert!((torque_pinion.abs() - motor.abs()).abs() < 1e-3 * motor.abs(), "{torque_pinion} vs {motor}");
    let spur = Model::from_toml_str(&drive_text(false, 0.0), "spur.toml").unwrap();
    let (spur_box, spur_state) = Gearbox::from_model(&spur, &options()).unwrap();
    let spur_motor = spur_box.couplings[0].torque(&spur_state.x);
    let k_t_twist = model.couplings[0].torsional_stiffness * model.operating.load_twist;
    eprintln!("spur drive: motor coupling {spur_motor:.3} N m (k_t Δφ = {k_t_twist} N m)");
    // The couplings (7e3 N m/rad) lose ~18 % of their twist to the shafts' wind-up (GJ/L ≈
    // 6e4 N m/rad between the motor hub and G1, the driven shaft's through the ratio); the
    // helix changes only the mesh's small share of that compliance, so the helical drive
    // carries the spur drive's torque to 1 % (measured 0.4 %). An axially free shaft slides
    // until the couplings are untwisted: torque ≈ 0.
    assert!((motor.abs() - spur_motor.abs()).abs() < 1e-2 * spur_motor.abs(), "{motor} vs spur {spur_motor}");
    // The mesh's axial force: F_n sin β_b by geometry, F_t tan β from the torque.
    let beta_b = geometry.base_helix_angle();
    assert!((axial_pinion.abs() - f_n * beta_b.sin()).abs() < 1e-12 * f_n, "{axial_pinion} vs F_n sin β_b");
    let r_pitch = geometry.pitch_radii()[0];
    let f_a = motor.abs() / r_pitch * HELIX.tan();
    assert!((axial_pinion.abs() - f_a).abs() < 1e-3 * f_a, "{axial_pinion} vs F_t tan β = {f_a}");
    assert!((axial_pinion + axial_wheel).abs() < 1e-12 * f_n, "action = reaction in the mesh");

    // Per shaft: the bearings' axial forces on the shaft plus the mesh's add up to 0.
    for (shaft, mesh_axial) in [(0, axial_pinion), (1, axial_wheel)] {
        let mut sum = mesh_axial;
        for (b, mb) in gearbox.bearings.iter().zip(&model.bearings) {
            if mb.inner.subsystem == shaft {
                let delta = b.relative_displacement(&state.x);
                let f = b.bearing.force(0.0, &delta);
                eprintln!("  {}: Δ = {:?} µm, F = {:?} N", b.name, delta.map(|v| v * 1e6), f);
                sum += f[2];
                // Microns, not the centimetre an axially free shaft slides: the ribbed B1 sits at
                // c_a/2 + F_a/k_a = 12 µm; the ball bearing's fixed-angle lines need
                // (c_r + δ)/sin α ≈ (5 + 10.5)/0.199 µm ≈ 78 µm under 969 N alone (less with
                // its radial load sharing the lines' clearance).
                assert!(delta[2].abs() < 100e-6, "{}: the shaft moved {} m axially", b.name, delta[2]);
            }
        }
        eprintln!("shaft {shaft}: axial balance {sum:e} N of {mesh_axial:.3} N");
        assert!(sum.abs() < 1e-8 * mesh_axial.abs(), "shaft {shaft}: axial balance {sum:e} N");
    }
    // The ribbed B1 sits against one rib: |Δz| = c_a/2 + F_a/k_a.
    let b1 = &gearbox.bearings[0];
    assert_eq!(b1.name, "B1");
    let dz = b1.relative_displacement(&state.x)[2];
    let expected = 0.5 * RIB_PLAY + axial_pinion.abs() / RIB_STIFFNESS;
    assert!((dz.abs() - expected).abs() < 1e-8 * expected, "B1 Δz {dz:e} vs {expected:e}");
    // The rib's force pushes the shaft against the mesh's axial force.
    assert_eq!(dz.signum(), axial_pinion.signum());
    // The floating B2 and B4 carry no axial force.
    for b in &gearbox.bearings[1..] {
        if b.name == "B2" || b.name == "B4" {
            assert_eq!(b.bearing.force(0.0, &b.relative_displacement(&state.x))[2], 0.0);
        }
    }
}

/// The same model with every bearing axially free (the reference gearbox's bearings as they
/// are) is refused, naming the shaft, the mesh and the remedy; the model-level check of
/// `gearvib check` finds the same shafts, and the CLI reports it.
#[test]
fn an_axially_free_helical_drive_is_refused() {
    let model = model(false);
    let err = match Gearbox::from_model(&model, &options()) {
        Ok(_) => panic!("an axially free helical drive was accepted"),
        Err(e) => e,
    };
    let message = err.to_string();
    eprintln!("{message}");
    assert!(matches!(&err, GearboxError::AxiallyFree { shaft, load, .. } if shaft == "driving" && load.contains("G1")));
    assert!(message.contains("axial = \"locating\"") && message.contains("B1, B2"), "{message}");
    let found: Vec<String> = axially_free_shafts(&model)
        .iter()
        .map(|e| match e {
            GearboxError::AxiallyFree { shaft, .. } => shaft.clone(),
            other => panic!("{other}"),
        })
        .collect();
    assert_eq!(found, ["driving", "driven"]);
    // One locating bearing on the driving shaft only: the driven shaft is still free.
    let text =
        helical_text(false).replace("name = \"B1\"\n", "name = \"B1\"\naxial = \"locating\"\naxial_stiffness = 5e8\n");
    let half = Model::from_toml_str(&text, "half.toml").unwrap();
    match Gearbox::from_model(&half, &options()) {
        Err(GearboxError::AxiallyFree { shaft, .. }) => assert_eq!(shaft, "driven"),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("the driven shaft is axially free"),
    }
    // The spur reference (no helix) needs no axial restraint.
    let spur = Model::from_toml_str(&drive_text(false, 0.0), "spur.toml").unwrap();
    assert!(axially_free_shafts(&spur).is_empty());
    assert!(Gearbox::from_model(&spur, &options()).is_ok());
    // An axial excitation loads a shaft axially as well: refused on the spur drive, accepted
    // once B1 locates the driving shaft.
    let shaker = "\n[[excitation]]\nname = \"shaker\"\nnode = \"driving:7\"\ncomponent = \"uz\"\namplitude = 50.0\n\
                  frequency_hz = 80.0\n";
    let spur_text = drive_text(false, 0.0);
    let shaken = Model::from_toml_str(&format!("{spur_text}{shaker}"), "shaken.toml").unwrap();
    match Gearbox::from_model(&shaken, &options()) {
        Err(GearboxError::AxiallyFree { shaft, load, .. }) => {
            assert_eq!((shaft.as_str(), load.as_str()), ("driving", "excitation `shaker`"))
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("an axially free shaft under an axial excitation was accepted"),
    }
    assert_eq!(axially_free_shafts(&shaken).len(), 1);
    let located = spur_text.replace("name = \"B1\"\n", "name = \"B1\"\naxial = \"locating\"\naxial_stiffness = 5e8\n");
    let located = Model::from_toml_str(&format!("{located}{shaker}"), "located.toml").unwrap();
    assert!(axially_free_shafts(&located).is_empty());
    Gearbox::from_model(&located, &options()).unwrap_or_else(|e| panic!("{e}"));

    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("axial-bearing");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("axially-free.toml");
    std::fs::write(&file, helical_text(false)).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gearvib")).arg("check").arg(&file).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "check accepted an axially free helical drive");
    assert!(stderr.contains("shaft `driving` is axially free") && stderr.contains("G1"), "{stderr}");
    std::fs::write(&file, helical_text(true)).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gearvib")).arg("check").arg(&file).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("axial locating (ribs: k_a = 5e8 N/m, axial play 2e-5 m)"), "{stdout}");
    assert!(stdout.contains("axial locating (contact lines at +alpha and -alpha)") && stdout.contains("axial free"));
}

/// An O arrangement of two tapered roller bearings (α = 0.25 rad) locates the driving shaft:
/// B1 "one-sided" carries the inner race's +z displacement, B2 "one-sided-reverse" the −z one.
/// The mesh pushes the pinion towards +z; B1 takes that force and, as every textbook
/// arrangement of single angular-contact rows does, the axial force that B2's radial load
/// induces in B2 (a radial load on an inclined row needs an axial reaction): B2 pushes the
/// shaft towards +z, B1 back towards −z with the sum of both.
#[test]
fn an_o_arrangement_of_one_sided_bearings_locates_the_shaft() {
    let text = helical_text(true)
        .replacen(
            &format!("axial = \"locating\"\naxial_stiffness = {RIB_STIFFNESS}\naxial_clearance = {RIB_PLAY}\n"),
            "axial = \"one-sided\"\ncontact_angle = 0.25\n",
            1,
        )
        .replacen("name = \"B2\"\n", "name = \"B2\"\naxial = \"one-sided-reverse\"\ncontact_angle = 0.25\n", 1);
    let model = Model::from_toml_str(&text, "o-arrangement.toml").unwrap_or_else(|e| panic!("{e}"));
    let (gearbox, state) = Gearbox::from_model(&model, &options()).unwrap_or_else(|e| panic!("{e}"));
    let g1 = &gearbox.meshes[0];
    let f_n = g1.mesh.law().force_at(g1.mesh.mean_stiffness(), g1.row.value(&state.x), 0.0);
    let axial_pinion = g1.mesh.geometry().nodal_forces(f_n).driving[2];
    assert!(axial_pinion > 0.0, "the mesh pushes the pinion towards +z here");
    let fz = |k: usize| {
        let b = &gearbox.bearings[k];
        b.bearing.force(0.0, &b.relative_displacement(&state.x))[2]
    };
    eprintln!(
        "O arrangement: mesh {axial_pinion:.3} N, B1 {:.3} N, B2 {:.3} N, balance {:e} N, residual {:e} N \
         after {} iterations",
        fz(0),
        fz(1),
        fz(0) + fz(1) + axial_pinion,
        state.residual,
        state.iterations
    );
    // As in the locating test the balance is off by the Newton residual's component along the
    // shaft's rigid axial translation a, |aᵀR| ≤ ‖a‖‖R‖ with ‖a‖ = √(shaft mass) < 3 √kg; the
    // Newton iteration stops here at ‖R‖ ≈ 2e-4 N (stagnation below 1e-6 of the load, the 10/9
    // Hertz law at the load-zone boundaries), and the balance is measured at 2e-5 N.
    let balance = fz(0) + fz(1) + axial_pinion;
    assert!(balance.abs() <= 3.0 * state.residual + 1e-10 * axial_pinion, "axial balance {balance:e} N");
    assert!(fz(1) > 0.0, "B2 (reversed) can only push the inner race towards +z");
    assert!(fz(0) < -axial_pinion, "B1 takes the mesh's force and B2's induced one");
}

/// A locating ball bearing at α = 0 is refused at validation with the reason.
#[test]
fn a_locating_ball_bearing_without_contact_angle_is_refused() {
    let text = helical_text(true).replace("contact_angle = 0.2", "contact_angle = 0.0");
    let message = Model::from_toml_str(&text, "zero-angle.toml").unwrap_err().to_string();
    assert!(message.contains("zero axial stiffness") && message.contains("arccos"), "{message}");
}

/// A short run of the helical drive at 2300 rpm under 210 N m (Δφ = 0.105 rad on the calibrated
/// reference gearbox's 2·10³ N m/rad motor coupling; the torque Δφ = 0.03 rad gave before its
/// couplings were softened, docs/reference-gearbox.md): G1 stays in normal mesh (no inverse
/// mesh, no loss of contact) and the locating bearings keep the shafts within microns axially.
#[test]
fn the_helical_drive_stays_in_mesh() {
    let mut model = model(true);
    model.operating.load_twist = 0.105;
    let (gearbox, state) = Gearbox::from_model(&model, &options()).unwrap();
    let m = gearbox.size();
    let mut y0 = vec![0.0; 2 * m];
    y0[..m].copy_from_slice(&state.x);
    let t_end = 20.0 * gearbox.meshes[0].mesh.period();
    let options =
        SimulationOptions { t_end, rtol: 1e-8, atol: 1e-12, points_per_mesh_period: 20, ..Default::default() };
    let sim = simulate(&gearbox, &y0, &options);
    eprintln!(
        "{} steps, {} mesh switches, {} bearing switches, regimes {:?}, error {:?}",
        sim.steps, sim.mesh_switches, sim.bearing_switches, sim.regime_entries, sim.error
    );
    assert!(sim.error.is_none(), "{:?}", sim.error);
    let gd = &sim.gearing_deformation[0];
    let lo = gd.iter().copied().fold(f64::INFINITY, f64::min);
    eprintln!("G1: GD ≥ {:.3} µm", lo * 1e6);
    assert!(lo > 0.0, "G1 lost contact: GD down to {lo:e} m");
    assert_eq!(sim.regime_entries[0], [0, 0, 0], "G1 changed regime");
    // B1's axial force (ribs) never changes sign: the shaft stays against its rib.
    let fz = &sim.bearing_force[0][2];
    assert!(fz.iter().all(|&f| f.signum() == fz[0].signum() && f != 0.0));
}
