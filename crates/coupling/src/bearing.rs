//! Rolling-element bearing coupling (SPEC §6; seed eq. (3), (4), the paper's F^ax).
//!
//! N rolling elements sit at `θ_j(t) = θ₀ + 2πj/N + ω_cage t` (angles in the fixed frame), with
//! the cage speed of rolling without slip on both races,
//!
//! ```text
//! ω_cage = ½ [ω_i (1 − D cos α / d_m) + ω_o (1 + D cos α / d_m)]
//! ```
//!
//! for inner and outer race speeds ω_i, ω_o (signed, fixed frame; ω_o = 0 for an outer race in
//! the housing, and ω_i = ω_o turns the whole bearing rigidly, ω_cage = ω_i). For the relative
//! displacement of the races `Δ = u_inner − u_outer` (translations), element j is compressed by
//!
//! ```text
//! δ_j = (Δx cos θ_j + Δy sin θ_j) cos α + Δz sin α − c_r
//! ```
//!
//! and carries the Hertz load `Q_j = k_c δ_j^e` while δ_j > 0 (0 otherwise: loss of contact),
//! e = 3/2 for balls (point contact) and 10/9 for rollers (line contact). The load acts on the
//! inner race along `−w_j`, `w_j = (cos θ_j cos α, sin θ_j cos α, sin α)`, and on the outer race
//! along `+w_j`. A negative clearance is a preload.
//!
//! # Axial load ([`AxialLaw`])
//!
//! The law above is [`AxialLaw::OneSided`], the default: with α = 0 it carries no axial force
//! at all (a floating bearing: an NU cylindrical roller bearing, a ball bearing whose outer ring
//! slides in its seat), with α > 0 it is one row of angular-contact elements, which carries the
//! inner race's displacement towards +z only (a single angular-contact ball or tapered roller
//! bearing). [`AxialLaw::OneSidedReverse`] is its mirror image (w_j with −sin α: it carries the
//! inner race's displacement towards −z), the partner of an O or X arrangement of two such
//! bearings. Two more laws fix the shaft axially in both directions in one bearing:
//!
//! * [`AxialLaw::Locating`], for α > 0: every element has a contact line at +α and one at −α,
//!   `δ⁺_j = (Δx cos θ_j + Δy sin θ_j) cos α + Δz sin α − c_r` along
//!   `w⁺_j = (cos θ_j cos α, sin θ_j cos α, +sin α)` and `δ⁻_j` with `−Δz sin α` along `w⁻_j`
//!   (z component −sin α), each a Hertz contact of its own. That is exactly a double-row
//!   angular-contact bearing or a duplex pair (element j stands for one ball of each row, k_c
//!   for one ball), and the standard fixed-contact-angle approximation of a deep-groove ball
//!   bearing at its free contact angle `α₀ = arccos(1 − P_d/(2A))`, `A = (f_i + f_o − 1) D`
//!   (P_d the diametral clearance, f_i, f_o the groove radii per ball diameter, typically
//!   0.52–0.53: α₀ ≈ 8–12° for normal or C3 clearance). Its limits as a deep-groove model: under a
//!   purely radial load both lines of an element carry (a real ball touches each race once), so
//!   the radial stiffness is higher than the groove geometry gives; and the axial play it gives,
//!   `2 c_r / sin α`, is the groove geometry's `2 A sin α₀` only approximately. With α = 0 the
//!   lines are radial and carry no axial force at zero axial load (zero axial stiffness there),
//!   so it is refused.
//! * [`AxialLaw::Ribs`], for rollers with α = 0 (NJ, NUP, NF): the radial contacts as above plus
//!   the two ribs as unilateral linear contacts `δ_± = ±Δz − c_a/2` with the axial stiffness
//!   k_a (N/m, all rollers against one rib together), c_a the **total** axial play (the
//!   catalogue's axial internal clearance: the inner ring moves c_a/2 either way before it
//!   touches a rib). Force on the inner race `∓k_a δ_±` along z while δ_± > 0.
//!
//! Every contact (element line, rib) has its own deflection as switching function
//! ([`RollingBearing::deflections`], [`RollingBearing::contact_count`] of them: N, 2N or N + 2),
//! so event location sees every contact change; the loaded flags of
//! [`RollingBearing::force_on_branch`] follow the same order.
//!
//! # Which force the condensed model uses
//!
//! Seed eq. (3) writes the bearing force on the inner race as `−K_B Δ − B_B Δ̇ + f_rem` with
//! K_B the tangent stiffness at the static equilibrium and `B_B = β_B K_B` (4). The condensed
//! model should put K_B and B_B into its linear operator and evaluate the **remainder**
//! `f_rem(Δ) = F(Δ) + K_B Δ` ([`RollingBearing::remainder`]) on the right-hand side: the total
//! elastic force is then exactly the Hertz law, and the linear operator (and the start value of
//! seed eq. (16)) sees the bearing's static stiffness. The damping force `−β_B K_B Δ̇` is linear
//! with the constant K_B (it does not vanish with loss of contact, as in the paper).
//!
//! The Hertz force is continuous at every contact switch, and so is its tangent stiffness
//! (`e k_c δ^{e−1} → 0`); a rib's force is continuous, its stiffness jumps by k_a. The
//! switching functions are for event location and bookkeeping, not for holding a branch.
//!
//! # Which element-passing frequency
//!
//! δ_j depends only on where the elements are in the fixed frame (the races are perfect rings,
//! their own rotation changes no contact geometry), so the force law above is right for any
//! race speeds once ω_cage is. The stiffness then varies with the passing of elements over a
//! *load direction*: for a load fixed in space (gravity, the mesh force) that is N |ω_cage|, the
//! absolute cage speed ([`RollingBearing::varying_compliance_frequency`]), whichever race turns.
//! Over a point of a race (a load or a defect turning with that race) elements pass at
//! N |ω_cage − ω_race| ([`RollingBearing::race_passing_frequencies`], BPFI and BPFO for a
//! stationary outer race); the model has no race-fixed loads, so these are for orders and
//! diagnostics only.
//!
//! Evaluation is allocation-free: the element pattern `(cos 2πj/N, sin 2πj/N)` is stored once
//! and rotated by the cage angle with one `sin_cos` per call.

use crate::error::{exact, finite, non_negative, positive, short, CouplingError};
use std::f64::consts::PI;

/// Kind of rolling element; it fixes the Hertz exponent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum RollingElementKind {
    /// Point contact, e = 3/2.
    #[default]
    Ball,
    /// Line contact, e = 10/9.
    Roller,
}

impl RollingElementKind {
    /// Hertz load–deflection exponent e of `Q = k_c δ^e`.
    pub fn hertz_exponent(self) -> f64 {
        match self {
            RollingElementKind::Ball => 1.5,
            RollingElementKind::Roller => 10.0 / 9.0,
        }
    }
}

/// How a bearing carries axial load (module docs, "Axial load").
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AxialLaw {
    /// One contact line per element at +α: no axial force for α = 0 (floating bearing), one
    /// angular-contact row carrying the inner race's +z displacement for α > 0.
    #[default]
    OneSided,
    /// The mirror image of `OneSided` (α > 0): one row carrying the inner race's −z
    /// displacement, w_j = (cos θ_j cos α, sin θ_j cos α, −sin α).
    OneSidedReverse,
    /// Two contact lines per element at ±α (α > 0): axially located in both directions.
    Locating,
    /// Radial contacts (α = 0) plus two unilateral linear rib contacts `±Δz − c_a/2`.
    Ribs {
        /// k_a of each rib contact, N/m (> 0).
        stiffness: f64,
        /// Total axial play c_a, m (≥ 0; c_a/2 on either side).
        clearance: f64,
    },
}

