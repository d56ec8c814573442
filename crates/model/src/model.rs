//! The resolved model: plain data, SI units, every default applied, every reference resolved.
//!
//! This is what the later pipeline stages (FE assembly, modal reduction, couplings) consume; they
//! never see TOML, spans or names that could dangle. Construct it with [`Model::from_path`],
//! [`Model::from_toml_str`] or [`Model::from_file`].
//!
//! ## Subsystems and node references
//!
//! Subsystems are numbered shafts first, then bodies, then the housing (SPEC §2: q stacks the
//! subsystems' coordinates in this order). A [`NodeRef`] names a node of one subsystem; an
//! [`Endpoint`] is a node or the fixed frame ([`Endpoint::Ground`]).
//!
//! ## DOF order (SPEC §1)
//!
//! Every node has 6 DOF `[ux, uy, uz, rx, ry, rz]`, in the global frame; `rz` is the torsion of
//! a shaft node. Shafts lie along the global z axis at `axis = [x, y]`; node k of a shaft is at
//! `(x, y, nodes[k])`. A free-rotating gear adds one torsional DOF to its shaft (it follows its
//! node in the other 5 DOF).

use std::path::{Path, PathBuf};

use crate::error::{ModelError, ModelErrors, ModelWarning};
pub use crate::file::{
    AxialSupport, BearingKind, CouplingSide, DampingMode, Hand, ModelFile, RollingElement, StiffnessModel,
};
pub use crate::plausibility::ValidateOptions;

/// A resolved, validated model (see the module docs for numbering conventions).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Model name.
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// All materials, in file order.
    pub materials: Vec<Material>,
    /// Shafts: subsystems `0..shafts.len()`.
    pub shafts: Vec<Shaft>,
    /// Rigid bodies: subsystems `shafts.len()..shafts.len() + bodies.len()`.
    pub bodies: Vec<Body>,
    /// Linear springs/dampers.
    pub springs: Vec<Spring>,
    /// Lumped masses.
    pub masses: Vec<PointMass>,
    /// Bearings.
    pub bearings: Vec<Bearing>,
    /// Gear meshes.
    pub meshes: Vec<Mesh>,
    /// Torsional couplings to motor and brake.
    pub couplings: Vec<Coupling>,
    /// Harmonic external forces and torques (f_E(t) of eq. (1)).
    pub excitations: Vec<Excitation>,
    /// `[[unbalance]]` in file order.
    pub unbalances: Vec<Unbalance>,
    /// The housing: subsystem `shafts.len() + bodies.len()` when present.
    pub housing: Option<Housing>,
    /// Operating point.
    pub operating: Operating,
    /// Numerical settings.
    pub analysis: Analysis,
    /// The file this model came from (serialised by [`Model::to_toml_string`]).
    pub source: ModelFile,
    /// What validation found implausible but accepted (docs/model-reference.md,
    /// "Plausibility"), in file order; the CLI prints them.
    pub warnings: Vec<ModelWarning>,
    /// The options this model was validated with (a model rebuilt from changed text, as in a
    /// sweep over a key, is validated with the same).
    pub options: ValidateOptions,
}

/// An isotropic linear-elastic material.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Name in the file.
    pub name: String,
    /// rho, kg/m^3.
    pub density: f64,
    /// E, Pa.
    pub youngs_modulus: f64,
    /// G, Pa: as given, or E / (2 (1 + nu)).
    pub shear_modulus: f64,
    /// nu: as given, else 0.3 when G is derived, else E / (2 G) - 1 when only G is given.
    pub poisson_ratio: f64,
}

/// Structural damping of a shaft or the housing (SPEC §2: proportional or modal).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Damping {
    /// No structural damping.
    #[default]
    None,
    /// B = alpha M + beta K.
    Rayleigh {
        /// 1/s.
        alpha: f64,
        /// s.
        beta: f64,
    },
    /// One ratio zeta for every retained mode.
    ModalRatio(f64),
    /// zeta per mode (mode 1 first); the last value applies to further modes.
    ModalRatios(Vec<f64>),
}

