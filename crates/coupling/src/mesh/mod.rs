//! Gear mesh coupling (SPEC §5; seed eq. (5)–(11)).
//!
//! * [`geometry`]: involute data of the pair, contact ratios, and for the front and the back
//!   flanks the normal and the 6-vectors δ_i, δ_j ([`MeshGeometry`], [`Flank`]).
//! * [`stiffness`]: k_z(t), constant or Cai's parabola per tooth pair, with its jump instants
//!   ([`MeshStiffness`]).
//! * [`transmission_error`]: Δ(t) ([`TransmissionError`]).
//! * [`force_law`]: the backlash law: two unilateral contacts (front, back) with their
//!   switching functions, and its torsional reduction with three regimes ([`BacklashLaw`]).
//!
//! [`GearMesh`] joins them into the one mesh object that the right-hand side, the static
//! solver and the plots share.

pub mod force_law;
pub mod geometry;
pub mod stiffness;
pub mod transmission_error;

use crate::error::CouplingError;
pub use force_law::{BacklashLaw, Contact, DampingMode, FlankForces, MeshRegime};
pub use geometry::{
    inverse_involute, involute, Flank, FlankGeometry, ForceArm, GearToothing, Hand, MeshGeometry, MeshGeometryData,
    MeshNodalForces, SplitMeshForces,
};
pub use stiffness::{
    cai_mean_stiffness, cai_pair_stiffness, cai_single_pair_stiffness, MeshStiffness, PairSet, StiffnessLaw,
    StiffnessValue, CAI_MEAN_FACTOR,
};
pub use transmission_error::{Harmonic, TransmissionError};

/// The dynamic data of a mesh (everything but the geometry), plain numbers, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshDynamicsData {
    /// Time dependence of the stiffness.
    pub stiffness_law: StiffnessLaw,
    /// k_m or the mean stiffness, N/m.
    pub stiffness: StiffnessValue,
    /// Phase φ between the stiffness and the transmission error, rad of the mesh cycle (pairs
    /// enter at `(p + φ/2π) T`).
    pub stiffness_phase: f64,
    /// Backlash c ≥ 0, m.
    pub backlash: f64,
    /// Mesh damping b ≥ 0, N s/m.
    pub damping: f64,
    /// When the damping acts.
    pub damping_mode: DampingMode,
    /// Harmonics k = 1, 2, … of the transmission error.
    pub transmission_error: Vec<Harmonic>,
}

/// Everything that one evaluation of the mesh law produces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshEvaluation {
    /// GD = d − Δ(t), m.
    pub gearing_deformation: f64,
    /// dGD/dt = ḋ − Δ̇(t), m/s.
    pub gearing_deformation_rate: f64,
    /// k_z(t), N/m.
    pub stiffness: f64,
    /// The regime the force was evaluated in.
    pub regime: MeshRegime,
    /// Normal force F, N (positive pushes the driven gear along n).
    pub force: f64,
}

/// Everything that one evaluation of the two-contact mesh law produces
/// ([`GearMesh::evaluate_flanks`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlankEvaluation {
    /// Front gearing deformation GD = d − Δ(t), m.
    pub gearing_deformation: f64,
    /// dGD/dt = ḋ − Δ̇(t), m/s.
    pub gearing_deformation_rate: f64,
    /// Back gearing deformation GD_b = d_b + Δ(t), m (back contact from GD_b ≥ c).
    pub back_gearing_deformation: f64,
    /// dGD_b/dt = ḋ_b + Δ̇(t), m/s.
    pub back_gearing_deformation_rate: f64,
    /// k_z(t), N/m.
    pub stiffness: f64,
    /// The contact state the forces were evaluated in.
    pub contact: Contact,
    /// `contact.regime()`.
    pub regime: MeshRegime,
    /// Front force F along n, N (positive pushes the driven gear along n; the free-flight
    /// damping when it acts always).
    pub force: f64,
    /// Back force F_b along n_b, N (positive pushes the driven gear along n_b).
    pub back_force: f64,
}

