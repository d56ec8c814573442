//! Coupled modes and Campbell diagram of the whole drive (issue 12, item 1): the linear
//! operator of the condensed model against independent results, branch tracking through a
//! crossing, and the mesh line of a free-rotating gear.

mod common;

use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::linear::campbell::{campbell, excitation_lines, LineKind};
use gearvib::linear::LinearDrive;
use gearvib::model::Model;
use std::f64::consts::PI;
use std::path::Path;

fn example(name: &str) -> Model {
    Model::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn condense(model: &Model) -> Gearbox {
    Gearbox::from_model(model, &GearboxOptions { shaft_modes: None, housing_modes: None, cache: None }).unwrap().0
}

/// examples/kahraman-singh.toml: the condensed drive is the two-inertia pair on the motor and
/// brake springs with the mesh between them (tests/kahraman_singh_example.rs, docs/kahraman-
/// singh.md). Its coupled modes are known in closed form: the relative (mesh) mode at
/// ω_n²(1 + ε²), ω_n = 30·2π·1000/60 rad/s, with the mesh damping ζ = 0.05 scaled by
/// ω_n/ω (the damping b acts on the relative coordinate only), and the rigid rotation on the
/// springs at ε²ω_n², undamped (the relative coordinate carries all of D).
#[test]
fn the_coupled_modes_of_the_kahraman_singh_pair_are_the_closed_form() {
    const EPS2: f64 = 4.7299026979959285e-5;
    let model = example("kahraman-singh.toml");
    let gearbox = condense(&model);
    let drive = LinearDrive::new(&model, &gearbox).unwrap();
    let wn = 30.0 * 2.0 * PI * 1000.0 / 60.0;
    let modes = drive.undamped_modes();
    assert_eq!(modes.len(), 2);
    let (w_rigid, w_rel) = (2.0 * PI * modes[0].frequency_hz, 2.0 * PI * modes[1].frequency_hz);
    // ω_n of the condensed pair agrees with the exact one to 4e-11 (the shaft halves' inertia,
    // tests/kahraman_singh_example.rs); the eigenvalue solve adds round-off ~1e-15. 1e-9 as
    // there; a wrong coupling (a missing mesh, k̄ on the wrong row) changes ω by ≥ 1e-5.
    assert!((w_rel / (wn * (1.0 + EPS2).sqrt()) - 1.0).abs() < 1e-9, "ω_rel = {w_rel}");
    // ε²ω_n² carries the 2.4e-10 of m_e twice over (the test there bounds ε² to 1e-8).
    assert!((w_rigid / (wn * EPS2.sqrt()) - 1.0).abs() < 1e-8, "ω_t = {w_rigid}");
    for m in &modes {
        assert_eq!(m.class.kind, "torsional", "{m:?}");
        assert!((m.class.torsional_share - 1.0).abs() < 1e-12);
    }
    // The mesh mode is the relative coordinate c/|c| in mass-normalised coordinates, c ≈
    // (r_b1/√J₁, −r_b2/√J₂): kinetic energies r_b1²/J₁ : r_b2²/J₂ = 1 : 2 (r_b2 = 2r_b1,
    // J₂ = 2J₁), the wheel's share 2/3. The retained modes lag a rigid rotation by 4e-8
    // (tests/kahraman_singh_example.rs); 1e-6 is far above that, far below a swapped block.
    let shares = &modes[1].class.kinetic_shares;
    assert!((shares[1] - 2.0 / 3.0).abs() < 1e-6, "{shares:?}");
    // The strain of the mesh mode is in the mesh (1/(1 + ε²) of it; the springs hold ε²).
    assert!((modes[1].class.coupling_strain_share - 1.0 / (1.0 + EPS2)).abs() < 1e-8, "{:?}", modes[1].class);

    let damped = drive.damped_modes(gearbox.omega0).unwrap();
    assert_eq!(damped.len(), 2);
    let zeta = 0.05 / (1.0 + EPS2).sqrt();
    // The 2×2 problem decouples exactly (D = b c cᵀ, c the relative mode): the damped root of
    // the mesh mode is ω(−ζ ± i√(1 − ζ²)) and the spring mode stays undamped. ζ itself is the
    // model's 0.05 to 1e-9 (tests/kahraman_singh_example.rs); round-off of the 4×4 state-space
    // eigenproblem is ~1e-15 relative.
    assert!((damped[1].damping_ratio / zeta - 1.0).abs() < 1e-8, "ζ = {}", damped[1].damping_ratio);
    let fd = w_rel * (1.0 - zeta * zeta).sqrt() / (2.0 * PI);
    assert!((damped[1].damped_frequency_hz / fd - 1.0).abs() < 1e-10, "{} vs {fd}", damped[1].damped_frequency_hz);
    assert!(damped[0].damping_ratio.abs() < 1e-12, "{}", damped[0].damping_ratio);
    assert!((damped[0].damped_frequency_hz / modes[0].frequency_hz - 1.0).abs() < 1e-10);
}

/// Friswell's two-disc rotor (examples/friswell-5.9.1.toml) with a torsional spring to the
/// frame at its larger disc: the rotor's torsion on the spring at about 45 Hz, a mode that does not
/// move with speed, between the second lateral pair (274.3 rad/s = 43.7 Hz at standstill)
/// whose forward branch rises through it (294.7 rad/s = 46.9 Hz at 4000 rpm, published). Torsion
/// and bending do not couple in a rotor on isotropic bearings, so the two branches cross
/// exactly. Followed by rank, the torsional mode would change its index at the crossing;
/// followed by shape it stays one branch, torsional at every speed, at its constant frequency.
#[test]
fn a_branch_keeps_its_mode_through_a_crossing() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/friswell-5.9.1.toml"))
        .unwrap()
        + r#"
[[coupling]]
name = "torsion-spring"
node = "rotor:4"
side = "drive"
torsional_stiffness = 1.0e5
"#;
    let model = Model::from_toml_str(&text, "friswell-torsion.toml").unwrap_or_else(|e| panic!("{e}"));
    let gearbox = condense(&model);
    let drive = LinearDrive::new(&model, &gearbox).unwrap();
    let speeds: Vec<f64> = (0..=40).map(|i| 200.0 * i as f64).collect();
    let d = campbell(&drive, &speeds, 8, Vec::new()).unwrap();
    let torsional: Vec<usize> =
        (0..d.branches.len()).filter(|&b| d.branches[b][0].mode.class.kind == "torsional").collect();
    assert!(
        !torsional.is_empty(),
        "no torsional branch among {:?}",
        d.branches.iter().map(|b| b[0].mode.damped_frequency_hz).collect::<Vec<_>>()
    );
    let t = torsional[0];
    let f_t = d.branches[t][0].mode.damped_frequency_hz;
    assert!((40.0..50.0).contains(&f_t), "torsional mode at {f_t} Hz");
    for (i, p) in d.branches[t].iter().enumerate() {
        assert_eq!(p.mode.class.kind, "torsional", "{} rpm", speeds[i]);
        // Undamped, not gyroscopic: the same root at every speed, to the round-off of the
        // eigenproblem (1e-12 relative of a 60×60 state matrix with entries up to ω_max).
        assert!(
            (p.mode.damped_frequency_hz / f_t - 1.0).abs() < 1e-9,
            "{} rpm: {}",
            speeds[i],
            p.mode.damped_frequency_hz
        );
        // Consecutive shapes are the same mode: MAC 1 to round-off (a swap with the lateral
        // branch would give MAC 0: torsion and bending are orthogonal).
        assert!(p.mac > 0.999, "{} rpm: MAC {}", speeds[i], p.mac);
    }
    // A lateral forward branch starts below the torsional mode and ends above it: the
    // crossing happened, and the torsional mode's rank among the roots changed.
    let rank = |i: usize, f: f64| {
        let mut all: Vec<f64> = d.branches.iter().map(|b| b[i].mode.damped_frequency_hz).collect();
        all.sort_by(f64::total_cmp);
        all.iter().position(|&g| g == f).unwrap()
    };
    let last = speeds.len() - 1;
    let crossing = d.branches.iter().enumerate().find(|(b, br)| {
        *b != t
            && br[0].mode.damped_frequency_hz < f_t
            && br[last].mode.damped_frequency_hz > f_t
            && br.iter().all(|p| p.mode.class.kind == "lateral")
    });
    let (c, br) = crossing.expect("a lateral branch crosses the torsional mode");
    assert_eq!(br[last].mode.class.whirl, gearvib::modal::Whirl::Forward, "branch {c}");
    // At standstill the isotropic rotor's lateral pairs are double roots (any combination of
    // x and y is a mode), so the first step's MAC of a lateral branch is 0.5 by chance of the
    // solver's basis; from there on the pair is split and each branch is one mode.
    assert!(br.iter().skip(2).all(|p| p.mac > 0.99), "branch {c}: {:?}", br.iter().map(|p| p.mac).collect::<Vec<_>>());
    assert_ne!(rank(0, f_t), rank(last, d.branches[t][last].mode.damped_frequency_hz), "the ranks swap");
}

