//! Lyapunov exponents: the `k` largest by the variational equations (with saltation at every
//! located switch) and Gram–Schmidt renormalisation (Benettin, Galgani, Giorgilli & Strelcyn,
//! *Meccanica* 15 (1980) 9–30), and the largest by two-trajectory divergence as an
//! independent check.

use super::linalg::{self, gram_schmidt};
use super::{AnalysisError, ForcedSystem, Propagator, SaltationStats};
use gearvib_ode::Options;

/// Settings of the Lyapunov estimates.
#[derive(Debug, Clone)]
pub struct LyapunovOptions {
    pub integration: Options,
    /// How many exponents (tangent vectors), at most the state dimension.
    pub exponents: usize,
    /// Renormalisation interval in s; `None`: one excitation period (an error for an
    /// autonomous system). Between renormalisations the tangent vectors grow by about
    /// `e^{λ₁τ}` and the later ones collapse towards the first by `e^{(λⱼ−λ₁)τ}`: τ must keep
    /// both far from overflow and from losing the smaller directions to rounding.
    pub interval: Option<f64>,
    /// Time integrated (and renormalised) before the averaging starts, in s: the state
    /// reaches the attractor and the tangent vectors align with the Lyapunov directions.
    pub transient: f64,
    /// Averaging time in s.
    pub duration: f64,
    /// Apply saltation matrices at switches (default true; false only to show their effect).
    pub saltation: bool,
    /// Start vectors (`exponents` columns of the state's length, one after the other), e.g.
    /// the aligned vectors of a neighbouring run ([`LyapunovResult::tangent`]); `None` or a
    /// wrong length: pseudo-random ones. A tenth of a pseudo-random vector is added to each,
    /// so that a start inside an invariant subspace still finds the directions outside it.
    /// Where a nearly neutral direction leads and the gap to the next exponent is small, an
    /// aligned start saves the hundreds of periods the alignment would need.
    pub start: Option<Vec<f64>>,
}

impl LyapunovOptions {
    pub fn new(integration: Options, transient: f64, duration: f64) -> Self {
        LyapunovOptions { integration, exponents: 1, interval: None, transient, duration, saltation: true, start: None }
    }
}

/// The result of [`lyapunov_spectrum`].
#[derive(Debug, Clone)]
pub struct LyapunovResult {
    /// The exponents in 1/s, largest first.
    pub exponents: Vec<f64>,
    /// The averaging time.
    pub time: f64,
    /// Renormalisations averaged over.
    pub intervals: usize,
    /// The running estimate of the largest exponent at the end of each tenth of the
    /// averaging time `(t, λ₁)`: how well it has settled.
    pub running: Vec<(f64, f64)>,
    /// Standard error of `exponents[0]` in 1/s, from how the log growth of the first tangent
    /// vector spreads over sub-windows of the average ([`growth_stderr`]); `None` with fewer
    /// than eight intervals. The local growth rate of a motion with impacts swings from one
    /// impact to the next, so a finite average has a spread of its own; a tangent vector
    /// still turning into its direction widens it too.
    pub stderr: Option<f64>,
    /// The largest exponent averaged over the first and over the second half of the
    /// averaging time, 1/s (`None` with fewer than two intervals): a difference well beyond
    /// the standard error is a tangent vector still turning into its direction.
    pub halves: Option<(f64, f64)>,
    /// The tangent vectors at the end, orthonormal (`exponents` columns of the state's
    /// length): a start for a neighbouring run ([`LyapunovOptions::start`]).
    pub tangent: Vec<f64>,
    /// Where the trajectory ended.
    pub end: (f64, Vec<f64>),
    pub saltation: SaltationStats,
}