/// One gear mesh: geometry, stiffness, transmission error and backlash law, for one driving
/// speed.
///
/// # Use in the condensed model (seed eq. (6), (14))
///
/// With `g = [δ_i; −δ_j] = ∂d/∂q` (so `d = gᵀq`), the nodal forces are `f = −g F`, and
/// `F = k̄ d + b ḋ − (k̄ Δ + b Δ̇) + f_corr` splits into
/// * `K_G = k̄ g gᵀ`, `B_G = b g gᵀ` in the linear operator (k̄ = [`Self::mean_stiffness`]),
/// * the kinematic excitation `f_G(t) = g·(k̄Δ + bΔ̇)` on the right ([`Self::linear_excitation`]),
/// * the correction `−g·f_corr` on the right ([`Self::correction`]), zero in normal mesh with
///   constant stiffness.
///
/// The paper's (7) puts `k_z(t)Δ` instead of `k̄Δ` into f_G; the sum is the same force law.
///
/// With the back flanks ([`Self::evaluate_flanks`]) the linear part stays along the front `g`,
/// and the correction is `−g·(F − k̄·GD − b·dGD/dt) − g_b·F_b` with `g_b = [δ_b,i; −δ_b,j]`
/// ([`Self::flank_corrections`]).
#[derive(Debug, Clone, PartialEq)]
pub struct GearMesh {
    geometry: MeshGeometry,
    stiffness: MeshStiffness,
    transmission_error: TransmissionError,
    law: BacklashLaw,
}

impl GearMesh {
    /// Builds the mesh for the driving gear's speed `driving_speed` (rad/s, signed or not;
    /// only |ω| sets the mesh period T = 2π/(z_i|ω|), eq. (10)). The stiffness uses the
    /// geometry's total contact ratio ε_γ.
    pub fn new(geometry: MeshGeometry, data: &MeshDynamicsData, driving_speed: f64) -> Result<Self, CouplingError> {
        let period = mesh_period_checked(&geometry, driving_speed)?;
        let stiffness = MeshStiffness::new(
            data.stiffness_law,
            data.stiffness,
            geometry.total_contact_ratio(),
            period,
            data.stiffness_phase,
        )?;
        let transmission_error = TransmissionError::new(&data.transmission_error, period)?;
        let law = BacklashLaw::new(data.backlash, data.damping, data.damping_mode)?;
        Ok(GearMesh { geometry, stiffness, transmission_error, law })
    }

    /// Sets a new driving speed (rad/s) without allocating: the mesh period of the stiffness and
    /// of the transmission error follows.
    pub fn set_driving_speed(&mut self, driving_speed: f64) -> Result<(), CouplingError> {
        let period = mesh_period_checked(&self.geometry, driving_speed)?;
        self.stiffness.set_period(period)?;
        self.transmission_error.set_period(period)
    }

    /// The geometry (δ_i, δ_j, contact ratios, …).
    pub fn geometry(&self) -> &MeshGeometry {
        &self.geometry
    }

    /// The stiffness law.
    pub fn stiffness(&self) -> &MeshStiffness {
        &self.stiffness
    }

    /// The transmission error.
    pub fn transmission_error(&self) -> &TransmissionError {
        &self.transmission_error
    }

    /// Mutable transmission error (its amplitude scale in a transmission-error sweep).
    pub fn transmission_error_mut(&mut self) -> &mut TransmissionError {
        &mut self.transmission_error
    }

    /// The backlash law.
    pub fn law(&self) -> &BacklashLaw {
        &self.law
    }

    /// Mutable backlash law (damping sweeps).
    pub fn law_mut(&mut self) -> &mut BacklashLaw {
        &mut self.law
    }

    /// Mesh period T, s.
    pub fn period(&self) -> f64 {
        self.stiffness.period()
    }

    /// k̄, N/m: the stiffness of the linearised K_G.
    pub fn mean_stiffness(&self) -> f64 {
        self.stiffness.mean_stiffness()
    }

    /// `(GD, dGD/dt)` = `(d − Δ(t), ḋ − Δ̇(t))` from the deformation d and its rate.
    #[inline]
    pub fn gearing_deformation(&self, t: f64, deformation: f64, deformation_rate: f64) -> (f64, f64) {
        let (te, te_rate) = self.transmission_error.value_and_rate(t);
        (deformation - te, deformation_rate - te_rate)
    }

