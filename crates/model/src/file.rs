//! Raw model-file types: a one-to-one serde mirror of the TOML schema
//! (`docs/model-reference.md`).
//!
//! These types only know the *shape* of a file: which keys exist, which are required, and their
//! TOML types. Every leaf value that validation may have to complain about is wrapped in
//! [`Spanned`], so that an error can point at the exact line and column of the offending value.
//! Semantic checks (positivity, references, coverage, ...) happen in [`crate::Model`]'s
//! validation, which turns a [`ModelFile`] into the resolved [`crate::Model`].
//!
//! All tables use `#[serde(deny_unknown_fields)]`: a misspelt key is an error, never silently
//! ignored (a silently ignored `bakclash` would change the physics without a word).
//!
//! Serialising a [`ModelFile`] (`toml::to_string`) gives an equivalent file: absent optional keys
//! and empty arrays of tables are omitted, so parse → serialise → parse yields an equal
//! `ModelFile` ([`Spanned`]'s `PartialEq` compares values only, not spans).
//!
//! To build a file in code, wrap values with [`spanned`] (a zero span; errors then carry no line
//! information, see [`crate::Model::from_file`]).

use serde::{Deserialize, Deserializer, Serialize};
pub use serde_spanned::Spanned;

/// A number with its location in the file (SI units, see each key).
pub type Num = Spanned<f64>;
/// A string with its location in the file.
pub type Str = Spanned<String>;
/// A non-negative integer with its location in the file (counts, node indices).
///
/// Deserialised through a visitor that rejects negative numbers and floats with the message
/// "expected a non-negative integer".
pub type Int = Spanned<u64>;
/// An array of numbers, located as a whole and element by element.
pub type NumArray = Spanned<Vec<Num>>;

/// Wraps a value with an empty span, for building a [`ModelFile`] in code.
pub fn spanned<T>(value: T) -> Spanned<T> {
    Spanned::new(0..0, value)
}

/// Wraps every number of a slice, for building a [`NumArray`] in code.
pub fn spanned_array(values: &[f64]) -> NumArray {
    spanned(values.iter().map(|&v| spanned(v)).collect())
}

/// A whole model file (top level).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Model name (required).
    pub name: Str,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<Str>,
    /// `[[material]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub material: Vec<MaterialDef>,
    /// `[[shaft]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub shaft: Vec<ShaftDef>,
    /// `[[body]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub body: Vec<BodyDef>,
    /// `[[spring]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub spring: Vec<SpringDef>,
    /// `[[mass]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mass: Vec<MassDef>,
    /// `[[bearing]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bearing: Vec<BearingDef>,
    /// `[[mesh]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mesh: Vec<MeshDef>,
    /// `[[coupling]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coupling: Vec<CouplingDef>,
    /// `[[excitation]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub excitation: Vec<ExcitationDef>,
    /// `[[unbalance]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unbalance: Vec<UnbalanceDef>,
    /// `[housing]`
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub housing: Option<Spanned<HousingDef>>,
    /// `[operating]`
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub operating: Option<OperatingDef>,
    /// `[analysis]`
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analysis: Option<AnalysisDef>,
}

/// The keys of the top level, in schema order (used for "unknown field" messages).
pub(crate) const MODEL_FILE_FIELDS: &[&str] = &[
    "name",
    "description",
    "material",
    "shaft",
    "body",
    "spring",
    "mass",
    "bearing",
    "mesh",
    "coupling",
    "excitation",
    "unbalance",
    "housing",
    "operating",
    "analysis",
];

impl ModelFile {
    /// An empty file with just a name (programmatic construction starts here).
    pub fn new(name: &str) -> Self {
        ModelFile {
            name: spanned(name.to_string()),
            description: None,
            material: Vec::new(),
            shaft: Vec::new(),
            body: Vec::new(),
            spring: Vec::new(),
            mass: Vec::new(),
            bearing: Vec::new(),
            mesh: Vec::new(),
            coupling: Vec::new(),
            excitation: Vec::new(),
            unbalance: Vec::new(),
            housing: None,
            operating: None,
            analysis: None,
        }
    }
}

