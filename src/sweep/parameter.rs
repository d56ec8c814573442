//! What a sweep varies, and how one value of it is put into a condensed gearbox.
//!
//! The built-in parameters change an operating point of an already condensed drive (speed,
//! load, a mesh's damping, backlash or transmission-error scale) through the gearbox's `set_*`
//! methods, applied to a fresh copy of the base drive for every point: a point's gearbox then
//! depends on its value alone, not on the path the sweep took to it, which `--resume` and the
//! thread-count invariance rely on. Any other numeric model key is set in the model text and
//! the drive condensed again (the housing's modes come from the cache).

use crate::condensed::gearbox::{Gearbox, GearboxError, StaticState};
use crate::model::Model;
use std::f64::consts::PI;

/// The paper's reference mesh damping b₁^ref, N s/m (SPEC §9), used when none is given.
pub const PAPER_DAMPING_REFERENCE: f64 = 1.63e3;

/// A swept quantity.
#[derive(Debug, Clone, PartialEq)]
pub enum Parameter {
    /// Speed of the driving shaft, rpm.
    Rpm,
    /// Static twist Δφ of the torsional couplings, rad.
    Load,
    /// Damping ratio b/b_ref of a mesh (dimensionless).
    Damping { mesh: usize },
    /// Backlash c of a mesh, m.
    Backlash { mesh: usize },
    /// Scale of a mesh's transmission-error amplitudes (1 = as in the model).
    TransmissionError { mesh: usize },
    /// Any numeric key of the model file, by its path.
    Key(String),
}

/// Why a parameter specification was refused.
#[derive(Debug, thiserror::Error)]
pub enum ParameterError {
    #[error(
        "unknown parameter `{0}`: expected rpm, load, damping:<mesh>, backlash:<mesh>, te:<mesh> or a numeric \
         model key path such as mesh.<name>.backlash (see docs/model-reference.md, \"Key paths\")"
    )]
    Unknown(String),
    #[error("`{spec}`: the model has no mesh `{mesh}` (its meshes: {known})")]
    UnknownMesh { spec: String, mesh: String, known: String },
    #[error("{name} = {} is not a valid value: {expected}", crate::model::exact(*.value))]
    Value { name: String, value: f64, expected: &'static str },
}

impl Parameter {
    /// Parses `rpm`, `load_twist` (the model's operating.load_twist; `load` is its former name,
    /// still accepted), `damping:<mesh>`, `backlash:<mesh>`, `te:<mesh>`, or a key path
    /// (anything with a dot; the path itself is checked against the model file by the caller).
    pub fn parse(spec: &str, model: &Model) -> Result<Self, ParameterError> {
        let mesh = |name: &str| {
            model.meshes.iter().position(|m| m.name == name).ok_or_else(|| ParameterError::UnknownMesh {
                spec: spec.to_string(),
                mesh: name.to_string(),
                known: model.meshes.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", "),
            })
        };
        Ok(match spec.split_once(':') {
            None if spec == "rpm" => Parameter::Rpm,
            None if spec == "load_twist" || spec == "load" => Parameter::Load,
            Some(("damping", m)) => Parameter::Damping { mesh: mesh(m)? },
            Some(("backlash", m)) => Parameter::Backlash { mesh: mesh(m)? },
            Some(("te", m)) => Parameter::TransmissionError { mesh: mesh(m)? },
            None if spec.contains('.') => Parameter::Key(spec.to_string()),
            _ => return Err(ParameterError::Unknown(spec.to_string())),
        })
    }

    /// The name as the user gives it (`damping:G1`), for files and plots.
    pub fn label(&self, model: &Model) -> String {
        match self {
            Parameter::Rpm => "rpm".into(),
            Parameter::Load => "load_twist".into(),
            Parameter::Damping { mesh } => format!("damping:{}", model.meshes[*mesh].name),
            Parameter::Backlash { mesh } => format!("backlash:{}", model.meshes[*mesh].name),
            Parameter::TransmissionError { mesh } => format!("te:{}", model.meshes[*mesh].name),
            Parameter::Key(path) => path.clone(),
        }
    }

    /// The axis label of a plot over this parameter.
    pub fn axis_label(&self, model: &Model) -> String {
        match self {
            Parameter::Rpm => "speed of the driving shaft [rpm]".into(),
            Parameter::Load => "static load Δφ [rad]".into(),
            Parameter::Damping { mesh } => format!("damping ratio b/b_ref of {} [-]", model.meshes[*mesh].name),
            Parameter::Backlash { mesh } => format!("backlash of {} [µm]", model.meshes[*mesh].name),
            Parameter::TransmissionError { mesh } => {
                format!("transmission-error scale of {} [-]", model.meshes[*mesh].name)
            }
            Parameter::Key(path) => format!("{path} [SI]"),
        }
    }

    /// Factor from the parameter's SI value to its axis unit (µm for backlash).
    pub fn axis_scale(&self) -> f64 {
        match self {
            Parameter::Backlash { .. } => 1e6,
            _ => 1.0,
        }
    }

    /// Refuses values that no gearbox can take (before any work is done).
    pub fn check(&self, value: f64, model: &Model) -> Result<(), ParameterError> {
        let bad = |expected| Err(ParameterError::Value { name: self.label(model), value, expected });
        if !value.is_finite() {
            return bad("a finite number");
        }
        match self {
            Parameter::Rpm if value <= 0.0 => bad("a positive speed in rpm"),
            Parameter::Load if value < 0.0 => bad("a non-negative twist in rad"),
            Parameter::Damping { .. } if value < 0.0 => bad("a non-negative damping ratio"),
            Parameter::Backlash { .. } if value < 0.0 => bad("a non-negative backlash in m"),
            _ => Ok(()),
        }
    }

    /// Whether a value needs a model re-condensed, not just an operating-point change.
    pub fn recondenses(&self) -> bool {
        matches!(self, Parameter::Key(_))
    }

    /// Puts `value` into `gearbox` (a fresh copy of the base drive), returning the static
    /// state when the value moved it (a load change), else `None`. `damping_reference` is
    /// b_ref of the damping ratio, N s/m.
    pub fn apply(
        &self,
        gearbox: &mut Gearbox,
        value: f64,
        damping_reference: f64,
    ) -> Result<Option<StaticState>, GearboxError> {
        match *self {
            Parameter::Rpm => {
                let omega = gearbox.omega0.signum() * value * 2.0 * PI / 60.0;
                gearbox.set_driving_speed(omega)?;
            }
            Parameter::Load => return gearbox.set_load(value).map(Some),
            Parameter::Damping { mesh } => gearbox.set_mesh_damping(mesh, value * damping_reference)?,
            Parameter::Backlash { mesh } => gearbox.set_mesh_backlash(mesh, value)?,
            Parameter::TransmissionError { mesh } => gearbox.set_transmission_error_scale(mesh, value)?,
            // Applied to the model text before condensing (see the sweep runner).
            Parameter::Key(_) => {}
        }
        Ok(None)
    }
}