/// Input of [`RollingBearing::new`]: plain numbers, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingBearingData {
    /// Number of rolling elements N ≥ 3.
    pub elements: usize,
    /// Ball or roller.
    pub element_kind: RollingElementKind,
    /// Contact stiffness k_c of one element (both races in series), N/m^e.
    pub contact_stiffness: f64,
    /// Radial clearance c_r, m (negative = preload).
    pub clearance: f64,
    /// Contact angle α ∈ [0, π/2), rad.
    pub contact_angle: f64,
    /// Pitch diameter d_m, m.
    pub pitch_diameter: f64,
    /// Rolling-element diameter D < d_m, m.
    pub element_diameter: f64,
    /// β_B of `B_B = β_B K_B` (4), s.
    pub damping_factor: f64,
    /// Angle θ₀ of element 0 at t = 0, rad.
    pub initial_angle: f64,
    /// How axial load is carried.
    pub axial: AxialLaw,
}

/// Load distribution of a bearing in static equilibrium ([`RollingBearing::static_equilibrium`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BearingEquilibrium {
    /// Relative displacement Δ = u_inner − u_outer, m.
    pub deflection: [f64; 3],
    /// The deflection of every contact (negative = no contact), m, in the order of
    /// [`RollingBearing::deflections`]: the N elements' (+) lines first, then the − lines or the
    /// two ribs.
    pub element_deflections: Vec<f64>,
    /// The load of every contact, N, in the same order.
    pub element_loads: Vec<f64>,
    /// Number of rolling elements with a loaded contact line (ribs not counted).
    pub loaded_elements: usize,
    /// max Q over the contacts, N.
    pub max_element_load: f64,
    /// Tangent stiffness at Δ, N/m: K_B of seed eq. (3).
    pub tangent_stiffness: [[f64; 3]; 3],
    /// Newton iterations used.
    pub iterations: usize,
}

/// The force law of one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ContactLaw {
    /// `k_c δ^e`.
    Hertz,
    /// `k δ` (a rib).
    Linear(f64),
}

/// One rolling-element bearing for one shaft speed.
#[derive(Debug, Clone, PartialEq)]
pub struct RollingBearing {
    data: RollingBearingData,
    exponent: f64,
    cos_alpha: f64,
    sin_alpha: f64,
    cage_speed: f64,
    /// ω_i and ω_o, rad/s.
    race_speeds: [f64; 2],
    /// `(cos 2πj/N, sin 2πj/N)`.
    pattern: Vec<(f64, f64)>,
}

impl RollingBearing {
    /// Builds the bearing for the speeds (rad/s, signed about +z, fixed frame) of its inner and
    /// its outer race (0 for an outer race in the housing or on any non-rotating part).
    pub fn new(data: &RollingBearingData, inner_speed: f64, outer_speed: f64) -> Result<Self, CouplingError> {
        if data.elements < 3 {
            return Err(CouplingError::InvalidParameter {
                name: "elements",
                value: data.elements as f64,
                expected: "at least 3 rolling elements",
            });
        }
        positive("contact_stiffness", data.contact_stiffness)?;
        finite("clearance", data.clearance)?;
        let alpha = non_negative("contact_angle", data.contact_angle)?;
        if alpha >= PI / 2.0 {
            return Err(CouplingError::InvalidParameter {
                name: "contact_angle",
                value: alpha,
                expected: "an angle in [0, π/2) rad",
            });
        }
        match data.axial {
            AxialLaw::OneSided => {}
            AxialLaw::OneSidedReverse => {
                if alpha == 0.0 {
                    return Err(CouplingError::InvalidParameter {
                        name: "contact_angle",
                        value: alpha,
                        expected: "a contact angle > 0 for a reversed angular-contact row",
                    });
                }
            }
            AxialLaw::Locating => {
                if alpha == 0.0 {
                    return Err(CouplingError::InvalidParameter {
                        name: "contact_angle",
                        value: alpha,
                        expected: "a contact angle > 0 for a locating bearing: with α = 0 the contact lines \
                                   are radial and carry no axial force at zero axial load (zero axial \
                                   stiffness); give the free contact angle α₀ = arccos(1 − P_d/(2A)), \
                                   A = (f_i + f_o − 1) D",
                    });
                }
            }
            AxialLaw::Ribs { stiffness, clearance } => {
                positive("axial_stiffness", stiffness)?;
                non_negative("axial_clearance", clearance)?;
                if alpha != 0.0 {
                    return Err(CouplingError::InvalidParameter {
                        name: "contact_angle",
                        value: alpha,
                        expected: "0 for rib contacts (an angular-contact bearing locates by its contact \
                                   lines: AxialLaw::Locating)",
                    });
                }
            }
        }
        let d_m = positive("pitch_diameter", data.pitch_diameter)?;
        let d = positive("element_diameter", data.element_diameter)?;
        if d >= d_m {
            return Err(CouplingError::InvalidParameter {
                name: "element_diameter",
                value: d,
                expected: "a diameter smaller than the pitch diameter",
            });
        }
        non_negative("damping_factor", data.damping_factor)?;
        finite("initial_angle", data.initial_angle)?;
        finite("inner_speed", inner_speed)?;
        finite("outer_speed", outer_speed)?;
        let n = data.elements;
        let pattern = (0..n)
            .map(|j| {
                let (s, c) = (2.0 * PI * j as f64 / n as f64).sin_cos();
                (c, s)
            })
            .collect();
        let mut bearing = RollingBearing {
            data: *data,
            exponent: data.element_kind.hertz_exponent(),
            cos_alpha: alpha.cos(),
            sin_alpha: alpha.sin(),
            cage_speed: 0.0,
            race_speeds: [0.0; 2],
            pattern,
        };
        bearing.set_race_speeds(inner_speed, outer_speed);
        Ok(bearing)
    }

    /// Sets the speeds of the inner and the outer race (rad/s, signed); the cage follows.
    pub fn set_race_speeds(&mut self, inner_speed: f64, outer_speed: f64) {
        let [ri, ro] = self.cage_speed_ratios();
        self.cage_speed = ri * inner_speed + ro * outer_speed;
        self.race_speeds = [inner_speed, outer_speed];
    }

    /// The input this bearing was built from.
    pub fn data(&self) -> &RollingBearingData {
        &self.data
    }

    /// Number of rolling elements N.
    pub fn element_count(&self) -> usize {
        self.pattern.len()
    }

    /// Number of contacts, each with its own switching function: N (one line per element), 2N
    /// (locating: a + and a − line per element) or N + 2 (the radial lines and two ribs).
    pub fn contact_count(&self) -> usize {
        let n = self.pattern.len();
        match self.data.axial {
            AxialLaw::OneSided | AxialLaw::OneSidedReverse => n,
            AxialLaw::Locating => 2 * n,
            AxialLaw::Ribs { .. } => n + 2,
        }
    }

    /// Whether the bearing can carry an axial force at all (some contact has a z component).
    pub fn carries_axial_load(&self) -> bool {
        self.sin_alpha > 0.0 || matches!(self.data.axial, AxialLaw::Ribs { .. })
    }

    /// What contact `index` (in the order of [`Self::deflections`]) is, for messages.
    pub fn contact_name(&self, index: usize) -> String {
        let n = self.pattern.len();
        match self.data.axial {
            AxialLaw::Locating if index < n => format!("element {index} + line"),
            AxialLaw::Locating if index < 2 * n => format!("element {} − line", index - n),
            AxialLaw::Ribs { .. } if index == n => "+z rib".to_string(),
            AxialLaw::Ribs { .. } if index == n + 1 => "−z rib".to_string(),
            _ if index < n => format!("element {index}"),
            _ => format!("contact {index}"),
        }
    }

