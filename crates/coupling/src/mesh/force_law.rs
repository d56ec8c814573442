//! The backlash force law of a gear mesh (SPEC §5; the function f_z of seed eq. (6)).
//!
//! With the gearing deformation `GD = d − Δ(t)` and the backlash c ≥ 0:
//!
//! | regime | condition | normal force F |
//! |---|---|---|
//! | [`MeshRegime::Normal`] | GD > 0 | `k(t)·GD + b·dGD/dt` |
//! | [`MeshRegime::Interruption`] | −c < GD ≤ 0 | elastic 0 (+ `b·dGD/dt` if damping acts always) |
//! | [`MeshRegime::Inverse`] | GD ≤ −c | `k(t)·(GD + c) + b·dGD/dt` |
//!
//! The integrator keeps the regime fixed within a step ([`BacklashLaw::force`] takes it as an
//! argument) and switches at the located roots of the two switching functions `GD` and
//! `GD + c` ([`BacklashLaw::switching_functions`]). The inverse mesh uses the same normal as the
//! forward mesh (the back flanks' line of action is the mirror one; for torsion both act on the
//! base radii, so the error is in the direction of the small transverse bearing load only).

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

    /// Changes the damping b (a damping sweep), N s/m.
    pub fn set_damping(&mut self, damping: f64) -> Result<(), CouplingError> {
        self.damping = non_negative("damping", damping)?;
        Ok(())
    }

    /// The regime of a gearing deformation GD (m).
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

    /// The switching functions `[GD, GD + c]`: the regime changes where one of them changes
    /// sign (loss/regain of contact of the driving flanks, resp. of the back flanks).
    #[inline]
    pub fn switching_functions(&self, gearing_deformation: f64) -> [f64; 2] {
        [gearing_deformation, gearing_deformation + self.backlash]
    }

    /// Normal force of the given regime, N, for the stiffness k (N/m), the gearing deformation
    /// GD (m) and its rate (m/s). The regime is taken as given, not checked against GD: within
    /// a step the integrator evaluates one smooth branch.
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
}