/// A rotating FE subsystem along the global z axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Shaft {
    /// Subsystem name.
    pub name: String,
    /// `[x, y]` of the axis, m.
    pub axis: [f64; 2],
    /// Axial node positions z, m, strictly increasing (at least 2).
    pub nodes: Vec<f64>,
    /// Element k joins node k and node k + 1: `elements.len() == nodes.len() - 1`.
    pub elements: Vec<Element>,
    /// Rigid discs.
    pub discs: Vec<Disc>,
    /// Gears.
    pub gears: Vec<Gear>,
    /// Structural damping.
    pub damping: Damping,
}

impl Shaft {
    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Global position `[x, y, z]` of node `k`, m.
    pub fn node_position(&self, k: usize) -> Option<[f64; 3]> {
        self.nodes.get(k).map(|&z| [self.axis[0], self.axis[1], z])
    }

    /// Number of DOF of the shaft subsystem: 6 per node plus one per free-rotating gear
    /// (SPEC §2), in that order (gear DOF after all node DOF, in gear order).
    pub fn dof_count(&self) -> usize {
        6 * self.nodes.len() + self.gears.iter().filter(|g| g.free_rotating).count()
    }
}

/// A Timoshenko beam element of a shaft (hollow circular section).
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// m.
    pub length: f64,
    /// m, > 0.
    pub outer_diameter: f64,
    /// m, 0 <= di < do.
    pub inner_diameter: f64,
    /// Material properties.
    pub material: Material,
}

impl Element {
    /// Cross-section area, m^2.
    pub fn area(&self) -> f64 {
        std::f64::consts::PI / 4.0 * (self.outer_diameter.powi(2) - self.inner_diameter.powi(2))
    }

    /// Second moment of area about a diameter, m^4.
    pub fn second_moment(&self) -> f64 {
        std::f64::consts::PI / 64.0 * (self.outer_diameter.powi(4) - self.inner_diameter.powi(4))
    }

    /// Polar moment of area, m^4.
    pub fn polar_moment(&self) -> f64 {
        2.0 * self.second_moment()
    }
}

/// A rigid disc on a shaft node.
#[derive(Debug, Clone, PartialEq)]
pub struct Disc {
    /// Optional name.
    pub name: Option<String>,
    /// Node index on the shaft.
    pub node: usize,
    /// kg.
    pub mass: f64,
    /// I_p, kg m^2.
    pub polar_inertia: f64,
    /// I_d, kg m^2.
    pub diametral_inertia: f64,
}

/// An external involute gear on a shaft node.
#[derive(Debug, Clone, PartialEq)]
pub struct Gear {
    /// Name, unique in the model.
    pub name: String,
    /// Node index on the shaft.
    pub node: usize,
    /// Number of teeth z.
    pub teeth: usize,
    /// m_n, m.
    pub normal_module: f64,
    /// alpha_n, rad.
    pub pressure_angle: f64,
    /// beta, rad (0 = spur).
    pub helix_angle: f64,
    /// Helix hand.
    pub hand: Hand,
    /// b, m.
    pub face_width: f64,
    /// x, dimensionless.
    pub profile_shift: f64,
    /// h_a*, dimensionless.
    pub addendum_coefficient: f64,
    /// Rotates freely on its shaft: own torsional DOF, no torque to the shaft (SPEC §2).
    pub free_rotating: bool,
    /// m.
    pub bore_diameter: f64,
    /// The gear's material (gear's, else shaft's); `None` when neither is given and the
    /// inertia was given explicitly.
    pub material: Option<Material>,
    /// kg (given or computed from geometry).
    pub mass: f64,
    /// I_p, kg m^2.
    pub polar_inertia: f64,
    /// I_d, kg m^2.
    pub diametral_inertia: f64,
}

