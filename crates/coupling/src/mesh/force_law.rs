//! The backlash force law of a gear mesh (SPEC §5; the function f_z of seed eq. (6)).
//!
//! # The two contacts
//!
//! The front (driving) flanks and the back flanks are two independent unilateral contacts, each
//! along its own normal ([`super::Flank`]). With the front gearing deformation `GD = d − Δ(t)`,
//! the back one `GD_b = d_b + Δ(t)` (`d`, `d_b` the flank approaches of
//! [`super::MeshGeometry::deformation_on`], Δ the transmission error) and the backlash c ≥ 0:
//!
//! | contact | condition | contact force, N |
//! |---|---|---|
//! | front | `GD > 0` | `F = k(t)·GD + b·dGD/dt`, along `n` |
//! | back | `GD_b ≥ c` | `F_b = k(t)·(GD_b − c) + b·dGD_b/dt`, along `n_b` |
//! | neither | | `F = b·dGD/dt` along `n` if damping acts always, else 0 |
//!
//! The back gap is measured with `+Δ`: the transmission error is an error of the driven gear's
//! position along the line of action, so what closes the front gap by Δ opens the back gap by Δ,
//! and in pure torsion (`d_b = −d`) `GD_b = −GD`, the back condition is `GD ≤ −c` and the back
//! force along `n_b` is today's one-dimensional inverse force `k(GD + c) + b·dGD/dt` along `n`
//! with the sign reversed. **Deviation from SPEC §5:** it prints the back condition as
//! `d_b − Δ_z ≥ c_z`, which in torsion is `d + Δ ≤ −c`, not the `GD ≤ −c` of the one-dimensional
//! law it says it reduces to; the `+Δ` form is the one consistent with that reduction.
//!
//! The damping of the "neither" row stays along the front normal because the paper keeps b in
//! the linear operator along n (14); in contact each contact carries its own damping, so the
//! torsional reduction counts b once.
//!
//! Both contacts at once cannot happen in pure torsion (it would need `GD > 0` and `GD ≤ −c`);
//! only a radial approach of the gear centres, which closes both gaps (the reverse of the
//! centre-distance test of [`super::geometry`]), can make it. [`Contact::regime`] reports it as
//! inverse mesh.
//!
//! The integrator keeps the contact state fixed within a step (the `*_on` evaluations take it as
//! an argument) and switches at the located roots of the two switching functions
//! `[GD, c − GD_b]` ([`BacklashLaw::flank_switching_functions`]): the front contact holds while
//! the first is positive, the back contact while the second is ≤ 0 (so `GD = −c` in torsion
//! counts as inverse mesh, as in the one-dimensional law).
//!
//! # The torsional reduction
//!
//! [`BacklashLaw::force`], [`BacklashLaw::regime`] and [`BacklashLaw::switching_functions`] are
//! the one-dimensional law of GD alone, along the front normal:
//!
//! | regime | condition | normal force F |
//! |---|---|---|
//! | [`MeshRegime::Normal`] | GD > 0 | `k(t)·GD + b·dGD/dt` |
//! | [`MeshRegime::Interruption`] | −c < GD ≤ 0 | elastic 0 (+ `b·dGD/dt` if damping acts always) |
//! | [`MeshRegime::Inverse`] | GD ≤ −c | `k(t)·(GD + c) + b·dGD/dt` |
//!
//! It equals the two-contact law for torsional motion only: its inverse force acts along the
//! front normal, whose radial part pulls the gears together where the back flanks push them
//! apart (an error of `2|F| sin α_w cos β_b` in the transverse load on the bearings).

use crate::error::{non_negative, CouplingError};

/// Contact state of a mesh, from its gearing deformation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MeshRegime {
    /// GD > 0: the driving flanks are in contact.
    Normal,
    /// −c < GD ≤ 0: free flight inside the backlash (mesh interruption).
    Interruption,
    /// GD ≤ −c: the back flanks are in contact (inverse mesh).
    Inverse,
}