    /// The mesh law at t with the regime taken from GD and the stiffness from the pairs in mesh
    /// at t: the torsional reduction, all along the front normal ([`force_law`] docs).
    #[inline]
    pub fn evaluate(&self, t: f64, deformation: f64, deformation_rate: f64) -> MeshEvaluation {
        let (gd, rate) = self.gearing_deformation(t, deformation, deformation_rate);
        self.law_at(self.law.regime(gd), self.stiffness.pairs_at(t), t, gd, rate)
    }

    /// The torsional mesh law on a fixed branch: the given regime and pair set (as the
    /// integrator holds them within one step, between located switches and scheduled jumps).
    #[inline]
    pub fn evaluate_branch(
        &self,
        regime: MeshRegime,
        pairs: PairSet,
        t: f64,
        deformation: f64,
        deformation_rate: f64,
    ) -> MeshEvaluation {
        let (gd, rate) = self.gearing_deformation(t, deformation, deformation_rate);
        self.law_at(regime, pairs, t, gd, rate)
    }

    #[inline]
    fn law_at(&self, regime: MeshRegime, pairs: PairSet, t: f64, gd: f64, rate: f64) -> MeshEvaluation {
        let k = self.stiffness.stiffness_of(pairs, t);
        MeshEvaluation {
            gearing_deformation: gd,
            gearing_deformation_rate: rate,
            stiffness: k,
            regime,
            force: self.law.force(regime, k, gd, rate),
        }
    }

    /// `(GD_b, dGD_b/dt)` = `(d_b + Δ(t), ḋ_b + Δ̇(t))` from the back approach d_b and its
    /// rate: the transmission error that opens the front gap closes the back gap
    /// ([`force_law`] docs).
    #[inline]
    pub fn back_gearing_deformation(&self, t: f64, back_deformation: f64, back_deformation_rate: f64) -> (f64, f64) {
        let (te, te_rate) = self.transmission_error.value_and_rate(t);
        (back_deformation + te, back_deformation_rate + te_rate)
    }

    /// The two-contact mesh law at t, with the contact state taken from GD and GD_b and the
    /// stiffness from the pairs in mesh at t; `deformation` is the front approach d, and
    /// `back_deformation` the back approach d_b ([`MeshGeometry::deformation_on`]).
    #[inline]
    pub fn evaluate_flanks(
        &self,
        t: f64,
        deformation: f64,
        deformation_rate: f64,
        back_deformation: f64,
        back_deformation_rate: f64,
    ) -> FlankEvaluation {
        let (te, te_rate) = self.transmission_error.value_and_rate(t);
        let (gd, rate) = (deformation - te, deformation_rate - te_rate);
        let (gd_b, rate_b) = (back_deformation + te, back_deformation_rate + te_rate);
        self.flank_law_at(self.law.contact(gd, gd_b), self.stiffness.pairs_at(t), t, [gd, rate, gd_b, rate_b])
    }