    /// Rolling elements with a contact line in contact, from the contacts' deflections (as
    /// [`Self::deflections`] writes them): an element counts once whichever of its lines
    /// carries; ribs are not elements.
    pub fn loaded_elements(&self, deflections: &[f64]) -> usize {
        let n = self.pattern.len();
        match self.data.axial {
            AxialLaw::Locating => (0..n).filter(|&j| deflections[j] > 0.0 || deflections[n + j] > 0.0).count(),
            _ => deflections[..n].iter().filter(|&&d| d > 0.0).count(),
        }
    }

    /// Hertz exponent e.
    pub fn hertz_exponent(&self) -> f64 {
        self.exponent
    }

    /// `∂ω_cage/∂ω_i = (1 − D cos α / d_m)/2` and `∂ω_cage/∂ω_o = (1 + D cos α / d_m)/2`
    /// (they add up to 1: a rigidly turning bearing takes its cage along).
    pub fn cage_speed_ratios(&self) -> [f64; 2] {
        let gamma = self.data.element_diameter * self.cos_alpha / self.data.pitch_diameter;
        [0.5 * (1.0 - gamma), 0.5 * (1.0 + gamma)]
    }

    /// ω_cage, rad/s (signed, fixed frame).
    pub fn cage_speed(&self) -> f64 {
        self.cage_speed
    }

    /// The races' speeds `[ω_i, ω_o]`, rad/s.
    pub fn race_speeds(&self) -> [f64; 2] {
        self.race_speeds
    }

    /// Element passing angular frequency N |ω_cage| over a direction fixed in space, rad/s: the
    /// varying-compliance excitation under a load fixed in space (see the module docs).
    pub fn varying_compliance_frequency(&self) -> f64 {
        self.pattern.len() as f64 * self.cage_speed.abs()
    }

    /// Element passing angular frequencies over a point of the inner and of the outer race,
    /// `[N |ω_i − ω_cage|, N |ω_o − ω_cage|]`, rad/s (BPFI and BPFO).
    pub fn race_passing_frequencies(&self) -> [f64; 2] {
        let n = self.pattern.len() as f64;
        let [wi, wo] = self.race_speeds;
        [n * (wi - self.cage_speed).abs(), n * (wo - self.cage_speed).abs()]
    }

    /// θ_j(t) = θ₀ + 2πj/N + ω_cage t, rad.
    pub fn element_angle(&self, element: usize, t: f64) -> f64 {
        self.data.initial_angle + 2.0 * PI * element as f64 / self.pattern.len() as f64 + self.cage_speed * t
    }

    /// `(cos φ, sin φ)` of the cage angle φ = θ₀ + ω_cage t, reduced to one turn first.
    #[inline]
    fn cage(&self, t: f64) -> (f64, f64) {
        let phi = (self.data.initial_angle + self.cage_speed * t).rem_euclid(2.0 * PI);
        let (s, c) = phi.sin_cos();
        (c, s)
    }

    /// `w_j = (cos θ_j cos α, sin θ_j cos α, sin α)` for the pattern entry `(c_j, s_j)`.
    #[inline]
    fn direction(&self, cage: (f64, f64), element: (f64, f64)) -> [f64; 3] {
        let cos_theta = cage.0 * element.0 - cage.1 * element.1;
        let sin_theta = cage.1 * element.0 + cage.0 * element.1;
        [cos_theta * self.cos_alpha, sin_theta * self.cos_alpha, self.sin_alpha]
    }

    /// Calls `visit(index, w, δ, law)` for every contact at t and Δ, in the order of
    /// [`Self::deflections`] (δ = w·Δ − clearance; the force on the inner race is `−Q(δ) w`).
    /// The + lines' δ is computed exactly as the one-sided law always was, so the default law's
    /// results do not change by a bit.
    #[inline(always)]
    fn for_each_contact(&self, t: f64, delta: &[f64; 3], mut visit: impl FnMut(usize, &[f64; 3], f64, ContactLaw)) {
        let cage = self.cage(t);
        let c = self.data.clearance;
        let n = self.pattern.len();
        let locating = matches!(self.data.axial, AxialLaw::Locating);
        let reverse = matches!(self.data.axial, AxialLaw::OneSidedReverse);
        for (j, &e) in self.pattern.iter().enumerate() {
            let mut w = self.direction(cage, e);
            if reverse {
                w[2] = -w[2];
            }
            let radial = w[0] * delta[0] + w[1] * delta[1];
            visit(j, &w, radial + w[2] * delta[2] - c, ContactLaw::Hertz);
            if locating {
                let w_minus = [w[0], w[1], -w[2]];
                visit(n + j, &w_minus, radial - w[2] * delta[2] - c, ContactLaw::Hertz);
            }
        }
        if let AxialLaw::Ribs { stiffness, clearance } = self.data.axial {
            let half = 0.5 * clearance;
            visit(n, &[0.0, 0.0, 1.0], delta[2] - half, ContactLaw::Linear(stiffness));
            visit(n + 1, &[0.0, 0.0, -1.0], -delta[2] - half, ContactLaw::Linear(stiffness));
        }
    }

    /// `(Q(δ), dQ/dδ)` of a contact for δ > 0.
    #[inline(always)]
    fn contact_load(&self, law: ContactLaw, delta: f64) -> (f64, f64) {
        match law {
            ContactLaw::Hertz => self.hertz(delta),
            ContactLaw::Linear(k) => (k * delta, k),
        }
    }

    /// `(k_c δ^e, e k_c δ^{e−1})` for δ > 0: sqrt for balls instead of `powf`.
    #[inline]
    fn hertz(&self, delta: f64) -> (f64, f64) {
        let k = self.data.contact_stiffness;
        match self.data.element_kind {
            RollingElementKind::Ball => {
                let root = delta.sqrt();
                (k * delta * root, 1.5 * k * root)
            }
            RollingElementKind::Roller => {
                // `powf`, not two `cbrt`: Rust's `cbrt` is a software routine that measured
                // 4× slower than the platform's `pow` here.
                let p = delta.powf(1.0 / 9.0);
                (k * delta * p, self.exponent * k * p)
            }
        }
    }

    /// Writes the deflection of every contact at (t, Δ) into `out` (length
    /// [`Self::contact_count`]): the switching functions of the bearing (contact is lost where
    /// one changes sign from + to −). Order: the elements' (+) lines δ_j, then for a locating
    /// bearing the − lines δ⁻_j, for rib contacts the +z and the −z rib.
    ///
    /// # Panics
    /// If `out.len()` is not the number of contacts (a programming error of the caller).
    pub fn deflections(&self, t: f64, delta: &[f64; 3], out: &mut [f64]) {
        assert_eq!(out.len(), self.contact_count(), "one switching function per contact");
        self.for_each_contact(t, delta, |i, _, d, _| out[i] = d);
    }

    /// Elastic force of the contacts on the inner race, `−Σ Q w`, N (the outer race gets the
    /// opposite).
    #[inline]
    pub fn force(&self, t: f64, delta: &[f64; 3]) -> [f64; 3] {
        let mut f = [0.0; 3];
        self.for_each_contact(t, delta, |_, w, d, law| {
            if d > 0.0 {
                let (q, _) = self.contact_load(law, d);
                for k in 0..3 {
                    f[k] -= q * w[k];
                }
            }
        });
        f
    }

