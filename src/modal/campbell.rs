//! Damped complex modes of a rotor on linear supports versus speed: the Campbell diagram.
//!
//! At each speed the quadratic eigenproblem `(λ² M + λ (B + ω₀ G) + K + K_c) v = 0` is solved
//! through its first-order state-space form `A = [[0, I], [−M⁻¹K, −M⁻¹(B + ω₀G)]]`. A complex
//! pair λ = σ ± iω_d gives the damped natural frequency ω_d/2π, the logarithmic decrement
//! δ = −2πσ/ω_d, and from the orbit of the lateral DOF the whirl direction relative to the spin.

use super::eigen::{generalized_symmetric_eigen, EigenError};
use crate::subsystem::Subsystem;
use faer::{c64, Mat};
use std::f64::consts::PI;

/// Sense of the orbit of a mode relative to the rotor's spin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Whirl {
    Forward,
    Backward,
    /// No lateral motion (torsional or axial mode), or an orbit that is a line.
    None,
}

impl Whirl {
    pub fn as_str(&self) -> &'static str {
        match self {
            Whirl::Forward => "forward",
            Whirl::Backward => "backward",
            Whirl::None => "none",
        }
    }
}

/// One damped mode at one speed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DampedMode {
    pub frequency_hz: f64,
    pub log_decrement: f64,
    pub whirl: Whirl,
}

/// Damped modes of a rotor at a list of speeds of the driving shaft.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CampbellDiagram {
    pub subsystem: String,
    pub speeds_rpm: Vec<f64>,
    /// `modes[i]`: the lowest damped modes at `speeds_rpm[i]`, ascending in frequency.
    pub modes: Vec<Vec<DampedMode>>,
}

impl CampbellDiagram {
    /// Speeds (rpm of the driving shaft) where a forward-whirl branch crosses the excitation
    /// line `f = order · (rotor speed in rev/s)`, by linear interpolation between sweep points.
    /// Branches are followed by their rank in frequency, so crossings of branches can hide one.
    pub fn critical_speeds_rpm(&self, order: f64, rotor_speed_ratio: f64) -> Vec<f64> {
        let mut out = Vec::new();
        let ranks = self.modes.iter().map(|m| m.len()).min().unwrap_or(0);
        for r in 0..ranks {
            for w in 1..self.speeds_rpm.len() {
                let (a, b) = (&self.modes[w - 1][r], &self.modes[w][r]);
                if a.whirl != Whirl::Forward || b.whirl != Whirl::Forward {
                    continue;
                }
                let line = |rpm: f64| order * rpm.abs() * rotor_speed_ratio.abs() / 60.0;
                let (s0, s1) = (self.speeds_rpm[w - 1], self.speeds_rpm[w]);
                let (g0, g1) = (a.frequency_hz - line(s0), b.frequency_hz - line(s1));
                if g0 > 0.0 && g1 <= 0.0 {
                    out.push(s0 + (s1 - s0) * g0 / (g0 - g1));
                }
            }
        }
        out.sort_by(f64::total_cmp);
        out
    }
}

