//! Periodic orbits of the stroboscopic map by Newton shooting, with the monodromy matrix
//! from the variational equations and the Floquet multipliers from it.

use super::linalg::{self, DMat};
use super::{AnalysisError, ForcedSystem, Propagator};
use gearvib_ode::{Options, Tolerance};

/// Settings of [`shoot`].
#[derive(Debug, Clone)]
pub struct ShootingOptions {
    /// The integration (its tolerances bound the accuracy of the orbit and of `M`).
    pub integration: Options,
    /// Newton stops when the correction is below `tol` relative to every component's scale
    /// `max(|xᵢ|, atolᵢ/rtolᵢ)` ([`relative_size`]).
    pub tol: f64,
    /// Newton iterations before [`AnalysisError::NoConvergence`].
    pub max_iter: usize,
    /// Largest Newton correction, relative to the components' scales as `tol`: longer
    /// corrections are shortened, which keeps a poor guess from jumping to another orbit far
    /// away (or into states where the integration crawls).
    pub max_step: f64,
}

impl ShootingOptions {
    pub fn new(integration: Options) -> Self {
        ShootingOptions { integration, tol: 1e-11, max_iter: 40, max_step: 0.5 }
    }
}

/// A periodic orbit: a fixed point of the `periods`-fold stroboscopic map.
#[derive(Debug, Clone)]
pub struct PeriodicOrbit {
    /// The stroboscopic phase: the orbit passes `state` at `t0 + j·periods·T`.
    pub t0: f64,
    pub state: Vec<f64>,
    /// How many excitation periods the orbit takes to close.
    pub periods: usize,
    /// Its period in s.
    pub period: f64,
    /// `∂P^m/∂x` at `state` (with saltation through every switch).
    pub monodromy: DMat,
    /// Eigenvalues of the monodromy matrix `(re, im)`, by decreasing modulus.
    pub multipliers: Vec<(f64, f64)>,
    pub newton_iterations: usize,
    /// `‖P^m(x) − x‖` at the returned state.
    pub residual: f64,
}

impl PeriodicOrbit {
    /// `det(I + M) = Π(1 + μᵢ)`: changes sign where a real multiplier crosses −1 (a period
    /// doubling), and only there (complex pairs contribute `|1 + μ|² > 0`).
    pub fn det_i_plus_m(&self) -> f64 {
        linalg::det(&self.monodromy.plus_identity(1.0))
    }

    /// `det(M − I)`: changes sign where a real multiplier crosses +1 (fold, pitchfork).
    pub fn det_m_minus_i(&self) -> f64 {
        linalg::det(&self.monodromy.plus_identity(-1.0))
    }

    /// Largest multiplier modulus.
    pub fn max_multiplier(&self) -> f64 {
        self.multipliers.first().map_or(0.0, |m| m.0.hypot(m.1))
    }

    /// The multiplier with the smallest real part (the one that reaches −1 first).
    pub fn most_negative_multiplier(&self) -> (f64, f64) {
        self.multipliers.iter().copied().min_by(|a, b| a.0.total_cmp(&b.0)).unwrap_or((0.0, 0.0))
    }

    /// Asymptotically stable (all multipliers inside the unit circle).
    pub fn is_stable(&self) -> bool {
        self.max_multiplier() < 1.0
    }

    /// The Lyapunov exponents of the orbit, `ln|μᵢ| / period` (1/s), largest first.
    pub fn floquet_exponents(&self) -> Vec<f64> {
        self.multipliers.iter().map(|m| m.0.hypot(m.1).ln() / self.period).collect()
    }
}

/// The scale below which each state component counts as small: `atol/rtol` of the
/// integration (what the step control itself treats as that component's noise floor), or 1
/// where both are zero.
pub fn component_floor(opts: &Options, n: usize) -> Vec<f64> {
    let of = |t: &Tolerance, i: usize| match t {
        Tolerance::Scalar(v) => *v,
        Tolerance::Vector(v) => v.get(i).copied().unwrap_or(0.0),
    };
    (0..n)
        .map(|i| {
            let (a, r) = (of(&opts.atol, i), of(&opts.rtol, i));
            if r > 0.0 && a > 0.0 {
                a / r
            } else {
                1.0
            }
        })
        .collect()
}

