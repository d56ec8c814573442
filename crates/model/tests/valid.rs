//! The complete example `tests/data/two_shafts.toml`: every table parses, resolves and
//! round-trips.

use std::f64::consts::PI;
use std::path::Path;

use gearvib_model::file::{spanned, spanned_array, MaterialDef, SectionDef, ShaftDef};
use gearvib_model::*;

fn data_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/two_shafts.toml")
}

fn load() -> Model {
    Model::from_path(&data_path()).unwrap_or_else(|e| panic!("{e}"))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn subsystems_are_shafts_then_bodies_then_housing() {
    let m = load();
    assert_eq!(m.subsystem_names(), ["input", "output", "oil_pump", "housing"]);
    assert_eq!(m.subsystem_count(), 4);
    assert!(matches!(m.subsystem(2), Some(Subsystem::Body(b)) if b.name == "oil_pump"));
    assert!(matches!(m.subsystem(3), Some(Subsystem::Housing(_))));
    assert!(m.subsystem(4).is_none());
    assert_eq!(m.subsystem_index("output"), Some(1));
}

#[test]
fn materials_derive_the_missing_elastic_constant() {
    let m = load();
    let steel = &m.materials[0];
    assert!(close(steel.shear_modulus, 2.1e11 / (2.0 * 1.3)));
    let iron = &m.materials[1];
    assert_eq!(iron.shear_modulus, 4.4e10);
    assert!(close(iron.poisson_ratio, 1.1e11 / (2.0 * 4.4e10) - 1.0));
}

#[test]
fn sections_expand_to_one_element_per_node_interval() {
    let m = load();
    let input = &m.shafts[0];
    assert_eq!(input.elements.len(), input.nodes.len() - 1);
    assert_eq!(input.elements[0].outer_diameter, 0.035);
    assert_eq!(input.elements[1].inner_diameter, 0.0);
    assert_eq!(input.elements[2].outer_diameter, 0.040);
    assert_eq!(input.elements[4].inner_diameter, 0.010);
    assert!(close(input.elements[3].length, 0.04));
    assert_eq!(input.elements[3].material.name, "steel");
    assert_eq!(input.damping, Damping::Rayleigh { alpha: 1.0, beta: 1.0e-5 });
    assert_eq!(m.shafts[1].damping, Damping::ModalRatios(vec![0.01, 0.02, 0.03]));
    assert_eq!(m.shafts[1].axis, [0.105, 0.0]);
    assert_eq!(m.shafts[1].node_position(2), Some([0.105, 0.0, 0.10]));
    // 6 DOF per node plus the torsional DOF of the free-rotating gear G2b.
    assert_eq!(m.shafts[0].dof_count(), 36);
    assert_eq!(m.shafts[1].dof_count(), 31);
}

#[test]
fn disc_and_gear_inertias_follow_the_hollow_cylinder_formulas() {
    let m = load();
    let hub = &m.shafts[0].discs[0];
    assert_eq!((hub.mass, hub.polar_inertia, hub.diametral_inertia), (1.2, 1.5e-3, 0.9e-3));

    let brake = &m.shafts[1].discs[0];
    let (rho, d_o, d_i, w) = (7200.0, 0.2, 0.045, 0.015);
    let mass = rho * PI / 4.0 * (d_o * d_o - d_i * d_i) * w;
    let ip = mass / 8.0 * (d_o * d_o + d_i * d_i);
    assert!(close(brake.mass, mass));
    assert!(close(brake.polar_inertia, ip));
    assert!(close(brake.diametral_inertia, ip / 2.0 + mass * w * w / 12.0));

    let g1a = &m.shafts[0].gears[0];
    let d = 23.0 * 0.003;
    assert!(close(g1a.pitch_diameter(), d));
    let mass = 7850.0 * PI / 4.0 * (d * d - 0.035 * 0.035) * 0.03;
    assert!(close(g1a.mass, mass));
    assert!(close(g1a.polar_inertia, mass / 8.0 * (d * d + 0.035 * 0.035)));
    assert!(close(g1a.pressure_angle, 20f64.to_radians()));
    assert_eq!(g1a.profile_shift, 0.1);

    let g2a = &m.shafts[0].gears[1];
    assert!(close(g2a.pressure_angle, 20f64.to_radians()));
    assert_eq!((g2a.helix_angle, g2a.hand, g2a.free_rotating), (0.0, Hand::Right, false));
    assert_eq!(g2a.addendum_coefficient, 1.0);

    let g2b = &m.shafts[1].gears[1];
    assert!(g2b.free_rotating);
    assert_eq!((g2b.mass, g2b.polar_inertia, g2b.diametral_inertia), (1.6, 2.9e-3, 1.5e-3));
    assert_eq!(m.gear_ref("G2b"), Some(GearRef { shaft: 1, gear: 1 }));
}

#[test]
fn node_references_resolve_to_subsystem_indices() {
    let m = load();
    let pump = &m.springs[0];
    assert_eq!(pump.node, NodeRef { subsystem: 2, node: NodeId::Index(0) });
    assert_eq!(pump.to, Endpoint::Node(NodeRef { subsystem: 3, node: NodeId::Seat(3) }));
    assert_eq!(m.endpoint_label(&pump.to), "housing:B_pump");
    assert_eq!(m.springs[1].to, Endpoint::Ground);
    assert_eq!(m.springs[1].stiffness[2], 1.0e6);
    assert_eq!(m.springs[1].damping, [0.0; 6]);
    assert_eq!(m.masses[0].node_label(&m), "output:1");
    assert_eq!(m.bodies[0].speed_of, Some(0));
}

trait Label {
    fn node_label(&self, m: &Model) -> String;
}
impl Label for PointMass {
    fn node_label(&self, m: &Model) -> String {
        m.node_label(&self.node)
    }
}

#[test]
fn bearings_of_both_kinds() {
    let m = load();
    let BearingModel::Rolling(b1) = &m.bearings[0].model else { panic!("B1 is rolling") };
    assert_eq!((b1.elements, b1.element), (20, RollingElement::Ball));
    assert_eq!(b1.hertz_exponent(), 1.5);
    assert_eq!(b1.clearance, 5.0e-6);
    let BearingModel::Rolling(b2) = &m.bearings[1].model else { panic!("B2 is rolling") };
    assert_eq!(b2.element.hertz_exponent(), 10.0 / 9.0);
    assert_eq!((b2.clearance, b2.damping_factor, b2.contact_angle), (0.0, 0.0, 0.0));
    let BearingModel::Linear(b3) = &m.bearings[2].model else { panic!("B3 is linear") };
    assert_eq!((b3.kxy, b3.kyx, b3.kry), (1.0e6, -1.0e6, 1.0e4));
    assert_eq!(m.bearings[3].outer, Endpoint::Ground);
    assert_eq!(m.bearings[0].inner, NodeRef { subsystem: 0, node: NodeId::Index(1) });
}

#[test]
fn meshes_couplings_housing_operating_analysis() {
    let m = load();
    let g1 = &m.meshes[0];
    assert_eq!(g1.driving, GearRef { shaft: 0, gear: 0 });
    assert_eq!(g1.driven, GearRef { shaft: 1, gear: 0 });
    assert_eq!(g1.stiffness_model, StiffnessModel::Cai);
    assert_eq!(g1.stiffness, MeshStiffness::SinglePair(1.4e9));
    assert_eq!(g1.transmission_error, vec![(5.0e-6, 0.0), (2.5e-6, 0.5), (1.66e-6, 1.0)]);
    let g2 = &m.meshes[1];
    assert_eq!(g2.stiffness, MeshStiffness::Mean(8.0e8));
    assert_eq!(g2.damping_mode, DampingMode::Contact);
    assert!(g2.transmission_error.is_empty());

    assert_eq!(m.couplings[0].side, CouplingSide::Drive);
    assert_eq!(m.couplings[1].torsional_damping, 0.0);

    let (e0, e1) = (&m.excitations[0], &m.excitations[1]);
    assert_eq!(e0.name.as_deref(), Some("motor_ripple"));
    assert_eq!((e0.node.clone(), e0.component), (NodeRef { subsystem: 0, node: NodeId::Index(0) }, NodeDof::Rz));
    assert_eq!((e0.amplitude, e0.phase, e0.frequency), (2.5, 0.4, ExcitationFrequency::Order(6.0)));
    // Order 6 of 3000 rpm is 300 Hz; a fixed frequency ignores the speed (and its sign).
    let w = m.operating.driving_speed();
    assert!(close(e0.frequency.angular_frequency(w), 6.0 * w));
    assert!(close(e0.frequency.angular_frequency(-w), 2.0 * PI * 300.0));
    assert_eq!(e1.name, None);
    assert_eq!(e1.node, NodeRef { subsystem: 3, node: NodeId::Seat(3) });
    assert_eq!((e1.component, e1.phase, e1.frequency), (NodeDof::Uy, 0.0, ExcitationFrequency::Fixed(120.0)));
    assert!(close(e1.frequency.angular_frequency(w), 2.0 * PI * 120.0));

    let h = m.housing.as_ref().unwrap();
    assert_eq!(h.modes, 100);
    let HousingSource::Generated(g) = &h.source else { panic!("generated housing") };
    assert_eq!(g.material.name, "cast_iron");
    assert_eq!(h.seats[0].location, SeatLocation::Ring { center: [0.0, 0.0, 0.04], radius: 0.04 });
    assert_eq!(h.seats[2].location, SeatLocation::Node(17));
    assert_eq!(h.supports[1].location, SupportLocation::Position([0.3, 0.0, 0.0]));

    assert_eq!(m.operating.driving_shaft, Some(0));
    assert_eq!((m.operating.speed_rpm, m.operating.spin, m.operating.load_twist), (3000.0, 1.0, 0.03));
    assert_eq!(m.analysis.modes, 30);
}

#[test]
fn speeds_follow_the_tooth_counts_and_free_gears_do_not_drive_their_shaft() {
    let m = load();
    let w = 3000.0 * 2.0 * PI / 60.0;
    let speeds = m.shaft_speeds();
    assert!(close(speeds[0], w));
    // G1: 23 -> 47 (external: the sense reverses).
    assert!(close(speeds[1], -w * 23.0 / 47.0));
    let gears = m.gear_speeds();
    assert!(close(gears[0][1], w));
    assert!(close(gears[1][0], speeds[1]));
    // G2b rotates freely: driven by G2a (30 teeth) at its own speed, not the output shaft's.
    assert!(close(gears[1][1], -w * 30.0 / 40.0));
    assert_eq!(m.shaft_speed_ratios()[0], 1.0);
    assert!(close(m.gear_speed_ratios()[1][1], -30.0 / 40.0));
}

#[test]
fn round_trip_gives_an_equal_file_and_an_equal_model() {
    let m = load();
    let text = m.to_toml_string();
    let again = Model::from_toml_str(&text, "round-trip.toml").unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(again.source, m.source);
    // Relative paths aside (there are none here), the resolved models are equal.
    assert_eq!(again, m);
    // And a second round is a fixed point of the text.
    assert_eq!(again.to_toml_string(), text);
}

#[test]
fn defaults_are_applied() {
    let src = r#"
name = "minimal"
[[material]]
name = "steel"
density = 7850
youngs_modulus = 2.1e11
[[shaft]]
name = "s"
nodes = [0, 1]
material = "steel"
[[shaft.section]]
from = 0
to = 1
outer_diameter = 0.05
"#;
    let m = Model::from_toml_str(src, "minimal.toml").unwrap();
    assert_eq!(m.shafts[0].axis, [0.0, 0.0]);
    assert_eq!(m.shafts[0].damping, Damping::None);
    assert_eq!(m.shafts[0].elements[0].inner_diameter, 0.0);
    assert_eq!(m.materials[0].poisson_ratio, 0.3);
    assert_eq!(m.operating, Operating { driving_shaft: Some(0), speed_rpm: 0.0, spin: 1.0, load_twist: 0.0 });
    assert_eq!(m.analysis, Analysis { modes: 30, t_end: 0.1, rtol: 1e-8, atol: 1e-12 });
    assert!(m.housing.is_none());
    assert_eq!(m.shaft_speeds(), vec![0.0]);
}

#[test]
fn an_imported_housing_resolves_paths_against_the_model_directory() {
    let dir = std::env::temp_dir().join(format!("gearvib-model-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("imported.toml");
    std::fs::write(
        &file,
        r#"
name = "imported"
[housing]
name = "case"
imported = { mass = "m.mtx", stiffness = "k.mtx", damping = "c.mtx", nodes = "nodes.csv" }
modes = 12
[[housing.seat]]
name = "s"
node = 4
[[housing.support]]
node = 1
damping = [1, 0, 0, 0, 0, 0]
"#,
    )
    .unwrap();
    let m = Model::from_path(&file).unwrap_or_else(|e| panic!("{e}"));
    let _ = std::fs::remove_dir_all(&dir);
    let h = m.housing.unwrap();
    assert_eq!(h.name, "case");
    assert_eq!(h.modes, 12);
    let HousingSource::Imported(imp) = h.source else { panic!("imported") };
    assert_eq!(imp.mass, dir.join("m.mtx"));
    assert_eq!(imp.damping, Some(dir.join("c.mtx")));
    assert_eq!(m.operating.driving_shaft, None);
}

fn programmatic_file(outer_diameter: f64) -> ModelFile {
    let mut f = ModelFile::new("built in code");
    f.material.push(MaterialDef {
        name: spanned("steel".into()),
        density: spanned(7850.0),
        youngs_modulus: spanned(2.1e11),
        poisson_ratio: None,
        shear_modulus: None,
    });
    f.shaft.push(ShaftDef {
        name: spanned("s".into()),
        axis: None,
        nodes: spanned_array(&[0.0, 0.5, 1.0]),
        material: Some(spanned("steel".into())),
        damping: None,
        section: vec![SectionDef {
            from: spanned(0),
            to: spanned(2),
            outer_diameter: spanned(outer_diameter),
            inner_diameter: None,
            material: None,
        }],
        disc: Vec::new(),
        gear: Vec::new(),
    });
    f
}

#[test]
fn a_model_built_in_code_validates_without_line_information() {
    let m = Model::from_file(programmatic_file(0.05)).unwrap();
    assert_eq!(m.shafts[0].elements.len(), 2);
    // It serialises to a file that loads to the same model.
    let again = Model::from_toml_str(&m.to_toml_string(), "x.toml").unwrap();
    assert_eq!(again, m);

    let errors = Model::from_file(programmatic_file(-1.0)).unwrap_err();
    let e = errors.iter().next().unwrap();
    assert_eq!(e.key_path, "shaft[0].section[0].outer_diameter");
    assert_eq!((e.line, e.column, e.snippet.as_deref()), (None, None, None));
    assert_eq!(
        errors.to_string(),
        "error: outer_diameter must be positive\n --> <model> (shaft[0].section[0].outer_diameter)\n  = expected a positive length in m"
    );
}

#[test]
fn the_example_of_the_reference_document_loads() {
    let doc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/model-reference.md");
    let text = std::fs::read_to_string(doc).unwrap();
    let start = text.find("```toml\n").expect("a toml example") + "```toml\n".len();
    let end = start + text[start..].find("```").unwrap();
    let m = Model::from_toml_str(&text[start..end], "model-reference.md").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.subsystem_names(), ["input", "output", "housing"]);
    assert!(m.shafts[1].gears[1].free_rotating);
    assert_eq!(m.shafts[1].damping, Damping::ModalRatio(0.02));
    assert_eq!(m.excitations[0].frequency, ExcitationFrequency::Order(23.0));
    assert_eq!((m.excitations[1].component, m.excitations[1].phase), (NodeDof::Uy, 1.0));
}

/// `[[unbalance]]`: a shaft node, m·e and phase (default 0); a body node, a negative magnitude
/// and an unknown key are refused with their key paths.
#[test]
fn unbalances_are_validated() {
    let head = r#"
name = "u"
[[material]]
name = "steel"
density = 7850.0
youngs_modulus = 2.1e11
poisson_ratio = 0.3
[[shaft]]
name = "rotor"
nodes = [0.0, 0.5, 1.0]
material = "steel"
[[shaft.section]]
from = 0
to = 2
outer_diameter = 0.05
[[body]]
name = "block"
position = [0.0, 0.3, 0.0]
mass = 10.0
inertia = [1.0, 1.0, 1.0]
"#;
    let good = format!("{head}\n[[unbalance]]\nname = \"u1\"\nnode = \"rotor:1\"\nmagnitude = 1e-4\nphase = 0.5\n\n[[unbalance]]\nnode = \"rotor:2\"\nmagnitude = 2e-4\n");
    let m = Model::from_toml_str(&good, "u.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.unbalances.len(), 2);
    assert_eq!(m.unbalances[0].name.as_deref(), Some("u1"));
    assert_eq!((m.unbalances[0].node.subsystem, m.unbalances[0].magnitude, m.unbalances[0].phase), (0, 1e-4, 0.5));
    assert_eq!(m.unbalances[1].phase, 0.0);
    let bad = format!("{head}\n[[unbalance]]\nnode = \"block:0\"\nmagnitude = -1.0\n\n[[unbalance]]\nnode = \"rotor:1\"\nmagnitude = 1.0\nradius = 2.0\n");
    let err = Model::from_toml_str(&bad, "u.toml").unwrap_err().to_string();
    assert!(err.contains("radius"), "{err}");
    let bad = format!("{head}\n[[unbalance]]\nnode = \"block:0\"\nmagnitude = -1.0\n");
    let err = Model::from_toml_str(&bad, "u.toml").unwrap_err().to_string();
    assert!(err.contains("unbalance[0].node") && err.contains("must be on a shaft node"), "{err}");
    assert!(err.contains("unbalance[0].magnitude"), "{err}");
}