/// Campbell diagram of one rotating subsystem. `spin` is the sense of the driving shaft about
/// +z (±1); `mode_count` damped modes are kept per speed.
///
/// The state-space matrix is formed in the subsystem's undamped modal coordinates `q = V x`
/// with the displacement part scaled by the modal frequencies, `z = [S x; ẋ]`, `S = Λ^{1/2}`:
/// `A = [[0, S], [−(Λ + Vᵀ K_c V) S⁻¹, −Vᵀ(B + ω₀G)V]]`. This is a similarity transform of
/// the physical state matrix (same eigenvalues), but its norm is √λ_max instead of λ_max, so
/// the eigenvalue round-off relative to the lowest modes drops from ε·λ_max/λ₁ to
/// ε·√(λ_max/λ₁): the difference between 3 and 11 correct digits for shafts with light,
/// stiff elements.
///
/// Rigid-body modes are deflated, not filtered. Their number comes from the undamped modal
/// basis (|λ| ≈ ε·λ₁ after the shift-inverted solve, ten orders of magnitude apart from
/// the elastic ones, see [`super::eigen`]). A rigid mode j has λ_j = 0, so unless a circulatory
/// stiffness acts on it the column of its displacement `z₁ⱼ` in A is zero: A is block
/// triangular with a 1×1 zero block, one exact root 0, and the displacement is removed from the
/// state (and recovered in mode shapes from `ẋⱼ = z₂ⱼ` as `xⱼ = z₂ⱼ/λ`). If in addition neither
/// damping nor the gyroscopic matrix acts on the rigid mode (axial translation and torsion of a
/// rotor on lateral bearings), its velocity is decoupled too and gives a second exact root 0;
/// it is removed as well. Left in, the two zeros form a Jordan block whose computed roots
/// scatter as √(ε‖A‖·ω₁) — 1e-4 rad/s for ordinary shafts — and came out as a spurious "mode"
/// at 0.00003–0.0001 Hz that no cut-off relative to ω₁ could separate reliably from the
/// physics. Whatever rigid velocities remain coupled (rigid damping, the nutation of a
/// free rotor's tilts) give genuine roots.
pub fn campbell_diagram(
    subsystem: &Subsystem,
    speeds_rpm: &[f64],
    spin: f64,
    mode_count: usize,
) -> Result<CampbellDiagram, EigenError> {
    let n = subsystem.dof_count();
    let label = &subsystem.name;
    let eig = generalized_symmetric_eigen(subsystem.stiffness.as_ref(), subsystem.mass.as_ref(), label)
        .map_err(|e| e.explained(subsystem.non_finite.as_ref()))?;
    let v = &eig.vectors;
    let rigid = eig.rigid_body_count;
    let modal_damping = v.transpose() * &subsystem.damping * v;
    let modal_gyroscopic = v.transpose() * &subsystem.gyroscopic * v;
    let modal_circulatory = subsystem.circulatory.as_ref().map(|c| v.transpose() * c * v);
    let mut base_damping = modal_damping;
    if let Some(ratios) = subsystem.modal_damping_ratios.as_ref().filter(|r| !r.is_empty()) {
        for i in rigid..n {
            let zeta = ratios[(i - rigid).min(ratios.len() - 1)];
            base_damping[(i, i)] += 2.0 * zeta * eig.eigenvalues[i].max(0.0).sqrt();
        }
    }
    let space = ModalStateSpace::new(&eig.eigenvalues, rigid, base_damping, modal_gyroscopic, modal_circulatory);

    let rotor_sense = (spin * subsystem.speed_ratio).signum();
    let pairs = |cx: usize, cy: usize| -> Vec<DofPair> {
        (0..subsystem.node_count()).map(|k| (subsystem.dof_index(k, cx), subsystem.dof_index(k, cy))).collect()
    };
    let lateral_pairs = pairs(0, 1);
    let tilt_pairs = pairs(3, 4);

    let mut all = Vec::with_capacity(speeds_rpm.len());
    let mut physical = vec![c64::new(0.0, 0.0); n];
    for &rpm in speeds_rpm {
        let omega0 = spin * rpm * 2.0 * PI / 60.0;
        let mut modes: Vec<(f64, DampedMode)> = Vec::new();
        for (root, modal) in space.roots(omega0, label)? {
            for (r, q) in physical.iter_mut().enumerate() {
                let mut acc = c64::new(0.0, 0.0);
                for (j, x) in modal.iter().enumerate() {
                    acc += *x * v[(r, j)];
                }
                *q = acc;
            }
            let whirl = whirl_of(|i| physical[i], &lateral_pairs, &tilt_pairs, n, rotor_sense);
            let mode =
                DampedMode { frequency_hz: root.im / (2.0 * PI), log_decrement: -2.0 * PI * root.re / root.im, whirl };
            modes.push((root.im, mode));
        }
        modes.sort_by(|x, y| x.0.total_cmp(&y.0));
        all.push(modes.into_iter().take(mode_count).map(|m| m.1).collect());
    }
    Ok(CampbellDiagram { subsystem: label.clone(), speeds_rpm: speeds_rpm.to_vec(), modes: all })
}

/// The first-order form of `q̈ + (B + ω₀G) q̇ + (Λ + C) q = 0` in undamped modal coordinates q
/// (mass-normalised: the modal mass is I), scaled and with its rigid roots deflated as
/// [`campbell_diagram`] describes; shared by the single-rotor Campbell diagram and the coupled
/// drive's (`crate::linear`).
#[derive(Debug, Clone)]
pub struct ModalStateSpace {
    n: usize,
    scale: Vec<f64>,
    modal_stiffness: Mat<f64>,
    base_damping: Mat<f64>,
    modal_gyroscopic: Mat<f64>,
    displacement_free: Vec<bool>,
    velocity_free: Vec<bool>,
    disp: Vec<usize>,
    vel: Vec<usize>,
    vel_pos: Vec<usize>,
}