/// `[[material]]`: an isotropic linear-elastic material.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialDef {
    /// Unique among materials.
    pub name: Str,
    /// kg/m^3, > 0.
    pub density: Num,
    /// Pa, > 0.
    pub youngs_modulus: Num,
    /// -1 < nu < 0.5; default 0.3 when `shear_modulus` is absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<Num>,
    /// Pa, > 0; default E / (2 (1 + nu)). Wins over `poisson_ratio` when both are given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear_modulus: Option<Num>,
}

/// `[[shaft]]`: a rotating FE subsystem along the global z axis.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShaftDef {
    /// Unique among all subsystems.
    pub name: Str,
    /// `[x, y]` of the shaft axis in m; default `[0, 0]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<NumArray>,
    /// Axial node positions z in m: at least 2, strictly increasing.
    pub nodes: NumArray,
    /// Default material of sections, discs and gears of this shaft.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<Str>,
    /// Damping of the shaft subsystem (one family only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<Spanned<DampingDef>>,
    /// `[[shaft.section]]`: must cover every element exactly once.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub section: Vec<SectionDef>,
    /// `[[shaft.disc]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub disc: Vec<DiscDef>,
    /// `[[shaft.gear]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gear: Vec<GearDef>,
}

/// `damping = { ... }` of a shaft or the housing: Rayleigh (`alpha`, `beta`) or modal (`modal_ratio` or
/// `modal_ratios`). All keys are optional here; validation enforces exactly one family, which
/// gives a far clearer message than an untagged serde enum ("data did not match any variant").
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct DampingDef {
    /// Mass-proportional coefficient, 1/s, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<Num>,
    /// Stiffness-proportional coefficient, s, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta: Option<Num>,
    /// One damping ratio for all modes, 0 <= zeta < 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modal_ratio: Option<Num>,
    /// Damping ratio per mode (the last applies to the remaining modes), 0 <= zeta < 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modal_ratios: Option<NumArray>,
}

/// `[[shaft.section]]`: a hollow circular cross-section over the elements `from..to`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SectionDef {
    /// First node index.
    #[serde(deserialize_with = "de_int")]
    pub from: Int,
    /// Last node index (> from).
    #[serde(deserialize_with = "de_int")]
    pub to: Int,
    /// m, > 0.
    pub outer_diameter: Num,
    /// m, 0 <= di < do; default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inner_diameter: Option<Num>,
    /// Default: the shaft's material.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<Str>,
}

/// `[[shaft.disc]]`: a rigid disc, given by its inertia or by its geometry.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DiscDef {
    /// Optional, unique among discs when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<Str>,
    /// Node index on the shaft.
    #[serde(deserialize_with = "de_int")]
    pub node: Int,
    /// kg, >= 0 (inertia form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<Num>,
    /// kg m^2, >= 0 (inertia form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polar_inertia: Option<Num>,
    /// kg m^2, >= 0 (inertia form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diametral_inertia: Option<Num>,
    /// m, > 0 (geometry form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outer_diameter: Option<Num>,
    /// m, 0 <= di < do; default 0 (geometry form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inner_diameter: Option<Num>,
    /// m, > 0 (geometry form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<Num>,
    /// Default: the shaft's material (geometry form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<Str>,
}

/// `[[shaft.gear]]`: an external involute gear (spur or helical) on a shaft node.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GearDef {
    /// Unique among all gears of the model.
    pub name: Str,
    /// Node index on the shaft.
    #[serde(deserialize_with = "de_int")]
    pub node: Int,
    /// Number of teeth, >= 5.
    #[serde(deserialize_with = "de_int")]
    pub teeth: Int,
    /// m, > 0.
    pub normal_module: Num,
    /// Normal pressure angle, rad, in (0, pi/2); default 20 deg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure_angle: Option<Num>,
    /// rad, in [0, pi/2); default 0 (spur).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub helix_angle: Option<Num>,
    /// Default right.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand: Option<Hand>,
    /// m, > 0.
    pub face_width: Num,
    /// Dimensionless, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile_shift: Option<Num>,
    /// Dimensionless, > 0, default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub addendum_coefficient: Option<Num>,
    /// The gear rotates freely on its shaft (own torsional DOF; SPEC §2). Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_rotating: Option<bool>,
    /// m, >= 0, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bore_diameter: Option<Num>,
    /// Default: the shaft's material.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<Str>,
    /// kg, >= 0 (all three inertia keys or none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<Num>,
    /// kg m^2, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polar_inertia: Option<Num>,
    /// kg m^2, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diametral_inertia: Option<Num>,
}

