//! Gear-pair geometry and the kinematics of the mesh coupling (SPEC §5, seed eq. (5), (8)).
//!
//! Everything here is computed once, in [`MeshGeometry::new`]: the involute data of the pair
//! (base radii, working pressure angle, contact ratios) and, for each of the two pairs of flanks
//! that can touch ([`Flank`]), the two 6-vectors `δ_i`, `δ_j` that map the node coordinates of
//! the driving gear `i` and the driven gear `j` to the approach of those flanks along their
//! normal,
//!
//! ```text
//! d = δ_iᵀ q_i − δ_jᵀ q_j        (positive = flanks compressed)
//! ```
//!
//! and, by virtual work (`F δd = fᵀ δq`), a contact force `F ≥ 0` back to nodal forces
//! `f_i = −δ_i F`, `f_j = +δ_j F`. The right-hand side, the static solver and the plots all read
//! these vectors from the same [`MeshGeometry`]. The front (driving) flanks carry the load in
//! normal mesh; the back flanks touch in inverse mesh, after the backlash is used up. Both are
//! needed because the two contacts push along different lines: an inverse-mesh force along the
//! front normal would pull the gears together, by `2F sin α_w cos β_b` wrong in the radial
//! direction, and load the bearings and the housing with the wrong sign.
//!
//! # Front line of action (derived again, see the tests)
//!
//! The driving gear `i` sits at the origin of its transverse plane, the driven gear `j` at
//! `a·ê`, `ê = (cos γ, sin γ, 0)`; `i` spins with sense `s = ±1` about `+z`. The tooth force on the
//! driven gear acts along the line of action
//!
//! ```text
//! t = s·(−sin(γ − s·α_w), cos(γ − s·α_w), 0),     n = cos β_b · t + h · sin β_b · ẑ.
//! ```
//!
//! Its tangential part `s·(ẑ × ê)·cos α_w` drives `j` against `i`'s rotation and its radial part
//! `+sin α_w·ê` points from `i` to `j`: the mesh **pushes the gears apart** (the separating force
//! `F_t tan α_w`). This is the line SPEC §5 prints; its mirror `γ + s·α_w` is the back flanks'
//! (below). The invariants of SPEC §5 hold for either line because they only involve base radii,
//! so they cannot tell the two apart; the separating-force test does.
//!
//! The axial sign is `h = −s·hand` with `hand = +1` for a right-hand **driving** gear (the driven
//! gear of an external pair has the opposite hand). Derivation: the flank contains its tooth
//! line, which on the working pitch cylinder at the pitch point runs along
//! `τ = hand·sin β_w (ẑ × ê) + cos β_w ẑ` (a right-hand helix turns in the positive sense as it
//! advances along `+z`; `tan β_w = tan β_b / cos α_w`), and the driven gear's tooth line of
//! opposite hand at the same point runs along the same `τ`. The flank normal is perpendicular to
//! it: `n·τ = 0` gives `h sin β_b cos β_w = −hand · (t·(ẑ × ê)) · cos β_b sin β_w`, and with
//! `t·(ẑ × ê) = s cos α_w` this is `h = −s·hand`: the axial part has the opposite sign of the
//! tangential part (times the hand). Reversing the spin loads the other flank and reverses the
//! whole normal (transverse *and* axial). The reaction on the driver follows the right-hand
//! rule: curl the fingers of the driver's hand in its sense of rotation, the thumb gives the
//! driver's thrust.
//!
//! # Back flanks (inverse mesh)
//!
//! The back flanks touch along the other inner tangent of the base circles, the mirror of `t`
//! about the centre line (radial part kept, tangential part reversed):
//!
//! ```text
//! t_b = s·(sin(γ + s·α_w), −cos(γ + s·α_w), 0) = 2(t·ê)ê − t,     n_b = cos β_b · t_b + h_b · sin β_b · ẑ.
//! ```
//!
//! Its radial part is again `+sin α_w·ê`: a back-flank contact also **pushes the gears apart**,
//! while its tangential part `−s·(ẑ × ê)·cos α_w` now drives the driver (the driven gear
//! overruns). Both inner tangents pass through the pitch point `C = r_wi·ê`, so the pitch-point
//! arms below are the same for both flanks. The back flank contains the same tooth line `τ` (it
//! is the other side of the same helical tooth), so `n_b·τ = 0` with `t_b·(ẑ × ê) = −s cos α_w`
//! gives `h_b = +s·hand = −h`: for the same sense of the force the back flank's thrust is
//! opposite to the front flank's.
//!
//! The back approach `d_b = δ_b,iᵀ q_i − δ_b,jᵀ q_j` with `δ_b = [n_b; ρ_b × n_b]` is positive
//! when the back flanks move towards each other (`n_b` points from the driver's back flank into
//! the driven gear's). The `rz` entries are `δ_b,i[5] = −s r_bi cos β_b = −δ_i[5]` and
//! `δ_b,j[5] = −δ_j[5]`, so a pure torsional motion gives `d_b = −d`: closing the front gap by a
//! rotation opens the back gap by as much. A translation of the driven gear along `ê` (a larger
//! centre distance) gives `d = d_b = −Δa sin α_w cos β_b`: it opens both gaps, the normal
//! backlash grows by `2Δa sin α_w cos β_b` (`2Δa sin α_w` for spur gears, the textbook
//! `j_bn`).
//!
//! # Arms of the contact force
//!
//! The moment of the normal force about each gear centre is `ρ × n F`. Two choices of the
//! contact point are offered ([`ForceArm`]); they give identical `δ` for spur gears and differ
//! only in the tilting moments of the helical axial force:
//! * [`ForceArm::PitchPoint`] (default, SPEC §5): both gears are loaded at the pitch point
//!   `C = r_wi·ê` (the mean contact point), `ρ_i = r_wi ê`, `ρ_j = −r_wj ê`, for both flanks. The
//!   mesh then exerts equal and opposite forces *at one point*, so it is in global moment
//!   equilibrium and a rigid motion of the whole gearbox does not deform it; the axial force
//!   tilts each gear with the textbook moment `F_a·d_w/2`.
//! * [`ForceArm::BaseTangency`]: the points where the line of action touches the base circles,
//!   `ρ_i = s·r_bi (t × ẑ)`, `ρ_j = −s·r_bj (t × ẑ)` on the front line and
//!   `ρ_b,i = −s·r_bi (t_b × ẑ)`, `ρ_b,j = +s·r_bj (t_b × ẑ)` on the back line (the sign flips
//!   with the tangential part of the line; each is the foot of the perpendicular from the gear
//!   centre onto its line, tested). For a helical mesh the two contact points differ by
//!   `a sin α_w · t`, so the pair leaves a net moment `F sin β_b · a sin α_w` and a rigid tilt of
//!   the whole assembly deforms the mesh.

use crate::error::{exact, finite, non_negative, positive, short, unit_sign, CouplingError};
use crate::vec3::{cross, dot6, scale, wrench};
use std::f64::consts::PI;

/// Hand of a helical gear's tooth line (a right-hand helix advances along the axis like a
/// right-hand screw).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Hand {
    /// Right-hand helix, sign `+1`.
    #[default]
    Right,
    /// Left-hand helix, sign `−1`.
    Left,
}

impl Hand {
    /// `+1` for right, `−1` for left.
    pub fn sign(self) -> f64 {
        match self {
            Hand::Right => 1.0,
            Hand::Left => -1.0,
        }
    }
}