impl Gear {
    /// Reference (pitch) diameter d = z m_n / cos(beta), m.
    pub fn pitch_diameter(&self) -> f64 {
        self.teeth as f64 * self.normal_module / self.helix_angle.cos()
    }

    /// Transverse pressure angle alpha_t = atan(tan(alpha_n) / cos(beta)), rad.
    pub fn transverse_pressure_angle(&self) -> f64 {
        (self.pressure_angle.tan() / self.helix_angle.cos()).atan()
    }

    /// Base diameter d_b = d cos(alpha_t), m.
    pub fn base_diameter(&self) -> f64 {
        self.pitch_diameter() * self.transverse_pressure_angle().cos()
    }

    /// Base helix angle beta_b = atan(tan(beta) cos(alpha_t)), rad.
    pub fn base_helix_angle(&self) -> f64 {
        (self.helix_angle.tan() * self.transverse_pressure_angle().cos()).atan()
    }

    /// Tip diameter d_a = d + 2 m_n (h_a* + x), m.
    pub fn tip_diameter(&self) -> f64 {
        self.pitch_diameter() + 2.0 * self.normal_module * (self.addendum_coefficient + self.profile_shift)
    }
}

/// Index of a gear: `model.shafts[shaft].gears[gear]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GearRef {
    /// Shaft index (= subsystem index).
    pub shaft: usize,
    /// Gear index on that shaft.
    pub gear: usize,
}

/// A rigid lumped subsystem: one node (index 0), 6 DOF.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Subsystem name.
    pub name: String,
    /// `[x, y, z]`, m.
    pub position: [f64; 3],
    /// kg.
    pub mass: f64,
    /// `[Ix, Iy, Iz]`, kg m^2 (about the body's node, global axes).
    pub inertia: [f64; 3],
    /// Index of the shaft this body spins with (gyroscopic term), if any.
    pub speed_of: Option<usize>,
}

/// A node inside a subsystem.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum NodeId {
    /// Node index of a shaft (`0..nodes.len()`) or a body (always 0).
    Index(usize),
    /// Seat index into [`Housing::seats`] (a housing is referenced by seat name in the file).
    Seat(usize),
}

/// A node of a subsystem.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct NodeRef {
    /// Subsystem index: shafts first, then bodies, then the housing.
    pub subsystem: usize,
    /// Node within the subsystem.
    pub node: NodeId,
}

/// A node or the fixed frame.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Endpoint {
    /// The fixed frame (`"ground"` in the file).
    Ground,
    /// A node.
    Node(NodeRef),
}

/// A linear spring/damper per DOF (SPEC §2).
#[derive(Debug, Clone, PartialEq)]
pub struct Spring {
    /// Optional name.
    pub name: Option<String>,
    /// First node.
    pub node: NodeRef,
    /// Second node or ground.
    pub to: Endpoint,
    /// `[kx, ky, kz, krx, kry, krz]`, N/m and N m/rad.
    pub stiffness: [f64; 6],
    /// `[cx, cy, cz, crx, cry, crz]`, N s/m and N m s/rad.
    pub damping: [f64; 6],
}

/// A lumped mass and inertia on a node.
#[derive(Debug, Clone, PartialEq)]
pub struct PointMass {
    /// Optional name.
    pub name: Option<String>,
    /// Node.
    pub node: NodeRef,
    /// kg.
    pub mass: f64,
    /// `[Ix, Iy, Iz]`, kg m^2.
    pub inertia: [f64; 3],
}

/// A bearing between a shaft node (inner race) and a node or ground (outer race).
#[derive(Debug, Clone, PartialEq)]
pub struct Bearing {
    /// Name.
    pub name: String,
    /// Shaft node.
    pub inner: NodeRef,
    /// Outer race centre: a node (housing seat, body, shaft) or ground.
    pub outer: Endpoint,
    /// The force law.
    pub model: BearingModel,
}