/// Hand of a helical gear.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[serde(rename_all = "lowercase")]
pub enum Hand {
    /// Right-handed helix (h = +1 in SPEC §5).
    #[default]
    Right,
    /// Left-handed helix (h = -1 in SPEC §5).
    Left,
}

impl Hand {
    /// The sign h = ±1 used by the mesh geometry (SPEC §5).
    pub fn sign(self) -> f64 {
        match self {
            Hand::Right => 1.0,
            Hand::Left => -1.0,
        }
    }
}

/// `[[body]]`: a rigid lumped subsystem with one node (index 0) and 6 DOF.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BodyDef {
    /// Unique among all subsystems.
    pub name: Str,
    /// `[x, y, z]` in m.
    pub position: NumArray,
    /// kg, > 0.
    pub mass: Num,
    /// `[Ix, Iy, Iz]` in kg m^2, each > 0.
    pub inertia: NumArray,
    /// The body spins with this shaft (gyroscopic term).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_of: Option<Str>,
}

/// `[[spring]]`: a linear spring/damper per DOF between a node and a node or ground.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SpringDef {
    /// Optional, unique among springs when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<Str>,
    /// Node reference `"<subsystem>:<node>"`.
    pub node: Str,
    /// Node reference or `"ground"` (default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<Str>,
    /// `[kx, ky, kz, krx, kry, krz]`, N/m and N m/rad, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<NumArray>,
    /// `[cx, cy, cz, crx, cry, crz]`, N s/m and N m s/rad, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<NumArray>,
}

/// `[[mass]]`: a lumped mass and inertia on a node.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MassDef {
    /// Optional, unique among masses when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<Str>,
    /// Node reference.
    pub node: Str,
    /// kg, >= 0, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<Num>,
    /// `[Ix, Iy, Iz]` kg m^2, >= 0, default zeros.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<NumArray>,
}

/// Bearing model selector.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "lowercase")]
pub enum BearingKind {
    /// Linear stiffness/damping coefficients.
    Linear,
    /// Rolling-element bearing with Hertz contacts (SPEC §6).
    Rolling,
}

/// How a rolling bearing carries axial load (docs/model-reference.md, section 7).
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum AxialSupport {
    /// No axial force (floating bearing: NU/N cylindrical roller bearing, ball bearing with a
    /// sliding outer ring); contact_angle must be 0.
    Free,
    /// Located in both directions: contact lines at +alpha and -alpha (balls, angular-contact
    /// pairs, contact_angle > 0) or rib contacts (rollers with contact_angle = 0: NJ, NUP).
    Locating,
    /// One angular-contact row (contact_angle > 0): carries the inner race's +z displacement only.
    OneSided,
    /// Its mirror image: carries the inner race's -z displacement only (the opposed bearing of an
    /// O or X arrangement).
    OneSidedReverse,
}

/// Rolling element type: fixes the Hertz exponent.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "lowercase")]
pub enum RollingElement {
    /// Point contact, exponent 3/2.
    Ball,
    /// Line contact, exponent 10/9.
    Roller,
}

impl RollingElement {
    /// Hertz load-deflection exponent e of `F = k_c δ^e` (SPEC §6).
    pub fn hertz_exponent(self) -> f64 {
        match self {
            RollingElement::Ball => 1.5,
            RollingElement::Roller => 10.0 / 9.0,
        }
    }
}

