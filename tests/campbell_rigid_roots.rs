//! Rigid-body roots in the Campbell analysis (issue 12, "fixes found in review"): a rotor on
//! lateral supports only keeps its axial translation and its torsion as rigid-body modes. In
//! state space each is a double root at 0 (a Jordan block), which an eigensolver returns
//! scattered by √(ε‖A‖·ω₁); `campbell` used to report that scatter as a "mode" at
//! 0.00003–0.0001 Hz with whirl "none". These rotors span two orders of magnitude in diameter
//! and bearing stiffness, so ‖A‖ ≈ ω_max and ω₁ differ widely between them.
//!
//! What is checked, at several speeds: the Campbell analysis returns exactly as many modes as
//! the undamped analysis has elastic modes (one per conjugate pair, none extra); at standstill
//! without damping their frequencies are the undamped ones; and with spin every mode without
//! every undamped axial and torsional mode is still there at its standstill frequency; and no
//! mode lies below a tenth of the lowest elastic frequency.

use gearvib::modal::{campbell_diagram, modal_analysis, ModeKind};
use gearvib::model::Model;
use gearvib::subsystem::builder::LinearSupport;
use gearvib::subsystem::disc::DiscInertia;
use gearvib::subsystem::from_model::build_subsystems;
use gearvib::subsystem::{Material, Section, Subsystem, SubsystemBuilder};
use std::f64::consts::PI;
use std::path::Path;

const STEEL: Material = Material { density: 7810.0, youngs_modulus: 211e9, shear_modulus: 81.2e9 };
const SPEEDS_RPM: [f64; 5] = [0.0, 1000.0, 3000.0, 6000.0, 12000.0];

/// A 1 m shaft of 20 elements (21 nodes), pinned laterally at both ends; axial translation and
/// torsion are left free (the two rigid-body modes).
fn pinned_shaft(diameter: f64) -> Subsystem {
    let z: Vec<f64> = (0..=20).map(|i| i as f64 / 20.0).collect();
    let mut b = SubsystemBuilder::shaft("pinned", [0.0, 0.0], &z, 1.0);
    for e in 0..20 {
        b.add_beam(e, e + 1, &Section::new(diameter, 0.0), &STEEL);
    }
    b.build().with_fixed_dofs(&[0, 1, 6 * 20, 6 * 20 + 1])
}

/// A steel disc of outer and inner diameter and width (m).
fn steel_disc(outer: f64, inner: f64, width: f64) -> DiscInertia {
    let (r2, ri2) = (0.25 * outer * outer, 0.25 * inner * inner);
    let mass = STEEL.density * PI * (r2 - ri2) * width;
    DiscInertia {
        mass,
        polar_inertia: 0.5 * mass * (r2 + ri2),
        diametral_inertia: mass * (3.0 * (r2 + ri2) + width * width) / 12.0,
    }
}

/// The two-disc rotor of Friswell et al., Example 5.9.1 (1.5 m, 50 mm, discs of 0.28 and
/// 0.35 m at 0.5 and 1.0 m, isotropic bearings of 1 MN/m at the ends), meshed with 12
/// elements instead of the book's 6.
fn two_disc_rotor() -> Subsystem {
    let z: Vec<f64> = (0..=12).map(|i| 0.125 * i as f64).collect();
    let mut b = SubsystemBuilder::shaft("two-disc", [0.0, 0.0], &z, 1.0);
    for e in 0..12 {
        b.add_beam(e, e + 1, &Section::new(0.05, 0.0), &STEEL);
    }
    b.add_disc(4, &steel_disc(0.28, 0.05, 0.07));
    b.add_disc(8, &steel_disc(0.35, 0.05, 0.07));
    let bearing = LinearSupport { kxx: 1e6, kyy: 1e6, ..Default::default() };
    b.add_linear_support(0, &bearing);
    b.add_linear_support(12, &bearing);
    b.build()
}

/// The same rotor as the model file examples/friswell-5.9.1.toml (6 elements).
fn friswell_example() -> Subsystem {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/friswell-5.9.1.toml");
    let model = Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    build_subsystems(&model).remove(0)
}