/// Where the normal force is applied on each gear (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ForceArm {
    /// At the common pitch point (default, SPEC §5): global moment equilibrium.
    #[default]
    PitchPoint,
    /// At each gear's tangency point of the flank's line of action with its base circle.
    BaseTangency,
}

/// Which pair of flanks a contact is on (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Flank {
    /// The driving flanks, loaded in normal mesh, along `t` and `n`.
    Front,
    /// The back flanks, loaded in inverse mesh (the driven gear overruns), along the mirrored
    /// line `t_b` and `n_b`.
    Back,
}

impl Flank {
    #[inline]
    fn index(self) -> usize {
        match self {
            Flank::Front => 0,
            Flank::Back => 1,
        }
    }
}

/// The kinematics of one pair of flanks: line of action, normal, arms and δ-vectors, computed
/// once by [`MeshGeometry::new`] (reach it with [`MeshGeometry::flank`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlankGeometry {
    axial_sign: f64,
    line_of_action: [f64; 3],
    normal: [f64; 3],
    arm: [[f64; 3]; 2],
    delta: [[f64; 6]; 2],
}

impl FlankGeometry {
    fn new(line_of_action: [f64; 3], axial_sign: f64, base_helix_angle: f64, arm: [[f64; 3]; 2]) -> Self {
        let t = line_of_action;
        let c = base_helix_angle.cos();
        let normal = [c * t[0], c * t[1], axial_sign * base_helix_angle.sin()];
        let delta = [wrench(normal, arm[0]), wrench(normal, arm[1])];
        FlankGeometry { axial_sign, line_of_action, normal, arm, delta }
    }

    /// The axial sign of the normal, `n_z = h sin β_b`: `h = −s·hand(driving)` on the front
    /// flanks, `h_b = −h` on the back flanks (module docs).
    pub fn axial_sign(&self) -> f64 {
        self.axial_sign
    }

    /// Unit line of action in the transverse plane (direction of this flank's contact force on
    /// the driven gear, projected): `t` or `t_b`.
    pub fn line_of_action(&self) -> [f64; 3] {
        self.line_of_action
    }

    /// Unit flank normal `cos β_b t + h sin β_b ẑ`; a positive contact force pushes the driven
    /// gear along it.
    pub fn normal(&self) -> [f64; 3] {
        self.normal
    }

    /// Arms `[ρ_i, ρ_j]` from each gear centre to its point of application of the force, m.
    pub fn arms(&self) -> [[f64; 3]; 2] {
        self.arm
    }

    /// `δ_i = [n; ρ_i × n]`: `∂d/∂q_i` of this flank's approach.
    pub fn delta_driving(&self) -> &[f64; 6] {
        &self.delta[0]
    }

    /// `δ_j = [n; ρ_j × n]`: `−∂d/∂q_j` of this flank's approach.
    pub fn delta_driven(&self) -> &[f64; 6] {
        &self.delta[1]
    }

    /// Approach of the flanks along their normal, `d = δ_iᵀ q_i − δ_jᵀ q_j` (positive = flanks
    /// compressed), from the 6 node coordinates `[ux, uy, uz, rx, ry, rz]` of each gear. The
    /// same call with node velocities gives the rate.
    #[inline]
    pub fn deformation(&self, q_i: &[f64; 6], q_j: &[f64; 6]) -> f64 {
        dot6(&self.delta[0], q_i) - dot6(&self.delta[1], q_j)
    }

    /// [`Self::deformation`] for gears that may rotate freely on their shafts (see
    /// [`MeshGeometry::deformation_with_rotations`]).
    #[inline]
    pub fn deformation_with_rotations(
        &self,
        q_i: &[f64; 6],
        rotation_i: Option<f64>,
        q_j: &[f64; 6],
        rotation_j: Option<f64>,
    ) -> f64 {
        let part = |delta: &[f64; 6], q: &[f64; 6], own: Option<f64>| match own {
            None => dot6(delta, q),
            Some(theta) => {
                delta[0] * q[0]
                    + delta[1] * q[1]
                    + delta[2] * q[2]
                    + delta[3] * q[3]
                    + delta[4] * q[4]
                    + delta[5] * theta
            }
        };
        part(&self.delta[0], q_i, rotation_i) - part(&self.delta[1], q_j, rotation_j)
    }

    /// Nodal forces of a contact force F on this flank (positive pushes the driven gear along
    /// the flank's normal), by virtual work `F δd = fᵀ δq`: `f_i = −δ_i F`, `f_j = +δ_j F`.
    #[inline]
    pub fn nodal_forces(&self, force: f64) -> MeshNodalForces {
        let mut out = MeshNodalForces { driving: [0.0; 6], driven: [0.0; 6] };
        for k in 0..6 {
            out.driving[k] = -self.delta[0][k] * force;
            out.driven[k] = self.delta[1][k] * force;
        }
        out
    }

    /// [`Self::nodal_forces`] for gears rotating freely on their shafts: for a free gear the
    /// moment about z goes to its own rotation DOF and the node's `rz` entry is 0.
    #[inline]
    pub fn nodal_forces_with_rotations(&self, force: f64, free_i: bool, free_j: bool) -> SplitMeshForces {
        let f = self.nodal_forces(force);
        let split = |mut node: [f64; 6], free: bool| {
            if free {
                let m = node[5];
                node[5] = 0.0;
                (node, m)
            } else {
                (node, 0.0)
            }
        };
        let (driving, driving_rotation) = split(f.driving, free_i);
        let (driven, driven_rotation) = split(f.driven, free_j);
        SplitMeshForces { driving, driving_rotation, driven, driven_rotation }
    }
}

/// Tooth data of one gear of the pair (the data that differs between the two gears).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearToothing {
    /// Number of teeth z.
    pub teeth: u32,
    /// Face width b, m.
    pub face_width: f64,
    /// Profile shift coefficient x (dimensionless, positive = away from the centre).
    pub profile_shift: f64,
    /// Addendum coefficient h_a* (1 for the standard basic rack).
    pub addendum_coefficient: f64,
}

impl GearToothing {
    /// A standard gear: `h_a* = 1`, no profile shift.
    pub fn standard(teeth: u32, face_width: f64) -> Self {
        GearToothing { teeth, face_width, profile_shift: 0.0, addendum_coefficient: 1.0 }
    }
}

/// Input of [`MeshGeometry::new`]: plain numbers, SI units (the caller maps the model file).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshGeometryData {
    /// The driving gear i (its tooth count defines the mesh period, eq. (10)).
    pub driving: GearToothing,
    /// The driven gear j.
    pub driven: GearToothing,
    /// Normal module m_n, m.
    pub normal_module: f64,
    /// Normal pressure angle α_n, rad.
    pub normal_pressure_angle: f64,
    /// Reference helix angle β ≥ 0, rad (0 = spur).
    pub helix_angle: f64,
    /// Hand of the driving gear; the driven gear has the opposite hand (external pair).
    /// Irrelevant for spur gears.
    pub driving_hand: Hand,
    /// Working centre distance a, m.
    pub centre_distance: f64,
    /// Angle γ of the centre line from i to j in the xy-plane, rad.
    pub centre_line_angle: f64,
    /// Spin sense s = ±1 of the driving gear about +z (SPEC §3).
    pub spin: f64,
    /// Point of application of the tooth force.
    pub force_arm: ForceArm,
}