/// `[[bearing]]`: all keys of both kinds are optional here; validation rejects keys of the other
/// kind and missing required keys of the chosen kind.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BearingDef {
    /// Unique among bearings.
    pub name: Str,
    /// Node reference of a shaft node (inner race).
    pub inner: Str,
    /// Node reference or `"ground"` (default): outer race centre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outer: Option<Str>,
    /// `"linear"` or `"rolling"`.
    pub kind: Spanned<BearingKind>,
    /// Linear: N/m, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kxx: Option<Num>,
    /// Linear: N/m, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kyy: Option<Num>,
    /// Linear: N/m (cross-coupling, any sign).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kxy: Option<Num>,
    /// Linear: N/m (cross-coupling, any sign).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kyx: Option<Num>,
    /// Linear: N/m, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kzz: Option<Num>,
    /// Linear: N s/m, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cxx: Option<Num>,
    /// Linear: N s/m, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cyy: Option<Num>,
    /// Linear: N s/m (any sign).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cxy: Option<Num>,
    /// Linear: N s/m (any sign).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cyx: Option<Num>,
    /// Linear: N s/m, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub czz: Option<Num>,
    /// Linear: N m/rad, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub krx: Option<Num>,
    /// Linear: N m/rad, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kry: Option<Num>,
    /// Rolling: number of rolling elements, >= 3.
    #[serde(default, deserialize_with = "de_opt_int", skip_serializing_if = "Option::is_none")]
    pub elements: Option<Int>,
    /// Rolling: `"ball"` or `"roller"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub element: Option<Spanned<RollingElement>>,
    /// Rolling: Hertz constant k_c in N/m^e, > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_stiffness: Option<Num>,
    /// Rolling: radial gap c_r of each element in m (half the diametral play), >= 0, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance: Option<Num>,
    /// Rolling: the catalogue's radial internal clearance (diametral play) in m, >= 0; the
    /// model's `clearance` is half of it. Not together with `clearance`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diametral_clearance: Option<Num>,
    /// Rolling: rad, in [0, pi/2), default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_angle: Option<Num>,
    /// Rolling: pitch diameter d_m in m, > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch_diameter: Option<Num>,
    /// Rolling: element diameter D in m, 0 < D < d_m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub element_diameter: Option<Num>,
    /// Rolling: beta_B in s (B_B = beta_B K_B), >= 0, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_factor: Option<Num>,
    /// Rolling: angle theta_0 of element 0, rad, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_angle: Option<Num>,
    /// Rolling: how axial load is carried; default `"free"` for contact_angle = 0 and
    /// `"one-sided"` for contact_angle > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axial: Option<Spanned<AxialSupport>>,
    /// Rolling, locating roller bearing (ribs): axial stiffness k_a of one rib contact, N/m, > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axial_stiffness: Option<Num>,
    /// Rolling, locating roller bearing (ribs): total axial play c_a, m, >= 0, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axial_clearance: Option<Num>,
}

/// The keys of a linear bearing (besides `name`, `inner`, `outer`, `kind`).
pub(crate) const LINEAR_BEARING_KEYS: &[&str] =
    &["kxx", "kyy", "kxy", "kyx", "kzz", "cxx", "cyy", "cxy", "cyx", "czz", "krx", "kry"];
/// The keys of a rolling bearing (besides `name`, `inner`, `outer`, `kind`).
pub(crate) const ROLLING_BEARING_KEYS: &[&str] = &[
    "elements",
    "element",
    "contact_stiffness",
    "clearance",
    "diametral_clearance",
    "contact_angle",
    "pitch_diameter",
    "element_diameter",
    "damping_factor",
    "initial_angle",
    "axial",
    "axial_stiffness",
    "axial_clearance",
];

/// Time dependence of the mesh stiffness (SPEC §5).
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[serde(rename_all = "lowercase")]
pub enum StiffnessModel {
    /// k_z = mean stiffness.
    #[default]
    Constant,
    /// Cai's parabola per tooth pair, eq. (9), (11).
    Cai,
}

/// When the mesh damping acts (SPEC §5).
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[serde(rename_all = "lowercase")]
pub enum DampingMode {
    /// Always in the linear operator, as the paper's (14).
    #[default]
    Always,
    /// Only while teeth are in contact.
    Contact,
}

