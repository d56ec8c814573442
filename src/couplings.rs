//! From the model file to the coupling objects of `gearvib-coupling`: one [`GearMesh`] per
//! `[[mesh]]` with its geometry computed once (SPEC §5, "one concept, one place").
//!
//! Conventions: the centre line runs from the driving gear's axis to the driven gear's axis
//! (its angle γ and the centre distance come from the shafts' `axis`), the spin sense is the
//! sign of the driving gear's speed at the operating point, and the helix hand is the driving
//! gear's physical hand (the coupling crate derives the axial sign from it and the spin).

use crate::model::{
    DampingMode as ModelDamping, Hand as ModelHand, MeshStiffness as ModelStiffness, Model, StiffnessModel,
};
use gearvib_coupling::mesh::{
    DampingMode, ForceArm, GearMesh, GearToothing, Hand, Harmonic, MeshDynamicsData, MeshGeometry, MeshGeometryData,
    StiffnessLaw, StiffnessValue,
};
use gearvib_coupling::CouplingError;

/// A gear mesh of the model, ready to evaluate.
#[derive(Debug, Clone)]
pub struct ModelMesh {
    pub name: String,
    pub driving_gear: String,
    pub driven_gear: String,
    pub mesh: GearMesh,
}

/// Why a mesh of the model cannot be set up.
#[derive(Debug, thiserror::Error)]
#[error("mesh `{mesh}`: {source}")]
pub struct MeshSetupError {
    pub mesh: String,
    #[source]
    pub source: CouplingError,
}

/// All meshes of `model` at its operating speed (`speed_rpm` = 0 falls back to 1 rpm for the
/// mesh period, so that geometry and stiffness laws can still be inspected).
pub fn build_meshes(model: &Model) -> Result<Vec<ModelMesh>, MeshSetupError> {
    (0..model.meshes.len()).map(|i| build_mesh(model, i)).collect()
}

/// Mesh `index` of `model` (as [`build_meshes`]); `gearvib check` builds each one to report
/// every mesh that cannot be set up, not just the first.
///
/// # Panics
/// If `index` is not a mesh of `model`.
pub fn build_mesh(model: &Model, index: usize) -> Result<ModelMesh, MeshSetupError> {
    let gear_speeds = model.gear_speed_ratios();
    let omega0 = model.operating.driving_speed();
    let omega0 = if omega0 == 0.0 { model.operating.spin * 2.0 * std::f64::consts::PI / 60.0 } else { omega0 };
    let m = &model.meshes[index];
    let err = |source| MeshSetupError { mesh: m.name.clone(), source };
    // A validated model's gear references resolve; index instead of unwrapping.
    let (si, sj) = (&model.shafts[m.driving.shaft], &model.shafts[m.driven.shaft]);
    let (gi, gj) = (&si.gears[m.driving.gear], &sj.gears[m.driven.gear]);
    let ratio = gear_speeds[m.driving.shaft][m.driving.gear];
    let spin = if ratio * omega0 < 0.0 { -1.0 } else { 1.0 };
    let tooth = |g: &crate::model::Gear| GearToothing {
        teeth: g.teeth as u32,
        face_width: g.face_width,
        profile_shift: g.profile_shift,
        addendum_coefficient: g.addendum_coefficient,
    };
    let data = MeshGeometryData {
        driving: tooth(gi),
        driven: tooth(gj),
        normal_module: gi.normal_module,
        normal_pressure_angle: gi.pressure_angle,
        helix_angle: gi.helix_angle,
        driving_hand: match gi.hand {
            ModelHand::Right => Hand::Right,
            ModelHand::Left => Hand::Left,
        },
        centre_distance: 0.0,
        centre_line_angle: 0.0,
        spin,
        force_arm: ForceArm::PitchPoint,
    }
    .with_centres(si.axis, sj.axis);
    let geometry = MeshGeometry::new(&data).map_err(err)?;
    let dynamics = MeshDynamicsData {
        stiffness_law: match m.stiffness_model {
            StiffnessModel::Constant => StiffnessLaw::Constant,
            StiffnessModel::Cai => StiffnessLaw::Cai,
        },
        stiffness: match m.stiffness {
            ModelStiffness::SinglePair(k) => StiffnessValue::SinglePair(k),
            ModelStiffness::Mean(k) => StiffnessValue::Mean(k),
        },
        stiffness_phase: m.stiffness_phase,
        backlash: m.backlash,
        damping: m.damping,
        damping_mode: match m.damping_mode {
            ModelDamping::Always => DampingMode::Always,
            ModelDamping::Contact => DampingMode::Contact,
        },
        transmission_error: m
            .transmission_error
            .iter()
            .map(|&(amplitude, phase)| Harmonic { amplitude, phase })
            .collect(),
    };
    let mesh = GearMesh::new(geometry, &dynamics, (ratio * omega0).abs()).map_err(err)?;
    Ok(ModelMesh { name: m.name.clone(), driving_gear: gi.name.clone(), driven_gear: gj.name.clone(), mesh })
}