impl MeshGeometryData {
    /// Sets the centre distance and the centre-line angle from the positions `[x, y]` of the
    /// two gear centres (the axes are parallel to z, SPEC §1).
    pub fn with_centres(mut self, driving: [f64; 2], driven: [f64; 2]) -> Self {
        let (dx, dy) = (driven[0] - driving[0], driven[1] - driving[1]);
        self.centre_distance = dx.hypot(dy);
        self.centre_line_angle = dy.atan2(dx);
        self
    }

    /// The centre distance at which the pair meshes without backlash (both flanks in contact),
    /// from the involute relation of ISO 21771:
    /// `inv α_w = inv α_t + 2 tan α_n (x_i + x_j)/(z_i + z_j)`, `a = (r_bi + r_bj)/cos α_w`.
    pub fn zero_backlash_centre_distance(&self) -> Result<f64, CouplingError> {
        let basic = BasicGeometry::new(self)?;
        let (zi, zj) = (self.driving.teeth as f64, self.driven.teeth as f64);
        let shift = self.driving.profile_shift + self.driven.profile_shift;
        let target = involute(basic.alpha_t) + 2.0 * self.normal_pressure_angle.tan() * shift / (zi + zj);
        if target <= 0.0 {
            return Err(CouplingError::NoMesh {
                reason: format!("the profile shift sum {} is too negative (inv α_w = {})", exact(shift), short(target)),
            });
        }
        let alpha_w = inverse_involute(target);
        Ok((basic.rb_i + basic.rb_j) / alpha_w.cos())
    }
}

/// The involute function inv α = tan α − α.
pub fn involute(alpha: f64) -> f64 {
    alpha.tan() - alpha
}

/// Inverse of [`involute`] on (0, π/2), by Newton's method on the monotone
/// `inv α` (`d inv/dα = tan² α`), started from the series `α ≈ (3 inv)^{1/3}`.
pub fn inverse_involute(value: f64) -> f64 {
    let mut alpha = (3.0 * value).cbrt().min(1.5);
    for _ in 0..60 {
        let tan = alpha.tan();
        let step = (involute(alpha) - value) / (tan * tan);
        // Keep the iterate inside (0, π/2): halve towards the bound instead of leaving.
        let next = alpha - step;
        alpha = if next <= 0.0 {
            alpha / 2.0
        } else if next >= PI / 2.0 {
            (alpha + PI / 2.0) / 2.0
        } else {
            next
        };
        if step.abs() <= 1e-15 * alpha {
            break;
        }
    }
    alpha
}

/// Data shared by the geometry and the zero-backlash centre distance.
struct BasicGeometry {
    alpha_t: f64,
    transverse_module: f64,
    r_i: f64,
    r_j: f64,
    rb_i: f64,
    rb_j: f64,
}

impl BasicGeometry {
    fn new(data: &MeshGeometryData) -> Result<Self, CouplingError> {
        if data.driving.teeth < 3 || data.driven.teeth < 3 {
            let teeth = data.driving.teeth.min(data.driven.teeth);
            return Err(CouplingError::InvalidParameter {
                name: "teeth",
                value: teeth as f64,
                expected: "at least 3 teeth on each gear",
            });
        }
        positive("normal_module", data.normal_module)?;
        let alpha_n = positive("normal_pressure_angle", data.normal_pressure_angle)?;
        if alpha_n >= PI / 2.0 {
            return Err(CouplingError::InvalidParameter {
                name: "normal_pressure_angle",
                value: alpha_n,
                expected: "an angle in (0, π/2) rad",
            });
        }
        let beta = non_negative("helix_angle", data.helix_angle)?;
        if beta >= PI / 2.0 {
            return Err(CouplingError::InvalidParameter {
                name: "helix_angle",
                value: beta,
                expected: "an angle in [0, π/2) rad (the hand is given separately)",
            });
        }
        let alpha_t = (alpha_n.tan() / beta.cos()).atan();
        let transverse_module = data.normal_module / beta.cos();
        let r_i = 0.5 * data.driving.teeth as f64 * transverse_module;
        let r_j = 0.5 * data.driven.teeth as f64 * transverse_module;
        Ok(BasicGeometry { alpha_t, transverse_module, r_i, r_j, rb_i: r_i * alpha_t.cos(), rb_j: r_j * alpha_t.cos() })
    }
}

/// Geometry of one external gear mesh, computed once (SPEC §5).
///
/// All lengths in m, angles in rad. Indices: `i` = driving gear, `j` = driven gear.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshGeometry {
    data: MeshGeometryData,
    transverse_pressure_angle: f64,
    working_pressure_angle: f64,
    base_helix_angle: f64,
    transverse_module: f64,
    pitch_radius: [f64; 2],
    base_radius: [f64; 2],
    working_pitch_radius: [f64; 2],
    tip_radius: [f64; 2],
    transverse_base_pitch: f64,
    path_of_contact: f64,
    transverse_contact_ratio: f64,
    overlap_ratio: f64,
    /// Indexed by [`Flank::index`]: front, back.
    flanks: [FlankGeometry; 2],
}

