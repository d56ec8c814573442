//! The period of a stroboscopic sequence: how many distinct Poincaré points an attractor has.

use crate::simulate::StroboscopicSample;

/// The smallest P ≤ `max_period` for which the samples repeat with period P over the whole
/// sequence — `|s_{k+P} − s_k|` within `tolerance·scale` in GD and `tolerance·scale·Ω` in
/// dGD/dt for every k —, or `None` (aperiodic, or a period above the limit). The sequence
/// must hold at least 2P samples for P to be tested, so that every Poincaré point is seen
/// twice.
///
/// `scale` (m) is the size of the motion (the GD range of the window plus the backlash): a
/// period-1 orbit has no spread in its samples to measure them by, so the spread cannot be
/// the yardstick. `omega` (rad/s) turns it into a rate.
pub fn stroboscopic_period(
    samples: &[StroboscopicSample],
    max_period: usize,
    tolerance: f64,
    scale: f64,
    omega: f64,
) -> Option<usize> {
    let (tol_gd, tol_rate) = (tolerance * scale, tolerance * scale * omega);
    (1..=max_period).take_while(|p| 2 * p <= samples.len()).find(|&p| {
        samples
            .iter()
            .zip(&samples[p..])
            .all(|(a, b)| (a.gd - b.gd).abs() <= tol_gd && (a.gd_rate - b.gd_rate).abs() <= tol_rate)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(values: impl Iterator<Item = f64>) -> Vec<StroboscopicSample> {
        values.enumerate().map(|(k, v)| StroboscopicSample { t: k as f64, gd: v, gd_rate: -v }).collect()
    }

    #[test]
    fn periods_of_the_logistic_map_cascade() {
        // x → r x (1 − x): period 1, 2, 4, 8 for r = 2.8, 3.2, 3.5, 3.55, chaos at 3.9. After
        // 10⁴ iterations the cycles are converged to round-off, far inside 1e-9.
        for (r, expected) in [(2.8, Some(1)), (3.2, Some(2)), (3.5, Some(4)), (3.55, Some(8)), (3.9, None)] {
            let mut x = 0.3;
            for _ in 0..10_000 {
                x = r * x * (1.0 - x);
            }
            let s = samples((0..64).map(|_| {
                x = r * x * (1.0 - x);
                x
            }));
            assert_eq!(stroboscopic_period(&s, 32, 1e-9, 1.0, 1.0), expected, "r = {r}");
        }
    }

    #[test]
    fn a_period_needs_two_full_cycles_and_respects_the_limit() {
        let three = samples((0..5).map(|k| (k % 3) as f64));
        assert_eq!(stroboscopic_period(&three, 32, 1e-9, 1.0, 1.0), None, "5 samples cannot show period 3 twice");
        let three = samples((0..6).map(|k| (k % 3) as f64));
        assert_eq!(stroboscopic_period(&three, 32, 1e-9, 1.0, 1.0), Some(3));
        assert_eq!(stroboscopic_period(&three, 2, 1e-9, 1.0, 1.0), None);
        // The tolerance is relative to the scale, and the rate is compared too.
        let mut near = samples((0..8).map(|k| 1.0 + 1e-7 * (k % 2) as f64));
        assert_eq!(stroboscopic_period(&near, 32, 1e-6, 1.0, 1.0), Some(1));
        assert_eq!(stroboscopic_period(&near, 32, 1e-8, 1.0, 1.0), Some(2));
        near[3].gd_rate += 1.0;
        assert_eq!(stroboscopic_period(&near, 32, 1e-6, 1.0, 1.0), None);
    }
}
