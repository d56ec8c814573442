//! Amplitude spectra of sampled time courses (the single-point views of `simulate --analysis`).
//!
//! The spectrum of a signal sampled at N points of a uniform grid (step dt) is its discrete
//! Fourier transform after the mean is removed and a Hann window
//! w_n = ½(1 − cos 2πn/N) is applied, scaled so that a sine of amplitude A whose frequency lies
//! on a bin reads A: `amp_k = 2 |Σ w_n x_n e^{−2πikn/N}| / Σ w_n` (one-sided; the DC bin and the
//! Nyquist bin without the factor 2). Σ w_n = N/2, so the scaling is Hann's amplitude
//! correction, 2, on top of the usual 2/N.
//!
//! Why Hann: the mesh harmonics of a gear drive are lines orders of magnitude above what lies
//! between them (side bands, bearing frequencies, subharmonics of a period doubling); on a
//! logarithmic amplitude axis the rectangular window's leakage (side lobes −13 dB, falling
//! 6 dB/octave) would bury those, Hann's (−31 dB, falling 18 dB/octave) does not. Its
//! amplitude error: none for a sine on a bin; at most −15.1 % (−1.42 dB, the scalloping loss)
//! for one half-way between two bins. A window that spans a whole number of mesh periods puts
//! every mesh harmonic on a bin (`simulate --analysis` chooses it so).
//!
//! The transform is an exact-length DFT (Bluestein's chirp-z algorithm over a radix-2 FFT), so
//! the bins are k/(N dt) for the N given, without zero-padding.

use std::f64::consts::PI;

/// A one-sided amplitude spectrum: `amplitude[k]` (the signal's unit) at `frequency[k]` (Hz),
/// k = 0..=N/2.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    pub frequency: Vec<f64>,
    pub amplitude: Vec<f64>,
    /// Bin spacing 1/(N dt), Hz.
    pub resolution: f64,
    /// The mean that was removed.
    pub mean: f64,
}

