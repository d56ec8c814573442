//! Fixtures shared by the integration tests (each test binary uses some of them).
#![allow(dead_code)]

use gearvib::condensed::gearbox::{Gearbox, GearboxOptions, StaticState};
use gearvib::modal::cache::ModeCache;
use gearvib::model::Model;
use std::path::Path;

pub mod kahraman_singh;

/// The shipped reference gearbox (examples/reference-gearbox.toml).
pub fn reference_model() -> Model {
    Model::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/reference-gearbox.toml")).unwrap()
}

/// The reference gearbox condensed at its operating point, with the housing modes cached in
/// the test target folder (the first test to need them pays the ~6 s reduction).
pub fn reference_gearbox() -> (Gearbox, StaticState) {
    let cache = ModeCache::new(Path::new(env!("CARGO_TARGET_TMPDIR")).join("gearbox-cache"));
    let options = GearboxOptions { shaft_modes: None, housing_modes: None, cache: Some(cache) };
    Gearbox::from_model(&reference_model(), &options).unwrap()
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