/// Standard error of `S(n)/(n τ)` where `S` is the cumulative sum of `logs` (the log growth
/// of the first tangent vector per renormalisation interval τ).
///
/// `S(t) = λt + W(t) + φ(t)`: a diffusive part (variance `D t`, the central limit of the local
/// growth rates) and a bounded one (φ, how the tangent vector's norm swings with its direction
/// and the state — impacts, near-passages — and the alignment still going on). Batch means
/// would count φ once per batch, although it telescopes in the total: on 100 chunks of a long
/// Lorenz run they overestimated the error 2.5-fold (this estimate: 0.99× at 200 intervals). So the increments of `S` over lags `L` from a
/// fortieth to a quarter of the window (all overlapping windows) give `V(L) = D L + C` with
/// `C = 2 var φ`, fitted by least squares, and the error of the average over `T` is
/// `√(D T + C) / T`. `None` with fewer than eight intervals.
fn growth_stderr(logs: &[f64], tau: f64) -> Option<f64> {
    let n = logs.len();
    if n < 8 {
        return None;
    }
    let mut s = Vec::with_capacity(n + 1);
    s.push(0.0);
    for x in logs {
        s.push(s.last().copied().unwrap_or(0.0) + x);
    }
    let rate = s[n] / n as f64;
    let (lo, hi) = ((n / 40).max(1), (n / 4).max(2));
    let lags: Vec<usize> = (1..=10).map(|j| lo + (hi - lo) * (j - 1) / 9).collect();
    let points: Vec<(f64, f64)> = lags
        .iter()
        .map(|&l| {
            let v = (0..=n - l).map(|i| (s[i + l] - s[i] - rate * l as f64).powi(2)).sum::<f64>() / (n - l + 1) as f64;
            (l as f64, v)
        })
        .collect();
    let m = points.len() as f64;
    let (sx, sy) = points.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (sxx, sxy) = points.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0 * p.0, b + p.0 * p.1));
    let det = m * sxx - sx * sx;
    let (mut d, mut c) =
        if det > 0.0 { ((m * sxy - sx * sy) / det, (sxx * sy - sx * sxy) / det) } else { (0.0, sy / m) };
    if c < 0.0 {
        (d, c) = (sxy / sxx, 0.0);
    }
    if d < 0.0 {
        (d, c) = (0.0, sy / m);
    }
    Some((d * n as f64 + c).max(0.0).sqrt() / (n as f64 * tau))
}

/// A fixed pseudo-random sequence (SplitMix64) for start directions: reproducible, and
/// generic enough not to start in an invariant subspace.
pub(crate) struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn interval_of<S: ForcedSystem + ?Sized>(sys: &S, opts: &LyapunovOptions) -> Result<f64, AnalysisError> {
    let tau = match opts.interval {
        Some(t) => t,
        None => sys.period().ok_or(AnalysisError::NotPeriodic("the default renormalisation interval"))?,
    };
    if !(tau.is_finite() && tau > 0.0) {
        return Err(AnalysisError::InvalidInput(format!("renormalisation interval {tau}")));
    }
    if !(opts.duration.is_finite() && opts.duration >= tau && opts.transient.is_finite() && opts.transient >= 0.0) {
        return Err(AnalysisError::InvalidInput(format!(
            "averaging time {} s (at least one interval of {tau} s) and transient {} s",
            opts.duration, opts.transient
        )));
    }
    Ok(tau)
}

/// The `opts.exponents` largest Lyapunov exponents from `(t0, y0)`.
pub fn lyapunov_spectrum<S: ForcedSystem + ?Sized>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    opts: &LyapunovOptions,
) -> Result<LyapunovResult, AnalysisError> {
    let n = sys.dim();
    let k = opts.exponents;
    if k == 0 || k > n {
        return Err(AnalysisError::InvalidInput(format!("{k} exponents of a system of dimension {n}")));
    }
    let tau = interval_of(sys, opts)?;
    let mut rng = SplitMix(0x5EED_1A9A_0000_0001);
    let mut v: Vec<f64> = (0..n * k).map(|_| rng.next_f64() - 0.5).collect();
    let mut r = vec![0.0; k];
    gram_schmidt(&mut v, n, &mut r);
    if let Some(start) = opts.start.as_deref().filter(|s| s.len() == n * k && s.iter().all(|x| x.is_finite())) {
        // Each start column at unit length plus a tenth of the unit random one.
        for (col, s) in v.chunks_mut(n).zip(start.chunks(n)) {
            let norm = s.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > 0.0 {
                for (c, x) in col.iter_mut().zip(s) {
                    *c = x / norm + 0.1 * *c;
                }
            }
        }
        gram_schmidt(&mut v, n, &mut r);
    }
    let mut prop = Propagator::new(sys, k, opts.integration.clone())?;
    prop.saltation = opts.saltation;
    prop.start(sys, t0, y0, &v)?;
    let mut t = t0;
    let transient_intervals = (opts.transient / tau).ceil() as usize;
    for _ in 0..transient_intervals {
        t += tau;
        prop.advance(sys, t)?;
        v.copy_from_slice(prop.tangent());
        gram_schmidt(&mut v, n, &mut r);
        prop.set_tangent(&v)?;
    }
    let intervals = (opts.duration / tau).round().max(1.0) as usize;
    let mut sums = vec![0.0; k];
    let mut running = Vec::new();
    let mut logs = Vec::with_capacity(intervals);
    for i in 1..=intervals {
        t += tau;
        prop.advance(sys, t)?;
        v.copy_from_slice(prop.tangent());
        gram_schmidt(&mut v, n, &mut r);
        if let Some(bad) = r.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(AnalysisError::InvalidInput(format!(
                "tangent vector {bad} overflowed or collapsed in one renormalisation interval of {tau} s: shorten it"
            )));
        }
        for (s, x) in sums.iter_mut().zip(&r) {
            *s += x.ln();
        }
        logs.push(r[0].ln());
        prop.set_tangent(&v)?;
        if (10 * i) % intervals < 10 {
            running.push((t, sums[0] / (i as f64 * tau)));
        }
    }
    let time = intervals as f64 * tau;
    Ok(LyapunovResult {
        exponents: sums.iter().map(|s| s / time).collect(),
        time,
        intervals,
        running,
        stderr: growth_stderr(&logs, tau),
        halves: (intervals >= 2).then(|| {
            let h = intervals / 2;
            let first = logs[..h].iter().sum::<f64>() / (h as f64 * tau);
            (first, logs[h..].iter().sum::<f64>() / ((intervals - h) as f64 * tau))
        }),
        tangent: v,
        end: (prop.t(), prop.state().to_vec()),
        saltation: prop.stats,
    })
}

