//! Subsystems of eq. (1): the linear FE models `M q̈ + (B + ω G) q̇ + K q = f` of each shaft,
//! lumped body and (later) the housing, each in its own coordinates (SPEC §1–2).
//!
//! Architecture invariant: this stage knows nothing of modal reduction or of the nonlinear
//! couplings; it only assembles linear matrices. Its input is either the resolved model
//! ([`from_model`]) or direct calls on a [`SubsystemBuilder`] (library users, tests).

pub mod beam;
pub mod builder;
pub mod disc;
pub mod from_model;
pub mod material;

pub use builder::SubsystemBuilder;
pub use material::{Material, Section};

use faer::Mat;

/// Which physical motion a DOF carries; used to classify modes by kinetic energy share.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DofKind {
    Lateral,
    Axial,
    Torsional,
}

/// What a DOF is: a component of a node's 6 DOF, or the extra rotation of a gear that turns
/// freely on its shaft (SPEC §2; the paper's mesh G2).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DofLabel {
    Node { node: usize, component: usize },
    FreeGearRotation { node: usize, gear: String },
}

/// Names of the six node DOF in SPEC §1 order.
pub const NODE_DOF_NAMES: [&str; 6] = ["ux", "uy", "uz", "rx", "ry", "rz"];

impl DofLabel {
    pub fn kind(&self) -> DofKind {
        match self {
            DofLabel::Node { component, .. } => match component {
                2 => DofKind::Axial,
                5 => DofKind::Torsional,
                _ => DofKind::Lateral,
            },
            DofLabel::FreeGearRotation { .. } => DofKind::Torsional,
        }
    }
}

/// Whether a subsystem spins (rotor: gyroscopic terms) or stands still (stator).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SubsystemKind {
    Shaft,
    Body,
    Housing,
}

/// Damping of a subsystem beyond its discrete dampers.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum StructuralDamping {
    #[default]
    None,
    /// B = α M + β K (α in 1/s, β in s).
    Proportional { alpha: f64, beta: f64 },
    /// Modal damping ratios ζ_k of the undamped modes (the last value repeats for higher modes).
    Modal { ratios: Vec<f64> },
}

impl From<&crate::model::Damping> for StructuralDamping {
    /// The model's `damping = { ... }` (of a shaft or the housing).
    fn from(d: &crate::model::Damping) -> Self {
        use crate::model::Damping;
        match d {
            Damping::None => StructuralDamping::None,
            Damping::Rayleigh { alpha, beta } => StructuralDamping::Proportional { alpha: *alpha, beta: *beta },
            Damping::ModalRatio(z) => StructuralDamping::Modal { ratios: vec![*z] },
            Damping::ModalRatios(z) => StructuralDamping::Modal { ratios: z.clone() },
        }
    }
}

/// A linear subsystem of eq. (1) in its own coordinates.
#[derive(Debug, Clone)]
pub struct Subsystem {
    pub name: String,
    pub kind: SubsystemKind,
    /// Node positions (x, y, z), m.
    pub node_positions: Vec<[f64; 3]>,
    /// One label per DOF: node DOF first (6 per node, node-major), then extra DOF.
    pub dofs: Vec<DofLabel>,
    pub mass: Mat<f64>,
    /// Symmetric stiffness (FE + springs + linear bearings' symmetric part + couplings to the
    /// outside). This is what the undamped modal analysis uses.
    pub stiffness: Mat<f64>,
    /// Skew-symmetric (circulatory) stiffness of cross-coupled linear bearings, if any.
    pub circulatory: Option<Mat<f64>>,
    /// Viscous damping from discrete dampers, bearings and proportional damping.
    pub damping: Mat<f64>,
    /// Modal damping ratios to add in modal coordinates (see [`StructuralDamping::Modal`]).
    pub modal_damping_ratios: Option<Vec<f64>>,
    /// Gyroscopic matrix per unit speed of the driving shaft: the physical term is
    /// `ω₀ · gyroscopic · q̇`; elements spinning at ω_e contribute `(ω_e/ω₀) G_e` (eq. 15).
    pub gyroscopic: Mat<f64>,
    /// Signed spin of this subsystem per unit driving speed, ω_s/ω₀.
    pub speed_ratio: f64,
    /// Why the matrices hold non-finite entries, when they do and the builder's caller could
    /// say (the element and the model keys behind it); `None` for sound matrices.
    pub non_finite: Option<String>,
}

impl Subsystem {
    pub fn dof_count(&self) -> usize {
        self.dofs.len()
    }

    pub fn node_count(&self) -> usize {
        self.node_positions.len()
    }

    /// Index of component `component` (0..6, SPEC §1 order) of node `node`, if that DOF exists
    /// (it is absent when held fixed by [`Subsystem::with_fixed_dofs`]).
    pub fn dof_index(&self, node: usize, component: usize) -> Option<usize> {
        let wanted = DofLabel::Node { node, component };
        // Unconstrained subsystems keep the natural order: try the direct position first.
        let direct = 6 * node + component;
        if self.dofs.get(direct) == Some(&wanted) {
            return Some(direct);
        }
        self.dofs.iter().position(|d| *d == wanted)
    }

    /// Human-readable name of a DOF, e.g. `3:uy` or `5:free-gear(z2)`.
    pub fn dof_name(&self, dof: usize) -> String {
        match &self.dofs[dof] {
            DofLabel::Node { node, component } => format!("{node}:{}", NODE_DOF_NAMES[*component]),
            DofLabel::FreeGearRotation { node, gear } => format!("{node}:free-gear({gear})"),
        }
    }
}

impl Subsystem {
    /// The subsystem with the given DOF held at zero (rows and columns removed): ideal
    /// supports such as the pinned or clamped ends of textbook beams.
    pub fn with_fixed_dofs(&self, fixed: &[usize]) -> Subsystem {
        let keep: Vec<usize> = (0..self.dof_count()).filter(|i| !fixed.contains(i)).collect();
        let pick = |a: &Mat<f64>| Mat::from_fn(keep.len(), keep.len(), |i, j| a[(keep[i], keep[j])]);
        Subsystem {
            name: self.name.clone(),
            kind: self.kind,
            node_positions: self.node_positions.clone(),
            dofs: keep.iter().map(|&i| self.dofs[i].clone()).collect(),
            mass: pick(&self.mass),
            stiffness: pick(&self.stiffness),
            circulatory: self.circulatory.as_ref().map(pick),
            damping: pick(&self.damping),
            modal_damping_ratios: self.modal_damping_ratios.clone(),
            gyroscopic: pick(&self.gyroscopic),
            speed_ratio: self.speed_ratio,
            non_finite: self.non_finite.clone(),
        }
    }
}