/// `[[mesh]]`: a gear mesh between two gears on different shafts.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeshDef {
    /// Unique among meshes.
    pub name: Str,
    /// Gear name.
    pub driving: Str,
    /// Gear name.
    pub driven: Str,
    /// Total backlash c_z in m (along the line of action), >= 0, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backlash: Option<Num>,
    /// Default constant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_model: Option<StiffnessModel>,
    /// k_m of one tooth pair in N/m, > 0 (exactly one of this and `mean_stiffness`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub single_pair_stiffness: Option<Num>,
    /// Mean mesh stiffness in N/m, > 0 (= 0.85 eps_gamma k_m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_stiffness: Option<Num>,
    /// Phase between stiffness and transmission error, rad, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_phase: Option<Num>,
    /// b_z in N s/m, >= 0, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<Num>,
    /// Default always.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_mode: Option<DampingMode>,
    /// b_ref in N s/m, > 0: the damping that a damping sweep's ratio b/b_ref refers to
    /// (`--param damping:<mesh>`); default the paper's 1.63e3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_reference: Option<Num>,
    /// Kinematic transmission error harmonics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transmission_error: Option<TransmissionErrorDef>,
}

/// `transmission_error = { amplitudes = [...], phases = [...] }`: harmonic k (1-based) of the
/// mesh frequency, `Δ(t) = Σ_k a_k sin(k Ω t + φ_k)` (SPEC §5, eq. (10)).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TransmissionErrorDef {
    /// m, >= 0.
    pub amplitudes: NumArray,
    /// rad, same length as `amplitudes`; default zeros.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phases: Option<NumArray>,
}

/// Side of a torsional coupling (SPEC §7).
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[serde(rename_all = "lowercase")]
pub enum CouplingSide {
    /// Joins the shaft to the motor.
    Drive,
    /// Joins the shaft to the brake.
    Brake,
}

/// `[[coupling]]`: a torsional coupling of a shaft node to the outside (motor or brake).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CouplingDef {
    /// Unique among couplings.
    pub name: Str,
    /// Node reference of a shaft node.
    pub node: Str,
    /// `"drive"` or `"brake"`.
    pub side: CouplingSide,
    /// N m/rad, > 0.
    pub torsional_stiffness: Num,
    /// N m s/rad, >= 0, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torsional_damping: Option<Num>,
}

/// `[[excitation]]`: a harmonic external force or torque `amplitude·cos(ω t + phase)` on one
/// DOF of a node (f_E(t) of eq. (1)); ω from a fixed `frequency_hz` or an `order` of the
/// driving shaft's speed (exactly one of the two).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExcitationDef {
    /// Optional, unique among excitations when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<Str>,
    /// Node reference `"<subsystem>:<node>"` (a shaft or body node, or a housing seat).
    pub node: Str,
    /// `"ux"`, `"uy"`, `"uz"` (force, N) or `"rx"`, `"ry"`, `"rz"` (torque, N m).
    pub component: Str,
    /// N or N m, >= 0.
    pub amplitude: Num,
    /// rad, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase: Option<Num>,
    /// Fixed frequency in Hz, > 0 (exactly one of this and `order`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency_hz: Option<Num>,
    /// Multiple of the driving shaft's speed, > 0: ω = order·|ω_driving|.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order: Option<Num>,
}

/// `[[unbalance]]`: a mass unbalance `magnitude = m·e` on a shaft node, turning with its
/// shaft: the rotating force m·e·Ω² at the shaft's speed Ω, at the angle Ω t + phase from +x.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct UnbalanceDef {
    /// Optional, unique among unbalances when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<Str>,
    /// Shaft node `"<shaft>:<node>"`.
    pub node: Str,
    /// m·e, kg m, >= 0.
    pub magnitude: Num,
    /// Angle of the unbalance at t = 0 from +x, rad, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase: Option<Num>,
}

/// `[housing]`: the stator subsystem.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HousingDef {
    /// Subsystem name, default `"housing"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<Str>,
    /// Built-in parametric box (exactly one of `generated` and `imported`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generated: Option<Spanned<GeneratedHousingDef>>,
    /// Imported FE matrices.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub imported: Option<Spanned<ImportedHousingDef>>,
    /// Number of retained modes, >= 1, default 100.
    #[serde(default, deserialize_with = "de_opt_int", skip_serializing_if = "Option::is_none")]
    pub modes: Option<Int>,
    /// Structural damping of the housing in its retained modes (the shafts' forms: modal
    /// ratios or Rayleigh); default none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<Spanned<DampingDef>>,
    /// `[[housing.seat]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub seat: Vec<SeatDef>,
    /// `[[housing.support]]`
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub support: Vec<SupportDef>,
}