/// Which flanks are in contact (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Contact {
    /// The front (driving) flanks touch: `GD > 0`.
    pub front: bool,
    /// The back flanks touch: `GD_b ≥ c`.
    pub back: bool,
}

impl Contact {
    /// No contact (free flight inside the backlash).
    pub const NONE: Contact = Contact { front: false, back: false };

    /// The contact state from the switching functions `[GD, c − GD_b]` of
    /// [`BacklashLaw::flank_switching_functions`]: front if the first is `> 0`, back if the
    /// second is `≤ 0`.
    #[inline]
    pub fn from_switching_functions(values: [f64; 2]) -> Self {
        Contact { front: values[0] > 0.0, back: values[1] <= 0.0 }
    }

    /// The regime this state is reported as: [`MeshRegime::Normal`] for the front flanks alone,
    /// [`MeshRegime::Interruption`] for neither, [`MeshRegime::Inverse`] whenever the back
    /// flanks touch (both at once needs a radial approach of the gears, module docs).
    #[inline]
    pub fn regime(self) -> MeshRegime {
        match (self.front, self.back) {
            (_, true) => MeshRegime::Inverse,
            (true, false) => MeshRegime::Normal,
            (false, false) => MeshRegime::Interruption,
        }
    }
}

impl From<MeshRegime> for Contact {
    /// The contact state of a torsional regime (front alone, neither, back alone).
    fn from(regime: MeshRegime) -> Self {
        match regime {
            MeshRegime::Normal => Contact { front: true, back: false },
            MeshRegime::Interruption => Contact::NONE,
            MeshRegime::Inverse => Contact { front: false, back: true },
        }
    }
}

/// The two contact force magnitudes of a mesh, N.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlankForces {
    /// Along the front normal n (positive pushes the driven gear along n); includes the damping
    /// of free flight when it acts always.
    pub front: f64,
    /// Along the back normal n_b (positive pushes the driven gear along n_b).
    pub back: f64,
}

/// When the mesh damping b acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum DampingMode {
    /// In every regime, as the paper keeps b in the linear operator (14) (default).
    #[default]
    Always,
    /// Only while flanks are in contact (normal or inverse mesh).
    Contact,
}

/// Backlash, damping and damping mode of one mesh; the stiffness comes per call (it varies in
/// time, [`super::MeshStiffness`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BacklashLaw {
    backlash: f64,
    damping: f64,
    mode: DampingMode,
}

impl BacklashLaw {
    /// Backlash c ≥ 0 (m), damping b ≥ 0 (N s/m).
    pub fn new(backlash: f64, damping: f64, mode: DampingMode) -> Result<Self, CouplingError> {
        Ok(BacklashLaw {
            backlash: non_negative("backlash", backlash)?,
            damping: non_negative("damping", damping)?,
            mode,
        })
    }

    /// Backlash c, m.
    pub fn backlash(&self) -> f64 {
        self.backlash
    }

    /// Damping b, N s/m.
    pub fn damping(&self) -> f64 {
        self.damping
    }

    /// When the damping acts (SPEC §5: `always`, the paper's, or only in `contact`).
    pub fn damping_mode(&self) -> DampingMode {
        self.mode
    }

    /// Changes the backlash c (a backlash sweep), m.
    pub fn set_backlash(&mut self, backlash: f64) -> Result<(), CouplingError> {
        self.backlash = non_negative("backlash", backlash)?;
        Ok(())
    }

    /// Changes the damping b (a damping sweep), N s/m.
    pub fn set_damping(&mut self, damping: f64) -> Result<(), CouplingError> {
        self.damping = non_negative("damping", damping)?;
        Ok(())
    }

    /// The contact state of the front and back gearing deformations `GD`, `GD_b` (m).
    #[inline]
    pub fn contact(&self, gearing_deformation: f64, back_gearing_deformation: f64) -> Contact {
        Contact::from_switching_functions(self.flank_switching_functions(gearing_deformation, back_gearing_deformation))
    }