/// Bearing force law.
#[derive(Debug, Clone, PartialEq)]
pub enum BearingModel {
    /// Linear coefficients.
    Linear(LinearBearing),
    /// Rolling elements with Hertz contacts (SPEC §6).
    Rolling(RollingBearing),
}

/// Linear bearing coefficients (relative displacement inner − outer).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinearBearing {
    /// N/m.
    pub kxx: f64,
    /// N/m.
    pub kyy: f64,
    /// N/m.
    pub kxy: f64,
    /// N/m.
    pub kyx: f64,
    /// N/m.
    pub kzz: f64,
    /// N s/m.
    pub cxx: f64,
    /// N s/m.
    pub cyy: f64,
    /// N s/m.
    pub cxy: f64,
    /// N s/m.
    pub cyx: f64,
    /// N s/m.
    pub czz: f64,
    /// N m/rad.
    pub krx: f64,
    /// N m/rad.
    pub kry: f64,
}

/// A rolling-element bearing (SPEC §6).
#[derive(Debug, Clone, PartialEq)]
pub struct RollingBearing {
    /// N_b, >= 3.
    pub elements: usize,
    /// Ball or roller.
    pub element: RollingElement,
    /// k_c, N/m^e.
    pub contact_stiffness: f64,
    /// Radial gap c_r of each rolling element, m: half the diametral play that catalogues call
    /// "radial internal clearance" (the file's `diametral_clearance`).
    pub clearance: f64,
    /// alpha, rad.
    pub contact_angle: f64,
    /// d_m, m.
    pub pitch_diameter: f64,
    /// D, m.
    pub element_diameter: f64,
    /// beta_B, s.
    pub damping_factor: f64,
    /// theta_0, rad.
    pub initial_angle: f64,
    /// How axial load is carried (resolved: the file's `axial`, or its default from alpha).
    pub axial: AxialSupport,
    /// k_a of each rib contact, N/m: > 0 for a locating roller bearing with alpha = 0, else 0.
    pub axial_stiffness: f64,
    /// Total axial play c_a of the rib contacts, m (0 unless ribs).
    pub axial_clearance: f64,
}

impl RollingBearing {
    /// Cage speed per unit speed of the inner and of the outer race,
    /// `[(1 - D cos(alpha) / d_m) / 2, (1 + D cos(alpha) / d_m) / 2]`: rolling without slip on
    /// both races (for an outer race at rest, the first alone is SPEC §6's ratio).
    pub fn cage_speed_ratios(&self) -> [f64; 2] {
        let gamma = self.element_diameter * self.contact_angle.cos() / self.pitch_diameter;
        [0.5 * (1.0 - gamma), 0.5 * (1.0 + gamma)]
    }

    /// Hertz exponent e.
    pub fn hertz_exponent(&self) -> f64 {
        self.element.hertz_exponent()
    }
}

/// How the mesh stiffness is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MeshStiffness {
    /// k_m of one tooth pair, N/m (Cai's parabola scales it).
    SinglePair(f64),
    /// Mean mesh stiffness, N/m (= 0.85 eps_gamma k_m).
    Mean(f64),
}

/// A gear mesh (SPEC §5).
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Name.
    pub name: String,
    /// Driving gear.
    pub driving: GearRef,
    /// Driven gear.
    pub driven: GearRef,
    /// c_z, m.
    pub backlash: f64,
    /// Time dependence of the stiffness.
    pub stiffness_model: StiffnessModel,
    /// Stiffness data.
    pub stiffness: MeshStiffness,
    /// Phase between stiffness and TE, rad.
    pub stiffness_phase: f64,
    /// b_z, N s/m.
    pub damping: f64,
    /// When the damping acts.
    pub damping_mode: DampingMode,
    /// b_ref, N s/m: what a damping sweep's ratio b/b_ref refers to; `None` leaves it to the
    /// sweep (the paper's 1.63e3 unless given there).
    pub damping_reference: Option<f64>,
    /// TE harmonics: `(amplitude m, phase rad)` of harmonic k = 1, 2, ... (SPEC §5, eq. (10)).
    pub transmission_error: Vec<(f64, f64)>,
}