impl MeshGeometry {
    /// Computes the geometry of the pair and checks that it can mesh.
    ///
    /// Tip radii are `r_a = r + m_n (h_a* + x)` (no tip shortening). The transverse contact
    /// ratio needs the tips to stay inside the interference points (each partial path of
    /// contact `√(r_a² − r_b²)` at most `a sin α_w`); otherwise this fails with
    /// [`CouplingError::NoMesh`].
    pub fn new(data: &MeshGeometryData) -> Result<Self, CouplingError> {
        let basic = BasicGeometry::new(data)?;
        positive("driving.face_width", data.driving.face_width)?;
        positive("driven.face_width", data.driven.face_width)?;
        finite("driving.profile_shift", data.driving.profile_shift)?;
        finite("driven.profile_shift", data.driven.profile_shift)?;
        non_negative("driving.addendum_coefficient", data.driving.addendum_coefficient)?;
        non_negative("driven.addendum_coefficient", data.driven.addendum_coefficient)?;
        let a = positive("centre_distance", data.centre_distance)?;
        let gamma = finite("centre_line_angle", data.centre_line_angle)?;
        let s = unit_sign("spin", data.spin)?;

        let rb = [basic.rb_i, basic.rb_j];
        let cos_alpha_w = (rb[0] + rb[1]) / a;
        if cos_alpha_w >= 1.0 {
            return Err(CouplingError::NoMesh {
                reason: format!(
                    "the centre distance {} m does not exceed the sum of the base radii {} m",
                    exact(a),
                    exact(rb[0] + rb[1])
                ),
            });
        }
        let alpha_w = cos_alpha_w.acos();
        let m_n = data.normal_module;
        let r = [basic.r_i, basic.r_j];
        let tip = [
            r[0] + m_n * (data.driving.addendum_coefficient + data.driving.profile_shift),
            r[1] + m_n * (data.driven.addendum_coefficient + data.driven.profile_shift),
        ];
        let limit = a * alpha_w.sin();
        let mut partial = [0.0; 2];
        for g in 0..2 {
            let name = if g == 0 { "driving" } else { "driven" };
            if tip[g] <= rb[g] {
                return Err(CouplingError::NoMesh {
                    reason: format!(
                        "the {name} gear's tip radius {} m is inside its base radius {} m",
                        exact(tip[g]),
                        exact(rb[g])
                    ),
                });
            }
            partial[g] = (tip[g] * tip[g] - rb[g] * rb[g]).sqrt();
            if partial[g] > limit {
                return Err(CouplingError::NoMesh {
                    reason: format!(
                        "the {name} gear's tip circle (r_a = {} m) reaches past the interference point of its mate \
                         ({} m > a sin α_w = {} m)",
                        short(tip[g]),
                        short(partial[g]),
                        short(limit)
                    ),
                });
            }
        }
        let path = partial[0] + partial[1] - limit;
        if path <= 0.0 {
            return Err(CouplingError::NoMesh {
                reason: format!("the tip circles leave no path of contact (length {} m)", short(path)),
            });
        }
        let beta = data.helix_angle;
        let alpha_t = basic.alpha_t;
        let base_pitch = PI * basic.transverse_module * alpha_t.cos();
        let face = data.driving.face_width.min(data.driven.face_width);
        let beta_b = (beta.tan() * alpha_t.cos()).atan();
        let h = -s * data.driving_hand.sign();

        let phi = gamma - s * alpha_w;
        let t = scale(s, [-phi.sin(), phi.cos(), 0.0]);
        let phi_b = gamma + s * alpha_w;
        let t_b = scale(s, [phi_b.sin(), -phi_b.cos(), 0.0]);
        let rw = [rb[0] / cos_alpha_w, rb[1] / cos_alpha_w];
        // `sense` = +1 for the front line, −1 for the back line: the sign of the line's
        // tangential part relative to s·(ẑ × ê), which decides on which side of the centre
        // line its base-circle tangency points lie.
        let arms = |line: [f64; 3], sense: f64| match data.force_arm {
            ForceArm::PitchPoint => {
                let e = [gamma.cos(), gamma.sin(), 0.0];
                [scale(rw[0], e), scale(-rw[1], e)]
            }
            ForceArm::BaseTangency => {
                let txz = cross(line, [0.0, 0.0, 1.0]);
                [scale(sense * s * rb[0], txz), scale(-sense * s * rb[1], txz)]
            }
        };
        let front = FlankGeometry::new(t, h, beta_b, arms(t, 1.0));
        let back = FlankGeometry::new(t_b, -h, beta_b, arms(t_b, -1.0));
        Ok(MeshGeometry {
            data: *data,
            transverse_pressure_angle: alpha_t,
            working_pressure_angle: alpha_w,
            base_helix_angle: beta_b,
            transverse_module: basic.transverse_module,
            pitch_radius: r,
            base_radius: rb,
            working_pitch_radius: rw,
            tip_radius: tip,
            transverse_base_pitch: base_pitch,
            path_of_contact: path,
            transverse_contact_ratio: path / base_pitch,
            overlap_ratio: face * beta.sin() / (PI * m_n),
            flanks: [front, back],
        })
    }

    /// The input this geometry was built from.
    pub fn data(&self) -> &MeshGeometryData {
        &self.data
    }

    /// Transverse pressure angle α_t = atan(tan α_n / cos β), rad.
    pub fn transverse_pressure_angle(&self) -> f64 {
        self.transverse_pressure_angle
    }

    /// Transverse working pressure angle α_w, from `cos α_w = (r_bi + r_bj)/a`, rad.
    pub fn working_pressure_angle(&self) -> f64 {
        self.working_pressure_angle
    }

    /// Base helix angle β_b = atan(tan β cos α_t), rad.
    pub fn base_helix_angle(&self) -> f64 {
        self.base_helix_angle
    }

    /// Transverse module m_t = m_n / cos β, m.
    pub fn transverse_module(&self) -> f64 {
        self.transverse_module
    }

    /// Reference (pitch) radii `[r_i, r_j]` = z m_t / 2, m.
    pub fn pitch_radii(&self) -> [f64; 2] {
        self.pitch_radius
    }

    /// Base radii `[r_bi, r_bj]` = r cos α_t, m.
    pub fn base_radii(&self) -> [f64; 2] {
        self.base_radius
    }

    /// Working pitch radii `[r_wi, r_wj]` = r_b / cos α_w (they add up to a), m.
    pub fn working_pitch_radii(&self) -> [f64; 2] {
        self.working_pitch_radius
    }

    /// Tip radii `[r_ai, r_aj]` = r + m_n (h_a* + x), m.
    pub fn tip_radii(&self) -> [f64; 2] {
        self.tip_radius
    }

    /// Transverse base pitch p_bt = π m_t cos α_t, m.
    pub fn transverse_base_pitch(&self) -> f64 {
        self.transverse_base_pitch
    }

    /// Length of the transverse path of contact
    /// g_α = √(r_ai² − r_bi²) + √(r_aj² − r_bj²) − a sin α_w, m.
    pub fn path_of_contact(&self) -> f64 {
        self.path_of_contact
    }

    /// Transverse contact ratio ε_α = g_α / p_bt.
    pub fn transverse_contact_ratio(&self) -> f64 {
        self.transverse_contact_ratio
    }

    /// Overlap ratio ε_β = b sin β / (π m_n), with b the smaller face width.
    pub fn overlap_ratio(&self) -> f64 {
        self.overlap_ratio
    }

    /// Total contact ratio ε_γ = ε_α + ε_β: the duration of one tooth pair's mesh in mesh
    /// periods, as Cai's law (9) needs it.
    pub fn total_contact_ratio(&self) -> f64 {
        self.transverse_contact_ratio + self.overlap_ratio
    }

    /// The kinematics of one pair of flanks.
    #[inline]
    pub fn flank(&self, flank: Flank) -> &FlankGeometry {
        &self.flanks[flank.index()]
    }

    /// The axial sign h = −s·hand(driving) of the front normal, `n_z = h sin β_b` (module
    /// docs; the back flanks have `−h`).
    pub fn axial_sign(&self) -> f64 {
        self.flanks[0].axial_sign
    }

    /// Unit front line of action t in the transverse plane (direction of the force on the
    /// driven gear, projected).
    pub fn line_of_action(&self) -> [f64; 3] {
        self.flanks[0].line_of_action
    }

    /// Unit front tooth normal n = cos β_b t + h sin β_b ẑ; a positive normal force pushes the
    /// driven gear along n.
    pub fn normal(&self) -> [f64; 3] {
        self.flanks[0].normal
    }

    /// Arms `[ρ_i, ρ_j]` of the front flanks from each gear centre to its point of application
    /// of the force, m.
    pub fn arms(&self) -> [[f64; 3]; 2] {
        self.flanks[0].arm
    }

    /// δ_i = [n; ρ_i × n]: `∂d/∂q_i` of the front flanks (SPEC §5).
    pub fn delta_driving(&self) -> &[f64; 6] {
        &self.flanks[0].delta[0]
    }

    /// δ_j = [n; ρ_j × n]: `−∂d/∂q_j` of the front flanks (SPEC §5).
    pub fn delta_driven(&self) -> &[f64; 6] {
        &self.flanks[0].delta[1]
    }

    /// Gearing deformation along the front normal, `d = δ_iᵀ q_i − δ_jᵀ q_j` (positive = teeth
    /// compressed), from the 6 node coordinates `[ux, uy, uz, rx, ry, rz]` of each gear.
    ///
    /// The paper's `c_z` of eq. (8) is this map with the opposite overall sign (SPEC §5).
    #[inline]
    pub fn deformation(&self, q_i: &[f64; 6], q_j: &[f64; 6]) -> f64 {
        self.flanks[0].deformation(q_i, q_j)
    }