    /// The switching functions `[GD, c − GD_b]` of the two contacts: the front contact changes
    /// where the first changes sign, the back contact where the second does. In torsion
    /// (`GD_b = −GD`) they are [`Self::switching_functions`].
    #[inline]
    pub fn flank_switching_functions(&self, gearing_deformation: f64, back_gearing_deformation: f64) -> [f64; 2] {
        [gearing_deformation, self.backlash - back_gearing_deformation]
    }

    /// The contact forces of the given contact state (not checked against the deformations:
    /// within a step the integrator evaluates one smooth branch), for the stiffness k (N/m), the
    /// front and back gearing deformations (m) and their rates (m/s).
    #[inline]
    pub fn flank_forces(
        &self,
        contact: Contact,
        stiffness: f64,
        gearing_deformation: f64,
        rate: f64,
        back_gearing_deformation: f64,
        back_rate: f64,
    ) -> FlankForces {
        let front = if contact.front {
            stiffness * gearing_deformation + self.damping * rate
        } else if !contact.back && self.mode == DampingMode::Always {
            self.damping * rate
        } else {
            0.0
        };
        let back = if contact.back {
            stiffness * (back_gearing_deformation - self.backlash) + self.damping * back_rate
        } else {
            0.0
        };
        FlankForces { front, back }
    }

    /// The regime of a gearing deformation GD (m), torsional reduction.
    #[inline]
    pub fn regime(&self, gearing_deformation: f64) -> MeshRegime {
        if gearing_deformation > 0.0 {
            MeshRegime::Normal
        } else if gearing_deformation > -self.backlash {
            MeshRegime::Interruption
        } else {
            MeshRegime::Inverse
        }
    }

    /// The switching functions `[GD, GD + c]` of the torsional reduction: the regime changes
    /// where one of them changes sign (loss/regain of contact of the driving flanks, resp. of
    /// the back flanks).
    #[inline]
    pub fn switching_functions(&self, gearing_deformation: f64) -> [f64; 2] {
        [gearing_deformation, gearing_deformation + self.backlash]
    }

    /// Normal force of the given regime along the front normal, N, torsional reduction (module
    /// docs), for the stiffness k (N/m), the gearing deformation GD (m) and its rate (m/s). The
    /// regime is taken as given, not checked against GD: within a step the integrator evaluates
    /// one smooth branch.
    #[inline]
    pub fn force(&self, regime: MeshRegime, stiffness: f64, gearing_deformation: f64, rate: f64) -> f64 {
        let damping = self.damping * rate;
        match regime {
            MeshRegime::Normal => stiffness * gearing_deformation + damping,
            MeshRegime::Interruption => match self.mode {
                DampingMode::Always => damping,
                DampingMode::Contact => 0.0,
            },
            MeshRegime::Inverse => stiffness * (gearing_deformation + self.backlash) + damping,
        }
    }

    /// Normal force with the regime taken from GD, N.
    #[inline]
    pub fn force_at(&self, stiffness: f64, gearing_deformation: f64, rate: f64) -> f64 {
        self.force(self.regime(gearing_deformation), stiffness, gearing_deformation, rate)
    }