/// The Hann-windowed amplitude spectrum of `x` sampled every `dt` seconds (mean removed; see
/// the module documentation). Fewer than 2 samples or a non-positive `dt` give an empty
/// spectrum; non-finite samples make every amplitude NaN.
pub fn amplitude_spectrum(x: &[f64], dt: f64) -> Spectrum {
    let n = x.len();
    if n < 2 || !(dt.is_finite() && dt > 0.0) {
        return Spectrum { frequency: Vec::new(), amplitude: Vec::new(), resolution: f64::NAN, mean: f64::NAN };
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let window: Vec<f64> = (0..n).map(|i| 0.5 * (1.0 - (2.0 * PI * i as f64 / n as f64).cos())).collect();
    let gain: f64 = window.iter().sum();
    let data: Vec<(f64, f64)> = x.iter().zip(&window).map(|(v, w)| ((v - mean) * w, 0.0)).collect();
    let transform = dft(&data);
    let half = n / 2;
    let resolution = 1.0 / (n as f64 * dt);
    let amplitude = (0..=half)
        .map(|k| {
            let (re, im) = transform[k];
            // The DC bin and (for even N) the Nyquist bin have no mirror image.
            let one_sided = if k == 0 || 2 * k == n { 1.0 } else { 2.0 };
            one_sided * re.hypot(im) / gain
        })
        .collect();
    Spectrum { frequency: (0..=half).map(|k| k as f64 * resolution).collect(), amplitude, resolution, mean }
}

/// The DFT `X_k = Σ x_n e^{−2πikn/N}` of any length: radix-2 directly, otherwise by
/// Bluestein's identity kn = (k² + n² − (k − n)²)/2, a convolution with a chirp done by
/// power-of-two FFTs of length ≥ 2N − 1.
pub fn dft(x: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let n = x.len();
    if n <= 1 {
        return x.to_vec();
    }
    if n.is_power_of_two() {
        let mut a = x.to_vec();
        fft_pow2(&mut a, false);
        return a;
    }
    // w_k = e^{−iπk²/N}, k² taken mod 2N so the phase stays exact for large k.
    let chirp: Vec<(f64, f64)> = (0..n)
        .map(|k| {
            let k2 = ((k as u128 * k as u128) % (2 * n as u128)) as f64;
            let phi = -PI * k2 / n as f64;
            (phi.cos(), phi.sin())
        })
        .collect();
    let m = (2 * n - 1).next_power_of_two();
    let mut a = vec![(0.0, 0.0); m];
    for k in 0..n {
        a[k] = mul(x[k], chirp[k]);
    }
    let mut b = vec![(0.0, 0.0); m];
    b[0] = conj(chirp[0]);
    for k in 1..n {
        b[k] = conj(chirp[k]);
        b[m - k] = conj(chirp[k]);
    }
    fft_pow2(&mut a, false);
    fft_pow2(&mut b, false);
    for (p, q) in a.iter_mut().zip(&b) {
        *p = mul(*p, *q);
    }
    fft_pow2(&mut a, true);
    let scale = 1.0 / m as f64;
    (0..n).map(|k| mul((a[k].0 * scale, a[k].1 * scale), chirp[k])).collect()
}

fn mul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

fn conj(a: (f64, f64)) -> (f64, f64) {
    (a.0, -a.1)
}

/// In-place iterative radix-2 FFT (length a power of two); `inverse` without the 1/N.
fn fft_pow2(a: &mut [(f64, f64)], inverse: bool) {
    let n = a.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            a.swap(i, j);
        }
    }
    let sign = if inverse { 1.0 } else { -1.0 };
    let mut len = 2;
    while len <= n {
        let half = len / 2;
        for start in (0..n).step_by(len) {
            for k in 0..half {
                // Twiddles computed directly (not by repeated multiplication): no drift.
                let phi = sign * 2.0 * PI * k as f64 / len as f64;
                let w = (phi.cos(), phi.sin());
                let u = a[start + k];
                let v = mul(a[start + k + half], w);
                a[start + k] = (u.0 + v.0, u.1 + v.1);
                a[start + k + half] = (u.0 - v.0, u.1 - v.1);
            }
        }
        len <<= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(x: &[(f64, f64)]) -> Vec<(f64, f64)> {
        let n = x.len();
        (0..n)
            .map(|k| {
                x.iter().enumerate().fold((0.0, 0.0), |acc, (j, v)| {
                    let phi = -2.0 * PI * ((k * j) % n) as f64 / n as f64;
                    let p = mul(*v, (phi.cos(), phi.sin()));
                    (acc.0 + p.0, acc.1 + p.1)
                })
            })
            .collect()
    }

    #[test]
    fn the_fft_of_any_length_is_the_dft() {
        for n in [1usize, 2, 3, 5, 8, 12, 37, 64, 100, 243] {
            let x: Vec<(f64, f64)> =
                (0..n).map(|i| ((0.37 * i as f64).sin() + 0.1 * i as f64, (1.3 * i as f64).cos())).collect();
            let (fast, slow) = (dft(&x), naive(&x));
            let scale = slow.iter().map(|v| v.0.hypot(v.1)).fold(1.0, f64::max);
            for (a, b) in fast.iter().zip(&slow) {
                assert!((a.0 - b.0).abs() < 1e-11 * scale && (a.1 - b.1).abs() < 1e-11 * scale, "n = {n}");
            }
        }
    }

    /// A sum of sines with a mean: on-bin components read their amplitudes to the leakage of
    /// the others (Hann's side lobes at ≥ 2 bins' distance are below 1e-3 here), one half-way
    /// between two bins within Hann's scalloping loss of 15.1 %; the mean is removed.
    #[test]
    fn a_sum_of_sines_shows_its_amplitudes_at_its_frequencies() {
        let dt = 1.0 / 4000.0;
        let n = 3000; // not a power of two: 0.75 s, bins every 4/3 Hz
        let df = 1.0 / (n as f64 * dt);
        // (bin, amplitude, phase): 400 Hz = bin 300, 800 Hz, 60 Hz = bin 45 and a small one.
        let lines = [(300.0, 2e-6, 0.3), (600.0, 5e-7, 1.1), (45.0, 1e-7, -0.7), (1000.5, 3e-7, 0.2)];
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                5e-6 + lines.iter().map(|&(b, a, p)| a * (2.0 * PI * b * df * t + p).sin()).sum::<f64>()
            })
            .collect();
        let s = amplitude_spectrum(&x, dt);
        assert_eq!(s.frequency.len(), n / 2 + 1);
        assert!((s.resolution - df).abs() < 1e-12 * df);
        assert!((s.mean - 5e-6).abs() < 1e-9 * 5e-6 + 1e-9);
        assert!(s.amplitude[0] < 1e-3 * 1e-7, "DC {}", s.amplitude[0]);
        for &(b, a, _) in &lines[..3] {
            let k = b as usize;
            assert!((s.frequency[k] - b * df).abs() < 1e-9);
            assert!((s.amplitude[k] - a).abs() < 1e-3 * 2e-6 + 1e-3 * a, "bin {k}: {} vs {a}", s.amplitude[k]);
            // The largest bin near the line is the line's own.
            let near = (k - 3..=k + 3).max_by(|&i, &j| s.amplitude[i].total_cmp(&s.amplitude[j])).unwrap();
            assert_eq!(near, k);
        }
        // Half-way between bins 1000 and 1001: both read between 0.849 A and A.
        for k in [1000, 1001] {
            let r = s.amplitude[k] / 3e-7;
            assert!((0.849 - 0.01..=1.0).contains(&r), "bin {k}: ratio {r}");
        }
        // The largest bin of all is the 2 µm line at 400 Hz.
        let top = (0..s.amplitude.len()).max_by(|&i, &j| s.amplitude[i].total_cmp(&s.amplitude[j])).unwrap();
        assert!((s.frequency[top] - 400.0).abs() < 1e-9);
    }

    #[test]
    fn too_short_or_bad_input_is_empty_not_a_panic() {
        assert!(amplitude_spectrum(&[1.0], 1e-3).amplitude.is_empty());
        assert!(amplitude_spectrum(&[1.0, 2.0], 0.0).amplitude.is_empty());
        assert!(amplitude_spectrum(&[1.0, f64::NAN, 2.0], 1e-3).amplitude.iter().all(|a| a.is_nan()));
    }
}