/// A torsional coupling of a shaft node to the motor or the brake (SPEC §7).
#[derive(Debug, Clone, PartialEq)]
pub struct Coupling {
    /// Name.
    pub name: String,
    /// Shaft node.
    pub node: NodeRef,
    /// Motor or brake.
    pub side: CouplingSide,
    /// k_t, N m/rad.
    pub torsional_stiffness: f64,
    /// N m s/rad.
    pub torsional_damping: f64,
}

/// One of the 6 DOF of a node, in the order of SPEC §1: `[ux, uy, uz, rx, ry, rz]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NodeDof {
    /// Translation along x (force in N).
    Ux,
    /// Translation along y.
    Uy,
    /// Translation along z.
    Uz,
    /// Rotation about x (torque in N m).
    Rx,
    /// Rotation about y.
    Ry,
    /// Rotation about z (a shaft node's torsion).
    Rz,
}

impl NodeDof {
    /// All six, in DOF order.
    pub const ALL: [NodeDof; 6] = [NodeDof::Ux, NodeDof::Uy, NodeDof::Uz, NodeDof::Rx, NodeDof::Ry, NodeDof::Rz];

    /// Position in the node's DOF order, 0..6.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The name in a model file (`"ux"`, ..., `"rz"`).
    pub fn name(self) -> &'static str {
        ["ux", "uy", "uz", "rx", "ry", "rz"][self.index()]
    }

    /// The DOF called `name` in a model file.
    pub fn from_name(name: &str) -> Option<NodeDof> {
        NodeDof::ALL.into_iter().find(|d| d.name() == name)
    }
}

/// How the angular frequency of an [`Excitation`] is set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExcitationFrequency {
    /// A fixed frequency, Hz.
    Fixed(f64),
    /// A multiple of the driving shaft's speed: ω = order·|ω_driving| (order = teeth of the
    /// driving gear is that mesh's frequency).
    Order(f64),
}

impl ExcitationFrequency {
    /// The angular frequency ω in rad/s when the driving shaft turns at `driving_speed` rad/s
    /// (its sign does not matter).
    pub fn angular_frequency(self, driving_speed: f64) -> f64 {
        match self {
            ExcitationFrequency::Fixed(hz) => 2.0 * std::f64::consts::PI * hz,
            ExcitationFrequency::Order(order) => order * driving_speed.abs(),
        }
    }
}

/// A harmonic external force or torque on one DOF of a node:
/// `f(t) = amplitude·cos(ω t + phase)` (f_E(t) of eq. (1); zero-mean, so it does not enter
/// the static state (16)).
#[derive(Debug, Clone, PartialEq)]
pub struct Excitation {
    /// Optional name.
    pub name: Option<String>,
    /// The node (shaft or body node, or housing seat).
    pub node: NodeRef,
    /// Which of its DOF the force (ux, uy, uz) or torque (rx, ry, rz) acts on.
    pub component: NodeDof,
    /// N or N m.
    pub amplitude: f64,
    /// rad.
    pub phase: f64,
    /// ω: fixed or following the driving speed.
    pub frequency: ExcitationFrequency,
}

/// A mass unbalance on a shaft node, turning with the shaft: the force
/// `m e Ω² (cos θ, sin θ)` in x, y with θ = Ω t + phase and Ω the shaft's signed speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Unbalance {
    /// Optional name.
    pub name: Option<String>,
    /// The shaft node (`node.subsystem` is the shaft's index).
    pub node: NodeRef,
    /// m·e, kg m.
    pub magnitude: f64,
    /// rad.
    pub phase: f64,
}