/// The reference gearbox's G2 meshes the G2 pinion on the driving shaft with the idler that
/// turns freely on the driven shaft: its tooth-passing frequency is z_pinion·n/60 = 30·n/60 Hz
/// (its mesh period), not an order of the driven shaft (45 idler teeth × the driven shaft's
/// 23/52 would give 16.6·n/60). G1's is 23·n/60.
#[test]
fn the_mesh_line_of_the_free_idler_is_its_own_tooth_passing_frequency() {
    let model = common::reference_model();
    let (gearbox, _) = common::reference_gearbox();
    let lines = excitation_lines(&model, &gearbox);
    let line =
        |name: &str| lines.iter().find(|l| l.name == name).unwrap_or_else(|| panic!("no line {name}: {lines:?}"));
    for (mesh, teeth) in [("G1", 23.0), ("G2", 30.0)] {
        let l = line(&format!("mesh {mesh}"));
        assert_eq!(l.kind, LineKind::Mesh);
        let k = gearbox.meshes.iter().position(|m| m.name == mesh).unwrap();
        // 1/T at 2300 rpm against z·n/60: the same numbers through a division by rpm (ulps).
        let f = l.frequency_hz(2300.0);
        assert!((f * gearbox.meshes[k].mesh.period() - 1.0).abs() < 1e-12, "{mesh}: {f} Hz");
        assert!((f / (teeth * 2300.0 / 60.0) - 1.0).abs() < 1e-12, "{mesh}: {f} Hz");
    }
    // The driven shaft's order: 23/52 of the driving speed.
    let driven = line("1x driven");
    assert!((driven.hz_per_rpm * 60.0 - 23.0 / 52.0).abs() < 1e-15);
    // Cage and ball-pass lines of the rolling bearings exist (inner race turning, outer fixed:
    // BPFI > BPFO > cage).
    let (cage, bpfo, bpfi) = (line("cage B1"), line("BPFO B1"), line("BPFI B1"));
    assert!(bpfi.hz_per_rpm > bpfo.hz_per_rpm && bpfo.hz_per_rpm > cage.hz_per_rpm && cage.hz_per_rpm > 0.0);
}