/// `max_i |dᵢ| / max(|xᵢ|, floorᵢ)`: the size of a change `d` of state `x` relative to each
/// component's own scale — so that µm displacements and m/s velocities in one state are
/// each measured against themselves, whatever the units.
pub fn relative_size(d: &[f64], x: &[f64], floor: &[f64]) -> f64 {
    d.iter().zip(x).zip(floor).map(|((di, xi), fl)| di.abs() / xi.abs().max(*fl)).fold(0.0, f64::max)
}

/// The state after `duration` from `(t0, x)`, and with `monodromy` also `∂/∂x` of it.
pub fn period_map<S: ForcedSystem + ?Sized>(
    sys: &mut S,
    opts: &Options,
    t0: f64,
    x: &[f64],
    duration: f64,
    monodromy: bool,
) -> Result<(Vec<f64>, Option<DMat>), AnalysisError> {
    let n = x.len();
    let cols = if monodromy { n } else { 0 };
    let mut prop = Propagator::new(sys, cols, opts.clone())?;
    let tangent = if monodromy { DMat::identity(n).data } else { Vec::new() };
    prop.start(sys, t0, x, &tangent)?;
    prop.advance(sys, t0 + duration)?;
    let m = monodromy.then(|| DMat { rows: n, cols: n, data: prop.tangent().to_vec() });
    Ok((prop.state().to_vec(), m))
}

/// Newton shooting for a fixed point of the `periods`-fold stroboscopic map from `guess`
/// at phase `t0`: `x ← x − (M − I)⁻¹ (P^m(x) − x)`, quadratically convergent with the exact
/// monodromy `M`, and well conditioned unless a multiplier is near +1 (a fold, or the
/// birth of this orbit in a period doubling, where `M − I` is singular).
pub fn shoot<S: ForcedSystem + ?Sized>(
    sys: &mut S,
    t0: f64,
    guess: &[f64],
    periods: usize,
    opts: &ShootingOptions,
) -> Result<PeriodicOrbit, AnalysisError> {
    let t = sys.period().ok_or(AnalysisError::NotPeriodic("shooting"))?;
    if periods == 0 {
        return Err(AnalysisError::InvalidInput("an orbit of 0 periods".into()));
    }
    let duration = periods as f64 * t;
    let mut x = guess.to_vec();
    let floor = component_floor(&opts.integration, x.len());
    let mut last = f64::INFINITY;
    for it in 1..=opts.max_iter {
        let (px, m) = period_map(sys, &opts.integration, t0, &x, duration, true)?;
        let m = m.expect("asked for the monodromy");
        let r: Vec<f64> = px.iter().zip(&x).map(|(a, b)| b - a).collect();
        let mut dx = linalg::solve(&m.plus_identity(-1.0), &r, "the Newton step of shooting (M − I)")?;
        let step = relative_size(&dx, &x, &floor);
        if step > opts.max_step {
            dx.iter_mut().for_each(|d| *d *= opts.max_step / step);
        }
        for (xi, d) in x.iter_mut().zip(&dx) {
            *xi += d;
        }
        last = step;
        if !step.is_finite() {
            break;
        }
        if step <= opts.tol {
            let (px, m) = period_map(sys, &opts.integration, t0, &x, duration, true)?;
            let monodromy = m.expect("asked for the monodromy");
            let residual = linalg::norm(&px.iter().zip(&x).map(|(a, b)| a - b).collect::<Vec<_>>());
            let multipliers = linalg::eigenvalues(&monodromy)?;
            return Ok(PeriodicOrbit {
                t0,
                state: x,
                periods,
                period: duration,
                monodromy,
                multipliers,
                newton_iterations: it,
                residual,
            });
        }
    }
    Err(AnalysisError::NoConvergence { iterations: opts.max_iter, correction: last })
}