/// The stator subsystem (SPEC §2).
#[derive(Debug, Clone, PartialEq)]
pub struct Housing {
    /// Subsystem name.
    pub name: String,
    /// Where the FE model comes from.
    pub source: HousingSource,
    /// Number of retained modes m_s.
    pub modes: usize,
    /// Structural damping in the retained modes: modal ratios ζ_k (2ζ_kω_k on the diagonal of
    /// the modal damping) or Rayleigh α + βω_k² (the modes are mass-normalised, so αM + βK is
    /// diagonal in them), added to the projection of an imported damping matrix and of the
    /// supports' dampers.
    pub damping: Damping,
    /// Bearing seats (referenced as `"<housing>:<seat>"`; [`NodeId::Seat`] indexes this).
    pub seats: Vec<Seat>,
    /// Supports to the fixed frame.
    pub supports: Vec<Support>,
}

/// Origin of the housing FE model.
#[derive(Debug, Clone, PartialEq)]
pub enum HousingSource {
    /// The built-in parametric box.
    Generated(GeneratedHousing),
    /// Imported matrices.
    Imported(ImportedHousing),
}

/// Parameters of the generated box housing.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratedHousing {
    /// Outer x dimension, m.
    pub length: f64,
    /// Outer y dimension, m.
    pub width: f64,
    /// Outer z dimension, m.
    pub height: f64,
    /// m.
    pub wall_thickness: f64,
    /// m.
    pub element_size: f64,
    /// Material.
    pub material: Material,
}

/// Paths of imported housing matrices: relative paths are resolved against the model file's
/// directory by [`Model::from_path`] and kept as written otherwise. Existence is not checked.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedHousing {
    /// Mass matrix.
    pub mass: PathBuf,
    /// Stiffness matrix.
    pub stiffness: PathBuf,
    /// Damping matrix.
    pub damping: Option<PathBuf>,
    /// Node table.
    pub nodes: PathBuf,
}

/// A bearing seat on the housing.
#[derive(Debug, Clone, PartialEq)]
pub struct Seat {
    /// Name.
    pub name: String,
    /// Where the outer-race centre is.
    pub location: SeatLocation,
}

/// Location of a seat (SPEC §2).
#[derive(Debug, Clone, PartialEq)]
pub enum SeatLocation {
    /// One housing node id.
    Node(usize),
    /// Weighted average of the bore nodes on a ring (RBE3-like).
    Ring {
        /// m.
        center: [f64; 3],
        /// m.
        radius: f64,
    },
}

/// A housing support spring to the fixed frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Support {
    /// Where it acts.
    pub location: SupportLocation,
    /// As [`Spring::stiffness`].
    pub stiffness: [f64; 6],
    /// As [`Spring::damping`].
    pub damping: [f64; 6],
}

/// Location of a support.
#[derive(Debug, Clone, PartialEq)]
pub enum SupportLocation {
    /// A housing node id.
    Node(usize),
    /// The housing node nearest to this point, m.
    Position([f64; 3]),
}

/// The operating point (SPEC §3, §7).
#[derive(Debug, Clone, PartialEq)]
pub struct Operating {
    /// Index of the driving shaft (`None` only when the model has no shaft).
    pub driving_shaft: Option<usize>,
    /// rev/min.
    pub speed_rpm: f64,
    /// +1 or -1: sense of the driving shaft about +z.
    pub spin: f64,
    /// Static twist Δφ of the couplings, rad.
    pub load_twist: f64,
}

impl Operating {
    /// Signed angular speed of the driving shaft, rad/s.
    pub fn driving_speed(&self) -> f64 {
        self.spin * self.speed_rpm * 2.0 * std::f64::consts::PI / 60.0
    }
}

/// Numerical settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// Master modes per shaft/body subsystem.
    pub modes: usize,
    /// End time, s.
    pub t_end: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