/// An overhung rotor: a 0.8 m shaft of 40 mm in 16 elements on two stiff bearings (100 MN/m,
/// at 0 and 0.5 m), a steel disc of 0.3 m diameter and 50 mm width on the
/// free end.
fn overhung_rotor() -> Subsystem {
    let z: Vec<f64> = (0..=16).map(|i| 0.05 * i as f64).collect();
    let mut b = SubsystemBuilder::shaft("overhung", [0.0, 0.0], &z, 1.0);
    for e in 0..16 {
        b.add_beam(e, e + 1, &Section::new(0.04, 0.0), &STEEL);
    }
    b.add_disc(16, &steel_disc(0.3, 0.0, 0.05));
    let bearing = LinearSupport { kxx: 1e8, kyy: 1e8, ..Default::default() };
    b.add_linear_support(0, &bearing);
    b.add_linear_support(10, &bearing);
    b.build()
}

fn check_rotor(label: &str, rotor: &Subsystem) {
    let undamped = modal_analysis(rotor, None).unwrap();
    assert_eq!(undamped.rigid_body_count, 2, "{label}: axial translation and torsion are the rigid-body modes");
    let elastic: Vec<_> = undamped.modes.iter().filter(|m| m.kind != ModeKind::RigidBody).collect();
    let axial_torsional: Vec<f64> = elastic
        .iter()
        .filter(|m| matches!(m.kind, ModeKind::Axial | ModeKind::Torsional))
        .map(|m| m.frequency_hz)
        .collect();
    let lowest = elastic[0].frequency_hz;
    assert!(lowest > 1.0, "{label}: lowest elastic mode {lowest} Hz");

    let diagram = campbell_diagram(rotor, &SPEEDS_RPM, 1.0, rotor.dof_count()).unwrap();
    for (rpm, modes) in SPEEDS_RPM.iter().zip(&diagram.modes) {
        // No rigid-body root may survive: below a tenth of the lowest elastic frequency there is
        // nothing physical in these rotors (the backward modes fall with speed, but by far less
        // than that at 12 000 rpm).
        let spurious: Vec<_> = modes.iter().filter(|m| m.frequency_hz < 0.1 * lowest).collect();
        assert!(spurious.is_empty(), "{label} at {rpm} rpm: spurious modes {spurious:?}");
        assert_eq!(modes.len(), elastic.len(), "{label} at {rpm} rpm: one damped mode per elastic undamped mode");
        if *rpm == 0.0 {
            // Undamped and not spinning: the same eigenvalues through the state-space form, to
            // its round-off ε·√(λ_max/λ_f) ≲ 1e-11 relative (see campbell_diagram); 1e-8 is slack.
            for (m, e) in modes.iter().zip(&elastic) {
                let rel = (m.frequency_hz - e.frequency_hz).abs() / e.frequency_hz;
                assert!(rel < 1e-8, "{label}: {} Hz vs undamped {} Hz", m.frequency_hz, e.frequency_hz);
            }
        } else {
            // The axial and torsional modes do not feel the spin (the gyroscopic matrices touch
            // the tilts only): each is still there at its standstill frequency, to the same
            // round-off as above.
            for f in &axial_torsional {
                let found = modes.iter().any(|m| (m.frequency_hz - f).abs() < 1e-8 * f);
                assert!(found, "{label} at {rpm} rpm: the axial/torsional mode at {f} Hz is missing");
            }
        }
    }
}

#[test]
fn pinned_shaft_of_50_mm_has_no_spurious_rigid_root() {
    check_rotor("pinned shaft, 50 mm", &pinned_shaft(0.05));
}

#[test]
fn pinned_shafts_of_very_different_stiffness_have_no_spurious_rigid_root() {
    for d in [0.01, 0.2] {
        check_rotor(&format!("pinned shaft, {} mm", 1000.0 * d), &pinned_shaft(d));
    }
}

#[test]
fn two_disc_rotor_has_no_spurious_rigid_root() {
    check_rotor("two-disc rotor, 12 elements", &two_disc_rotor());
    check_rotor("examples/friswell-5.9.1.toml", &friswell_example());
}

#[test]
fn overhung_rotor_has_no_spurious_rigid_root() {
    check_rotor("overhung rotor", &overhung_rotor());
}
