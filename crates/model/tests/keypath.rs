//! Key paths on the shipped examples: listing, setting, errors, assignments and the model hash.

use gearvib_model::file::spanned;
use gearvib_model::keypath::KeyPathError;
use gearvib_model::*;

const REFERENCE: &str = include_str!("../../../examples/reference-gearbox.toml");
const FRISWELL: &str = include_str!("../../../examples/friswell-5.9.1.toml");
const TWO_SHAFTS: &str = include_str!("data/two_shafts.toml");

fn load(text: &str) -> Model {
    Model::from_toml_str(text, "model.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn tree(text: &str) -> toml::Table {
    toml::from_str(text).unwrap()
}

fn set(text: &str, path: &str, value: f64) -> String {
    set_number(text, path, value).unwrap_or_else(|e| panic!("{e}"))
}

fn err(text: &str, path: &str, value: f64) -> KeyPathError {
    set_number(text, path, value).expect_err(path)
}

#[test]
fn every_numeric_key_of_the_examples_can_be_set_to_its_own_value() {
    for (label, text) in [("reference", REFERENCE), ("friswell", FRISWELL), ("two_shafts", TWO_SHAFTS)] {
        let model = load(text);
        let keys = numeric_keys(text).unwrap();
        assert!(keys.len() > 20, "{label}: {keys:?}");
        for path in &keys {
            let value = get_number(text, path).unwrap().unwrap_or_else(|| panic!("{label}: {path} has no value"));
            let out = set(text, path, value);
            assert_eq!(tree(&out), tree(text), "{label}: {path}");
            assert_eq!(load(&out), model, "{label}: {path}");
            // A present key is replaced in place: the comments survive.
            assert_eq!(out.matches('#').count(), text.matches('#').count(), "{label}: {path}");
        }
    }
}

#[test]
fn every_numeric_key_changes_alone() {
    for (label, text) in [("reference", REFERENCE), ("two_shafts", TWO_SHAFTS)] {
        let hash = model_hash(text).unwrap();
        for path in numeric_keys(text).unwrap() {
            let value = get_number(text, &path).unwrap().unwrap();
            let out = set(text, &path, value + 1.0);
            assert_eq!(get_number(&out, &path).unwrap(), Some(value + 1.0), "{label}: {path}");
            assert_ne!(tree(&out), tree(text), "{label}: {path}");
            assert_ne!(model_hash(&out).unwrap(), hash, "{label}: {path}");
            // Putting the value back restores the whole tree: nothing else changed.
            assert_eq!(tree(&set(&out, &path, value)), tree(text), "{label}: {path}");
        }
    }
}

#[test]
fn numeric_keys_follow_the_files_tables_and_names() {
    assert_eq!(
        numeric_keys(FRISWELL).unwrap(),
        [
            "material.steel.density",
            "material.steel.youngs_modulus",
            "material.steel.shear_modulus",
            "shaft.rotor.nodes.0",
            "shaft.rotor.nodes.1",
            "shaft.rotor.nodes.2",
            "shaft.rotor.nodes.3",
            "shaft.rotor.nodes.4",
            "shaft.rotor.nodes.5",
            "shaft.rotor.nodes.6",
            "shaft.rotor.section.0.from",
            "shaft.rotor.section.0.to",
            "shaft.rotor.section.0.outer_diameter",
            "shaft.rotor.disc.disc-1.node",
            "shaft.rotor.disc.disc-1.outer_diameter",
            "shaft.rotor.disc.disc-1.inner_diameter",
            "shaft.rotor.disc.disc-1.width",
            "shaft.rotor.disc.disc-2.node",
            "shaft.rotor.disc.disc-2.outer_diameter",
            "shaft.rotor.disc.disc-2.inner_diameter",
            "shaft.rotor.disc.disc-2.width",
            "bearing.bearing-left.kxx",
            "bearing.bearing-left.kyy",
            "bearing.bearing-right.kxx",
            "bearing.bearing-right.kyy",
            "operating.speed_rpm",
        ]
    );
    let reference = numeric_keys(REFERENCE).unwrap();
    for path in [
        "mesh.G1.single_pair_stiffness",
        "mesh.G1.backlash",
        "mesh.G1.transmission_error.amplitudes.2",
        "bearing.B1.clearance",
        "bearing.B4.elements",
        "operating.speed_rpm",
        "operating.load_twist",
        "analysis.modes",
        "shaft.driving.section.1.outer_diameter",
        "shaft.driving.disc.coupling-hub.width",
        "shaft.driving.gear.G1-pinion.teeth",
        "shaft.driving.damping.modal_ratio",
        "shaft.driven.axis.0",
        "housing.modes",
        "housing.generated.wall_thickness",
        "housing.seat.B1.ring.radius",
        "housing.seat.B3.ring.center.0",
        "coupling.brake.torsional_stiffness",
        "material.grey-cast-iron.poisson_ratio",
    ] {
        assert!(reference.iter().any(|k| k == path), "{path} missing");
    }
    // Strings, names and enums are not numeric keys.
    for not in ["name", "mesh.G1.driving", "bearing.B1.kind", "housing.generated.material"] {
        assert!(!reference.iter().any(|k| k == not), "{not}");
    }
    // Optional names: an unnamed element goes by its 0-based index; sections and supports too.
    let two = numeric_keys(TWO_SHAFTS).unwrap();
    for path in [
        "spring.pump_mount.damping.0",
        "spring.1.stiffness.2",
        "mass.sensor.inertia.2",
        "housing.support.1.position.0",
        "housing.seat.B3.node",
        "shaft.input.damping.beta",
        "shaft.output.damping.modal_ratios.2",
        "mesh.G1.transmission_error.phases.1",
        "operating.spin",
        "body.oil_pump.inertia.1",
    ] {
        assert!(two.iter().any(|k| k == path), "{path} missing");
    }
}

#[test]
fn setting_the_backlash_changes_exactly_that_field() {
    let model = load(REFERENCE);
    let out = set(REFERENCE, "mesh.G1.backlash", 20e-6);
    // In place: only the literal changes, the comment after it stays.
    let first = REFERENCE.find("backlash = 12e-6").unwrap();
    let expected_text = format!("{}backlash = 2e-5{}", &REFERENCE[..first], &REFERENCE[first + 16..]);
    assert_eq!(out, expected_text);

    let mut expected = model.clone();
    expected.meshes[0].backlash = 20e-6;
    expected.source.mesh[0].backlash = Some(spanned(20e-6));
    assert_eq!(load(&out), expected);
    assert_ne!(load(&out), model);
}

#[test]
fn absent_optional_keys_and_their_tables_are_added() {
    let model = load(REFERENCE);
    let out = set(REFERENCE, "mesh.G2.stiffness_phase", 0.5);
    let mut expected = model.clone();
    expected.meshes[1].stiffness_phase = 0.5;
    expected.source.mesh[1].stiffness_phase = Some(spanned(0.5));
    assert_eq!(load(&out), expected);
    assert_eq!(get_number(REFERENCE, "mesh.G2.stiffness_phase").unwrap(), None);
    assert_eq!(get_number(&out, "mesh.G2.stiffness_phase").unwrap(), Some(0.5));
    // Written below the element's header; the rest of the file is untouched.
    let g2 = REFERENCE.find("[[mesh]]\nname = \"G2\"").unwrap() + "[[mesh]]\n".len();
    assert_eq!(out, format!("{}stiffness_phase = 0.5\n{}", &REFERENCE[..g2], &REFERENCE[g2..]));

    let out = set(REFERENCE, "analysis.t_end", 0.25);
    let mut expected = model.clone();
    expected.analysis.t_end = 0.25;
    expected.source.analysis.as_mut().unwrap().t_end = Some(spanned(0.25));
    assert_eq!(load(&out), expected);
    assert!(out.contains("[analysis]\nt_end = 0.25\nmodes = 30"), "{out}");

    // Into an inline table.
    let out = set(REFERENCE, "housing.seat.B2.ring.radius", 0.04);
    assert!(out.contains("ring = { center = [0.0, 0.0, 0.29], radius = 0.04 }\n"), "in place");
    let out = set(REFERENCE, "shaft.driving.damping.alpha", 2.0);
    assert!(out.contains("damping = { modal_ratio = 0.01, alpha = 2.0 }\n"));
    assert_eq!(out.matches('#').count(), REFERENCE.matches('#').count());

    // Friswell's rotor has no damping table and no [analysis]: both are created.
    let friswell = load(FRISWELL);
    let out = set(FRISWELL, "shaft.rotor.damping.modal_ratio", 0.02);
    assert!(out.contains("[[shaft]]\ndamping.modal_ratio = 0.02\nname = \"rotor\""), "{out}");
    let changed = load(&out);
    assert_eq!(changed.shafts[0].damping, Damping::ModalRatio(0.02));
    let mut expected = friswell.clone();
    expected.shafts[0].damping = Damping::ModalRatio(0.02);
    expected.source = changed.source.clone();
    assert_eq!(changed, expected);
    let out = set(FRISWELL, "analysis.modes", 12.0);
    assert_eq!(out, format!("{FRISWELL}\n[analysis]\nmodes = 12\n"));
    assert_eq!(load(&out).analysis.modes, 12);
    assert!(numeric_keys(&out).unwrap().contains(&"analysis.modes".to_string()));
}

/// Implicit tables (`[housing.generated]` without `[housing]`) and dotted-key tables cannot take
/// a new line in place; the document is then rewritten from its value tree, comments lost.
#[test]
fn absent_keys_of_implicit_and_dotted_tables_rewrite_the_document() {
    for (text, path) in [
        ("name = \"x\" # c\n[housing.generated]\nlength = 1.0\n", "housing.modes"),
        ("name = \"x\" # c\noperating.speed_rpm = 1.0\n", "operating.load_twist"),
        ("name = \"x\" # c\n[housing]\ngenerated.length = 1.0\n", "housing.generated.width"),
    ] {
        let out = set(text, path, 2.0);
        assert!(!out.contains('#'), "{out}");
        let mut expected = numeric_keys(text).unwrap();
        expected.push(path.to_string());
        let mut got = numeric_keys(&out).unwrap();
        got.sort();
        expected.sort();
        assert_eq!(got, expected, "{path}");
        assert_eq!(get_number(&out, path).unwrap(), Some(2.0), "{path}");
        assert_eq!(tree(&out).get("name"), tree(text).get("name"));
    }
    // With an explicit header, the same keys go in place.
    let text = "name = \"x\" # c\n[housing]\n[housing.generated]\nlength = 1.0\n";
    assert_eq!(
        set(text, "housing.modes", 2.0),
        "name = \"x\" # c\n[housing]\nmodes = 2\n[housing.generated]\nlength = 1.0\n"
    );
}

#[test]
fn integer_keys_take_integers_only() {
    let out = set(REFERENCE, "shaft.driving.gear.G1-pinion.teeth", 24.0);
    assert!(out.contains("teeth = 24\n"), "written as an integer");
    assert_eq!(load(&out).shafts[0].gears[0].teeth, 24);

    let e = err(REFERENCE, "shaft.driving.gear.G1-pinion.teeth", 24.5);
    assert_eq!(
        e.to_string(),
        "`shaft.driving.gear.G1-pinion.teeth` is an integer key: 24.5 is not a non-negative integer"
    );
    assert!(matches!(err(REFERENCE, "analysis.modes", -1.0), KeyPathError::NotInteger { .. }));
    assert!(matches!(err(REFERENCE, "bearing.B1.elements", 1e300), KeyPathError::NotInteger { .. }));

    // `spin` is a signed integer.
    let out = set(FRISWELL, "operating.spin", -1.0);
    assert!(out.contains("[operating]\nspin = -1\nspeed_rpm = 4000.0\n"));
    assert_eq!(load(&out).operating.spin, -1.0);
    assert!(matches!(err(FRISWELL, "operating.spin", 0.5), KeyPathError::NotInteger { .. }));

    // A float key given an integral value is written as a float.
    let out = set(FRISWELL, "operating.speed_rpm", 3000.0);
    assert!(out.contains("speed_rpm = 3000.0\n"));
}

#[test]
fn each_error_names_the_path_and_what_would_do() {
    let cases: &[(&str, &str)] = &[
        (
            "meshes.G1.backlash",
            "`meshes.G1.backlash`: a model file has no table `meshes`; the tables with numeric keys are \
             `material`, `shaft`, `body`, `spring`, `mass`, `bearing`, `mesh`, `coupling`, `excitation`, `unbalance`, `housing`, \
             `operating`, `analysis`",
        ),
        ("mesh.G3.backlash", "`mesh.G3.backlash`: `mesh` has no element `G3`; the elements are `G1`, `G2`"),
        ("mesh.0.backlash", "`mesh.0.backlash`: `mesh` has no element `0`; the elements are `G1`, `G2`"),
        (
            "shaft.driving.section.4.outer_diameter",
            "`shaft.driving.section.4.outer_diameter`: `shaft.driving.section` has no element `4`; the \
             elements are `0`, `1`, `2`, `3`",
        ),
        ("body.pump.mass", "`body.pump.mass`: `body` has no element `pump`; the model has no such element"),
        (
            "mesh.G1.backlsh",
            "`mesh.G1.backlsh`: `mesh.G1` has no key `backlsh`; its numeric keys are `backlash`, \
             `single_pair_stiffness`, `mean_stiffness`, `stiffness_phase`, `damping`, `damping_reference`, \
             `transmission_error.amplitudes.<index>`, `transmission_error.phases.<index>`",
        ),
        ("mesh.G1.driving", "`mesh.G1.driving` is not a numeric key: it is a gear name"),
        ("name", "`name` is not a numeric key: it is a name"),
        (
            "operating",
            "`operating` is a table, not a number; continue the path with one of `speed_rpm`, `spin`, \
             `load_twist`",
        ),
        ("mesh", "`mesh` is an array of tables, not a number; continue the path with one of `G1`, `G2`"),
        ("body", "`body` is an array of tables, not a number; the model has nothing below it"),
        (
            "shaft.driven.axis",
            "`shaft.driven.axis` is an array of 2 numbers, not a number; continue the path with one of `0`, `1`",
        ),
        (
            "shaft.driven.axis.2",
            "`shaft.driven.axis.2`: `shaft.driven.axis` has 2 values, indexed 0 to 1; `2` is none of them",
        ),
        ("operating.speed_rpm.x", "`operating.speed_rpm.x`: `operating.speed_rpm` is a number; nothing lies below it"),
        (
            "mesh.G2.transmission_error.amplitudes.0",
            "`mesh.G2.transmission_error.amplitudes.0`: `mesh.G2.transmission_error.amplitudes` is absent from \
             the model; a key path sets one value, it does not create arrays (write \
             `mesh.G2.transmission_error.amplitudes` into the model file)",
        ),
        (
            "bearing.B1.kxx",
            "`bearing.B1.kxx`: `kxx` is not a key of a table with kind = \"rolling\"; its numeric keys are \
             `elements`, `contact_stiffness`, `clearance`, `diametral_clearance`, `contact_angle`, \
             `pitch_diameter`, `element_diameter`, `damping_factor`, `initial_angle`, `axial_stiffness`, \
             `axial_clearance`",
        ),
        (
            "mesh.G1 .backlash",
            "`mesh.G1 .backlash` is not a key path: ` ` is not allowed in a bare segment (quote the segment: \"...\")",
        ),
    ];
    for &(path, message) in cases {
        assert_eq!(err(REFERENCE, path, 1.0).to_string(), message, "{path}");
        // Reading the key fails the same way.
        assert_eq!(get_number(REFERENCE, path).unwrap_err().to_string(), message, "{path}");
    }
    for value in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(
            err(REFERENCE, "mesh.G1.backlash", value).to_string(),
            format!("`mesh.G1.backlash`: {value} is not a finite number")
        );
    }
    // A linear bearing refuses the rolling keys, and accepts its own absent ones.
    assert!(matches!(
        err(FRISWELL, "bearing.bearing-left.clearance", 1e-6),
        KeyPathError::OtherVariant { ref variant, .. } if variant == "linear"
    ));
    let out = load(&set(FRISWELL, "bearing.bearing-left.kzz", 1e7));
    assert!(matches!(&out.bearings[0].model, BearingModel::Linear(l) if l.kzz == 1e7));
    // Not TOML at all.
    assert!(matches!(set_number("a = ", "operating.speed_rpm", 1.0), Err(KeyPathError::Toml(_))));
    assert!(matches!(numeric_keys("[x"), Err(KeyPathError::Toml(_))));
    assert!(matches!(model_hash("a = = 1"), Err(KeyPathError::Toml(_))));
    // The text holds something other than the format's type.
    assert_eq!(
        err("[operating]\nspeed_rpm = \"fast\"\n", "operating.speed_rpm", 1.0).to_string(),
        "`operating.speed_rpm`: `operating.speed_rpm` is a string in the model, where the model format has a number"
    );
}