    /// The two-contact mesh law on a fixed branch: the given contact state and pair set (as
    /// the integrator holds them within one step).
    // The four kinematic scalars stay separate arguments, as the right-hand side computes them.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn evaluate_flanks_on(
        &self,
        contact: Contact,
        pairs: PairSet,
        t: f64,
        deformation: f64,
        deformation_rate: f64,
        back_deformation: f64,
        back_deformation_rate: f64,
    ) -> FlankEvaluation {
        let (te, te_rate) = self.transmission_error.value_and_rate(t);
        let (gd, rate) = (deformation - te, deformation_rate - te_rate);
        let (gd_b, rate_b) = (back_deformation + te, back_deformation_rate + te_rate);
        self.flank_law_at(contact, pairs, t, [gd, rate, gd_b, rate_b])
    }

    /// `[GD, dGD/dt, GD_b, dGD_b/dt]` → evaluation.
    #[inline]
    fn flank_law_at(&self, contact: Contact, pairs: PairSet, t: f64, g: [f64; 4]) -> FlankEvaluation {
        let k = self.stiffness.stiffness_of(pairs, t);
        let forces = self.law.flank_forces(contact, k, g[0], g[1], g[2], g[3]);
        FlankEvaluation {
            gearing_deformation: g[0],
            gearing_deformation_rate: g[1],
            back_gearing_deformation: g[2],
            back_gearing_deformation_rate: g[3],
            stiffness: k,
            contact,
            regime: contact.regime(),
            force: forces.front,
            back_force: forces.back,
        }
    }

    /// `[GD, c − GD_b]`, see [`BacklashLaw::flank_switching_functions`].
    #[inline]
    pub fn flank_switching_functions(&self, gearing_deformation: f64, back_gearing_deformation: f64) -> [f64; 2] {
        self.law.flank_switching_functions(gearing_deformation, back_gearing_deformation)
    }

    /// The correction of seed eq. (6) for the two-contact law, N: `front = F − k̄·GD − b·dGD/dt`
    /// along n (what the linear operator `k̄ g gᵀ`, `b g gᵀ` and the excitation do not
    /// represent) and `back = F_b` along n_b (the linear operator has no back-flank part).
    #[inline]
    pub fn flank_corrections(&self, evaluation: &FlankEvaluation) -> FlankForces {
        FlankForces {
            front: evaluation.force
                - (self.mean_stiffness() * evaluation.gearing_deformation
                    + self.law.damping() * evaluation.gearing_deformation_rate),
            back: evaluation.back_force,
        }
    }

    /// `f_corr = F − k̄·GD − b·dGD/dt` of an evaluation, N (seed eq. (6)), torsional reduction.
    #[inline]
    pub fn correction(&self, evaluation: &MeshEvaluation) -> f64 {
        evaluation.force
            - (self.mean_stiffness() * evaluation.gearing_deformation
                + self.law.damping() * evaluation.gearing_deformation_rate)
    }

    /// `k̄·Δ(t) + b·Δ̇(t)`, N: the kinematic excitation of the linearised mesh (eq. (7) with the
    /// mean stiffness).
    #[inline]
    pub fn linear_excitation(&self, t: f64) -> f64 {
        let (te, te_rate) = self.transmission_error.value_and_rate(t);
        self.mean_stiffness() * te + self.law.damping() * te_rate
    }

    /// `[GD, GD + c]` of the torsional reduction, see [`BacklashLaw::switching_functions`].
    #[inline]
    pub fn switching_functions(&self, gearing_deformation: f64) -> [f64; 2] {
        self.law.switching_functions(gearing_deformation)
    }

    /// The next instant after t at which k_z jumps (a step boundary), s.
    #[inline]
    pub fn next_jump_after(&self, t: f64) -> f64 {
        self.stiffness.next_jump_after(t)
    }
}