    /// Approach of the given flanks, `d = δ_iᵀ q_i − δ_jᵀ q_j` with that flank's δ (the back
    /// approach `d_b` is positive when the back flanks move towards each other; `d_b = −d` in
    /// pure torsion). The same call with node velocities gives the rate.
    #[inline]
    pub fn deformation_on(&self, flank: Flank, q_i: &[f64; 6], q_j: &[f64; 6]) -> f64 {
        self.flank(flank).deformation(q_i, q_j)
    }

    /// Rate of the gearing deformation, `ḋ = δ_iᵀ q̇_i − δ_jᵀ q̇_j` (the same linear map on the
    /// node velocities).
    #[inline]
    pub fn deformation_rate(&self, v_i: &[f64; 6], v_j: &[f64; 6]) -> f64 {
        self.deformation(v_i, v_j)
    }

    /// [`Self::deformation`] for gears that may rotate freely on their shafts (SPEC §2, mesh G2
    /// of the paper): `Some(θ)` replaces the node's `rz` by the gear's own rotation DOF θ (the
    /// node's `rz` entry is then ignored), `None` takes the gear rigidly with its node. The
    /// same call with velocities gives the rate.
    #[inline]
    pub fn deformation_with_rotations(
        &self,
        q_i: &[f64; 6],
        rotation_i: Option<f64>,
        q_j: &[f64; 6],
        rotation_j: Option<f64>,
    ) -> f64 {
        self.flanks[0].deformation_with_rotations(q_i, rotation_i, q_j, rotation_j)
    }

    /// [`Self::deformation_with_rotations`] on the given flanks.
    #[inline]
    pub fn deformation_with_rotations_on(
        &self,
        flank: Flank,
        q_i: &[f64; 6],
        rotation_i: Option<f64>,
        q_j: &[f64; 6],
        rotation_j: Option<f64>,
    ) -> f64 {
        self.flank(flank).deformation_with_rotations(q_i, rotation_i, q_j, rotation_j)
    }

    /// Nodal forces of a front normal force F (positive pushes the driven gear along n), by
    /// virtual work `F δd = fᵀ δq`: `f_i = −δ_i F`, `f_j = +δ_j F` (seed eq. (5)).
    #[inline]
    pub fn nodal_forces(&self, force: f64) -> MeshNodalForces {
        self.flanks[0].nodal_forces(force)
    }

    /// Nodal forces of a contact force F on the given flanks (positive pushes the driven gear
    /// along that flank's normal; a back-flank contact force `F_b ≥ 0` pushes along `n_b`).
    #[inline]
    pub fn nodal_forces_on(&self, flank: Flank, force: f64) -> MeshNodalForces {
        self.flank(flank).nodal_forces(force)
    }

    /// [`Self::nodal_forces`] for gears rotating freely on their shafts: for a free gear the
    /// moment about z goes to its own rotation DOF and the node's `rz` entry is 0.
    #[inline]
    pub fn nodal_forces_with_rotations(&self, force: f64, free_i: bool, free_j: bool) -> SplitMeshForces {
        self.flanks[0].nodal_forces_with_rotations(force, free_i, free_j)
    }

    /// [`Self::nodal_forces_with_rotations`] on the given flanks.
    #[inline]
    pub fn nodal_forces_with_rotations_on(
        &self,
        flank: Flank,
        force: f64,
        free_i: bool,
        free_j: bool,
    ) -> SplitMeshForces {
        self.flank(flank).nodal_forces_with_rotations(force, free_i, free_j)
    }

    /// Mesh period T = 2π/(z_i |ω_i|) of seed eq. (10), s, for the driving gear's speed ω_i
    /// (rad/s, sign ignored).
    pub fn mesh_period(&self, driving_speed: f64) -> f64 {
        2.0 * PI / (self.data.driving.teeth as f64 * driving_speed.abs())
    }

    /// Mesh frequency z_i |ω_i| / 2π, Hz.
    pub fn mesh_frequency_hz(&self, driving_speed: f64) -> f64 {
        self.data.driving.teeth as f64 * driving_speed.abs() / (2.0 * PI)
    }
}

/// Generalized forces of a mesh on the two gear nodes, `[fx, fy, fz, mx, my, mz]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshNodalForces {
    /// On the driving gear's node, `−δ_i F`.
    pub driving: [f64; 6],
    /// On the driven gear's node, `+δ_j F`.
    pub driven: [f64; 6],
}