/// Borrowed view of one subsystem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Subsystem<'a> {
    /// A shaft.
    Shaft(&'a Shaft),
    /// A rigid body.
    Body(&'a Body),
    /// The housing.
    Housing(&'a Housing),
}

impl<'a> Subsystem<'a> {
    /// Subsystem name.
    pub fn name(self) -> &'a str {
        match self {
            Subsystem::Shaft(s) => &s.name,
            Subsystem::Body(b) => &b.name,
            Subsystem::Housing(h) => &h.name,
        }
    }
}

impl Model {
    /// Reads, parses and validates a model file. Relative paths of an imported housing are
    /// resolved against the file's directory.
    pub fn from_path(path: &Path) -> Result<Model, ModelErrors> {
        Model::from_path_with(path, ValidateOptions::default())
    }

    /// [`Model::from_path`] with validation options.
    pub fn from_path_with(path: &Path, options: ValidateOptions) -> Result<Model, ModelErrors> {
        let label = path.display().to_string();
        let src = std::fs::read_to_string(path)
            .map_err(|e| ModelErrors(vec![ModelError::whole_file(&label, format!("cannot read model file: {e}"))]))?;
        Model::from_toml_str_at_with(&src, path, options)
    }

    /// [`Model::from_toml_str`] for the text of the file at `path` (as read, or changed, e.g.
    /// by `--set`): errors name that file, and relative paths of an imported housing are
    /// resolved against its directory.
    pub fn from_toml_str_at(src: &str, path: &Path) -> Result<Model, ModelErrors> {
        Model::from_toml_str_at_with(src, path, ValidateOptions::default())
    }

    /// [`Model::from_toml_str_at`] with validation options.
    pub fn from_toml_str_at_with(src: &str, path: &Path, options: ValidateOptions) -> Result<Model, ModelErrors> {
        let label = path.display().to_string();
        let mut model = Model::from_toml_str_with(src, &label, options)?;
        if let (Some(dir), Some(Housing { source: HousingSource::Imported(imp), .. })) =
            (path.parent(), model.housing.as_mut())
        {
            imp.mass = dir.join(&imp.mass);
            imp.stiffness = dir.join(&imp.stiffness);
            imp.nodes = dir.join(&imp.nodes);
            if let Some(d) = imp.damping.as_mut() {
                *d = dir.join(&*d);
            }
        }
        Ok(model)
    }

    /// Parses and validates TOML text; `file_label` names the file in error reports.
    pub fn from_toml_str(src: &str, file_label: &str) -> Result<Model, ModelErrors> {
        Model::from_toml_str_with(src, file_label, ValidateOptions::default())
    }

    /// [`Model::from_toml_str`] with validation options (`plausibility: false` accepts
    /// implausible research models, with a warning for each refusal).
    pub fn from_toml_str_with(src: &str, file_label: &str, options: ValidateOptions) -> Result<Model, ModelErrors> {
        let file = crate::parse::parse_model_file(src, file_label).map_err(ModelErrors::sorted)?;
        crate::validate::validate(file, Some(src), file_label, options)
    }

    /// Validates a [`ModelFile`] built in code. Errors carry key paths but no line information
    /// (spans of such a file mean nothing); the file label is `<model>`.
    pub fn from_file(file: ModelFile) -> Result<Model, ModelErrors> {
        Model::from_file_with(file, ValidateOptions::default())
    }

    /// [`Model::from_file`] with validation options.
    pub fn from_file_with(file: ModelFile, options: ValidateOptions) -> Result<Model, ModelErrors> {
        crate::validate::validate(file, None, "<model>", options)
    }

    /// The model file as TOML (serialises [`Model::source`]); parsing it gives the same model.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&self.source).unwrap_or_else(|e| format!("# gearvib: the model could not be serialised: {e}\n"))
    }

    /// Number of subsystems (shafts + bodies + housing).
    pub fn subsystem_count(&self) -> usize {
        self.shafts.len() + self.bodies.len() + usize::from(self.housing.is_some())
    }

    /// Subsystem names in subsystem order (shafts, bodies, housing).
    pub fn subsystem_names(&self) -> Vec<&str> {
        self.shafts
            .iter()
            .map(|s| s.name.as_str())
            .chain(self.bodies.iter().map(|b| b.name.as_str()))
            .chain(self.housing.iter().map(|h| h.name.as_str()))
            .collect()
    }

    /// The subsystem with index `index`.
    pub fn subsystem(&self, index: usize) -> Option<Subsystem<'_>> {
        let ns = self.shafts.len();
        let nb = self.bodies.len();
        if let Some(s) = self.shafts.get(index) {
            Some(Subsystem::Shaft(s))
        } else if let Some(b) = index.checked_sub(ns).and_then(|i| self.bodies.get(i)) {
            Some(Subsystem::Body(b))
        } else if index == ns + nb {
            self.housing.as_ref().map(Subsystem::Housing)
        } else {
            None
        }
    }

    /// Index of the subsystem called `name`.
    pub fn subsystem_index(&self, name: &str) -> Option<usize> {
        self.subsystem_names().iter().position(|n| *n == name)
    }

    /// The gear a [`GearRef`] points at.
    pub fn gear(&self, r: GearRef) -> Option<&Gear> {
        self.shafts.get(r.shaft).and_then(|s| s.gears.get(r.gear))
    }

    /// Where the gear called `name` is.
    pub fn gear_ref(&self, name: &str) -> Option<GearRef> {
        self.shafts
            .iter()
            .enumerate()
            .find_map(|(shaft, s)| s.gears.iter().position(|g| g.name == name).map(|gear| GearRef { shaft, gear }))
    }

    /// A node reference as written in a file (`"shaft1:3"`, `"housing:B1"`, `"ground"`).
    pub fn endpoint_label(&self, e: &Endpoint) -> String {
        match e {
            Endpoint::Ground => "ground".to_string(),
            Endpoint::Node(n) => self.node_label(n),
        }
    }

    /// A node reference as written in a file.
    pub fn node_label(&self, n: &NodeRef) -> String {
        let sub = self.subsystem(n.subsystem);
        let name = sub.map_or("?", |s| s.name());
        match (&n.node, sub) {
            (NodeId::Index(i), _) => format!("{name}:{i}"),
            (NodeId::Seat(i), Some(Subsystem::Housing(h))) => {
                format!("{name}:{}", h.seats.get(*i).map_or("?", |s| s.name.as_str()))
            }
            (NodeId::Seat(i), _) => format!("{name}:seat#{i}"),
        }
    }

    /// Signed nominal speed of every shaft about +z, rad/s (SPEC §3).
    ///
    /// The driving shaft turns at `spin · speed_rpm · 2π/60`; a mesh between gears fixed on their
    /// shafts imposes `ω_driven = −ω_driving · z_driving / z_driven` (external gears). A
    /// free-rotating gear is a rotor of its own, so a mesh with it does not drive its shaft.
    /// Shafts not connected to the driving shaft get 0.
    pub fn shaft_speeds(&self) -> Vec<f64> {
        let w = self.operating.driving_speed();
        crate::speeds::speed_ratios(self).shafts.into_iter().map(|r| r * w).collect()
    }

    /// Nominal speed of every gear, `[shaft][gear]`, rad/s: the shaft's speed for a fixed gear,
    /// its own speed (from its mesh partners) for a free-rotating gear; 0 when unconnected.
    pub fn gear_speeds(&self) -> Vec<Vec<f64>> {
        let w = self.operating.driving_speed();
        crate::speeds::speed_ratios(self).gears.into_iter().map(|g| g.into_iter().map(|r| r * w).collect()).collect()
    }

    /// Shaft speeds per unit signed driving speed (what a speed sweep scales).
    pub fn shaft_speed_ratios(&self) -> Vec<f64> {
        crate::speeds::speed_ratios(self).shafts
    }

    /// Gear speeds per unit signed driving speed, `[shaft][gear]` (see [`Model::gear_speeds`]).
    pub fn gear_speed_ratios(&self) -> Vec<Vec<f64>> {
        crate::speeds::speed_ratios(self).gears
    }
}
