//! Rolling-element bearing coupling (SPEC §6; seed eq. (3), (4)).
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
//! (`e k_c δ^{e−1} → 0`); the switching functions δ_j ([`RollingBearing::deflections`]) are for
//! event location and bookkeeping, not for holding a branch.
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
}

/// Load distribution of a bearing in static equilibrium ([`RollingBearing::static_equilibrium`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BearingEquilibrium {
    /// Relative displacement Δ = u_inner − u_outer, m.
    pub deflection: [f64; 3],
    /// δ_j of every element (negative = no contact), m.
    pub element_deflections: Vec<f64>,
    /// Q_j of every element, N.
    pub element_loads: Vec<f64>,
    /// Number of elements with Q_j > 0.
    pub loaded_elements: usize,
    /// max_j Q_j, N.
    pub max_element_load: f64,
    /// Tangent stiffness at Δ, N/m: K_B of seed eq. (3).
    pub tangent_stiffness: [[f64; 3]; 3],
    /// Newton iterations used.
    pub iterations: usize,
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

    /// Writes δ_j(t, Δ) of every element into `out` (length N): the switching functions of
    /// the bearing (contact is lost where δ_j changes sign from + to −).
    ///
    /// # Panics
    /// If `out.len()` is not the number of elements (a programming error of the caller).
    pub fn deflections(&self, t: f64, delta: &[f64; 3], out: &mut [f64]) {
        assert_eq!(out.len(), self.pattern.len(), "one switching function per rolling element");
        let cage = self.cage(t);
        for (o, &e) in out.iter_mut().zip(&self.pattern) {
            let w = self.direction(cage, e);
            *o = w[0] * delta[0] + w[1] * delta[1] + w[2] * delta[2] - self.data.clearance;
        }
    }

    /// Elastic force of the elements on the inner race, `−Σ_j Q_j w_j`, N (the outer race gets
    /// the opposite).
    #[inline]
    pub fn force(&self, t: f64, delta: &[f64; 3]) -> [f64; 3] {
        let cage = self.cage(t);
        let mut f = [0.0; 3];
        for &e in &self.pattern {
            let w = self.direction(cage, e);
            let d = w[0] * delta[0] + w[1] * delta[1] + w[2] * delta[2] - self.data.clearance;
            if d > 0.0 {
                let (q, _) = self.hertz(d);
                for k in 0..3 {
                    f[k] -= q * w[k];
                }
            }
        }
        f
    }

    /// [`Self::force`] with each element held on a branch of its law, as the integrator needs
    /// between located contact switches: element j (in the order of [`Self::deflections`])
    /// acts if `loaded[j]`, whatever the sign of its deflection, with the odd extension
    /// `Q = k_c sign(δ)|δ|^e` of the Hertz law (C¹ through δ = 0); an unloaded element carries
    /// nothing even where δ > 0. Away from the switches this is [`Self::force`]; inside a trial
    /// step that crosses a switch it keeps the law smooth, so the step is rejected for its
    /// accuracy and not for the kink (the crossing is located and the step cut there).
    #[inline]
    pub fn force_on_branch(&self, t: f64, delta: &[f64; 3], loaded: &[bool]) -> [f64; 3] {
        let cage = self.cage(t);
        let mut f = [0.0; 3];
        for (&e, _) in self.pattern.iter().zip(loaded).filter(|(_, &on)| on) {
            let w = self.direction(cage, e);
            let d = w[0] * delta[0] + w[1] * delta[1] + w[2] * delta[2] - self.data.clearance;
            let q = if d >= 0.0 { self.hertz(d).0 } else { -self.hertz(-d).0 };
            for k in 0..3 {
                f[k] -= q * w[k];
            }
        }
        f
    }

    /// [`Self::force`] and the tangent stiffness `K = −∂f/∂Δ = Σ_{δ_j>0} e k_c δ_j^{e−1} w_j w_jᵀ`
    /// (symmetric, positive semi-definite), N/m.
    #[inline]
    pub fn force_and_tangent_stiffness(&self, t: f64, delta: &[f64; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
        let cage = self.cage(t);
        let mut f = [0.0; 3];
        let mut stiffness = [[0.0; 3]; 3];
        for &e in &self.pattern {
            let w = self.direction(cage, e);
            let d = w[0] * delta[0] + w[1] * delta[1] + w[2] * delta[2] - self.data.clearance;
            if d > 0.0 {
                let (q, kt) = self.hertz(d);
                for r in 0..3 {
                    f[r] -= q * w[r];
                    for c in 0..3 {
                        stiffness[r][c] += kt * w[r] * w[c];
                    }
                }
            }
        }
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

    /// `U(Δ) = Σ k_c ⟨δ_j⟩^{e+1}/(e+1)`, the elastic energy whose gradient is `−F(Δ)`.
    fn energy(&self, t: f64, delta: &[f64; 3]) -> f64 {
        let cage = self.cage(t);
        let mut u = 0.0;
        for &e in &self.pattern {
            let w = self.direction(cage, e);
            let d = w[0] * delta[0] + w[1] * delta[1] + w[2] * delta[2] - self.data.clearance;
            if d > 0.0 {
                u += self.hertz(d).0 * d / (self.exponent + 1.0);
            }
        }
        u
    }

    /// Static equilibrium `F(Δ) + load = 0` of the inner race under an external `load` (N, on
    /// the inner race, e.g. `[F_r, 0, 0]` for a radial load along x), at the element positions
    /// of time t.
    ///
    /// Newton's method on Δ, globalised as the minimisation of the convex energy
    /// `U(Δ) − loadᵀΔ` (the Hertz law is the gradient of a convex potential, so the
    /// equilibrium is unique where it exists, and a descent step with backtracking always
    /// makes progress). With α = 0 the axial direction carries nothing: Δz stays 0 and an axial
    /// load is refused. A load that no set of contacts can carry (e.g. a purely radial load on
    /// one angular-contact row) fails with [`CouplingError::NoEquilibrium`].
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
        let dims = if self.sin_alpha > 0.0 { 3 } else { 2 };
        if dims == 2 && load[2] != 0.0 {
            return Err(fail("an axial load on a bearing with zero contact angle"));
        }
        let load_norm = (load[0] * load[0] + load[1] * load[1] + load[2] * load[2]).sqrt();
        let n = self.pattern.len();
        let k_c = self.data.contact_stiffness;
        let e = self.exponent;
        let clearance = self.data.clearance;
        let mut delta = [0.0; 3];
        let mut iterations = 0;
        if load_norm > 0.0 || clearance < 0.0 {
            // Stribeck's estimate Q_max ≈ 5 F / N sets the deflection and stiffness scales.
            let q_est = (5.0 * load_norm / n as f64).max(k_c * clearance.min(0.0).abs().powf(e));
            let deflection_scale = (q_est / k_c).powf(1.0 / e).max(f64::MIN_POSITIVE);
            let stiffness_scale = e * k_c * deflection_scale.powf(e - 1.0) * n as f64 / 4.0;
            if load_norm > 0.0 {
                let u = [load[0] / load_norm, load[1] / load_norm, load[2] / load_norm];
                let cage = self.cage(t);
                let best = self
                    .pattern
                    .iter()
                    .map(|&el| {
                        let w = self.direction(cage, el);
                        w[0] * u[0] + w[1] * u[1] + w[2] * u[2]
                    })
                    .fold(f64::NEG_INFINITY, f64::max);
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
        let mut element_deflections = vec![0.0; n];
        self.deflections(t, &delta, &mut element_deflections);
        let element_loads: Vec<f64> =
            element_deflections.iter().map(|&d| if d > 0.0 { self.hertz(d).0 } else { 0.0 }).collect();
        let loaded_elements = element_loads.iter().filter(|&&q| q > 0.0).count();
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
}