/// Mesh forces when a gear may rotate freely on its shaft (see
/// [`MeshGeometry::nodal_forces_with_rotations`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitMeshForces {
    /// On the driving gear's shaft node (`rz` entry 0 if that gear is free).
    pub driving: [f64; 6],
    /// Moment on the driving gear's own rotation DOF (0 if it is fixed to its node).
    pub driving_rotation: f64,
    /// On the driven gear's shaft node (`rz` entry 0 if that gear is free).
    pub driven: [f64; 6],
    /// Moment on the driven gear's own rotation DOF (0 if it is fixed to its node).
    pub driven_rotation: f64,
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn data(helix: f64, spin: f64, gamma: f64, arm: ForceArm) -> MeshGeometryData {
        MeshGeometryData {
            driving: GearToothing::standard(23, 0.04),
            driven: GearToothing::standard(57, 0.035),
            normal_module: 0.003,
            normal_pressure_angle: 20f64.to_radians(),
            helix_angle: helix,
            driving_hand: Hand::Right,
            centre_distance: 0.0,
            centre_line_angle: gamma,
            spin,
            force_arm: arm,
        }
    }

    /// All combinations of spin, centre-line angle, helix and arm that the invariants must hold for.
    pub(crate) fn cases() -> Vec<MeshGeometry> {
        let mut out = Vec::new();
        for &spin in &[1.0, -1.0] {
            for &gamma in &[0.0, 0.7, -2.4] {
                for &helix in &[0.0, 15f64.to_radians()] {
                    for &arm in &[ForceArm::PitchPoint, ForceArm::BaseTangency] {
                        let mut d = data(helix, spin, gamma, arm);
                        // A centre distance slightly above the zero-backlash one.
                        d.centre_distance = d.zero_backlash_centre_distance().unwrap() + 1e-4;
                        out.push(MeshGeometry::new(&d).unwrap());
                    }
                }
            }
        }
        out
    }

    fn rotation(rz: f64) -> [f64; 6] {
        [0.0, 0.0, 0.0, 0.0, 0.0, rz]
    }

    // Tolerances: every quantity below is a sum of a few O(1)·O(r) products of doubles, so
    // 1e-14 relative to the scale r_b·ε is several ulps of headroom.

    #[test]
    fn rigid_rotation_in_kinematic_ratio_gives_zero_mesh_deformation() {
        for g in cases() {
            let [rbi, rbj] = g.base_radii();
            let eps = 1e-3;
            let d = g.deformation(&rotation(eps), &rotation(-rbi / rbj * eps));
            assert!(d.abs() < 1e-14 * rbi * eps, "d = {d}");
        }
    }

    #[test]
    fn equal_translation_of_both_gears_gives_zero_mesh_deformation() {
        for g in cases() {
            let u = [1e-4, -3e-5, 2e-5, 0.0, 0.0, 0.0];
            assert!(g.deformation(&u, &u).abs() < 1e-18);
        }
    }

    #[test]
    fn pinion_rotation_alone_compresses_teeth_by_its_base_arc() {
        for g in cases() {
            let eps = 2e-3;
            let d = g.deformation(&rotation(eps), &[0.0; 6]);
            let expected = g.data().spin * g.base_radii()[0] * g.base_helix_angle().cos() * eps;
            assert!((d - expected).abs() < 1e-14 * expected.abs(), "{d} vs {expected}");
        }
    }

    #[test]
    fn virtual_work_of_nodal_forces_equals_force_times_deformation() {
        let q_i = [1e-5, -2e-5, 3e-6, 1e-4, -2e-4, 5e-4];
        let q_j = [-4e-6, 7e-6, -1e-6, 3e-5, 8e-5, -2e-4];
        for g in cases() {
            let force = 1234.5;
            let f = g.nodal_forces(force);
            // Generalized forces do the work −F·d (the restoring force opposes compression).
            let work = dot6(&f.driving, &q_i) + dot6(&f.driven, &q_j);
            let d = g.deformation(&q_i, &q_j);
            assert!((work + force * d).abs() < 1e-12 * force * 1e-4);
        }
    }

    #[test]
    fn mesh_forces_are_equal_and_opposite() {
        for g in cases() {
            let f = g.nodal_forces(1000.0);
            for k in 0..3 {
                assert!((f.driving[k] + f.driven[k]).abs() < 1e-12);
            }
            // The moment on each gear is its arm times its force.
            for (node, arm) in [(f.driving, g.arms()[0]), (f.driven, g.arms()[1])] {
                let m = cross(arm, [node[0], node[1], node[2]]);
                for k in 0..3 {
                    assert!((m[k] - node[3 + k]).abs() < 1e-10);
                }
            }
        }
    }

    #[test]
    fn pitch_point_arms_put_the_mesh_in_global_moment_equilibrium() {
        for g in cases() {
            let f = g.nodal_forces(1000.0);
            let a = g.data().centre_distance;
            let gamma = g.data().centre_line_angle;
            let c_j = [a * gamma.cos(), a * gamma.sin(), 0.0];
            let m_j = cross(c_j, [f.driven[0], f.driven[1], f.driven[2]]);
            let total: Vec<f64> = (0..3).map(|k| f.driving[3 + k] + f.driven[3 + k] + m_j[k]).collect();
            let norm = total.iter().map(|x| x * x).sum::<f64>().sqrt();
            let beta_b = g.base_helix_angle();
            match g.data().force_arm {
                ForceArm::PitchPoint => assert!(norm < 1e-10, "net moment {norm}"),
                // SPEC's base-tangency arms leave F sin β_b · a sin α_w (module docs).
                ForceArm::BaseTangency => {
                    let expected = 1000.0 * beta_b.sin() * a * g.working_pressure_angle().sin();
                    assert!((norm - expected).abs() < 1e-10, "{norm} vs {expected}");
                }
            }
        }
    }

    #[test]
    fn both_arm_choices_agree_for_spur_gears() {
        let mut d = data(0.0, 1.0, 0.3, ForceArm::PitchPoint);
        d.centre_distance = d.zero_backlash_centre_distance().unwrap();
        let p = MeshGeometry::new(&d).unwrap();
        d.force_arm = ForceArm::BaseTangency;
        let b = MeshGeometry::new(&d).unwrap();
        for k in 0..6 {
            assert!((p.delta_driving()[k] - b.delta_driving()[k]).abs() < 1e-15);
            assert!((p.delta_driven()[k] - b.delta_driven()[k]).abs() < 1e-15);
        }
    }

    #[test]
    fn separating_force_pushes_the_gears_apart_and_drives_the_driven_gear() {
        for g in cases() {
            let f = g.nodal_forces(1000.0);
            let gamma = g.data().centre_line_angle;
            let e = [gamma.cos(), gamma.sin()];
            // Radial part on the driven gear: along +ê with magnitude F cos β_b sin α_w.
            let radial = f.driven[0] * e[0] + f.driven[1] * e[1];
            let expected = 1000.0 * g.base_helix_angle().cos() * g.working_pressure_angle().sin();
            assert!((radial - expected).abs() < 1e-9, "{radial} vs {expected}");
            // The driven gear is turned against the driver's sense, the driver is braked.
            let s = g.data().spin;
            assert!(f.driven[5] * s < 0.0 && f.driving[5] * s < 0.0);
        }
    }

    #[test]
    fn helical_normal_has_axial_part_and_right_hand_rule_thrust() {
        for g in cases() {
            let n = g.normal();
            let h = g.axial_sign();
            assert!((n[2] - h * g.base_helix_angle().sin()).abs() < 1e-15);
            assert!((n[0] * n[0] + n[1] * n[1] + n[2] * n[2] - 1.0).abs() < 1e-15);
            // Right-hand driver: its thrust (−n_z F) points along its spin vector s·ẑ.
            if g.data().helix_angle > 0.0 {
                let thrust_on_driver = g.nodal_forces(1.0).driving[2];
                assert!(thrust_on_driver * g.data().spin > 0.0);
            }
        }
    }

    #[test]
    fn free_rotating_variant_matches_the_node_form() {
        let q_i = [1e-5, -2e-5, 3e-6, 1e-4, -2e-4, 5e-4];
        let q_j = [-4e-6, 7e-6, -1e-6, 3e-5, 8e-5, -2e-4];
        for g in cases() {
            let whole = g.deformation(&q_i, &q_j);
            let mut qi = q_i;
            qi[5] = 99.0; // ignored when the rotation is given separately
            let split = g.deformation_with_rotations(&qi, Some(q_i[5]), &q_j, None);
            assert!((whole - split).abs() < 1e-18);
            let s = g.nodal_forces_with_rotations(10.0, false, true);
            let f = g.nodal_forces(10.0);
            assert_eq!(s.driving, f.driving);
            assert_eq!(s.driving_rotation, 0.0);
            assert_eq!(s.driven[5], 0.0);
            assert_eq!(s.driven_rotation, f.driven[5]);
        }
    }

    #[test]
    fn zero_backlash_centre_distance_of_unshifted_gears_is_the_reference_one() {
        let d = data(12f64.to_radians(), 1.0, 0.0, ForceArm::PitchPoint);
        let a = d.zero_backlash_centre_distance().unwrap();
        let a0 = (23.0 + 57.0) * 0.003 / (2.0 * 12f64.to_radians().cos());
        assert!((a - a0).abs() < 1e-14);
        let g = MeshGeometry::new(&MeshGeometryData { centre_distance: a, ..d }).unwrap();
        assert!((g.working_pressure_angle() - g.transverse_pressure_angle()).abs() < 1e-7);
    }

    #[test]
    fn inverse_involute_inverts() {
        for &alpha in &[0.05, 0.2, 0.35, 0.6, 1.2, 1.5] {
            assert!((inverse_involute(involute(alpha)) - alpha).abs() < 1e-13);
        }
    }

    #[test]
    fn centres_give_distance_and_angle() {
        let d = data(0.0, 1.0, 0.0, ForceArm::PitchPoint).with_centres([0.1, 0.2], [0.1, 0.32]);
        assert!((d.centre_distance - 0.12).abs() < 1e-15);
        assert!((d.centre_line_angle - PI / 2.0).abs() < 1e-15);
    }

    #[test]
    fn impossible_meshes_are_refused() {
        let mut d = data(0.0, 1.0, 0.0, ForceArm::PitchPoint);
        d.centre_distance = 0.1; // below r_bi + r_bj = 0.1128 m
        assert!(matches!(MeshGeometry::new(&d), Err(CouplingError::NoMesh { .. })));
        d.centre_distance = 0.2; // tips far apart
        assert!(matches!(MeshGeometry::new(&d), Err(CouplingError::NoMesh { .. })));
        d.centre_distance = 0.12;
        d.spin = 0.5;
        assert!(matches!(MeshGeometry::new(&d), Err(CouplingError::InvalidParameter { name: "spin", .. })));
    }

    #[test]
    fn mesh_period_follows_eq_10() {
        let mut d = data(0.0, 1.0, 0.0, ForceArm::PitchPoint);
        d.centre_distance = d.zero_backlash_centre_distance().unwrap();
        let g = MeshGeometry::new(&d).unwrap();
        let omega = -2.0 * PI * 1500.0 / 60.0;
        assert!((g.mesh_period(omega) - 2.0 / (23.0 * 50.0)).abs() < 1e-17);
        assert!((g.mesh_frequency_hz(omega) - 23.0 * 25.0).abs() < 1e-10);
    }

    // ---- Back flanks -------------------------------------------------------------------------

    fn norm3(a: [f64; 3]) -> f64 {
        (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
    }

    fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }

    fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    fn centre_line(g: &MeshGeometry) -> [f64; 3] {
        let gamma = g.data().centre_line_angle;
        [gamma.cos(), gamma.sin(), 0.0]
    }

    // Tolerances of the geometric identities: unit vectors and radii O(0.1 m) built from a few
    // trigonometric values, so each identity holds to a few ulps; 1e-15 for unit quantities
    // and 1e-15 m for lengths of O(0.1 m) leave several ulps of headroom.

    #[test]
    fn back_line_is_the_mirror_of_the_front_line_about_the_centre_line() {
        for g in cases() {
            let (t, t_b, e) = (g.line_of_action(), g.flank(Flank::Back).line_of_action(), centre_line(&g));
            let te = dot3(t, e);
            for k in 0..3 {
                assert!((t_b[k] - (2.0 * te * e[k] - t[k])).abs() < 1e-15, "{t_b:?} vs mirror of {t:?}");
            }
            // Radial part +sin α_w (pushes apart), tangential part −s cos α_w (drives the driver).
            let alpha_w = g.working_pressure_angle();
            let tangential = [-e[1], e[0], 0.0];
            assert!((dot3(t_b, e) - alpha_w.sin()).abs() < 1e-15);
            assert!((dot3(t_b, tangential) + g.data().spin * alpha_w.cos()).abs() < 1e-15);
        }
    }

    #[test]
    fn back_line_is_the_other_inner_tangent_through_the_pitch_point() {
        for g in cases() {
            let back = g.flank(Flank::Back);
            let t_b = back.line_of_action();
            let e = centre_line(&g);
            let a = g.data().centre_distance;
            let pitch = scale(g.working_pitch_radii()[0], e);
            let c_j = scale(a, e);
            let [rbi, rbj] = g.base_radii();
            // The base-tangency arms, whatever the arm choice of g (same formula as new()).
            let s = g.data().spin;
            let txz = cross(t_b, [0.0, 0.0, 1.0]);
            let (rho_i, rho_j) = (scale(-s * rbi, txz), scale(s * rbj, txz));
            if g.data().force_arm == ForceArm::BaseTangency {
                assert_eq!(back.arms(), [rho_i, rho_j]);
            }
            // Each is the foot of the perpendicular from the gear centre onto the line through
            // the pitch point along t_b: on the base circle, perpendicular to t_b, on the line.
            for (rho, centre, rb) in [(rho_i, [0.0; 3], rbi), (rho_j, c_j, rbj)] {
                assert!((norm3(rho) - rb).abs() < 1e-15, "|ρ| = {} vs r_b = {rb}", norm3(rho));
                assert!(dot3(rho, t_b).abs() < 1e-15);
                let on_line = cross(sub3([centre[0] + rho[0], centre[1] + rho[1], 0.0], pitch), t_b);
                assert!(norm3(on_line) < 1e-15, "tangency point off the line by {}", norm3(on_line));
            }
            // An inner tangent: the two centres lie on opposite sides of the line.
            let side_i = cross(sub3([0.0; 3], pitch), t_b)[2];
            let side_j = cross(sub3(c_j, pitch), t_b)[2];
            assert!(side_i * side_j < 0.0);
            // And it is not the front line (α_w > 0).
            assert!(norm3(cross(t_b, g.line_of_action())) > 0.1);
        }
    }

    #[test]
    fn front_base_tangency_arms_are_on_the_front_line() {
        // The same foot-of-perpendicular check for the front arms of new(), as a control of the
        // back-arm test's method.
        for g in cases().into_iter().filter(|g| g.data().force_arm == ForceArm::BaseTangency) {
            let (t, e) = (g.line_of_action(), centre_line(&g));
            let pitch = scale(g.working_pitch_radii()[0], e);
            let c_j = scale(g.data().centre_distance, e);
            for (rho, centre) in [(g.arms()[0], [0.0; 3]), (g.arms()[1], c_j)] {
                assert!(dot3(rho, t).abs() < 1e-15);
                assert!(norm3(cross(sub3([centre[0] + rho[0], centre[1] + rho[1], 0.0], pitch), t)) < 1e-15);
            }
        }
    }

    #[test]
    fn both_flank_normals_are_perpendicular_to_the_tooth_line() {
        // Checks h = −s·hand and h_b = −h from the tooth line at the pitch point (module docs):
        // τ = hand·sin β_w (ẑ × ê) + cos β_w ẑ, β_w from the reference helix and the pitch radii,
        // tan β_w = tan β · r_w / r, independently of the β_b that built n.
        for hand in [Hand::Right, Hand::Left] {
            for g in cases() {
                let mut d = *g.data();
                d.driving_hand = hand;
                let g = MeshGeometry::new(&d).unwrap();
                let e = centre_line(&g);
                let beta_w = (d.helix_angle.tan() * g.working_pitch_radii()[0] / g.pitch_radii()[0]).atan();
                let tangential = [-e[1], e[0], 0.0];
                let tau = [
                    hand.sign() * beta_w.sin() * tangential[0],
                    hand.sign() * beta_w.sin() * tangential[1],
                    beta_w.cos(),
                ];
                let (front, back) = (g.flank(Flank::Front), g.flank(Flank::Back));
                assert!(dot3(front.normal(), tau).abs() < 1e-15, "front n·τ = {}", dot3(front.normal(), tau));
                assert!(dot3(back.normal(), tau).abs() < 1e-15, "back n_b·τ = {}", dot3(back.normal(), tau));
                assert!((norm3(back.normal()) - 1.0).abs() < 1e-15);
                assert_eq!(front.axial_sign(), -d.spin * hand.sign());
                assert_eq!(back.axial_sign(), -front.axial_sign());
            }
        }
    }

    #[test]
    fn pure_torsion_gives_the_opposite_back_approach() {
        for g in cases() {
            for &(rz_i, rz_j) in &[(1e-3, 0.0), (0.0, -2e-3), (3e-4, 7e-4), (-5e-4, 2e-4)] {
                let (q_i, q_j) = (rotation(rz_i), rotation(rz_j));
                let d = g.deformation(&q_i, &q_j);
                let d_b = g.deformation_on(Flank::Back, &q_i, &q_j);
                let [rbi, rbj] = g.base_radii();
                // A difference of two O(r_b·rz) products per flank: 1e-14 of that scale is
                // tens of ulps.
                let scale = rbi * rz_i.abs() + rbj * rz_j.abs();
                assert!((d_b + d).abs() < 1e-14 * scale, "d_b = {d_b}, d = {d}");
                assert_eq!(g.deformation_on(Flank::Front, &q_i, &q_j), d);
            }
        }
    }

    #[test]
    fn back_flank_invariants_of_spec_5() {
        for g in cases() {
            let back = g.flank(Flank::Back);
            let [rbi, rbj] = g.base_radii();
            // Rigid rotation in the kinematic ratio; same 1e-14 relative tolerance as the front.
            let eps = 1e-3;
            let d_b = back.deformation(&rotation(eps), &rotation(-rbi / rbj * eps));
            assert!(d_b.abs() < 1e-14 * rbi * eps, "d_b = {d_b}");
            // Equal translation: the force parts cancel exactly up to one rounding each.
            let u = [1e-4, -3e-5, 2e-5, 0.0, 0.0, 0.0];
            assert!(back.deformation(&u, &u).abs() < 1e-18);
            // Pinion rotation alone opens the back gap by its base arc.
            let eps = 2e-3;
            let d_b = back.deformation(&rotation(eps), &[0.0; 6]);
            let expected = -g.data().spin * rbi * g.base_helix_angle().cos() * eps;
            assert!((d_b - expected).abs() < 1e-14 * expected.abs(), "{d_b} vs {expected}");
        }
    }

    #[test]
    fn a_larger_centre_distance_opens_both_gaps() {
        // Translating the driven gear by Δa·ê: d = d_b = −Δa sin α_w cos β_b (spur: −Δa sin α_w).
        for g in cases() {
            let da = 1e-5;
            let e = centre_line(&g);
            let q_j = [da * e[0], da * e[1], 0.0, 0.0, 0.0, 0.0];
            let expected = -da * g.working_pressure_angle().sin() * g.base_helix_angle().cos();
            let d = g.deformation(&[0.0; 6], &q_j);
            let d_b = g.deformation_on(Flank::Back, &[0.0; 6], &q_j);
            // Two products of O(1) unit-vector components with Δa: 1e-15·Δa is a few ulps.
            assert!((d - expected).abs() < 1e-15 * da, "front {d} vs {expected}");
            assert!((d_b - expected).abs() < 1e-15 * da, "back {d_b} vs {expected}");
            if g.data().helix_angle == 0.0 {
                assert!((d_b + da * g.working_pressure_angle().sin()).abs() < 1e-15 * da);
            }
        }
    }

    #[test]
    fn back_virtual_work_and_action_equals_reaction() {
        let q_i = [1e-5, -2e-5, 3e-6, 1e-4, -2e-4, 5e-4];
        let q_j = [-4e-6, 7e-6, -1e-6, 3e-5, 8e-5, -2e-4];
        for g in cases() {
            let force = 1234.5;
            let f = g.nodal_forces_on(Flank::Back, force);
            // Same bound as the front test: 12 products of O(F·1e-4) summed.
            let work = dot6(&f.driving, &q_i) + dot6(&f.driven, &q_j);
            let d_b = g.deformation_on(Flank::Back, &q_i, &q_j);
            assert!((work + force * d_b).abs() < 1e-12 * force * 1e-4, "work {work} vs −F d_b {}", -force * d_b);
            // Equal and opposite forces; moments are arm × force on each gear (1e-12 N and
            // 1e-10 N m: round-off of O(1e3) products).
            for k in 0..3 {
                assert!((f.driving[k] + f.driven[k]).abs() < 1e-12);
            }
            let back = g.flank(Flank::Back);
            for (node, arm) in [(f.driving, back.arms()[0]), (f.driven, back.arms()[1])] {
                let m = cross(arm, [node[0], node[1], node[2]]);
                for k in 0..3 {
                    assert!((m[k] - node[3 + k]).abs() < 1e-10);
                }
            }
            // The force on the driven gear is F_b along n_b.
            for k in 0..3 {
                assert!((f.driven[k] - force * back.normal()[k]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn back_contact_force_also_pushes_the_gears_apart_and_drives_the_driver() {
        for g in cases() {
            let force = 1000.0;
            let f = g.nodal_forces_on(Flank::Back, force);
            let front = g.nodal_forces(force);
            let e = centre_line(&g);
            let radial = f.driven[0] * e[0] + f.driven[1] * e[1];
            let expected = force * g.base_helix_angle().cos() * g.working_pressure_angle().sin();
            // O(1e3 N) products: 1e-9 N is ~1e-12 relative.
            assert!((radial - expected).abs() < 1e-9, "{radial} vs {expected}");
            let front_radial = front.driven[0] * e[0] + front.driven[1] * e[1];
            assert!((radial - front_radial).abs() < 1e-9);
            // The driven gear is braked (torque along its own spin −s), the driver accelerated.
            let s = g.data().spin;
            assert!(f.driven[5] * s > 0.0 && f.driving[5] * s > 0.0);
        }
    }

    #[test]
    fn back_thrust_is_opposite_to_the_front_thrust() {
        for g in cases().into_iter().filter(|g| g.data().helix_angle > 0.0) {
            let (front, back) = (g.nodal_forces(1.0), g.nodal_forces_on(Flank::Back, 1.0));
            let thrust = g.base_helix_angle().sin();
            assert!((front.driving[2] + back.driving[2]).abs() < 1e-16);
            assert!((back.driving[2].abs() - thrust).abs() < 1e-16);
            // Right-hand driver on the back flank: thrust on the driver against its spin vector.
            assert!(back.driving[2] * g.data().spin < 0.0);
        }
    }

    #[test]
    fn front_accessors_are_the_front_flank() {
        let q_i = [1e-5, -2e-5, 3e-6, 1e-4, -2e-4, 5e-4];
        let q_j = [-4e-6, 7e-6, -1e-6, 3e-5, 8e-5, -2e-4];
        for g in cases() {
            let front = g.flank(Flank::Front);
            assert_eq!(front.normal(), g.normal());
            assert_eq!(front.line_of_action(), g.line_of_action());
            assert_eq!(front.arms(), g.arms());
            assert_eq!(front.delta_driving(), g.delta_driving());
            assert_eq!(front.delta_driven(), g.delta_driven());
            assert_eq!(front.axial_sign(), g.axial_sign());
            assert_eq!(g.deformation_on(Flank::Front, &q_i, &q_j), g.deformation(&q_i, &q_j));
            assert_eq!(g.nodal_forces_on(Flank::Front, 3.0), g.nodal_forces(3.0));
        }
    }

    #[test]
    fn back_free_rotating_variant_matches_the_node_form() {
        let q_i = [1e-5, -2e-5, 3e-6, 1e-4, -2e-4, 5e-4];
        let q_j = [-4e-6, 7e-6, -1e-6, 3e-5, 8e-5, -2e-4];
        for g in cases() {
            let whole = g.deformation_on(Flank::Back, &q_i, &q_j);
            let mut qj = q_j;
            qj[5] = 99.0; // ignored when the rotation is given separately
            let split = g.deformation_with_rotations_on(Flank::Back, &q_i, None, &qj, Some(q_j[5]));
            assert!((whole - split).abs() < 1e-18);
            let s = g.nodal_forces_with_rotations_on(Flank::Back, 10.0, true, false);
            let f = g.nodal_forces_on(Flank::Back, 10.0);
            assert_eq!(s.driven, f.driven);
            assert_eq!(s.driven_rotation, 0.0);
            assert_eq!(s.driving[5], 0.0);
            assert_eq!(s.driving_rotation, f.driving[5]);
            assert_eq!(&s.driving[..5], &f.driving[..5]);
        }
    }
}
