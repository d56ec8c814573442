//! Fixtures shared by the integration tests (each test binary uses some of them).
#![allow(dead_code)]

use gearvib::condensed::gearbox::{Gearbox, GearboxOptions, StaticState};
use gearvib::modal::cache::ModeCache;
use gearvib::model::Model;
use std::path::Path;

pub mod kahraman_singh;
pub mod ks_pair;

/// The shipped reference gearbox (examples/reference-gearbox.toml).
pub fn reference_model() -> Model {
    Model::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/reference-gearbox.toml")).unwrap()
}

/// The reference gearbox condensed at its operating point, with the housing modes cached in
/// the test target folder (the first test to need them pays the ~6 s reduction).
pub fn reference_gearbox() -> (Gearbox, StaticState) {
    condense(&reference_model())
}

/// `model` condensed at its operating point, with the housing modes cached as above.
pub fn condense(model: &Model) -> (Gearbox, StaticState) {
    let cache = ModeCache::new(Path::new(env!("CARGO_TARGET_TMPDIR")).join("gearbox-cache"));
    let options = GearboxOptions { shaft_modes: None, housing_modes: None, cache: Some(cache) };
    Gearbox::from_model(model, &options).unwrap()
}

/// Runs the gearvib binary with `args`.
pub fn gearvib(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_gearvib")).args(args).output().expect("run gearvib")
}

/// Runs the gearvib binary with `args`, which must succeed; its stdout.
pub fn gearvib_ok(args: &[String]) -> String {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = gearvib(&args);
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// An empty folder `name` in the test target folder (removed first if a run left it).
pub fn scratch(name: &str) -> std::path::PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `[x; 0]`: a state at rest at the displacement x.
#[allow(unused_imports)] // not every test binary that shares this module uses it
pub use gearvib::sweep::at_rest;

/// TOML of a model's head and a 1:2 spur pair on short shafts: `name`, steel, the shaft
/// `pinion-shaft` with gear `pinion` (z₁ teeth, polar inertia j₁) and `wheel-shaft` with gear
/// `wheel` (2z₁, j₂) at the centre distance 1.5 z₁ m; the caller adds the mesh and the rest.
pub fn gear_pair(name: &str, z1: f64, module: f64, j1: f64, j2: f64, bearing: f64) -> String {
    let centre = 0.5 * 3.0 * z1 * module;
    format!(
        r#"
name = "{name}"
[[material]]
name = "steel"
density = 7850.0
youngs_modulus = 2.1e11
poisson_ratio = 0.3
{}
{}
"#,
        short_gear_shaft("pinion-shaft", 0.0, "pinion", z1, module, j1, bearing),
        short_gear_shaft("wheel-shaft", centre, "wheel", 2.0 * z1, module, j2, bearing),
    )
}

/// TOML of a short steel shaft (two nodes 20 mm apart, d = 20 mm) at `axis_x` carrying one spur
/// gear on node 0 with the given polar inertia (mass 1 kg), on two linear bearings to the
/// ground of stiffness `bearing` (N/m; axial only at node 0): the torsional gear-pair fixtures
/// of the Kahraman–Singh and energy tests.
pub fn short_gear_shaft(name: &str, axis_x: f64, gear: &str, teeth: f64, module: f64, j: f64, bearing: f64) -> String {
    format!(
        r#"
[[shaft]]
name = "{name}"
axis = [{axis_x}, 0.0]
nodes = [0.0, 0.02]
material = "steel"
[[shaft.section]]
from = 0
to = 1
outer_diameter = 0.02
[[shaft.gear]]
name = "{gear}"
node = 0
teeth = {teeth}
normal_module = {module}
face_width = 0.02
mass = 1.0
polar_inertia = {j}
diametral_inertia = {half}
[[bearing]]
name = "{name}-0"
inner = "{name}:0"
kind = "linear"
kxx = {bearing}
kyy = {bearing}
kzz = {bearing}
[[bearing]]
name = "{name}-1"
inner = "{name}:1"
kind = "linear"
kxx = {bearing}
kyy = {bearing}
"#,
        half = j / 2.0
    )
}

/// k_a of the ribbed B1 in [`helical_reference_text`], N/m.
pub const HELICAL_RIB_STIFFNESS: f64 = 5e8;
/// Total axial play c_a of the ribbed B1 in [`helical_reference_text`], m.
pub const HELICAL_RIB_PLAY: f64 = 20e-6;

/// The reference gearbox's text without its housing (bearings to the ground) and with the helix
/// angle `helix` (rad; 0 gives the spur reference at its 150 mm) on G1 and G2, the driven shaft
/// at the helical centre distance; `locating` makes B1 a locating NUP roller bearing (ribs,
/// [`HELICAL_RIB_STIFFNESS`], [`HELICAL_RIB_PLAY`]) and B3 a locating deep-groove ball bearing
/// at its free contact angle 0.2 rad (tests/axial_bearing.rs).
pub fn helical_reference_text(locating: bool, helix: f64) -> String {
    let reference =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/reference-gearbox.toml")).unwrap();
    let start = reference.find("[housing]").unwrap();
    let end = reference.find("[[bearing]]").unwrap();
    let mut text = format!("{}{}", &reference[..start], &reference[end..]);
    for seat in ["B1", "B2", "B3", "B4"] {
        text = text.replace(&format!("outer = \"housing:{seat}\""), "outer = \"ground\"");
    }
    for (gear, hand) in [("G1-pinion", "right"), ("G1-wheel", "left"), ("G2-pinion", "right"), ("G2-idler", "left")] {
        let name = format!("name = \"{gear}\"\n");
        text = text.replace(&name, &format!("{name}helix_angle = {helix}\nhand = \"{hand}\"\n"));
    }
    // Both stages have 75 teeth in all: the helical centre distance 75 m_n/(2 cos β).
    let centre = 75.0 * 0.004 / (2.0 * helix.cos());
    text = text.replace("axis = [0.15, 0.0]", &format!("axis = [{centre}, 0.0]"));
    if locating {
        text = text.replace(
            "name = \"B1\"\n",
            &format!(
                "name = \"B1\"\naxial = \"locating\"\naxial_stiffness = {HELICAL_RIB_STIFFNESS}\naxial_clearance = {HELICAL_RIB_PLAY}\n"
            ),
        );
        let b3 = text.find("name = \"B3\"").unwrap();
        let b3_end = b3 + text[b3..].find("[[bearing]]").unwrap();
        let block = text[b3..b3_end]
            .replace("element = \"roller\"", "element = \"ball\"\naxial = \"locating\"\ncontact_angle = 0.2")
            .replace("elements = 20", "elements = 12")
            .replace("contact_stiffness = 4.5e9", "contact_stiffness = 1.2e10")
            .replace("element_diameter = 0.009", "element_diameter = 0.0127");
        text.replace_range(b3..b3_end, &block);
    }
    text
}
