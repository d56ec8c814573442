//! The gearbox as a [`ForcedSystem`]: [`GearboxSystem`] already holds every mesh and rolling
//! element on one branch of its law between switches, so the default Jacobian-vector product
//! (central differences of `rhs_on_branch`, formed by structure: exact linear part, the
//! coupling laws differenced on their own coordinates) never mixes contact states, and its switching
//! functions (GD, GD + c, the elements' deflections) are the same continuous functions on
//! all branches, as the differenced saltation needs. The state is continuous through every
//! switch (no impact law), and Cai's stiffness jumps are time events (saltation = I).
//!
//! The excitation period is the first mesh's period, as in the sweeps. The gearbox is exactly
//! periodic with it only when every excitation is a harmonic of it (one mesh, or meshes with
//! commensurate periods whose common period is a multiple; no unbalance or cage rotation at
//! another frequency); otherwise the stroboscopic map of the first mesh is only an
//! approximation of a Poincaré map and shooting finds no true fixed point.

use super::{AnalysisError, Family, ForcedSystem};
use crate::condensed::gearbox::Gearbox;
use crate::simulate::GearboxSystem;
use crate::sweep::at_rest;
use crate::sweep::parameter::Parameter;

impl ForcedSystem for GearboxSystem<'_> {
    fn period(&self) -> Option<f64> {
        self.gearbox.meshes.first().map(|mc| mc.mesh.period())
    }

    /// The static equilibrium at rest at t = 0 (zeros if the static solution fails).
    fn start(&self) -> (f64, Vec<f64>) {
        let y = match self.gearbox.static_state() {
            Ok(st) => at_rest(&st.x),
            Err(_) => vec![0.0; 2 * self.gearbox.size()],
        };
        (0.0, y)
    }

    fn sync_branch(&mut self, t: f64, y: &[f64]) {
        GearboxSystem::sync_branch(self, t, y)
    }

    fn rhs_difference(&mut self, t: f64, y: &[f64], v: &[f64], h: f64, out: &mut [f64]) -> bool {
        GearboxSystem::rhs_difference(self, t, y, v, h, out);
        true
    }
}

/// The gearbox at each value of a sweep [`Parameter`]: a fresh copy of the base drive with
/// the value put in through its `set_*` methods, as the sweeps do (so an orbit at a value does
/// not depend on the path to it), and a [`GearboxSystem`] on it. Parameters that need a new
/// condensation (model key paths) are not supported here yet.
pub struct GearboxFamily {
    base: Gearbox,
    parameter: Parameter,
    damping_reference: f64,
    current: Option<(f64, Gearbox)>,
}

impl GearboxFamily {
    /// `damping_reference`: b_ref of a damping-ratio parameter, N s/m.
    pub fn new(base: Gearbox, parameter: Parameter, damping_reference: f64) -> Result<Self, AnalysisError> {
        if parameter.recondenses() {
            return Err(AnalysisError::InvalidInput(format!(
                "{parameter:?}: a model key needs a new condensation per value, which the analysis does not do yet; \
                 use rpm, load, damping:<mesh>, backlash:<mesh> or te:<mesh>"
            )));
        }
        if base.meshes.is_empty() {
            return Err(AnalysisError::NotPeriodic("a gearbox cascade (the drive has no mesh)"));
        }
        Ok(GearboxFamily { base, parameter, damping_reference, current: None })
    }

    /// The drive at value `p` (built on first use).
    pub fn gearbox_at(&mut self, p: f64) -> Result<&Gearbox, AnalysisError> {
        if self.current.as_ref().map(|c| c.0) != Some(p) {
            let mut g = self.base.clone();
            self.parameter
                .apply(&mut g, p, self.damping_reference)
                .map_err(|e| AnalysisError::InvalidInput(format!("{:?} = {p}: {e}", self.parameter)))?;
            self.current = Some((p, g));
        }
        Ok(&self.current.as_ref().expect("just set").1)
    }
}

impl Family for GearboxFamily {
    fn at(&mut self, p: f64) -> Result<Box<dyn ForcedSystem + '_>, AnalysisError> {
        let g = self.gearbox_at(p)?;
        let zero = vec![0.0; 2 * g.size()];
        Ok(Box::new(GearboxSystem::new(g, 0.0, &zero)))
    }
}

/// Whether the drive at this operating point is exactly periodic with its first mesh's period
/// `T` (`Ok`), so that the first mesh's stroboscopic map is a Poincaré map and shooting has true
/// fixed points; otherwise why not. Every other mesh's frequency and every excitation's must be
/// an integer multiple of `1/T` (to 1e-9), and there must be no unbalance (it turns at a shaft
/// speed, a sub-harmonic of a mesh frequency) and no rolling bearing (its cage and ball-pass
/// frequencies are not harmonics of a mesh frequency either).
pub fn exactly_periodic(gearbox: &Gearbox, model: &crate::model::Model) -> Result<(), String> {
    let Some(first) = gearbox.meshes.first() else { return Err("the drive has no mesh".into()) };
    let t = first.mesh.period();
    let harmonic = |f: f64| {
        let k = f * t;
        k.round() >= 1.0 && (k - k.round()).abs() <= 1e-9 * k.max(1.0)
    };
    let mut why = Vec::new();
    for (mc, m) in gearbox.meshes.iter().zip(&model.meshes).skip(1) {
        if !harmonic(1.0 / mc.mesh.period()) {
            why.push(format!(
                "mesh {} has {:.6} times the frequency of mesh {}, not an integer",
                m.name,
                t / mc.mesh.period(),
                model.meshes[0].name
            ));
        }
    }
    let driving = gearbox.omega0.abs();
    for (k, e) in model.excitations.iter().enumerate() {
        let f = e.frequency.angular_frequency(driving) / (2.0 * std::f64::consts::PI);
        if !harmonic(f) {
            let name = e.name.clone().unwrap_or_else(|| format!("#{}", k + 1));
            why.push(format!(
                "excitation {name} at {f:.6} Hz is not a harmonic of the mesh frequency {:.6} Hz",
                1.0 / t
            ));
        }
    }
    if !model.unbalances.is_empty() {
        why.push("unbalances turn at a shaft speed, a sub-harmonic of the mesh frequency".into());
    }
    let rolling: Vec<&str> = model
        .bearings
        .iter()
        .filter(|b| matches!(b.model, crate::model::BearingModel::Rolling(_)))
        .map(|b| b.name.as_str())
        .collect();
    if !rolling.is_empty() {
        why.push(format!(
            "rolling bearings {} have cage and ball-pass frequencies that are no harmonics of the mesh frequency",
            rolling.join(", ")
        ));
    }
    if why.is_empty() {
        Ok(())
    } else {
        Err(why.join("; "))
    }
}