impl ModalStateSpace {
    /// `eigenvalues`: λ = ω² ascending, the first `rigid` of them rigid-body modes (taken as
    /// exactly 0); `damping` B and `gyroscopic` G (per unit ω₀) in the same modal coordinates,
    /// `circulatory` C the skew-symmetric stiffness, if any.
    pub fn new(
        eigenvalues: &[f64],
        rigid: usize,
        damping: Mat<f64>,
        gyroscopic: Mat<f64>,
        circulatory: Option<Mat<f64>>,
    ) -> Self {
        let n = eigenvalues.len();
        // Rigid-body eigenvalues are round-off around zero: they are zero.
        let lambda: Vec<f64> =
            eigenvalues.iter().enumerate().map(|(i, l)| if i < rigid { 0.0 } else { l.max(0.0) }).collect();
        let lowest_elastic = lambda.get(rigid).copied().unwrap_or(1.0).max(f64::MIN_POSITIVE);
        // Any positive scale works for rigid-body modes that are kept (their Λ is zero); use the
        // lowest elastic one.
        let scale: Vec<f64> =
            (0..n).map(|i| if i < rigid { lowest_elastic.sqrt() } else { lambda[i].sqrt() }).collect();
        let mut modal_stiffness = circulatory.clone().unwrap_or_else(|| Mat::<f64>::zeros(n, n));
        for i in 0..n {
            modal_stiffness[(i, i)] += lambda[i];
        }
        // Which rigid modes act on nothing. A matrix that does not act on a rigid mode still shows
        // round-off in its column, ε times the products summed (≲ 1e-13 of its largest entry for
        // the sizes met here); 1e-10 of the largest entry is a thousand times above that and, for
        // a genuine action, far below anything that would move a root by a measurable amount.
        let negligible_column = |a: &Mat<f64>, j: usize| {
            let tolerance = 1e-10 * a.norm_max();
            (0..n).all(|r| a[(r, j)].abs() <= tolerance && a[(j, r)].abs() <= tolerance)
        };
        let displacement_free: Vec<bool> =
            (0..n).map(|j| j < rigid && circulatory.as_ref().is_none_or(|c| negligible_column(c, j))).collect();
        let velocity_free: Vec<bool> = (0..n)
            .map(|j| displacement_free[j] && negligible_column(&damping, j) && negligible_column(&gyroscopic, j))
            .collect();
        // State layout after deflation: kept displacements, then kept velocities.
        let disp: Vec<usize> = (0..n).filter(|&j| !displacement_free[j]).collect();
        let vel: Vec<usize> = (0..n).filter(|&j| !velocity_free[j]).collect();
        // Position of mode j's velocity in the reduced state (every kept displacement has one).
        let mut vel_pos = vec![usize::MAX; n];
        for (p, &j) in vel.iter().enumerate() {
            vel_pos[j] = disp.len() + p;
        }
        Self {
            n,
            scale,
            modal_stiffness,
            base_damping: damping,
            modal_gyroscopic: gyroscopic,
            displacement_free,
            velocity_free,
            disp,
            vel,
            vel_pos,
        }
    }

    /// The roots with positive imaginary part (one member of each complex pair; real roots carry
    /// no frequency) at driving speed ω₀ (rad/s, signed), each with its displacement shape in
    /// the modal coordinates q, unsorted. `label` names the problem in errors.
    pub fn roots(&self, omega0: f64, label: &str) -> Result<Vec<(c64, Vec<c64>)>, EigenError> {
        let (n, nd) = (self.n, self.disp.len());
        let size = nd + self.vel.len();
        let (disp, vel, vel_pos, scale) = (&self.disp, &self.vel, &self.vel_pos, &self.scale);
        let mut a = Mat::<f64>::zeros(size, size);
        for (p, &i) in disp.iter().enumerate() {
            a[(p, vel_pos[i])] = scale[i];
        }
        for (p, &i) in vel.iter().enumerate() {
            for (q, &j) in disp.iter().enumerate() {
                a[(nd + p, q)] = -self.modal_stiffness[(i, j)] / scale[j];
            }
            for (q, &j) in vel.iter().enumerate() {
                a[(nd + p, nd + q)] = -(self.base_damping[(i, j)] + omega0 * self.modal_gyroscopic[(i, j)]);
            }
        }
        // Roots that are real in exact arithmetic (overdamped modes, the zero of a rigid mode
        // with damping) come out of the real Schur form exactly real, unless two coincide; then
        // they may split into a complex pair, to first order in round-off: |Im| ≲ ε‖A‖ times the
        // conditioning of the pair. 1e3·ε·‖A‖_F (about 1e-7–1e-5 rad/s for shafts) keeps every
        // physical frequency (the lowest elastic one is ten orders of magnitude higher).
        let round_off = 1e3 * f64::EPSILON * a.norm_l2();
        if size == 0 {
            return Ok(Vec::new());
        }
        let evd = a.eigen().map_err(|_| EigenError::NoConvergence(label.to_string()))?;
        let s = evd.S().column_vector();
        let u = evd.U();
        let mut out = Vec::new();
        for k in 0..size {
            let root: c64 = s[k];
            if root.im <= round_off {
                continue;
            }
            // Back to modal displacements: x_j = z₁ⱼ/s_j, or z₂ⱼ/λ for a deflated rigid
            // displacement (ẋⱼ = z₂ⱼ), zero for a decoupled rigid mode.
            let mut modal = vec![c64::new(0.0, 0.0); n];
            for (j, x) in modal.iter_mut().enumerate() {
                if self.displacement_free[j] && !self.velocity_free[j] {
                    *x = u[(vel_pos[j], k)] / root;
                }
            }
            for (p, &j) in disp.iter().enumerate() {
                modal[j] = u[(p, k)] / scale[j];
            }
            out.push((root, modal));
        }
        Ok(out)
    }
}