/// The largest exponent twice on one reference trajectory (see
/// [`lyapunov_two_trajectory`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Divergence {
    /// By two-trajectory divergence, 1/s.
    pub two_trajectory: f64,
    /// By the variational equations with saltation on the same reference trajectory, 1/s
    /// (equal to [`lyapunov_spectrum`] with one exponent and the same options).
    pub variational: f64,
}

/// The largest Lyapunov exponent by two-trajectory divergence: a neighbour starts at
/// distance `d0_rel·max(‖y₀‖, 1)` and is pulled back to that distance along the current
/// separation after every interval; the mean log growth per time is the exponent. It uses no
/// Jacobian and no saltation (each trajectory switches on its own), so it checks
/// [`lyapunov_spectrum`] — and it does so on the *same* reference trajectory: the reference
/// carries one tangent vector, renormalised as in [`lyapunov_spectrum`], so both estimates
/// average over the same stretch of a chaotic attractor and differ only by their method
/// errors, not by the sampling of two diverging trajectories. `d0_rel` must be small enough
/// for linear growth within an interval and large against the integration error of the
/// restarted neighbour (1e-7 with rtol 1e-12, say).
pub fn lyapunov_two_trajectory<S: ForcedSystem + Clone>(
    sys: &S,
    t0: f64,
    y0: &[f64],
    d0_rel: f64,
    opts: &LyapunovOptions,
) -> Result<Divergence, AnalysisError> {
    let tau = interval_of(sys, opts)?;
    let n = sys.dim();
    let mut a = sys.clone();
    let mut b = sys.clone();
    let mut pa = Propagator::new(&a, 1, opts.integration.clone())?;
    pa.saltation = opts.saltation;
    let mut pb = Propagator::new(&b, 0, opts.integration.clone())?;
    let mut rng = SplitMix(0x5EED_1A9A_0000_0001);
    let mut v: Vec<f64> = (0..n).map(|_| rng.next_f64() - 0.5).collect();
    let mut r = [0.0];
    gram_schmidt(&mut v, n, &mut r);
    pa.start(&mut a, t0, y0, &v)?;
    let d0 = d0_rel * linalg::norm(y0).max(1.0);
    let mut rng = SplitMix(0x7E57_0002);
    let mut u: Vec<f64> = (0..n).map(|_| rng.next_f64() - 0.5).collect();
    let un = linalg::norm(&u);
    u.iter_mut().for_each(|x| *x *= d0 / un);
    let mut yb: Vec<f64> = y0.iter().zip(&u).map(|(y, d)| y + d).collect();
    let mut t = t0;
    let transient_intervals = (opts.transient / tau).ceil() as usize;
    let intervals = (opts.duration / tau).round().max(1.0) as usize;
    let (mut sum, mut sum_var) = (0.0, 0.0);
    for i in 0..transient_intervals + intervals {
        pb.start(&mut b, t, &yb, &[])?;
        t += tau;
        pa.advance(&mut a, t)?;
        pb.advance(&mut b, t)?;
        v.copy_from_slice(pa.tangent());
        gram_schmidt(&mut v, n, &mut r);
        pa.set_tangent(&v)?;
        let ya = pa.state();
        let d = linalg::norm(&pb.state().iter().zip(ya).map(|(x, y)| x - y).collect::<Vec<_>>());
        if !(d.is_finite() && d > 0.0) {
            return Err(AnalysisError::InvalidInput(format!("the neighbour trajectory's distance became {d}")));
        }
        if i >= transient_intervals {
            sum += (d / d0).ln();
            sum_var += r[0].ln();
        }
        yb = ya.iter().zip(pb.state()).map(|(y, x)| y + (x - y) * d0 / d).collect();
    }
    let time = intervals as f64 * tau;
    Ok(Divergence { two_trajectory: sum / time, variational: sum_var / time })
}
