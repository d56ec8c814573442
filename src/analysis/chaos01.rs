//! The 0–1 test for chaos (Gottwald & Melbourne, "On the implementation of the 0–1 test for
//! chaos", *SIAM J. Appl. Dyn. Syst.* 8 (2009) 129–145), correlation method.
//!
//! For a scalar observable `φ(j)` (sampled at the stroboscopic times, say) and a frequency
//! `c`, the translation variables `p(n) = Σ_{j≤n} φ(j) cos jc`, `q(n) = Σ φ(j) sin jc` stay
//! bounded for regular motion and behave like Brownian motion for chaotic motion. Their
//! mean square displacement `M(n)`, less its oscillatory part `(Eφ)²(1 − cos nc)/(1 − cos c)`,
//! is correlated with `n`: `K_c ≈ 0` regular, `≈ 1` chaotic. The median over 100 values of
//! `c ∈ (π/5, 4π/5)` removes the rare resonances of `c` with the motion's frequencies.

use super::lyapunov::SplitMix;
use super::AnalysisError;

/// K of the 0–1 test for the series `phi` (at least 100 samples; a few thousand for a
/// clear answer). `M(n)` is taken for `n ≤ N/10`, as Gottwald & Melbourne recommend.
pub fn zero_one_test(phi: &[f64]) -> Result<f64, AnalysisError> {
    let big_n = phi.len();
    if big_n < 100 {
        return Err(AnalysisError::InvalidInput(format!("the 0–1 test needs at least 100 samples, got {big_n}")));
    }
    if phi.iter().any(|x| !x.is_finite()) {
        return Err(AnalysisError::InvalidInput("the 0–1 test got non-finite samples".into()));
    }
    let mean = phi.iter().sum::<f64>() / big_n as f64;
    let var = phi.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / big_n as f64;
    // A constant series (a period-1 orbit sampled once per period) is regular; the
    // correlation of its round-off with n would be meaningless.
    if var <= 1e-24 * (mean * mean).max(1e-300) {
        return Ok(0.0);
    }
    let ncut = big_n / 10;
    let mut rng = SplitMix(0x01_7E57);
    let mut ks = Vec::with_capacity(100);
    let mut p = vec![0.0; big_n + 1];
    let mut q = vec![0.0; big_n + 1];
    let xi: Vec<f64> = (1..=ncut).map(|n| n as f64).collect();
    let mut d = vec![0.0; ncut];
    for _ in 0..100 {
        let c = std::f64::consts::PI * (0.2 + 0.6 * rng.next_f64());
        for j in 0..big_n {
            let a = (j + 1) as f64 * c;
            p[j + 1] = p[j] + phi[j] * a.cos();
            q[j + 1] = q[j] + phi[j] * a.sin();
        }
        let terms = big_n - ncut;
        for n in 1..=ncut {
            let mut s = 0.0;
            for j in 1..=terms {
                let dp = p[j + n] - p[j];
                let dq = q[j + n] - q[j];
                s += dp * dp + dq * dq;
            }
            let osc = mean * mean * (1.0 - (n as f64 * c).cos()) / (1.0 - c.cos());
            d[n - 1] = s / terms as f64 - osc;
        }
        ks.push(correlation(&xi, &d));
    }
    ks.sort_by(f64::total_cmp);
    Ok(0.5 * (ks[49] + ks[50]))
}

/// Pearson correlation; 0 where one series is constant.
fn correlation(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx == 0.0 || syy == 0.0 {
        0.0
    } else {
        sxy / (sxx * syy).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The logistic map: r = 4 is chaotic (λ = ln 2), r = 3.5 has a stable period-4 orbit, and
    /// r = 3.83 a stable period-3 window — Gottwald & Melbourne's own test case.
    fn logistic(r: f64, n: usize) -> Vec<f64> {
        let mut x = 0.3;
        for _ in 0..1000 {
            x = r * x * (1.0 - x);
        }
        (0..n)
            .map(|_| {
                x = r * x * (1.0 - x);
                x
            })
            .collect()
    }

    #[test]
    fn logistic_map_regular_and_chaotic() {
        let k4 = zero_one_test(&logistic(4.0, 2000)).unwrap();
        let k39 = zero_one_test(&logistic(3.9, 2000)).unwrap();
        let k35 = zero_one_test(&logistic(3.5, 2000)).unwrap();
        let k383 = zero_one_test(&logistic(3.83, 2000)).unwrap();
        assert!(k4 > 0.9 && k39 > 0.9, "chaotic: K = {k4}, {k39}");
        assert!(k35.abs() < 0.1 && k383.abs() < 0.1, "periodic: K = {k35}, {k383}");
        assert_eq!(zero_one_test(&vec![0.7; 500]).unwrap(), 0.0);
        assert!(zero_one_test(&[1.0; 10]).is_err());
    }
}