fn mesh_period_checked(geometry: &MeshGeometry, driving_speed: f64) -> Result<f64, CouplingError> {
    if !(driving_speed.is_finite() && driving_speed != 0.0) {
        return Err(CouplingError::InvalidParameter {
            name: "driving_speed",
            value: driving_speed,
            expected: "a finite non-zero speed in rad/s",
        });
    }
    Ok(geometry.mesh_period(driving_speed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn dynamics(law: StiffnessLaw, mode: DampingMode) -> MeshDynamicsData {
        MeshDynamicsData {
            stiffness_law: law,
            stiffness: StiffnessValue::Mean(5e8),
            stiffness_phase: 0.0,
            backlash: 12e-6,
            damping: 1.63e3,
            damping_mode: mode,
            transmission_error: vec![
                Harmonic { amplitude: 5e-6, phase: 0.0 },
                Harmonic { amplitude: 2.5e-6, phase: 0.0 },
                Harmonic { amplitude: 1.66e-6, phase: 0.0 },
            ],
        }
    }

    fn mesh(law: StiffnessLaw, mode: DampingMode) -> GearMesh {
        let mut data = MeshGeometryData {
            driving: GearToothing::standard(23, 0.04),
            driven: GearToothing::standard(57, 0.04),
            normal_module: 0.003,
            normal_pressure_angle: 20f64.to_radians(),
            helix_angle: 0.0,
            driving_hand: Hand::Right,
            centre_distance: 0.0,
            centre_line_angle: 0.0,
            spin: 1.0,
            force_arm: ForceArm::PitchPoint,
        };
        data.centre_distance = data.zero_backlash_centre_distance().unwrap();
        let geometry = MeshGeometry::new(&data).unwrap();
        GearMesh::new(geometry, &dynamics(law, mode), 2.0 * PI * 2300.0 / 60.0).unwrap()
    }

    #[test]
    fn linear_part_plus_correction_is_the_force_law() {
        for law in [StiffnessLaw::Constant, StiffnessLaw::Cai] {
            for mode in [DampingMode::Always, DampingMode::Contact] {
                let m = mesh(law, mode);
                for step in 0..300 {
                    let t = step as f64 * 0.037 * m.period();
                    let d = 20e-6 * (step as f64 * 0.31).sin();
                    let v = 0.05 * (step as f64 * 0.17).cos();
                    let e = m.evaluate(t, d, v);
                    let k_mean = m.mean_stiffness();
                    let b = m.law().damping();
                    let total = k_mean * d + b * v - m.linear_excitation(t) + m.correction(&e);
                    // All terms are O(1e4 N) sums of doubles: 1e-9 N is ~1e-13 relative.
                    assert!((total - e.force).abs() < 1e-9 * e.force.abs().max(1.0), "step {step}");
                }
            }
        }
    }

    #[test]
    fn constant_stiffness_in_normal_mesh_needs_no_correction() {
        let m = mesh(StiffnessLaw::Constant, DampingMode::Always);
        let e = m.evaluate(1e-4, 40e-6, 0.0);
        assert_eq!(e.regime, MeshRegime::Normal);
        assert!(m.correction(&e).abs() < 1e-9);
    }

    #[test]
    fn speed_change_rescales_both_periods() {
        let mut m = mesh(StiffnessLaw::Cai, DampingMode::Always);
        let t0 = m.period();
        m.set_driving_speed(2.0 * PI * 1150.0 / 60.0).unwrap();
        assert!((m.period() - 2.0 * t0).abs() < 1e-15);
        assert_eq!(m.transmission_error().period(), m.period());
        assert!(m.set_driving_speed(0.0).is_err());
    }

    #[test]
    fn evaluation_on_a_fixed_branch_is_smooth_across_a_jump() {
        let m = mesh(StiffnessLaw::Cai, DampingMode::Always);
        let jump = m.next_jump_after(0.1 * m.period());
        let pairs = m.stiffness().pairs_at(0.5 * (0.1 * m.period() + jump));
        let at = m.evaluate_branch(MeshRegime::Normal, pairs, jump, 30e-6, 0.0);
        let before = m.evaluate_branch(MeshRegime::Normal, pairs, jump * (1.0 - 1e-12), 30e-6, 0.0);
        assert!((at.stiffness - before.stiffness).abs() < 1e-6 * at.stiffness);
        // The right-continuous evaluation at the jump is a different branch.
        assert!((m.evaluate(jump, 30e-6, 0.0).stiffness - at.stiffness).abs() > 0.1 * at.stiffness);
    }

    /// Meshes over all geometry cases (spin, γ, helix, arm), stiffness laws and damping modes.
    fn flank_meshes() -> Vec<GearMesh> {
        let mut out = Vec::new();
        for g in geometry::tests::cases() {
            for law in [StiffnessLaw::Constant, StiffnessLaw::Cai] {
                for mode in [DampingMode::Always, DampingMode::Contact] {
                    out.push(GearMesh::new(g.clone(), &dynamics(law, mode), 2.0 * PI * 2300.0 / 60.0).unwrap());
                }
            }
        }
        out
    }

    fn rotation(rz: f64) -> [f64; 6] {
        [0.0, 0.0, 0.0, 0.0, 0.0, rz]
    }

    /// Node rotations (rz only) whose front gearing deformation at t is `target`, with an
    /// arbitrary driven-gear rotation `rz_j`.
    fn torsion_for(m: &GearMesh, t: f64, target: f64, rz_j: f64) -> ([f64; 6], [f64; 6]) {
        let g = m.geometry();
        let (te, _) = m.transmission_error().value_and_rate(t);
        let rz_i = (target + te + g.delta_driven()[5] * rz_j) / g.delta_driving()[5];
        (rotation(rz_i), rotation(rz_j))
    }

    #[test]
    fn flank_law_in_pure_torsion_reproduces_the_torsional_law() {
        // GD values well inside each regime (c = 12 µm), so that round-off of d_b = −d cannot
        // move a sample across a switch.
        let targets = [6e-6, -4e-6, -9e-6, -20e-6];
        for m in flank_meshes() {
            let g = m.geometry();
            for (step, &target) in targets.iter().cycle().take(24).enumerate() {
                let t = step as f64 * 0.173 * m.period();
                let rz_j = 3e-4 * (step as f64 * 0.7).sin();
                let (q_i, q_j) = torsion_for(&m, t, target, rz_j);
                let (v_i, v_j) = (rotation(0.4 * (step as f64).cos()), rotation(-0.2 * (step as f64 * 1.3).sin()));
                let (d, v) = (g.deformation(&q_i, &q_j), g.deformation(&v_i, &v_j));
                let (d_b, v_b) = (g.deformation_on(Flank::Back, &q_i, &q_j), g.deformation_on(Flank::Back, &v_i, &v_j));
                let today = m.evaluate(t, d, v);
                let flank = m.evaluate_flanks(t, d, v, d_b, v_b);
                assert_eq!(flank.regime, today.regime, "step {step}");
                assert_eq!(flank.contact, Contact::from(today.regime));
                assert_eq!(flank.stiffness, today.stiffness);
                // Round-off scale of the kinematics: |d| + |Δ| + c (m) and |ḋ| + |Δ̇| (m/s);
                // d_b = −d holds to ~1e-16 of |d| and GD_b = −GD to ~1e-16 of |d| + |Δ|, so
                // 1e-13 of the scale (times k or b for forces) is ample and still far below any
                // sign or formula error (which would be O(scale)).
                let (te, te_rate) = m.transmission_error().value_and_rate(t);
                let length = d.abs() + te.abs() + m.law().backlash();
                let speed = v.abs() + te_rate.abs();
                let force_scale = today.stiffness * length + m.law().damping() * speed;
                assert!((flank.back_gearing_deformation + flank.gearing_deformation).abs() < 1e-13 * length);
                assert!((flank.back_gearing_deformation_rate + flank.gearing_deformation_rate).abs() < 1e-13 * speed);
                // Along n: the front force, minus the back force (n_b's torsional part is −n's).
                let along_n = flank.force - flank.back_force;
                assert!(
                    (along_n - today.force).abs() < 1e-13 * force_scale,
                    "step {step}: {along_n} vs {}",
                    today.force
                );
                match today.regime {
                    MeshRegime::Inverse => assert_eq!(flank.force, 0.0),
                    _ => assert_eq!(flank.back_force, 0.0),
                }
                // Every branch, held fixed, against the torsional branch.
                for r in [MeshRegime::Normal, MeshRegime::Interruption, MeshRegime::Inverse] {
                    let pairs = m.stiffness().pairs_at(t);
                    let a = m.evaluate_branch(r, pairs, t, d, v);
                    let b = m.evaluate_flanks_on(Contact::from(r), pairs, t, d, v, d_b, v_b);
                    assert!((b.force - b.back_force - a.force).abs() < 1e-13 * force_scale, "{r:?} step {step}");
                    // The nodal moments about z are today's, on both gears.
                    let today_f = g.nodal_forces(a.force);
                    let front_f = g.nodal_forces(b.force);
                    let back_f = g.nodal_forces_on(Flank::Back, b.back_force);
                    let rb = g.base_radii();
                    for (k, (x, y, z)) in [
                        (0, (today_f.driving[5], front_f.driving[5], back_f.driving[5])),
                        (1, (today_f.driven[5], front_f.driven[5], back_f.driven[5])),
                    ] {
                        assert!((y + z - x).abs() < 1e-13 * force_scale * rb[k], "{r:?} moment {k}");
                    }
                }
                assert_eq!(
                    m.flank_switching_functions(flank.gearing_deformation, flank.back_gearing_deformation)[0],
                    m.switching_functions(today.gearing_deformation)[0]
                );
                let sw_b = m.flank_switching_functions(flank.gearing_deformation, flank.back_gearing_deformation)[1];
                assert!((sw_b - m.switching_functions(today.gearing_deformation)[1]).abs() < 1e-13 * length);
            }
        }
    }

    #[test]
    fn linear_part_plus_flank_corrections_is_the_two_contact_law() {
        // A general motion (all DOFs), so that the back force does not lie along n.
        let q_i = [1e-6, -2e-6, 3e-7, 1e-5, -2e-5, 4e-4];
        let q_j = [-4e-7, 7e-7, -1e-7, 3e-6, 8e-6, -1.5e-4];
        let (v_i, v_j) = ([0.01, 0.0, -0.02, 0.1, 0.0, 0.3], [0.0, 0.01, 0.0, 0.0, -0.1, -0.2]);
        for m in flank_meshes() {
            let g = m.geometry();
            for &scale in &[1.0, -0.3, -2.0] {
                let q_i: [f64; 6] = std::array::from_fn(|k| scale * q_i[k]);
                let (d, v) = (g.deformation(&q_i, &q_j), g.deformation(&v_i, &v_j));
                let (d_b, v_b) = (g.deformation_on(Flank::Back, &q_i, &q_j), g.deformation_on(Flank::Back, &v_i, &v_j));
                let t = 0.31 * m.period();
                let e = m.evaluate_flanks(t, d, v, d_b, v_b);
                let total = [g.nodal_forces(e.force), g.nodal_forces_on(Flank::Back, e.back_force)];
                let linear = g.nodal_forces(m.mean_stiffness() * d + m.law().damping() * v - m.linear_excitation(t));
                let c = m.flank_corrections(&e);
                let corr = [g.nodal_forces(c.front), g.nodal_forces_on(Flank::Back, c.back)];
                // Forces of O(1e4 N) and moments of O(1e3 N m): 1e-8 is ~1e-12 relative.
                for k in 0..6 {
                    let sum = linear.driving[k] + corr[0].driving[k] + corr[1].driving[k];
                    assert!((sum - total[0].driving[k] - total[1].driving[k]).abs() < 1e-8);
                    let sum = linear.driven[k] + corr[0].driven[k] + corr[1].driven[k];
                    assert!((sum - total[0].driven[k] - total[1].driven[k]).abs() < 1e-8);
                }
            }
        }
    }

    #[test]
    fn flank_evaluation_takes_its_contact_from_the_switching_functions() {
        for m in flank_meshes() {
            let t = 0.2 * m.period();
            let (te, _) = m.transmission_error().value_and_rate(t);
            let c = m.law().backlash();
            // (GD, GD_b) in each of the four states: front only, none, back only, both.
            for (gd, gd_b) in [(5e-6, -5e-6), (-3e-6, 3e-6), (-20e-6, c + 8e-6), (2e-6, c + 1e-6)] {
                let e = m.evaluate_flanks(t, gd + te, 0.01, gd_b - te, -0.01);
                // (GD ± Δ) ∓ Δ round-trips to a few ulps of |GD| + |Δ| ≲ 4e-5 m (ulp ~7e-21 m).
                assert!(
                    (e.gearing_deformation - gd).abs() < 1e-20 && (e.back_gearing_deformation - gd_b).abs() < 1e-20
                );
                let sw = m.flank_switching_functions(e.gearing_deformation, e.back_gearing_deformation);
                assert_eq!(e.contact, Contact::from_switching_functions(sw));
                assert_eq!(e.contact, Contact { front: gd > 0.0, back: gd_b >= c });
                assert_eq!(e.regime, e.contact.regime());
                let fixed =
                    m.evaluate_flanks_on(e.contact, m.stiffness().pairs_at(t), t, gd + te, 0.01, gd_b - te, -0.01);
                assert_eq!(fixed, e);
                assert_eq!(
                    m.back_gearing_deformation(t, gd_b - te, -0.01),
                    (e.back_gearing_deformation, e.back_gearing_deformation_rate)
                );
                // Contact forces are compressive where in contact, away from the switches.
                if e.contact.back {
                    assert!(e.back_force > 0.0);
                }
            }
        }
    }
}