#[test]
fn names_that_are_not_bare_are_quoted() {
    let text = FRISWELL.replace("\"steel\"", "\"steel 1.4301 \\\"rolled\\\"\"");
    let keys = numeric_keys(&text).unwrap();
    let path = r#"material."steel 1.4301 \"rolled\"".density"#;
    assert_eq!(keys[0], path);
    let out = set(&text, path, 7850.0);
    assert_eq!(load(&out).materials[0].density, 7850.0);
    assert_eq!(parse_assignment(&format!("{path}=7850")).unwrap(), (path.to_string(), 7850.0));
}

#[test]
fn assignments_split_at_the_last_equals_sign() {
    assert_eq!(parse_assignment("mesh.G1.backlash=12e-6").unwrap(), ("mesh.G1.backlash".to_string(), 12e-6));
    assert_eq!(parse_assignment(" operating.speed_rpm = 2300 ").unwrap(), ("operating.speed_rpm".to_string(), 2300.0));
    assert_eq!(
        parse_assignment(r#"material."a=b".density=-.5"#).unwrap(),
        (r#"material."a=b".density"#.to_string(), -0.5)
    );
    for (text, message) in [
        ("mesh.G1.backlash", "`mesh.G1.backlash` is not PATH=VALUE: there is no `=`"),
        ("=1", "`=1` is not PATH=VALUE: the path before `=` is empty"),
        ("mesh.G1.backlash=", "`mesh.G1.backlash=` is not PATH=VALUE: the value after `=` is empty"),
        ("mesh.G1.backlash=12 µm", "`mesh.G1.backlash=12 µm` is not PATH=VALUE: `12 µm` is not a number"),
        ("mesh.G1.backlash=inf", "`mesh.G1.backlash`: inf is not a finite number"),
        ("mesh.G1.backlash=NaN", "`mesh.G1.backlash`: NaN is not a finite number"),
        ("mesh..backlash=1", "`mesh..backlash` is not a key path: a segment is empty"),
    ] {
        assert_eq!(parse_assignment(text).unwrap_err().to_string(), message, "{text}");
    }
}

#[test]
fn model_hash_ignores_layout_but_not_values() {
    let hash = model_hash(REFERENCE).unwrap();
    assert_eq!(hash.len(), 64);
    assert!(hash.chars().all(|c| c.is_ascii_hexdigit()));
    // Comments, blank lines, indentation, key order and table style are layout.
    let reserialised = toml::to_string(&tree(REFERENCE)).unwrap();
    assert_ne!(reserialised, REFERENCE);
    assert_eq!(model_hash(&reserialised).unwrap(), hash);
    let uncommented: String = REFERENCE
        .lines()
        .map(|l| l.split('#').next().unwrap().trim())
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("\n");
    assert_eq!(model_hash(&uncommented).unwrap(), hash);
    assert_eq!(model_hash(&REFERENCE.replace("density = 7850.0", "density   =   7850  # kg/m^3")).unwrap(), hash);
    assert_eq!(model_hash(&REFERENCE.replace("backlash = 12e-6", "backlash = 0.000012")).unwrap(), hash);
    // Setting a key to its own value through the re-serialising path keeps the hash.
    assert_eq!(model_hash(&set(REFERENCE, "mesh.G1.backlash", 12e-6)).unwrap(), hash);

    // Any value is meaning.
    for changed in [
        set(REFERENCE, "mesh.G1.backlash", 12.000000000000002e-6),
        set(REFERENCE, "mesh.G2.stiffness_phase", 0.0),
        REFERENCE.replace("name = \"B1\"\ninner", "name = \"B0\"\ninner"),
        REFERENCE.replace("free_rotating = true", "free_rotating = false"),
        REFERENCE.replace("Two-stage test gearbox", "Two-stage gearbox"),
        REFERENCE.replace("amplitudes = [5e-6, 2.5e-6, 1.66e-6]", "amplitudes = [2.5e-6, 5e-6, 1.66e-6]"),
    ] {
        assert_ne!(model_hash(&changed).unwrap(), hash);
    }
    // Two models differ; the hash is a fixed function of the tree (a resume check compares
    // hashes written by earlier versions of gearvib).
    assert_ne!(model_hash(FRISWELL).unwrap(), hash);
    let small = "name = \"x\"\n[operating]\nspeed_rpm = 1\n";
    assert_eq!(model_hash(small).unwrap(), "d659f98fa6d01378d3c6b47012005ee854bcc5b4e886dddbe430147fdc15e3ba");
    // The documented encoding: a version prefix, then type tags and u64 LE lengths, table keys
    // sorted, every number as the bits of an f64.
    let mut bytes = b"gearvib model hash v1\0".to_vec();
    let len = |n: usize| (n as u64).to_le_bytes();
    bytes.push(b't');
    bytes.extend(len(2));
    bytes.push(b'k');
    bytes.extend(len(4));
    bytes.extend(b"name");
    bytes.push(b's');
    bytes.extend(len(1));
    bytes.extend(b"x");
    bytes.push(b'k');
    bytes.extend(len(9));
    bytes.extend(b"operating");
    bytes.push(b't');
    bytes.extend(len(1));
    bytes.push(b'k');
    bytes.extend(len(9));
    bytes.extend(b"speed_rpm");
    bytes.push(b'f');
    bytes.extend(len(8));
    bytes.extend(1.0f64.to_bits().to_le_bytes());
    assert_eq!(model_hash(small).unwrap(), blake3::hash(&bytes).to_hex().to_string());
}

/// With any one line of the complete example deleted (keys, headers, names gone), listing and
/// setting keys never panics, and whatever is set reads back.
#[test]
fn damaged_files_never_panic_and_set_what_they_say() {
    let lines: Vec<&str> = TWO_SHAFTS.lines().collect();
    let fixed =
        ["mesh.G1.backlash", "shaft.input.section.1.outer_diameter", "housing.seat.B1.ring.radius", "analysis.t_end"];
    for skip in 0..lines.len() {
        let text: String =
            lines.iter().enumerate().filter(|(i, _)| *i != skip).map(|(_, l)| format!("{l}\n")).collect();
        let Ok(keys) = numeric_keys(&text) else { continue };
        assert_eq!(model_hash(&text).unwrap().len(), 64);
        for path in keys.iter().step_by(17).map(String::as_str).chain(fixed) {
            match set_number(&text, path, 3.0) {
                Ok(out) => assert_eq!(get_number(&out, path).unwrap(), Some(3.0), "line {skip}: {path}"),
                Err(e) => {
                    assert!(e.to_string().contains(path), "line {skip}: {e}");
                }
            }
        }
    }
}

/// `diametral_clearance` is the catalogue's radial internal clearance, twice the model's
/// per-element `clearance`: B1 of the reference gearbox given either way is the same model (the
/// halving is exact in binary floating point, so equality is exact: same bearings), a key path
/// sets it, and a key path that adds `clearance` next to it is refused by the validation (one
/// of the two, not both).
#[test]
fn diametral_clearance_is_twice_the_radial_gap() {
    let b1 = "inner = \"driving:4\"\nouter = \"housing:B1\"\nkind = \"rolling\"\nelements = 20\nelement = \"roller\"\n\
              contact_stiffness = 3.5e9\n";
    let radial = format!("{b1}clearance = 5e-6\n");
    let diametral = format!("{b1}diametral_clearance = 10e-6\n");
    assert_eq!(REFERENCE.matches(&radial).count(), 1);
    let text = REFERENCE.replace(&radial, &diametral);
    // (the whole `Model` also holds the parsed file with its spans, which differ)
    assert_eq!(load(&text).bearings, load(REFERENCE).bearings);
    assert!(numeric_keys(&text).unwrap().iter().any(|k| k == "bearing.B1.diametral_clearance"));
    let clearance = |m: &Model| match &m.bearings[0].model {
        BearingModel::Rolling(r) => r.clearance,
        BearingModel::Linear(_) => panic!("B1 is rolling"),
    };
    assert_eq!(clearance(&load(&set(&text, "bearing.B1.diametral_clearance", 3e-5))), 1.5e-5);
    let both = set(&text, "bearing.B1.clearance", 5e-6);
    let errors = Model::from_toml_str(&both, "both.toml").unwrap_err();
    assert_eq!(errors.len(), 1, "{errors}");
    let e = errors.iter().next().unwrap();
    assert_eq!((e.file.as_str(), e.key_path.as_str()), ("both.toml", "bearing[0].diametral_clearance"));
    assert!(e.message.contains("both `clearance` and `diametral_clearance`"), "{}", e.message);
    assert!(e.line.is_some() && e.column.is_some());
}