    /// The correction of seed eq. (6): the part of the force that the linearised mesh
    /// `k̄·GD + b·dGD/dt` does not represent, `F − k̄·GD − b·dGD/dt`, N. It is
    /// `(k(t) − k̄)·GD` in normal mesh, `−k̄·GD` (and `−b·dGD/dt` in contact mode) during
    /// interruption, `(k(t) − k̄)·GD + k(t)·c` in inverse mesh.
    #[inline]
    pub fn correction(
        &self,
        regime: MeshRegime,
        stiffness: f64,
        mean_stiffness: f64,
        gearing_deformation: f64,
        rate: f64,
    ) -> f64 {
        self.force(regime, stiffness, gearing_deformation, rate)
            - (mean_stiffness * gearing_deformation + self.damping * rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const K: f64 = 5e8;
    const C: f64 = 12e-6;
    const B: f64 = 1.63e3;

    #[test]
    fn regimes_follow_the_sign_of_gd_and_gd_plus_c() {
        let law = BacklashLaw::new(C, B, DampingMode::Always).unwrap();
        assert_eq!(law.regime(1e-9), MeshRegime::Normal);
        assert_eq!(law.regime(0.0), MeshRegime::Interruption);
        assert_eq!(law.regime(-C + 1e-9), MeshRegime::Interruption);
        assert_eq!(law.regime(-C), MeshRegime::Inverse);
        assert_eq!(law.regime(-1e-3), MeshRegime::Inverse);
        assert_eq!(law.switching_functions(-5e-6), [-5e-6, -5e-6 + C]);
        // Zero backlash: no interruption band.
        let tight = BacklashLaw::new(0.0, B, DampingMode::Always).unwrap();
        assert_eq!(tight.regime(0.0), MeshRegime::Inverse);
    }

    #[test]
    fn force_law_per_regime_and_damping_mode() {
        let always = BacklashLaw::new(C, B, DampingMode::Always).unwrap();
        let contact = BacklashLaw::new(C, B, DampingMode::Contact).unwrap();
        let (gd, v) = (3e-6, 0.01);
        assert_eq!(always.force_at(K, gd, v), K * gd + B * v);
        assert_eq!(contact.force_at(K, gd, v), K * gd + B * v);
        let gd = -5e-6;
        assert_eq!(always.force_at(K, gd, v), B * v);
        assert_eq!(contact.force_at(K, gd, v), 0.0);
        let gd = -20e-6;
        assert_eq!(always.force_at(K, gd, v), K * (gd + C) + B * v);
        assert_eq!(contact.force_at(K, gd, v), K * (gd + C) + B * v);
        // The elastic force is continuous at both switches.
        for law in [always, contact] {
            assert_eq!(law.force(MeshRegime::Normal, K, 0.0, 0.0), law.force(MeshRegime::Interruption, K, 0.0, 0.0));
            let f_inv = law.force(MeshRegime::Inverse, K, -C, 0.0);
            assert!(f_inv.abs() < 1e-20 && law.force(MeshRegime::Interruption, K, -C, 0.0) == 0.0);
        }
    }

    #[test]
    fn correction_completes_the_linear_mesh() {
        let k_mean = 4.2e8;
        for mode in [DampingMode::Always, DampingMode::Contact] {
            let law = BacklashLaw::new(C, B, mode).unwrap();
            for &gd in &[4e-6, -3e-6, -30e-6] {
                let v = -0.02;
                let r = law.regime(gd);
                let total = k_mean * gd + B * v + law.correction(r, K, k_mean, gd, v);
                assert!((total - law.force(r, K, gd, v)).abs() < 1e-9);
            }
            // Constant stiffness in normal mesh: nothing to correct.
            assert_eq!(law.correction(MeshRegime::Normal, k_mean, k_mean, 4e-6, 0.3), 0.0);
        }
    }

    #[test]
    fn negative_parameters_are_refused() {
        assert!(BacklashLaw::new(-1e-6, B, DampingMode::Always).is_err());
        assert!(BacklashLaw::new(C, f64::NAN, DampingMode::Always).is_err());
    }

    #[test]
    fn contacts_follow_the_two_switching_functions() {
        let law = BacklashLaw::new(C, B, DampingMode::Always).unwrap();
        let front = Contact { front: true, back: false };
        let back = Contact { front: false, back: true };
        let both = Contact { front: true, back: true };
        assert_eq!(law.contact(1e-9, -1e-9), front);
        assert_eq!(law.contact(0.0, 0.0), Contact::NONE);
        assert_eq!(law.contact(-5e-6, C - 1e-9), Contact::NONE);
        // GD_b = c exactly is back contact (as GD = −c is inverse mesh in torsion).
        assert_eq!(law.contact(-C, C), back);
        assert_eq!(law.contact(-1e-3, 1e-3), back);
        // A radial approach can close both gaps.
        assert_eq!(law.contact(1e-6, C + 1e-6), both);
        assert_eq!(law.flank_switching_functions(-5e-6, 5e-6), [-5e-6, C - 5e-6]);
        assert_eq!(front.regime(), MeshRegime::Normal);
        assert_eq!(Contact::NONE.regime(), MeshRegime::Interruption);
        assert_eq!(back.regime(), MeshRegime::Inverse);
        assert_eq!(both.regime(), MeshRegime::Inverse);
        for r in [MeshRegime::Normal, MeshRegime::Interruption, MeshRegime::Inverse] {
            assert_eq!(Contact::from(r).regime(), r);
        }
        // Zero backlash, torsion: GD = 0 is back contact, as in the one-dimensional law.
        let tight = BacklashLaw::new(0.0, B, DampingMode::Always).unwrap();
        assert_eq!(tight.contact(0.0, -0.0), back);
    }

    #[test]
    fn flank_forces_per_contact_and_damping_mode() {
        let (gd, v, gd_b, v_b) = (3e-6, 0.01, 15e-6, -0.02);
        let both = Contact { front: true, back: true };
        for mode in [DampingMode::Always, DampingMode::Contact] {
            let law = BacklashLaw::new(C, B, mode).unwrap();
            let f = |c: Contact| law.flank_forces(c, K, gd, v, gd_b, v_b);
            let front = K * gd + B * v;
            let back = K * (gd_b - C) + B * v_b;
            assert_eq!(f(Contact::from(MeshRegime::Normal)), FlankForces { front, back: 0.0 });
            assert_eq!(f(Contact::from(MeshRegime::Inverse)), FlankForces { front: 0.0, back });
            assert_eq!(f(both), FlankForces { front, back });
            let free = if mode == DampingMode::Always { B * v } else { 0.0 };
            assert_eq!(f(Contact::NONE), FlankForces { front: free, back: 0.0 });
        }
        // The elastic back force vanishes where its contact starts.
        let law = BacklashLaw::new(C, B, DampingMode::Contact).unwrap();
        assert_eq!(law.flank_forces(Contact::from(MeshRegime::Inverse), K, -C, 0.0, C, 0.0).back, 0.0);
    }

    #[test]
    fn flank_law_in_torsion_is_the_one_dimensional_law() {
        // GD_b = −GD, dGD_b/dt = −dGD/dt. Exact equality: IEEE rounding commutes with negation,
        // so k((−GD) − c) + b(−v) is bit for bit −(k(GD + c) + bv).
        for mode in [DampingMode::Always, DampingMode::Contact] {
            for c in [C, 0.0] {
                let law = BacklashLaw::new(c, B, mode).unwrap();
                for &gd in &[4e-6, 0.0, -3e-6, -c, -12.5e-6, -30e-6] {
                    for &v in &[0.03, -0.02, 0.0] {
                        let regime = law.regime(gd);
                        let contact = law.contact(gd, -gd);
                        assert_eq!(contact.regime(), regime, "GD = {gd}, c = {c}");
                        assert_eq!(law.flank_switching_functions(gd, -gd), law.switching_functions(gd));
                        // On every branch, not only the one GD selects.
                        for r in [MeshRegime::Normal, MeshRegime::Interruption, MeshRegime::Inverse] {
                            let f = law.flank_forces(Contact::from(r), K, gd, v, -gd, -v);
                            let along_n = f.front - f.back;
                            assert_eq!(along_n, law.force(r, K, gd, v), "{r:?} GD = {gd} v = {v}");
                        }
                    }
                }
            }
        }
    }
}
