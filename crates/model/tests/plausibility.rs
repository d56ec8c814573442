//! Plausibility (docs/model-reference.md, "Plausibility"): warnings for what is merely unusual,
//! and the switch that turns refusals into warnings. The refusals themselves are bad files in
//! tests/bad/ (`plausibility_*.toml`).

use std::path::Path;

use gearvib_model::{Model, ValidateOptions};

fn bad(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad").join(name);
    std::fs::read_to_string(path).expect("bad file readable")
}

const PLAIN: &str = r#"
name = "m"
[[material]]
name = "steel"
density = 7850
youngs_modulus = 2.1e11
[[shaft]]
name = "a"
nodes = [0.0, 0.1, 0.2]
material = "steel"
[[shaft.section]]
from = 0
to = 2
outer_diameter = 0.04
"#;

fn warnings(src: &str) -> Vec<String> {
    let model = Model::from_toml_str(src, "m.toml").unwrap_or_else(|e| panic!("{e}"));
    model.warnings.iter().map(|w| w.to_string()).collect()
}

#[test]
fn a_plain_steel_shaft_has_no_warning() {
    assert!(warnings(PLAIN).is_empty());
}

#[test]
fn values_in_the_wrong_unit_are_warned_about_with_key_and_line() {
    // g/cm^3, GPa and mm instead of kg/m^3, Pa and m (a 40 mm shaft given as 0.04 mm).
    let src = PLAIN.replace("density = 7850", "density = 7.85").replace("2.1e11", "210").replace("0.04", "4e-5");
    let w = warnings(&src);
    assert_eq!(w.len(), 3, "{w:#?}");
    assert!(
        w[0].starts_with("warning: density = 7.85 is outside the range of steel machines (90 to 200000)"),
        "{}",
        w[0]
    );
    assert!(w[0].contains("m.toml:5:11 (material[0].density)"), "{}", w[0]);
    assert!(w[1].contains("youngs_modulus = 210 is outside") && w[1].contains("(material[0].youngs_modulus)"));
    assert!(w[2].contains("outer_diameter = 4e-5 is outside") && w[2].contains("m.toml:14:18"), "{}", w[2]);
}

#[test]
fn a_loose_tolerance_is_warned_about() {
    let w = warnings(&format!("{PLAIN}[analysis]\nrtol = 1e-2\n"));
    assert_eq!(w.len(), 1, "{w:#?}");
    assert!(w[0].contains("rtol = 0.01 is looser than 0.001") && w[0].contains("(analysis.rtol)"), "{}", w[0]);
    // 1e-3 itself is fine.
    assert!(warnings(&format!("{PLAIN}[analysis]\nrtol = 1e-3\n")).is_empty());
}

#[test]
fn a_transmission_error_larger_than_the_backlash_is_warned_about() {
    // The contact-ratio file's gears at their zero-backlash centre distance.
    let src = bad("plausibility_contact_ratio.toml").replace("axis = [0.108, 0.0]", "axis = [0.105, 0.0]");
    assert!(warnings(&src).is_empty(), "{:#?}", warnings(&src));
    let mesh = "mean_stiffness = 5e8\nbacklash = 1e-5\n";
    let w =
        warnings(&src.replace(
            "mean_stiffness = 5e8\n",
            &format!("{mesh}transmission_error = {{ amplitudes = [8e-6, 4e-6] }}\n"),
        ));
    assert_eq!(w.len(), 1, "{w:#?}");
    assert!(w[0].contains("amplitudes add up to 1.2e-5 m, more than the backlash 1e-5 m"), "{}", w[0]);
    assert!(w[0].contains("(mesh[0].transmission_error.amplitudes)"), "{}", w[0]);
    let w = warnings(
        &src.replace("mean_stiffness = 5e8\n", &format!("{mesh}transmission_error = {{ amplitudes = [8e-6] }}\n")),
    );
    assert!(w.is_empty(), "{w:#?}");
}

#[test]
fn without_plausibility_checks_refusals_become_warnings() {
    let off = ValidateOptions { plausibility: false };
    for (file, key) in [
        ("plausibility_contact_ratio.toml", "mesh[0].driven"),
        ("plausibility_short_element.toml", "shaft[0].nodes[2]"),
        ("plausibility_seat_not_coaxial.toml", "bearing[0].outer"),
    ] {
        let src = bad(file);
        assert!(Model::from_toml_str(&src, file).is_err(), "{file} is refused by default");
        let model = Model::from_toml_str_with(&src, file, off).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(model.options, off);
        assert_eq!(model.warnings.len(), 1, "{file}: {:#?}", model.warnings);
        let w = &model.warnings[0];
        assert_eq!(w.0.key_path, key);
        assert!(
            w.to_string().starts_with("warning: ") && w.0.message.ends_with("(accepted: plausibility checks are off)")
        );
    }
}

#[test]
fn the_contact_ratio_at_the_standard_centre_distance_is_the_textbook_value() {
    // z = 20/50, m = 3 mm, alpha = 20°, a = 105 mm: eps_alpha = 1.6558 (closed form, ISO 21771,
    // evaluated independently); the refused file pulls the axes apart to 108 mm: 0.7519.
    let src = bad("plausibility_contact_ratio.toml");
    let off = ValidateOptions { plausibility: false };
    for (axis, expected) in [(0.105, 1.655_755_794), (0.108, 0.751_931_487)] {
        let text = src.replace("axis = [0.108, 0.0]", &format!("axis = [{axis}, 0.0]"));
        let model = Model::from_toml_str_with(&text, "m.toml", off).unwrap();
        let eps = gearvib_model::plausibility::transverse_contact_ratio(&model, &model.meshes[0]).unwrap();
        assert!((eps - expected).abs() < 1e-8, "a = {axis}: {eps}");
    }
}