/// Indices of the x and y components of one node (absent where a DOF is held fixed).
pub(crate) type DofPair = (Option<usize>, Option<usize>);

/// Orbit sense from the complex mode shape: for λ with positive imaginary part, a node orbit
/// `x = Re(u e^{iωt}), y = Re(v e^{iωt})` turns counter-clockwise (towards +z) when
/// `Im(conj(u) v) < 0`. Translations decide unless they are negligible (pure tilt), then tilts.
pub(crate) fn whirl_of(
    shape: impl Fn(usize) -> c64,
    lateral: &[DofPair],
    tilt: &[DofPair],
    n: usize,
    rotor_sense: f64,
) -> Whirl {
    let zero = c64::new(0.0, 0.0);
    let orbit = |pairs: &[DofPair]| {
        let (mut signed, mut size) = (0.0, 0.0);
        for &(ix, iy) in pairs {
            let (u, v) = (ix.map_or(zero, &shape), iy.map_or(zero, &shape));
            signed += (u.conj() * v).im;
            size += u.norm_sqr() + v.norm_sqr();
        }
        (signed, size)
    };
    let total: f64 = (0..n).map(|i| shape(i).norm_sqr()).sum();
    let (mut signed, mut size) = orbit(lateral);
    if size < 1e-6 * total {
        (signed, size) = orbit(tilt);
    }
    // A line orbit (|signed| ≪ size) or no lateral motion at all has no whirl sense.
    if size < 1e-3 * total || signed.abs() < 1e-3 * size {
        return Whirl::None;
    }
    let counter_clockwise = signed < 0.0;
    let sense = if rotor_sense == 0.0 { 1.0 } else { rotor_sense };
    if counter_clockwise == (sense > 0.0) {
        Whirl::Forward
    } else {
        Whirl::Backward
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::subsystem::disc::DiscInertia;
    use crate::subsystem::SubsystemBuilder;

    /// A free rigid disc: all six modes are rigid, so every displacement is deflated. The tilt
    /// velocities stay coupled through the gyroscopic matrix and give the nutation root
    /// λ = ±iΩ I_p/I_d (forward), exactly; the axial velocity, coupled only by a damper to the
    /// ground, gives the real root −c/m (no frequency); lateral translation and torsion act on
    /// nothing and are removed. At standstill nothing oscillates.
    #[test]
    fn rigid_modes_that_stay_coupled_keep_their_genuine_roots() {
        let disc = DiscInertia { mass: 20.0, polar_inertia: 0.4, diametral_inertia: 0.25 };
        let mut b = SubsystemBuilder::shaft("disc", [0.0, 0.0], &[0.0], 1.0);
        b.add_disc(0, &disc);
        b.add_ground_spring(0, [0.0; 6], [0.0, 0.0, 50.0, 0.0, 0.0, 0.0]);
        let s = b.build();
        let diagram = campbell_diagram(&s, &[0.0, 3000.0], 1.0, 6).unwrap();
        assert!(diagram.modes[0].is_empty(), "{:?}", diagram.modes[0]);
        let omega = 3000.0 * 2.0 * PI / 60.0;
        let nutation_hz = omega * disc.polar_inertia / disc.diametral_inertia / (2.0 * PI);
        let modes = &diagram.modes[1];
        assert_eq!(modes.len(), 1, "{modes:?}");
        // A 4×4 eigenproblem with entries of order Ω I_p/I_d: round-off 1e-15 relative.
        assert!((modes[0].frequency_hz - nutation_hz).abs() < 1e-12 * nutation_hz, "{modes:?} vs {nutation_hz}");
        assert!(modes[0].log_decrement.abs() < 1e-12);
        assert_eq!(modes[0].whirl, Whirl::Forward);
    }
}