    /// [`Self::force`] with each contact held on a branch of its law, as the integrator needs
    /// between located contact switches: contact i (in the order of [`Self::deflections`])
    /// acts if `loaded[i]`, whatever the sign of its deflection, with the odd extension
    /// `Q = k_c sign(δ)|δ|^e` of the Hertz law (C¹ through δ = 0; a rib's linear law extends
    /// itself); an unloaded contact carries nothing even where δ > 0. Away from the switches
    /// this is [`Self::force`]; inside a trial step that crosses a switch it keeps the law
    /// smooth, so the step is rejected for its accuracy and not for the kink (the crossing is
    /// located and the step cut there).
    #[inline]
    pub fn force_on_branch(&self, t: f64, delta: &[f64; 3], loaded: &[bool]) -> [f64; 3] {
        let mut f = [0.0; 3];
        self.for_each_contact(t, delta, |i, w, d, law| {
            if loaded[i] {
                let q = if d >= 0.0 { self.contact_load(law, d).0 } else { -self.contact_load(law, -d).0 };
                for k in 0..3 {
                    f[k] -= q * w[k];
                }
            }
        });
        f
    }

    /// [`Self::force`] and the tangent stiffness `K = −∂f/∂Δ = Σ_{δ>0} Q'(δ) w wᵀ` (symmetric,
    /// positive semi-definite), N/m.
    #[inline]
    pub fn force_and_tangent_stiffness(&self, t: f64, delta: &[f64; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
        let mut f = [0.0; 3];
        let mut stiffness = [[0.0; 3]; 3];
        self.for_each_contact(t, delta, |_, w, d, law| {
            if d > 0.0 {
                let (q, kt) = self.contact_load(law, d);
                for r in 0..3 {
                    f[r] -= q * w[r];
                    for c in 0..3 {
                        stiffness[r][c] += kt * w[r] * w[c];
                    }
                }
            }
        });
        (f, stiffness)
    }

    /// Tangent stiffness at Δ, N/m (see [`Self::force_and_tangent_stiffness`]).
    pub fn tangent_stiffness(&self, t: f64, delta: &[f64; 3]) -> [[f64; 3]; 3] {
        self.force_and_tangent_stiffness(t, delta).1
    }

    /// The remainder of seed eq. (3), `f_rem = F(Δ) + K_B Δ`, N: what the right-hand side adds
    /// when `K_B` is in the linear operator (module docs).
    #[inline]
    pub fn remainder(&self, t: f64, delta: &[f64; 3], linear_stiffness: &[[f64; 3]; 3]) -> [f64; 3] {
        let mut f = self.force(t, delta);
        for r in 0..3 {
            for c in 0..3 {
                f[r] += linear_stiffness[r][c] * delta[c];
            }
        }
        f
    }

    /// `B_B = β_B K_B` (4), N s/m.
    pub fn damping_matrix(&self, linear_stiffness: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        let mut b = *linear_stiffness;
        for row in &mut b {
            for v in row.iter_mut() {
                *v *= self.data.damping_factor;
            }
        }
        b
    }

    /// `U(Δ) = Σ ∫₀^⟨δ⟩ Q`: `k_c ⟨δ⟩^{e+1}/(e+1)` per Hertz contact, `k ⟨δ⟩²/2` per rib; the
    /// elastic energy whose gradient is `−F(Δ)`.
    fn energy(&self, t: f64, delta: &[f64; 3]) -> f64 {
        let mut u = 0.0;
        self.for_each_contact(t, delta, |_, _, d, law| {
            if d > 0.0 {
                let exponent = match law {
                    ContactLaw::Hertz => self.exponent,
                    ContactLaw::Linear(_) => 1.0,
                };
                u += self.contact_load(law, d).0 * d / (exponent + 1.0);
            }
        });
        u
    }

    /// Static equilibrium `F(Δ) + load = 0` of the inner race under an external `load` (N, on
    /// the inner race, e.g. `[F_r, 0, 0]` for a radial load along x), at the element positions
    /// of time t.
    ///
    /// Newton's method on Δ, globalised as the minimisation of the convex energy
    /// `U(Δ) − loadᵀΔ` (every contact law is the gradient of a convex potential, so the
    /// equilibrium is unique where it exists, and a descent step with backtracking always
    /// makes progress). A bearing that carries no axial force (α = 0, one-sided) keeps Δz = 0
    /// and refuses an axial load. A load that no set of contacts can carry (e.g. a purely
    /// radial load on one angular-contact row) fails with [`CouplingError::NoEquilibrium`].
    pub fn static_equilibrium(&self, t: f64, load: [f64; 3]) -> Result<BearingEquilibrium, CouplingError> {
        let fail = |reason: &str| CouplingError::NoEquilibrium {
            load_x: load[0],
            load_y: load[1],
            load_z: load[2],
            reason: reason.to_string(),
        };
        // The keys a failed iteration points at, for its message.
        let keys = format!(
            "clearance = {} m, contact_angle = {} rad, contact_stiffness = {}",
            exact(self.data.clearance),
            exact(self.data.contact_angle),
            exact(self.data.contact_stiffness)
        );
        if load.iter().any(|v| !v.is_finite()) {
            return Err(fail("the load is not finite"));
        }
        let dims = if self.carries_axial_load() { 3 } else { 2 };
        if dims == 2 && load[2] != 0.0 {
            return Err(fail("an axial load on a bearing with zero contact angle"));
        }
        let load_norm = (load[0] * load[0] + load[1] * load[1] + load[2] * load[2]).sqrt();
        let n = self.pattern.len();
        let k_c = self.data.contact_stiffness;
        let e = self.exponent;
        let clearance = match self.data.axial {
            AxialLaw::Ribs { clearance: axial, .. } => self.data.clearance.max(0.5 * axial),
            _ => self.data.clearance,
        };
        let mut delta = [0.0; 3];
        let mut iterations = 0;
        if load_norm > 0.0 || clearance < 0.0 {
            // Stribeck's estimate Q_max ≈ 5 F / N sets the deflection and stiffness scales.
            let q_est = (5.0 * load_norm / n as f64).max(k_c * clearance.min(0.0).abs().powf(e));
            let deflection_scale = (q_est / k_c).powf(1.0 / e).max(f64::MIN_POSITIVE);
            let stiffness_scale = e * k_c * deflection_scale.powf(e - 1.0) * n as f64 / 4.0;
            if load_norm > 0.0 {
                let u = [load[0] / load_norm, load[1] / load_norm, load[2] / load_norm];
                let mut best = f64::NEG_INFINITY;
                self.for_each_contact(t, &[0.0; 3], |_, w, _, _| {
                    best = best.max(w[0] * u[0] + w[1] * u[1] + w[2] * u[2]);
                });
                if best <= 0.0 {
                    return Err(fail(&format!(
                        "no rolling element can take load in its direction (contact_angle = {} rad)",
                        exact(self.data.contact_angle)
                    )));
                }
                let reach = (clearance.max(0.0) + deflection_scale) / best;
                delta = [reach * u[0], reach * u[1], reach * u[2]];
            }
            let objective = |d: &[f64; 3]| self.energy(t, d) - (load[0] * d[0] + load[1] * d[1] + load[2] * d[2]);
            let mut converged = false;
            for iteration in 1..=200 {
                iterations = iteration;
                let (f, k) = self.force_and_tangent_stiffness(t, &delta);
                let mut grad = [-f[0] - load[0], -f[1] - load[1], -f[2] - load[2]];
                if dims == 2 {
                    grad[2] = 0.0;
                }
                let grad_norm = (grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]).sqrt();
                let force_scale = load_norm.max(q_est);
                if grad_norm <= 1e-13 * force_scale {
                    converged = true;
                    break;
                }
                // Levenberg–Newton step: the shift vanishes as the residual does (quadratic
                // convergence), and keeps the system definite while few elements touch.
                let mu = 1e-3 * stiffness_scale * (grad_norm / force_scale).min(1.0);
                let step = solve_spd(&k, mu, &grad, dims).ok_or_else(|| {
                    fail(&format!(
                        "the tangent stiffness is singular after {iteration} Newton iterations (residual {} N; {keys})",
                        short(grad_norm)
                    ))
                })?;
                let slope = grad[0] * step[0] + grad[1] * step[1] + grad[2] * step[2];
                let phi0 = objective(&delta);
                let mut s = 1.0;
                let mut accepted = false;
                for _ in 0..80 {
                    let trial = [delta[0] - s * step[0], delta[1] - s * step[1], delta[2] - s * step[2]];
                    let phi = objective(&trial);
                    let (ft, _) = self.force_and_tangent_stiffness(t, &trial);
                    let mut g = [-ft[0] - load[0], -ft[1] - load[1], -ft[2] - load[2]];
                    if dims == 2 {
                        g[2] = 0.0;
                    }
                    let g_norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
                    // Armijo on the energy, or (near the solution, where the energy difference
                    // drowns in rounding) a halved residual.
                    if phi <= phi0 - 1e-4 * s * slope || g_norm <= 0.5 * grad_norm {
                        delta = trial;
                        accepted = true;
                        break;
                    }
                    s *= 0.5;
                }
                if !accepted {
                    if grad_norm <= 1e-9 * force_scale {
                        converged = true;
                        break;
                    }
                    return Err(fail(&format!(
                        "the Newton iteration stalled after {iteration} iterations at a residual of {} N ({keys})",
                        short(grad_norm)
                    )));
                }
                let size = (delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2]).sqrt();
                if !size.is_finite() || size > 1e6 * (clearance.abs() + deflection_scale) {
                    return Err(fail(&format!(
                        "the deflection diverges ({} m after {iteration} Newton iterations): no set of contacts carries \
                         this load ({keys})",
                        short(size)
                    )));
                }
            }
            if !converged {
                let (f, _) = self.force_and_tangent_stiffness(t, &delta);
                let mut g = [f[0] + load[0], f[1] + load[1], f[2] + load[2]];
                if dims == 2 {
                    g[2] = 0.0;
                }
                return Err(fail(&format!(
                    "no convergence in {iterations} Newton iterations: residual {} N ({keys})",
                    short((g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt())
                )));
            }
        }
        let mut element_deflections = vec![0.0; self.contact_count()];
        self.deflections(t, &delta, &mut element_deflections);
        let mut element_loads = vec![0.0; element_deflections.len()];
        self.for_each_contact(t, &delta, |i, _, d, law| {
            if d > 0.0 {
                element_loads[i] = self.contact_load(law, d).0;
            }
        });
        let loaded_elements = self.loaded_elements(&element_deflections);
        let max_element_load = element_loads.iter().copied().fold(0.0, f64::max);
        Ok(BearingEquilibrium {
            deflection: delta,
            element_deflections,
            element_loads,
            loaded_elements,
            max_element_load,
            tangent_stiffness: self.tangent_stiffness(t, &delta),
            iterations,
        })
    }
}