/// `generated = { ... }`: a box housing built by the housing generator.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeneratedHousingDef {
    /// Outer x dimension in m, > 0.
    pub length: Num,
    /// Outer y dimension in m, > 0.
    pub width: Num,
    /// Outer z dimension in m, > 0.
    pub height: Num,
    /// m, > 0 and < half of every outer dimension.
    pub wall_thickness: Num,
    /// Target element edge length in m, > 0.
    pub element_size: Num,
    /// Material name.
    pub material: Str,
}

/// `imported = { ... }`: FE matrices exported by an FE program (paths relative to the model file).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ImportedHousingDef {
    /// Mass matrix (Matrix Market).
    pub mass: Str,
    /// Stiffness matrix (Matrix Market).
    pub stiffness: Str,
    /// Optional damping matrix (Matrix Market).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<Str>,
    /// Node table: node id -> DOF indices and coordinates.
    pub nodes: Str,
}

/// `[[housing.seat]]`: an outer-race centre on the housing (SPEC §2).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SeatDef {
    /// Unique among seats; referenced as `"<housing>:<seat>"`.
    pub name: Str,
    /// One housing node id (exactly one of `node` and `ring`).
    #[serde(default, deserialize_with = "de_opt_int", skip_serializing_if = "Option::is_none")]
    pub node: Option<Int>,
    /// The weighted average of a ring of bore nodes (RBE3-like).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ring: Option<Spanned<RingDef>>,
}

/// `ring = { center = [x, y, z], radius = r }`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RingDef {
    /// m.
    pub center: NumArray,
    /// m, > 0.
    pub radius: Num,
}

/// `[[housing.support]]`: a spring from a housing node to the fixed frame.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SupportDef {
    /// Housing node id (exactly one of `node` and `position`).
    #[serde(default, deserialize_with = "de_opt_int", skip_serializing_if = "Option::is_none")]
    pub node: Option<Int>,
    /// `[x, y, z]` in m: the nearest housing node.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<NumArray>,
    /// 6 values as `[[spring]]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<NumArray>,
    /// 6 values as `[[spring]]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<NumArray>,
}

/// `[operating]`: the operating point.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct OperatingDef {
    /// Shaft name, default the first shaft.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driving_shaft: Option<Str>,
    /// rev/min, >= 0, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_rpm: Option<Num>,
    /// 1 or -1, the sense of the driving shaft about +z; default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spin: Option<Spanned<i64>>,
    /// Static twist Δφ of the couplings in rad, >= 0, default 0 (SPEC §7).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_twist: Option<Num>,
}

/// `[analysis]`: numerical settings.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct AnalysisDef {
    /// Master modes per shaft/body subsystem, >= 1, default 30.
    #[serde(default, deserialize_with = "de_opt_int", skip_serializing_if = "Option::is_none")]
    pub modes: Option<Int>,
    /// End time in s, > 0, default 0.1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t_end: Option<Num>,
    /// Relative tolerance, 0 < rtol < 1, default 1e-8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rtol: Option<Num>,
    /// Absolute tolerance, > 0, default 1e-12.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atol: Option<Num>,
}

/// A non-negative integer, with a clear message for negative numbers and floats (serde's `u64`
/// would say "expected u64", which means nothing to a gear engineer).
struct NonNegativeInt(u64);

impl<'de> Deserialize<'de> for NonNegativeInt {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = NonNegativeInt;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a non-negative integer")
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(NonNegativeInt(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
                u64::try_from(v)
                    .map(NonNegativeInt)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Signed(v), &self))
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

fn de_int<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Int, D::Error> {
    let v = Spanned::<NonNegativeInt>::deserialize(deserializer)?;
    let span = v.span();
    Ok(Spanned::new(span, v.into_inner().0))
}

fn de_opt_int<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Option<Int>, D::Error> {
    let v = Option::<Spanned<NonNegativeInt>>::deserialize(deserializer)?;
    Ok(v.map(|v| {
        let span = v.span();
        Spanned::new(span, v.into_inner().0)
    }))
}
