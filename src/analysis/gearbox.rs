//! The gearbox as a [`ForcedSystem`]: [`GearboxSystem`] already holds every mesh and rolling
//! element on one branch of its law between switches, so the default Jacobian-vector product
//! (central differences of `rhs_on_branch`) never mixes contact states, and its switching
//! functions (GD, GD + c, the elements' deflections) are the same continuous functions on
//! all branches, as the differenced saltation needs. The state is continuous through every
//! switch (no impact law), and Cai's stiffness jumps are time events (saltation = I).
//!
//! The excitation period is the first mesh's period, as in the sweeps. The gearbox is exactly
//! periodic with it only when every excitation is a harmonic of it (one mesh, or meshes with
//! commensurate periods whose common period is a multiple; no unbalance or cage rotation at
//! another frequency); otherwise the stroboscopic map of the first mesh is only an
//! approximation of a Poincaré map and shooting finds no true fixed point.

use super::ForcedSystem;
use crate::simulate::GearboxSystem;
use crate::sweep::at_rest;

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
}
