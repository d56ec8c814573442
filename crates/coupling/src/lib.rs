//! The nonlinear couplings of the condensed gear-drive model (SPEC §5, §6; seed eq. (3)–(11)):
//! gear meshes and rolling-element bearings.
//!
//! They are evaluated in the right-hand side of the equations of motion, so every evaluation
//! function is allocation-free and cheap: plain arrays and slices in, forces out. Geometry and
//! everything else that does not change during a run is computed once, at construction, and
//! lives in one object per coupling ([`GearMesh`], [`RollingBearing`]) that the right-hand
//! side, the static solver and the plots share. Inputs are plain numbers in SI units; mapping a
//! model file to them is the caller's job.
//!
//! * [`mesh`]: gear-pair geometry and the mesh kinematics δ_i, δ_j of the front and the back
//!   flanks ([`MeshGeometry`], [`Flank`]), the mesh stiffness (constant or Cai's law,
//!   [`MeshStiffness`]), the transmission error ([`TransmissionError`]) and the backlash law
//!   with its two contacts and its torsional regimes ([`BacklashLaw`]).
//! * [`bearing`]: Hertz contacts of N rolling elements on a rotating cage, tangent stiffness,
//!   remainder force, switching functions and the static load distribution.
//!
//! ```
//! use gearvib_coupling::*;
//!
//! // A spur pair z = 20/40, m = 4 mm, α = 20°, at the reference centre distance.
//! let data = MeshGeometryData {
//!     driving: GearToothing::standard(20, 0.03),
//!     driven: GearToothing::standard(40, 0.03),
//!     normal_module: 0.004,
//!     normal_pressure_angle: 20f64.to_radians(),
//!     helix_angle: 0.0,
//!     driving_hand: Hand::Right,
//!     centre_distance: 0.120,
//!     centre_line_angle: 0.0,
//!     spin: 1.0,
//!     force_arm: ForceArm::PitchPoint,
//! };
//! let geometry = MeshGeometry::new(&data)?;
//! assert!((geometry.transverse_contact_ratio() - 1.6345).abs() < 1e-3);
//!
//! // Pinion rotation ε compresses the teeth by r_b·ε.
//! let d = geometry.deformation(&[0.0, 0.0, 0.0, 0.0, 0.0, 1e-4], &[0.0; 6]);
//! assert!((d - 0.040 * 20f64.to_radians().cos() * 1e-4).abs() < 1e-15);
//! # Ok::<(), CouplingError>(())
//! ```

pub mod bearing;
mod error;
pub mod mesh;
mod vec3;

pub use bearing::{AxialLaw, BearingEquilibrium, RollingBearing, RollingBearingData, RollingElementKind};
pub use error::CouplingError;
pub use mesh::{
    cai_mean_stiffness, cai_pair_stiffness, cai_single_pair_stiffness, inverse_involute, involute, BacklashLaw,
    Contact, DampingMode, Flank, FlankEvaluation, FlankForces, FlankGeometry, ForceArm, GearMesh, GearToothing, Hand,
    Harmonic, MeshDynamicsData, MeshEvaluation, MeshGeometry, MeshGeometryData, MeshNodalForces, MeshRegime,
    MeshStiffness, PairSet, SplitMeshForces, StiffnessLaw, StiffnessValue, TransmissionError, CAI_MEAN_FACTOR,
};
