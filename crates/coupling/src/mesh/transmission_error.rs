//! Kinematic transmission error Δ(t) = Σ_k A_k sin(k Ω t + φ_k), Ω = 2π/T (SPEC §5, seed
//! eq. (7), (10)).
//!
//! The harmonics are stored once; evaluation is allocation-free. The mesh angle is reduced to
//! one cycle (`Ω t = 2π·frac(t/T)`) before the harmonics are formed, so long runs (10⁴ and more
//! mesh periods) lose no phase accuracy to a large argument of `sin`.

use crate::error::{finite, positive, CouplingError};
use std::f64::consts::PI;

/// One harmonic of the transmission error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// Amplitude A_k, m.
    pub amplitude: f64,
    /// Phase φ_k, rad.
    pub phase: f64,
}

/// Δ(t) of one mesh for one mesh period T.
#[derive(Debug, Clone, PartialEq)]
pub struct TransmissionError {
    /// `(A_k, cos φ_k, sin φ_k)` of harmonic k = 1, 2, …
    harmonics: Vec<(f64, f64, f64)>,
    source: Vec<Harmonic>,
    period: f64,
}

impl TransmissionError {
    /// Harmonic k + 1 is `harmonics[k]` (the first mesh harmonic first). `period` is the mesh
    /// period T, s.
    pub fn new(harmonics: &[Harmonic], period: f64) -> Result<Self, CouplingError> {
        let period = positive("period", period)?;
        for h in harmonics {
            finite("transmission_error.amplitude", h.amplitude)?;
            finite("transmission_error.phase", h.phase)?;
        }
        Ok(TransmissionError {
            harmonics: harmonics.iter().map(|h| (h.amplitude, h.phase.cos(), h.phase.sin())).collect(),
            source: harmonics.to_vec(),
            period,
        })
    }

    /// No transmission error (Δ ≡ 0).
    pub fn zero(period: f64) -> Result<Self, CouplingError> {
        Self::new(&[], period)
    }

    /// From `(amplitude m, phase rad)` pairs, the model crate's representation.
    pub fn from_pairs(pairs: &[(f64, f64)], period: f64) -> Result<Self, CouplingError> {
        let h: Vec<Harmonic> = pairs.iter().map(|&(amplitude, phase)| Harmonic { amplitude, phase }).collect();
        Self::new(&h, period)
    }

    /// The harmonics as given.
    pub fn harmonics(&self) -> &[Harmonic] {
        &self.source
    }

    /// Mesh period T, s.
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Scales every amplitude to `scale` times the given one (a transmission-error sweep);
    /// the harmonics as given ([`Self::harmonics`]) stay the reference, so the result does not
    /// depend on earlier scalings.
    pub fn set_amplitude_scale(&mut self, scale: f64) -> Result<(), CouplingError> {
        let scale = finite("transmission_error scale", scale)?;
        for (h, given) in self.harmonics.iter_mut().zip(&self.source) {
            h.0 = scale * given.amplitude;
        }
        Ok(())
    }

    /// Changes the mesh period (a new driving speed) without allocating.
    pub fn set_period(&mut self, period: f64) -> Result<(), CouplingError> {
        self.period = positive("period", period)?;
        Ok(())
    }

    /// `(Δ(t), dΔ/dt)`, m and m/s.
    #[inline]
    pub fn value_and_rate(&self, t: f64) -> (f64, f64) {
        if self.harmonics.is_empty() {
            return (0.0, 0.0);
        }
        let cycles = t / self.period;
        let theta = 2.0 * PI * (cycles - cycles.floor());
        let omega = 2.0 * PI / self.period;
        // sin(kθ), cos(kθ) by the angle-addition recurrence from one sin_cos: the error grows
        // like k·ε, negligible for the few harmonics of a TE.
        let (s1, c1) = theta.sin_cos();
        let (mut sk, mut ck) = (s1, c1);
        let (mut value, mut rate) = (0.0, 0.0);
        for (k, &(amplitude, cos_phi, sin_phi)) in self.harmonics.iter().enumerate() {
            let kf = (k + 1) as f64;
            // sin(kθ + φ) = sin kθ cos φ + cos kθ sin φ, cos(kθ + φ) = cos kθ cos φ − sin kθ sin φ.
            value += amplitude * (sk * cos_phi + ck * sin_phi);
            rate += amplitude * kf * omega * (ck * cos_phi - sk * sin_phi);
            let next_s = sk * c1 + ck * s1;
            ck = ck * c1 - sk * s1;
            sk = next_s;
        }
        (value, rate)
    }

    /// Δ(t), m.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.value_and_rate(t).0
    }

    /// dΔ/dt, m/s.
    #[inline]
    pub fn rate(&self, t: f64) -> f64 {
        self.value_and_rate(t).1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_te(period: f64) -> TransmissionError {
        // The paper's G1 amplitudes (5, 2.5, 1.66 µm) with arbitrary phases.
        TransmissionError::from_pairs(&[(5e-6, 0.0), (2.5e-6, 0.4), (1.66e-6, -1.1)], period).unwrap()
    }

    #[test]
    fn value_is_the_fourier_sum() {
        let t_mesh = 1.3e-3;
        let te = paper_te(t_mesh);
        let omega = 2.0 * PI / t_mesh;
        for step in 0..500 {
            let t = step as f64 * 3.7e-5;
            let direct: f64 = te
                .harmonics()
                .iter()
                .enumerate()
                .map(|(k, h)| h.amplitude * ((k + 1) as f64 * omega * t + h.phase).sin())
                .sum();
            // Direct evaluation with arguments up to ~270 rad loses ~3e-14 rad of phase, i.e.
            // ~1e-19 m at these amplitudes; 1e-17 m leaves two orders of headroom.
            assert!((te.value(t) - direct).abs() < 1e-17, "t = {t}");
        }
    }

    #[test]
    fn rate_is_the_derivative() {
        let te = paper_te(1.3e-3);
        for step in 0..200 {
            let t = 0.01 + step as f64 * 1.1e-5;
            let h = 1e-9;
            let fd = (te.value(t + h) - te.value(t - h)) / (2.0 * h);
            // Central difference error ~ h² Δ''' ≈ 1e-18·(3Ω)³·5e-6 ≈ 5e-13, rounding ~1e-20/1e-9.
            assert!((te.rate(t) - fd).abs() < 1e-7 * te.rate(t).abs().max(1e-3), "t = {t}");
        }
    }

    #[test]
    fn periodic_in_the_mesh_period_even_after_many_periods() {
        let t_mesh = 1.0 / 1733.0;
        let te = paper_te(t_mesh);
        let t = 0.2345 * t_mesh;
        // t + 20000 T carries ~1e-11 cycles of rounding (ulp of t and of t/T), i.e. about
        // 2π·3·5e-6·1e-11 ≈ 1e-15 m; 1e-14 m is the bound.
        assert!((te.value(t) - te.value(t + 20_000.0 * t_mesh)).abs() < 1e-14);
        assert_eq!(TransmissionError::zero(1.0).unwrap().value_and_rate(3.0), (0.0, 0.0));
    }
}