/// Solves `(K + μI) x = b` on the leading `dims` (2 or 3) coordinates by Cholesky; the rest of
/// x is 0. `None` if the shifted matrix is not positive definite.
fn solve_spd(k: &[[f64; 3]; 3], mu: f64, b: &[f64; 3], dims: usize) -> Option<[f64; 3]> {
    let mut l = [[0.0; 3]; 3];
    for r in 0..dims {
        for c in 0..=r {
            let mut sum = k[r][c] + if r == c { mu } else { 0.0 };
            for p in 0..c {
                sum -= l[r][p] * l[c][p];
            }
            if r == c {
                if sum <= 0.0 || !sum.is_finite() {
                    return None;
                }
                l[r][r] = sum.sqrt();
            } else {
                l[r][c] = sum / l[c][c];
            }
        }
    }
    let mut y = [0.0; 3];
    for r in 0..dims {
        let mut sum = b[r];
        for p in 0..r {
            sum -= l[r][p] * y[p];
        }
        y[r] = sum / l[r][r];
    }
    let mut x = [0.0; 3];
    for r in (0..dims).rev() {
        let mut sum = y[r];
        for p in r + 1..dims {
            sum -= l[p][r] * x[p];
        }
        x[r] = sum / l[r][r];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ball(clearance: f64, contact_angle: f64) -> RollingBearingData {
        RollingBearingData {
            elements: 20,
            element_kind: RollingElementKind::Ball,
            contact_stiffness: 1.0e10,
            clearance,
            contact_angle,
            pitch_diameter: 0.07,
            element_diameter: 0.011,
            damping_factor: 1e-5,
            initial_angle: 0.1,
            axial: AxialLaw::OneSided,
        }
    }

    /// On the branch the deflections give, the held law is the full law bit for bit; a held
    /// element carries the odd extension −k_c|δ|^e a little past its switch (continuous with
    /// the loaded law), and an element held unloaded carries nothing though it is compressed.
    #[test]
    fn the_branch_held_force_is_the_law_on_its_branch_and_its_odd_extension_past_it() {
        for kind in [RollingElementKind::Ball, RollingElementKind::Roller] {
            let data = RollingBearingData { element_kind: kind, ..ball(2e-6, 0.0) };
            let b = RollingBearing::new(&data, 120.0, 0.0).unwrap();
            let (t, delta) = (0.004, [5e-6, 1.5e-6, 0.0]);
            let mut d = [0.0; 20];
            b.deflections(t, &delta, &mut d);
            let loaded: Vec<bool> = d.iter().map(|&x| x > 0.0).collect();
            assert!(loaded.iter().any(|&l| l) && !loaded.iter().all(|&l| l));
            assert_eq!(b.force_on_branch(t, &delta, &loaded), b.force(t, &delta));
            // Hold element j loaded and compare with the force computed element by element.
            let j = loaded.iter().position(|&l| !l).unwrap();
            let mut held = loaded.clone();
            held[j] = true;
            let theta = b.element_angle(j, t);
            let w = [theta.cos(), theta.sin(), 0.0];
            let q = -data.contact_stiffness * (-d[j]).powf(b.hertz_exponent());
            let expected: Vec<f64> = (0..3).map(|k| b.force(t, &delta)[k] - q * w[k]).collect();
            let got = b.force_on_branch(t, &delta, &held);
            for k in 0..3 {
                // One more term of size k_c|δ|^e ≤ 1e10·(1e-5)^1.5 = 0.3 N in the sum: round-off
                // 1e-15 of the total (≤ 1e3 N).
                assert!((got[k] - expected[k]).abs() <= 1e-12 * (1.0 + expected[k].abs()), "{kind:?} {k}");
            }
            // Held unloaded: a compressed element drops out of the sum.
            let i = loaded.iter().position(|&l| l).unwrap();
            let mut off = loaded.clone();
            off[i] = false;
            let theta = b.element_angle(i, t);
            let w = [theta.cos(), theta.sin(), 0.0];
            let q = data.contact_stiffness * d[i].powf(b.hertz_exponent());
            let got = b.force_on_branch(t, &delta, &off);
            for k in 0..3 {
                let expected = b.force(t, &delta)[k] + q * w[k];
                assert!((got[k] - expected).abs() <= 1e-12 * (1.0 + expected.abs()), "{kind:?} {k}");
            }
        }
    }

    #[test]
    fn cage_speed_and_element_angles() {
        let b = RollingBearing::new(&ball(0.0, 0.0), -150.0, 0.0).unwrap();
        let ratio = 0.5 * (1.0 - 0.011 / 0.07);
        assert!((b.cage_speed() + 150.0 * ratio).abs() < 1e-12);
        assert!((b.varying_compliance_frequency() - 20.0 * 150.0 * ratio).abs() < 1e-10);
        let t = 0.0123;
        let theta = b.element_angle(3, t);
        assert!((theta - (0.1 + 2.0 * PI * 3.0 / 20.0 - 150.0 * ratio * t)).abs() < 1e-14);
        // Deflection of element 3 by the SPEC formula.
        let delta = [2e-6, -1e-6, 0.0];
        let mut out = [0.0; 20];
        b.deflections(t, &delta, &mut out);
        assert!((out[3] - (delta[0] * theta.cos() + delta[1] * theta.sin())).abs() < 1e-20);
    }

    /// Rolling without slip on both races: the contact points on the races move at
    /// ω_i (d_m − D cos α)/2 and ω_o (d_m + D cos α)/2, the element centre at their mean, so
    /// ω_cage = [ω_i (d_m − D cos α) + ω_o (d_m + D cos α)]/(2 d_m). Checked here from the
    /// contact velocities directly, and for the rigid rotation ω_i = ω_o (ω_cage = ω_i, no
    /// element passes over either race).
    #[test]
    fn cage_speed_with_a_rotating_outer_race() {
        let alpha = 0.3;
        let (wi, wo) = (150.0, -40.0);
        let mut b = RollingBearing::new(&ball(0.0, alpha), wi, wo).unwrap();
        let (d_m, d) = (0.07, 0.011 * f64::cos(alpha));
        let inner_contact = wi * (d_m - d) / 2.0;
        let outer_contact = wo * (d_m + d) / 2.0;
        let expected = 0.5 * (inner_contact + outer_contact) / (d_m / 2.0);
        // A few operations on numbers of order 100: round-off 1e-13.
        assert!((b.cage_speed() - expected).abs() < 1e-12, "{} vs {expected}", b.cage_speed());
        assert_eq!(b.race_speeds(), [wi, wo]);
        assert!((b.varying_compliance_frequency() - 20.0 * expected.abs()).abs() < 1e-10);
        let [bpfi, bpfo] = b.race_passing_frequencies();
        assert!((bpfi - 20.0 * (wi - expected).abs()).abs() < 1e-10);
        assert!((bpfo - 20.0 * (wo - expected).abs()).abs() < 1e-10);
        // Element angles advance with the cage speed in the fixed frame.
        let t = 0.02;
        assert!((b.element_angle(0, t) - (0.1 + expected * t)).abs() < 1e-14);

        for w in [150.0, -37.5] {
            b.set_race_speeds(w, w);
            assert!((b.cage_speed() - w).abs() < 1e-12 * w.abs(), "rigid rotation: {} vs {w}", b.cage_speed());
            let [bpfi, bpfo] = b.race_passing_frequencies();
            assert!(bpfi < 1e-10 && bpfo < 1e-10);
        }
        // An outer race at rest gives back the classical ω_cage = ω_i (1 − D cos α/d_m)/2.
        b.set_race_speeds(wi, 0.0);
        assert!((b.cage_speed() - wi * 0.5 * (1.0 - d / d_m)).abs() < 1e-12);
        // Only the outer race turning: ω_cage = ω_o (1 + D cos α/d_m)/2.
        b.set_race_speeds(0.0, wo);
        assert!((b.cage_speed() - wo * 0.5 * (1.0 + d / d_m)).abs() < 1e-12);
        assert!(RollingBearing::new(&ball(0.0, alpha), wi, f64::NAN).is_err());
    }

    #[test]
    fn tangent_stiffness_is_the_derivative_of_the_force() {
        for kind in [RollingElementKind::Ball, RollingElementKind::Roller] {
            for &alpha in &[0.0, 0.4] {
                let data = RollingBearingData { element_kind: kind, ..ball(2e-6, alpha) };
                let b = RollingBearing::new(&data, 100.0, 0.0).unwrap();
                let t = 0.003;
                let delta = [9e-6, -4e-6, if alpha > 0.0 { 6e-6 } else { 0.0 }];
                let (_, k) = b.force_and_tangent_stiffness(t, &delta);
                for c in 0..3 {
                    let h = 1e-11;
                    let mut p = delta;
                    let mut m = delta;
                    p[c] += h;
                    m[c] -= h;
                    let (fp, fm) = (b.force(t, &p), b.force(t, &m));
                    for r in 0..3 {
                        let fd = -(fp[r] - fm[r]) / (2.0 * h);
                        // Central differences: truncation ~h²·k_c δ^{e−3} ≪ 1e-6 relative here,
                        // rounding ~ε·|F|/h ≈ 1e-16·1e4/1e-11 = 1e-1 N/m.
                        assert!((fd - k[r][c]).abs() < 1e-6 * (k[r][r].abs() + 1.0), "{kind:?} α {alpha}");
                    }
                }
                for r in 0..3 {
                    for c in 0..3 {
                        assert!((k[r][c] - k[c][r]).abs() <= 1e-15 * k[0][0]);
                    }
                }
            }
        }
    }

    #[test]
    fn remainder_plus_linear_force_is_the_hertz_force() {
        let b = RollingBearing::new(&ball(1e-6, 0.0), 100.0, 0.0).unwrap();
        let k_b = b.static_equilibrium(0.0, [3000.0, -1000.0, 0.0]).unwrap().tangent_stiffness;
        let delta = [3e-6, 2e-6, 0.0];
        let rem = b.remainder(0.01, &delta, &k_b);
        let f = b.force(0.01, &delta);
        for r in 0..3 {
            let lin: f64 = (0..3).map(|c| k_b[r][c] * delta[c]).sum();
            assert!((rem[r] - lin - f[r]).abs() < 1e-9);
        }
        let damping = b.damping_matrix(&k_b);
        assert!((damping[0][0] - 1e-5 * k_b[0][0]).abs() < 1e-9);
    }

    #[test]
    fn no_contact_inside_the_clearance() {
        let b = RollingBearing::new(&ball(5e-6, 0.0), 100.0, 0.0).unwrap();
        assert_eq!(b.force(0.2, &[3e-6, -3e-6, 0.0]), [0.0; 3]);
        let eq = b.static_equilibrium(0.0, [0.0; 3]).unwrap();
        assert_eq!((eq.loaded_elements, eq.deflection), (0, [0.0; 3]));
    }

    #[test]
    fn equilibrium_balances_the_load_in_any_direction() {
        for &(alpha, load) in &[(0.0, [1500.0, 2600.0, 0.0]), (0.3, [2000.0, -500.0, 1800.0])] {
            let b = RollingBearing::new(&ball(3e-6, alpha), 100.0, 0.0).unwrap();
            let eq = b.static_equilibrium(0.004, load).unwrap();
            let f = b.force(0.004, &eq.deflection);
            for k in 0..3 {
                assert!((f[k] + load[k]).abs() < 1e-9 * 3000.0, "α {alpha}: {f:?}");
            }
            assert!(eq.iterations < 50);
        }
    }

    #[test]
    fn preloaded_bearing_carries_load_on_every_element() {
        let b = RollingBearing::new(&ball(-2e-6, 0.0), 100.0, 0.0).unwrap();
        let eq = b.static_equilibrium(0.0, [0.0; 3]).unwrap();
        assert_eq!(eq.loaded_elements, 20);
        assert!(eq.deflection.iter().all(|d| d.abs() < 1e-15));
        let eq = b.static_equilibrium(0.0, [300.0, 0.0, 0.0]).unwrap();
        assert_eq!(eq.loaded_elements, 20);
        let f = b.force(0.0, &eq.deflection);
        assert!((f[0] + 300.0).abs() < 1e-9 && f[1].abs() < 1e-9);
    }

    #[test]
    fn force_varies_with_the_element_passing_period() {
        let b = RollingBearing::new(&ball(1e-6, 0.0), 300.0, 0.0).unwrap();
        let period = 2.0 * PI / b.varying_compliance_frequency();
        let delta = [12e-6, 3e-6, 0.0];
        let (f0, f_half, f_full) =
            (b.force(0.01, &delta), b.force(0.01 + 0.5 * period, &delta), b.force(0.01 + period, &delta));
        // One element pitch later the pattern repeats (rounding of the cage angle ~1e-15 rad).
        for k in 0..2 {
            assert!((f0[k] - f_full[k]).abs() < 1e-9 * f0[0].abs());
        }
        // Half a pitch later it differs: the varying-compliance excitation.
        assert!((f0[0] - f_half[0]).abs() > 1e-4 * f0[0].abs());
    }

    #[test]
    fn impossible_loads_are_refused() {
        let radial = RollingBearing::new(&ball(0.0, 0.0), 100.0, 0.0).unwrap();
        assert!(matches!(radial.static_equilibrium(0.0, [0.0, 0.0, 100.0]), Err(CouplingError::NoEquilibrium { .. })));
        // One angular-contact row cannot carry a radial load without an axial one.
        let angular = RollingBearing::new(&ball(0.0, 0.5), 100.0, 0.0).unwrap();
        assert!(matches!(
            angular.static_equilibrium(0.0, [1000.0, 0.0, 0.0]),
            Err(CouplingError::NoEquilibrium { .. })
        ));
        // The refusal names the keys that decide it, in short form.
        let text = angular.static_equilibrium(0.0, [1e308, 0.0, 0.0]).unwrap_err().to_string();
        assert!(text.contains("[1e308, 0, 0] N") && text.contains("contact_angle = 0.5 rad"), "{text}");
        assert!(!text.contains("00000000"), "{text}");
        assert!(RollingBearing::new(&RollingBearingData { elements: 2, ..ball(0.0, 0.0) }, 1.0, 0.0).is_err());
        assert!(
            RollingBearing::new(&RollingBearingData { element_diameter: 0.08, ..ball(0.0, 0.0) }, 1.0, 0.0).is_err()
        );
    }

    fn locating_ball(clearance: f64, alpha: f64) -> RollingBearing {
        RollingBearing::new(&RollingBearingData { axial: AxialLaw::Locating, ..ball(clearance, alpha) }, 100.0, 0.0)
            .unwrap()
    }

    fn ribbed_roller(clearance: f64, stiffness: f64, axial_play: f64) -> RollingBearing {
        let data = RollingBearingData {
            element_kind: RollingElementKind::Roller,
            axial: AxialLaw::Ribs { stiffness, clearance: axial_play },
            ..ball(clearance, 0.0)
        };
        RollingBearing::new(&data, 100.0, 0.0).unwrap()
    }

    /// A pure axial Δz on a locating ball bearing loads the N lines on one side equally, each by
    /// `δ = Δz sin α − c_r`, the others not at all: `F_z = ∓N k_c (|Δz| sin α − c_r)^{3/2} sin α`
    /// and no radial force (the N equal loads along w_j cancel radially: Σ cos θ_j = 0).
    #[test]
    fn a_locating_ball_bearing_under_pure_axial_displacement_follows_the_closed_form() {
        let (c_r, alpha) = (2e-6, 0.26);
        let b = locating_ball(c_r, alpha);
        assert_eq!(b.contact_count(), 40);
        assert!(b.carries_axial_load());
        for dz in [12e-6, -12e-6] {
            let f = b.force(0.003, &[0.0, 0.0, dz]);
            let d = dz.abs() * alpha.sin() - c_r;
            let expected = -dz.signum() * 20.0 * 1.0e10 * d.powf(1.5) * alpha.sin();
            // 20 terms of ~1e2 N: round-off 1e-14 of the total.
            assert!((f[2] - expected).abs() <= 1e-12 * expected.abs(), "{dz}: {} vs {expected}", f[2]);
            assert!(f[0].abs() <= 1e-12 * expected.abs() && f[1].abs() <= 1e-12 * expected.abs());
            // Exactly the lines on the compressed side touch.
            let mut defl = [0.0; 40];
            b.deflections(0.003, &[0.0, 0.0, dz], &mut defl);
            let (plus, minus) = defl.split_at(20);
            let (loaded, open) = if dz > 0.0 { (plus, minus) } else { (minus, plus) };
            assert!(loaded.iter().all(|&x| (x - d).abs() < 1e-18) && open.iter().all(|&x| x < 0.0));
            assert_eq!(b.loaded_elements(&defl), 20);
        }
        // Inside the axial play (|Δz| sin α < c_r) nothing touches.
        assert_eq!(b.force(0.0, &[0.0, 0.0, 0.9 * c_r / alpha.sin()]), [0.0; 3]);
    }

    /// Mirror symmetry z → −z of the locating law: F(Δx, Δy, −Δz) = (Fx, Fy, −Fz) at any Δ, and
    /// so a pure ±Δz gives ∓F_z. The one-sided law has no such symmetry.
    #[test]
    fn the_locating_laws_are_symmetric_in_the_axial_direction() {
        let bearings = [locating_ball(2e-6, 0.3), ribbed_roller(2e-6, 3e8, 4e-6)];
        for b in &bearings {
            for delta in [[7e-6, -3e-6, 9e-6], [0.0, 0.0, 15e-6], [-2e-6, 5e-6, 4e-6]] {
                let f = b.force(0.011, &delta);
                let g = b.force(0.011, &[delta[0], delta[1], -delta[2]]);
                let scale = f.iter().fold(1.0f64, |a, v| a.max(v.abs()));
                // The same terms summed in another order: round-off 1e-15 of the largest.
                assert!((f[0] - g[0]).abs() <= 1e-13 * scale && (f[1] - g[1]).abs() <= 1e-13 * scale);
                assert!((f[2] + g[2]).abs() <= 1e-13 * scale, "{f:?} {g:?}");
            }
        }
        let one_sided = RollingBearing::new(&ball(2e-6, 0.3), 100.0, 0.0).unwrap();
        assert!(one_sided.force(0.0, &[0.0, 0.0, 15e-6])[2] < 0.0);
        assert_eq!(one_sided.force(0.0, &[0.0, 0.0, -15e-6]), [0.0; 3]);
        // The reversed row is the one-sided row's mirror image, F_rev(Δx, Δy, Δz) =
        // mirror(F(Δx, Δy, −Δz)), term by term in the same order: exactly.
        let data = RollingBearingData { axial: AxialLaw::OneSidedReverse, ..ball(2e-6, 0.3) };
        let reverse = RollingBearing::new(&data, 100.0, 0.0).unwrap();
        for delta in [[7e-6, -3e-6, 9e-6], [0.0, 0.0, -15e-6], [-2e-6, 5e-6, -4e-6]] {
            let f = reverse.force(0.011, &delta);
            let g = one_sided.force(0.011, &[delta[0], delta[1], -delta[2]]);
            assert_eq!(f, [g[0], g[1], -g[2]]);
        }
        assert!(reverse.force(0.0, &[0.0, 0.0, -15e-6])[2] > 0.0 && reverse.carries_axial_load());
        let zero = RollingBearingData { axial: AxialLaw::OneSidedReverse, ..ball(2e-6, 0.0) };
        assert!(RollingBearing::new(&zero, 100.0, 0.0).is_err());
    }

    /// The rib contacts: free inside ±c_a/2, then ∓k_a(|Δz| − c_a/2) on the inner race; no
    /// radial force from a pure axial displacement.
    #[test]
    fn rib_contacts_are_two_unilateral_linear_springs() {
        let (k_a, play) = (3e8, 4e-6);
        let b = ribbed_roller(5e-6, k_a, play);
        assert_eq!(b.contact_count(), 22);
        assert_eq!(b.force(0.0, &[0.0, 0.0, 0.49 * play]), [0.0; 3]);
        for dz in [7e-6, -7e-6] {
            let f = b.force(0.0, &[0.0, 0.0, dz]);
            let expected = -dz.signum() * k_a * (dz.abs() - 0.5 * play);
            assert!((f[2] - expected).abs() <= 1e-15 * expected.abs() && f[0] == 0.0 && f[1] == 0.0);
            let k = b.tangent_stiffness(0.0, &[0.0, 0.0, dz]);
            assert_eq!(k[2][2], k_a);
        }
        let mut d = [0.0; 22];
        b.deflections(0.0, &[0.0, 0.0, 3e-6], &mut d);
        assert_eq!([d[20], d[21]], [3e-6 - 2e-6, -3e-6 - 2e-6]);
        assert_eq!(b.loaded_elements(&d), 0, "ribs are not rolling elements");
        assert_eq!((b.contact_name(20).as_str(), b.contact_name(21).as_str()), ("+z rib", "−z rib"));
        assert_eq!(b.contact_name(3), "element 3");
        let l = locating_ball(2e-6, 0.3);
        assert_eq!((l.contact_name(3).as_str(), l.contact_name(23).as_str()), ("element 3 + line", "element 3 − line"));
    }

    /// The tangent stiffness of the new laws against central differences of their force, at a
    /// state with both line families (or a rib) loaded.
    #[test]
    fn the_locating_laws_tangent_stiffness_is_the_derivative_of_their_force() {
        let bearings = [locating_ball(2e-6, 0.3), ribbed_roller(2e-6, 3e8, 4e-6)];
        for b in &bearings {
            let (t, delta) = (0.003, [9e-6, -4e-6, 5e-6]);
            let mut defl = vec![0.0; b.contact_count()];
            b.deflections(t, &delta, &mut defl);
            let n = b.element_count();
            assert!(defl[..n].iter().any(|&d| d > 0.0) && defl[n..].iter().any(|&d| d > 0.0), "both families");
            let (_, k) = b.force_and_tangent_stiffness(t, &delta);
            for c in 0..3 {
                let h = 1e-11;
                let (mut p, mut m) = (delta, delta);
                p[c] += h;
                m[c] -= h;
                let (fp, fm) = (b.force(t, &p), b.force(t, &m));
                for r in 0..3 {
                    let fd = -(fp[r] - fm[r]) / (2.0 * h);
                    // As in the one-sided test: truncation ≪ 1e-6, rounding ~1e-1 N/m. No
                    // contact switches within ±h here (every |δ| ≫ 1e-11 m).
                    assert!((fd - k[r][c]).abs() < 1e-6 * (k[r][r].abs() + 1.0), "{r}{c}: {fd} vs {}", k[r][c]);
                }
            }
            assert!(defl.iter().all(|d| d.abs() > 1e-9));
            for r in 0..3 {
                for c in 0..3 {
                    assert!((k[r][c] - k[c][r]).abs() <= 1e-15 * k[0][0]);
                }
            }
        }
    }

    /// Action = reaction and energy: the force on the inner race is minus the gradient of the
    /// elastic energy (so the outer race, which gets −F, sees the reaction), checked by finite
    /// differences of U; the static equilibrium balances a combined load with the axial part in
    /// either sense, and the held-branch force is the law on the branch of the deflections.
    #[test]
    fn the_locating_laws_derive_from_an_energy_and_carry_axial_load_both_ways() {
        let bearings = [locating_ball(2e-6, 0.3), ribbed_roller(2e-6, 3e8, 4e-6)];
        for b in &bearings {
            let (t, delta) = (0.002, [6e-6, 2e-6, -7e-6]);
            let f = b.force(t, &delta);
            for c in 0..3 {
                let h = 1e-10;
                let (mut p, mut m) = (delta, delta);
                p[c] += h;
                m[c] -= h;
                let grad = (b.energy(t, &p) - b.energy(t, &m)) / (2.0 * h);
                // U ~ 1e-2 J: rounding ε·U/h ~ 1e-8 N, truncation h²·|F''| ≪ 1e-6 N.
                assert!((grad + f[c]).abs() < 1e-6 * (1.0 + f[c].abs()), "{c}: {grad} vs {}", f[c]);
            }
            let mut defl = vec![0.0; b.contact_count()];
            b.deflections(t, &delta, &mut defl);
            let loaded: Vec<bool> = defl.iter().map(|&d| d > 0.0).collect();
            assert_eq!(b.force_on_branch(t, &delta, &loaded), f);
            for axial in [2500.0, -2500.0] {
                let load = [1800.0, -600.0, axial];
                let eq = b.static_equilibrium(t, load).unwrap();
                let f = b.force(t, &eq.deflection);
                for k in 0..3 {
                    assert!((f[k] + load[k]).abs() < 1e-9 * 3000.0, "{axial}: {f:?}");
                }
                assert!(eq.deflection[2].signum() == axial.signum() && eq.iterations < 60);
            }
        }
    }

    #[test]
    fn a_locating_ball_bearing_needs_a_contact_angle_and_ribs_need_a_stiffness() {
        let zero = RollingBearingData { axial: AxialLaw::Locating, ..ball(2e-6, 0.0) };
        let message = RollingBearing::new(&zero, 1.0, 0.0).unwrap_err().to_string();
        assert!(message.contains("zero axial stiffness") && message.contains("arccos"), "{message}");
        for (stiffness, clearance) in [(0.0, 1e-6), (1e8, -1e-6), (f64::NAN, 0.0)] {
            let data = RollingBearingData { axial: AxialLaw::Ribs { stiffness, clearance }, ..ball(2e-6, 0.0) };
            assert!(RollingBearing::new(&data, 1.0, 0.0).is_err());
        }
        let angular_ribs =
            RollingBearingData { axial: AxialLaw::Ribs { stiffness: 1e8, clearance: 0.0 }, ..ball(2e-6, 0.2) };
        assert!(RollingBearing::new(&angular_ribs, 1.0, 0.0).is_err());
    }

    /// The default law is SPEC §6's formula evaluated exactly as before the axial laws came:
    /// δ_j = w_j·Δ − c_r summed left to right, `F = −Σ k_c δ_j^e w_j`, `K = Σ e k_c δ_j^{e−1} w_j w_jᵀ`
    /// — bit for bit, so every existing model keeps its results.
    #[test]
    fn the_default_law_is_the_one_line_formula_bit_for_bit() {
        for kind in [RollingElementKind::Ball, RollingElementKind::Roller] {
            for alpha in [0.0, 0.35] {
                let data = RollingBearingData { element_kind: kind, ..ball(1.5e-6, alpha) };
                let b = RollingBearing::new(&data, 120.0, 0.0).unwrap();
                for (t, delta) in [(0.0, [4e-6, -2e-6, 3e-6]), (0.0137, [-7e-6, 1e-6, 8e-6]), (0.5, [1e-5, 1e-5, 0.0])]
                {
                    let phi = (data.initial_angle + b.cage_speed() * t).rem_euclid(2.0 * PI);
                    let (sp, cp) = phi.sin_cos();
                    let (mut f, mut k) = ([0.0; 3], [[0.0; 3]; 3]);
                    for j in 0..data.elements {
                        let (s, c) = (2.0 * PI * j as f64 / data.elements as f64).sin_cos();
                        let (ct, st) = (cp * c - sp * s, sp * c + cp * s);
                        let w = [ct * alpha.cos(), st * alpha.cos(), alpha.sin()];
                        let d = w[0] * delta[0] + w[1] * delta[1] + w[2] * delta[2] - data.clearance;
                        if d > 0.0 {
                            let (q, kt) = b.hertz(d);
                            for r in 0..3 {
                                f[r] -= q * w[r];
                                for cc in 0..3 {
                                    k[r][cc] += kt * w[r] * w[cc];
                                }
                            }
                        }
                    }
                    assert_eq!(b.force(t, &delta), f);
                    assert_eq!(b.force_and_tangent_stiffness(t, &delta), (f, k));
                    assert_eq!(b.contact_count(), data.elements);
                }
            }
        }
    }
}
