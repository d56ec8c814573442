//! Period-doubling cascades: follow a stable periodic orbit in a parameter by shooting
//! (natural continuation, each orbit the guess for the next), detect where a Floquet
//! multiplier crosses −1 by the sign of `det(I + M)`, refine that parameter by a bracketing
//! secant (Illinois) to a tolerance, switch to the doubled orbit along the critical
//! eigenvector, and go on.
//!
//! The refined point is where the period-`m` orbit's multiplier is −1; its accuracy is the
//! bracket width plus what the integration tolerance does to `M` (see the pendulum
//! example's table versus `rtol`).

use super::linalg::{self, DMat};
use super::shooting::{component_floor, period_map, relative_size, shoot, PeriodicOrbit, ShootingOptions};
use super::{AnalysisError, ForcedSystem};

/// Settings of [`cascade`].
#[derive(Debug, Clone)]
pub struct CascadeOptions {
    pub shooting: ShootingOptions,
    /// The doubling points are refined until their bracket is narrower than this.
    pub tol_param: f64,
    /// Continuation step before the first doubling (and the largest one).
    pub first_step: f64,
    /// Steps shorter than this end the continuation with an error.
    pub min_step: f64,
    /// How many doubling points to find.
    pub doublings: usize,
    /// Excitation periods simulated at the start before shooting (to reach the attractor).
    pub transient_periods: usize,
    /// The largest period (in excitation periods) tried for the orbit at the start.
    pub max_start_periods: usize,
    /// After a doubling at distance `g` from the previous one, the continuation steps by
    /// `g / steps_per_gap` (the next gap is about `g/4.7`, so 20 gives about 4 steps).
    pub steps_per_gap: f64,
}

impl CascadeOptions {
    pub fn new(shooting: ShootingOptions) -> Self {
        CascadeOptions {
            shooting,
            tol_param: 1e-9,
            first_step: 1e-3,
            min_step: 1e-12,
            doublings: 4,
            transient_periods: 300,
            max_start_periods: 8,
            steps_per_gap: 20.0,
        }
    }
}

/// What a row of the cascade table is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// A continuation step.
    Continuation,
    /// An evaluation while refining a doubling point.
    Refinement,
    /// A refined doubling point (the orbit that doubles there).
    Doubling,
    /// The first orbit on the doubled branch.
    BranchSwitch,
}

impl RowKind {
    pub fn as_str(self) -> &'static str {
        match self {
            RowKind::Continuation => "continuation",
            RowKind::Refinement => "refinement",
            RowKind::Doubling => "doubling",
            RowKind::BranchSwitch => "branch_switch",
        }
    }
}

/// One orbit computed along the cascade.
#[derive(Debug, Clone)]
pub struct CascadeRow {
    pub param: f64,
    pub kind: RowKind,
    /// Period of the orbit in excitation periods.
    pub periods: usize,
    /// The orbit's state at the stroboscopic phase.
    pub state: Vec<f64>,
    /// Floquet multipliers `(re, im)` by decreasing modulus.
    pub multipliers: Vec<(f64, f64)>,
    pub det_i_plus_m: f64,
    pub newton_iterations: usize,
    pub residual: f64,
}

/// The result of [`cascade`].
#[derive(Debug, Clone)]
pub struct Cascade {
    /// The doubling points `p₁, p₂, …` in the direction followed.
    pub doubling_points: Vec<f64>,
    /// The final bracket of each point (width below the tolerance).
    pub brackets: Vec<(f64, f64)>,
    /// Period (in excitation periods) of the orbit that doubles at each point.
    pub periods: Vec<usize>,
    /// `δ_k = (p_k − p_{k−1}) / (p_{k+1} − p_k)` for `k = 2, …, K−1` (first entry δ₂).
    pub delta: Vec<f64>,
    pub rows: Vec<CascadeRow>,
}

/// Feigenbaum's constant δ (the limit of the ratios for a quadratic extremum).
pub const FEIGENBAUM_DELTA: f64 = 4.669_201_609_102_99;

/// The ratios `δ_k` of successive gaps.
pub fn delta_ratios(points: &[f64]) -> Vec<f64> {
    points.windows(3).map(|w| (w[1] - w[0]) / (w[2] - w[1])).collect()
}

fn row(o: &PeriodicOrbit, param: f64, kind: RowKind) -> CascadeRow {
    CascadeRow {
        param,
        kind,
        periods: o.periods,
        state: o.state.clone(),
        multipliers: o.multipliers.clone(),
        det_i_plus_m: o.det_i_plus_m(),
        newton_iterations: o.newton_iterations,
        residual: o.residual,
    }
}

/// Whether `o` closes already after half its periods (an orbit of the lower period).
fn closes_after<S: ForcedSystem + ?Sized>(
    sys: &mut S,
    o: &PeriodicOrbit,
    periods: usize,
    opts: &ShootingOptions,
) -> Result<bool, AnalysisError> {
    let t = sys.period().ok_or(AnalysisError::NotPeriodic("a cascade"))?;
    let (y, _) = period_map(sys, &opts.integration, o.t0, &o.state, periods as f64 * t, false)?;
    let d: Vec<f64> = y.iter().zip(&o.state).map(|(a, b)| a - b).collect();
    let floor = component_floor(&opts.integration, d.len());
    Ok(relative_size(&d, &o.state, &floor) <= 1e-6)
}

/// A one-parameter family of systems: the system at each parameter value. The cascade asks
/// for it anew at every value it visits, so a family may rebuild its system per value (the
/// gearbox: a fresh copy of the base drive with the value applied, and a `GearboxSystem`
/// borrowing it).
pub trait Family {
    /// The system at parameter value `p`.
    fn at(&mut self, p: f64) -> Result<Box<dyn ForcedSystem + '_>, AnalysisError>;
}

/// A family from one system and a function that puts a value into it.
pub struct Setter<'s, S: ?Sized, F> {
    pub sys: &'s mut S,
    pub set: F,
}

impl<S, F> Family for Setter<'_, S, F>
where
    S: ForcedSystem + ?Sized,
    F: FnMut(&mut S, f64) -> Result<(), AnalysisError>,
{
    fn at(&mut self, p: f64) -> Result<Box<dyn ForcedSystem + '_>, AnalysisError> {
        (self.set)(self.sys, p)?;
        Ok(Box::new(&mut *self.sys))
    }
}

/// [`cascade_family`] for one system whose parameter `set_param` changes in place.
pub fn cascade<S, F>(
    sys: &mut S,
    set_param: F,
    from: f64,
    to: f64,
    t0: f64,
    guess: &[f64],
    opts: &CascadeOptions,
) -> Result<Cascade, AnalysisError>
where
    S: ForcedSystem + ?Sized,
    F: FnMut(&mut S, f64) -> Result<(), AnalysisError>,
{
    cascade_family(&mut Setter { sys, set: set_param }, from, to, t0, guess, opts)
}

/// Follows the attractor reached from `guess` (at phase `t0`) from parameter `from`
/// towards `to`, and returns the first `opts.doublings` period-doubling points (fewer if
/// `to` comes first; check `doubling_points.len()`).
///
/// The start orbit is the stable periodic orbit of the smallest period (1, 2, 4, … up to
/// `max_start_periods`) reached after the transient. Errors: no stable orbit at the start,
/// the orbit lost other than by a doubling, no doubling before `to`
/// ([`AnalysisError::NoDoubling`] when none at all).
pub fn cascade_family<Fam: Family + ?Sized>(
    family: &mut Fam,
    from: f64,
    to: f64,
    t0: f64,
    guess: &[f64],
    opts: &CascadeOptions,
) -> Result<Cascade, AnalysisError> {
    let mut sys = family.at(from)?;
    let t = sys.period().ok_or(AnalysisError::NotPeriodic("a cascade"))?;
    if !(from.is_finite() && to.is_finite() && from != to) {
        return Err(AnalysisError::InvalidInput(format!("cascade range {from} … {to}")));
    }
    if !(opts.tol_param > 0.0 && opts.first_step > 0.0 && opts.doublings > 0) {
        return Err(AnalysisError::InvalidInput("tolerance, first step and doublings must be positive".into()));
    }
    let dir = (to - from).signum();
    let sh = &opts.shooting;
    let (x, _) = period_map(&mut *sys, &sh.integration, t0, guess, opts.transient_periods as f64 * t, false)?;
    let mut m = 1;
    let mut orbit = None;
    while m <= opts.max_start_periods {
        if let Ok(o) = shoot(&mut *sys, t0, &x, m, sh) {
            if o.is_stable() && (m == 1 || !closes_after(&mut *sys, &o, m / 2, sh)?) {
                orbit = Some(o);
                break;
            }
        }
        m *= 2;
    }
    let mut orbit = orbit.ok_or_else(|| AnalysisError::ContinuationFailed {
        param: from,
        reason: format!("no stable periodic orbit of up to {} periods at the start", opts.max_start_periods),
    })?;
    drop(sys);
    let mut out = Cascade { doubling_points: vec![], brackets: vec![], periods: vec![], delta: vec![], rows: vec![] };
    out.rows.push(row(&orbit, from, RowKind::Continuation));
    let mut p = from;
    let mut chi = orbit.det_i_plus_m();
    let mut max_step = opts.first_step;
    let mut step = max_step;
    while out.doubling_points.len() < opts.doublings && (to - p) * dir > 0.0 {
        let p_new = if (to - (p + dir * step)) * dir < 0.0 { to } else { p + dir * step };
        let next = shoot(&mut *family.at(p_new)?, t0, &orbit.state, m, sh);
        let o_new = match next {
            Ok(o) => o,
            Err(e) => {
                step *= 0.5;
                if step < opts.min_step {
                    return Err(AnalysisError::ContinuationFailed { param: p_new, reason: e.to_string() });
                }
                continue;
            }
        };
        let chi_new = o_new.det_i_plus_m();
        if chi_new.signum() == chi.signum() && !o_new.is_stable() {
            // Lost stability other than through −1 (a fold, symmetry breaking, a torus):
            // approach it to be sure no doubling hides in the step, then give up.
            step *= 0.5;
            if step < opts.min_step.max(opts.tol_param) {
                return Err(AnalysisError::ContinuationFailed {
                    param: p_new,
                    reason: format!(
                        "the period-{m} orbit loses stability other than by period doubling (|μ| = {:.6})",
                        o_new.max_multiplier()
                    ),
                });
            }
            continue;
        }
        out.rows.push(row(&o_new, p_new, RowKind::Continuation));
        if chi_new.signum() == chi.signum() {
            p = p_new;
            orbit = o_new;
            chi = chi_new;
            step = (step * 1.5).min(max_step);
            continue;
        }
        // A multiplier crossed −1 in [p, p_new]: refine.
        let (p_star, bracket, o_star) = refine(family, (p, orbit, chi), (p_new, o_new, chi_new), opts, &mut out)?;
        out.rows.push(row(&o_star, p_star, RowKind::Doubling));
        let gap =
            out.doubling_points.last().map_or(opts.first_step * opts.steps_per_gap / 4.0, |&q| (p_star - q).abs());
        out.doubling_points.push(p_star);
        out.brackets.push(bracket);
        out.periods.push(m);
        if out.doubling_points.len() == opts.doublings {
            break;
        }
        // Onto the doubled branch, a little past the doubling.
        let eps = (gap / (4.0 * opts.steps_per_gap)).max(100.0 * opts.tol_param);
        let p_after = p_star + dir * eps;
        let mut sys = family.at(p_after)?;
        let old = shoot(&mut *sys, t0, &o_star.state, m, sh)
            .map_err(|e| AnalysisError::ContinuationFailed { param: p_after, reason: e.to_string() })?;
        let new = switch_branch(&mut *sys, &old, opts)
            .map_err(|e| AnalysisError::ContinuationFailed { param: p_after, reason: e.to_string() })?;
        drop(sys);
        m *= 2;
        out.rows.push(row(&new, p_after, RowKind::BranchSwitch));
        chi = new.det_i_plus_m();
        orbit = new;
        p = p_after;
        max_step = gap / opts.steps_per_gap;
        step = max_step;
    }
    if out.doubling_points.is_empty() {
        return Err(AnalysisError::NoDoubling { from, to, periods: m });
    }
    out.delta = delta_ratios(&out.doubling_points);
    Ok(out)
}

type Bracketed = (f64, PeriodicOrbit, f64);

/// Illinois (bracketing secant) on `det(I + M)(p)` between `a` and `b`, down to the
/// tolerance. Returns the interpolated zero, the final bracket and the orbit at the bracket
/// end on the side where it is still stable.
fn refine<Fam: Family + ?Sized>(
    family: &mut Fam,
    start: Bracketed,
    end: Bracketed,
    opts: &CascadeOptions,
    out: &mut Cascade,
) -> Result<(f64, (f64, f64), PeriodicOrbit), AnalysisError> {
    let sign_before = start.2.signum();
    let (mut a, mut oa, mut fa) = start;
    let (mut b, mut ob, mut fb) = end;
    let m = oa.periods;
    for _ in 0..200 {
        if (b - a).abs() <= opts.tol_param {
            break;
        }
        let mut c = b - fb * (b - a) / (fb - fa);
        let (lo, hi) = (a.min(b), a.max(b));
        let margin = 0.01 * (hi - lo);
        if !(c > lo + margin && c < hi - margin && c.is_finite()) {
            c = 0.5 * (a + b);
        }
        let guess = if (c - a).abs() < (c - b).abs() { oa.state.clone() } else { ob.state.clone() };
        let oc = shoot(&mut *family.at(c)?, oa.t0, &guess, m, &opts.shooting)
            .map_err(|e| AnalysisError::ContinuationFailed { param: c, reason: e.to_string() })?;
        let fc = oc.det_i_plus_m();
        out.rows.push(row(&oc, c, RowKind::Refinement));
        if fc == 0.0 {
            return Ok((c, (c, c), oc));
        }
        if fc.signum() != fb.signum() {
            a = b;
            fa = fb;
            oa = ob;
        } else {
            fa *= 0.5;
        }
        b = c;
        fb = fc;
        ob = oc;
    }
    let root = if fb != fa { b - fb * (b - a) / (fb - fa) } else { 0.5 * (a + b) };
    let stable = if fa.signum() == sign_before { oa } else { ob };
    Ok((root, (a.min(b), a.max(b)), stable))
}

/// The critical eigenvector of `M` for its real multiplier `mu` (one inverse iteration with
/// a shift next to it).
fn eigenvector(m: &DMat, mu: f64) -> Result<Vec<f64>, AnalysisError> {
    let n = m.rows;
    let shifted = m.plus_identity(-(mu + 1e-9 * mu.abs().max(1e-3)));
    let mut v = vec![1.0; n];
    for _ in 0..3 {
        v = linalg::solve(&shifted, &v, "the inverse iteration for the critical eigenvector")?;
        let s = linalg::norm(&v);
        v.iter_mut().for_each(|x| *x /= s);
    }
    Ok(v)
}

/// From the period-`m` orbit `old` just past its doubling (a multiplier just below −1) to
/// the stable period-`2m` orbit born there: Newton on `P^{2m}` from `old ± a·v` for
/// growing `a` (the new orbit lies about `√(p − p*)` away along the eigenvector `v`), and
/// failing that, a transient simulation from there.
fn switch_branch<S: ForcedSystem + ?Sized>(
    sys: &mut S,
    old: &PeriodicOrbit,
    opts: &CascadeOptions,
) -> Result<PeriodicOrbit, AnalysisError> {
    let (mu, _) = old.most_negative_multiplier();
    let m = old.periods;
    let sh = &opts.shooting;
    let floor = component_floor(&sh.integration, old.state.len());
    // The eigenvector scaled to relative size 1: `a·v` changes no component by more than `a`
    // of its own scale.
    let mut v = eigenvector(&old.monodromy, mu)?;
    let vs = relative_size(&v, &old.state, &floor);
    v.iter_mut().for_each(|x| *x /= vs);
    let accept = |sys: &mut S, o: &PeriodicOrbit| -> Result<bool, AnalysisError> {
        let d: Vec<f64> = o.state.iter().zip(&old.state).map(|(a, b)| a - b).collect();
        Ok(o.is_stable() && relative_size(&d, &old.state, &floor) > 1e-6 && !closes_after(sys, o, m, sh)?)
    };
    for a in [1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3] {
        let guess: Vec<f64> = old.state.iter().zip(&v).map(|(x, vi)| x + a * vi).collect();
        if let Ok(o) = shoot(sys, old.t0, &guess, 2 * m, sh) {
            if accept(sys, &o)? {
                return Ok(o);
            }
        }
    }
    let t = sys.period().ok_or(AnalysisError::NotPeriodic("a cascade"))?;
    let guess: Vec<f64> = old.state.iter().zip(&v).map(|(x, vi)| x + 1e-2 * vi).collect();
    let (x, _) = period_map(sys, &sh.integration, old.t0, &guess, (opts.transient_periods * m) as f64 * t, false)?;
    let o = shoot(sys, old.t0, &x, 2 * m, sh)?;
    if accept(sys, &o)? {
        Ok(o)
    } else {
        Err(AnalysisError::ContinuationFailed {
            param: f64::NAN,
            reason: format!("no stable period-{} orbit next to the doubled period-{m} orbit", 2 * m),
        })
    }
}

/// How close to −1 both ends of a refined bracket's multiplier must be for a smooth crossing
/// ([`refine_crossing`]): the bracket is narrower than the tolerance, across which a smoothly
/// moving multiplier changes by far less than this.
pub const CROSSING_WINDOW: f64 = 0.05;

/// A doubling point refined on the Floquet multiplier ([`refine_crossing`]).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Crossing {
    /// Where `det(I + M)` of the period-`m` orbit changes sign (interpolated in the final bracket).
    pub point: f64,
    /// The final bracket.
    pub bracket: (f64, f64),
    /// The most negative multiplier of the orbit at the bracket's two ends.
    pub multipliers: ((f64, f64), (f64, f64)),
    /// Orbits computed (each a Newton shooting).
    pub orbits: usize,
}

/// Refines a period doubling of a period-`m` orbit bracketed by an observed-period bisection
/// to `(a, b)` (`a` on the side where the period is still `m`): the orbit is found by shooting
/// at `a` from `guess` (a state on the attractor there, after its transient), continued to
/// `b`, and the parameter where `det(I + M)` changes sign refined by the Illinois method to
/// `opts.tol_param`. The observed boundary is blurred by the slow transients next to the
/// doubling, so the multiplier may cross −1 outside `(a, b)`: the bracket is then widened
/// outwards, doubling its width on the side where the sign says the crossing lies, up to
/// `max_widen` times.
pub fn refine_crossing<Fam: Family + ?Sized>(
    family: &mut Fam,
    m: usize,
    (a, b): (f64, f64),
    t0: f64,
    guess: &[f64],
    opts: &CascadeOptions,
    max_widen: usize,
) -> Result<Crossing, AnalysisError> {
    let sh = &opts.shooting;
    let mut orbits = 0;
    let mut at = |family: &mut Fam, p: f64, guess: &[f64]| -> Result<PeriodicOrbit, AnalysisError> {
        orbits += 1;
        shoot(&mut *family.at(p)?, t0, guess, m, sh)
            .map_err(|e| AnalysisError::ContinuationFailed { param: p, reason: e.to_string() })
    };
    let oa = at(family, a, guess)?;
    let ob = at(family, b, &oa.state)?;
    let (mut lo, mut hi) = ((a, oa), (b, ob));
    let width = (b - a).abs().max(opts.tol_param);
    let dir = (b - a).signum();
    let mut widen = 0;
    // Stable (|μ| < 1, χ = det(I + M) with the sign it has before the crossing) at `lo`,
    // past −1 at `hi`: walk outwards until that holds.
    loop {
        let (fa, fb) = (lo.1.det_i_plus_m(), hi.1.det_i_plus_m());
        if fa.signum() != fb.signum() {
            break;
        }
        if widen == max_widen {
            return Err(AnalysisError::ContinuationFailed {
                param: hi.0,
                reason: format!(
                    "no Floquet multiplier of the period-{m} orbit crosses −1 within {max_widen} widenings of the \
                     bracket [{a}, {b}] (most negative multipliers {:?} and {:?})",
                    lo.1.most_negative_multiplier(),
                    hi.1.most_negative_multiplier()
                ),
            });
        }
        let step = width * 2f64.powi(widen as i32 + 1);
        if lo.1.most_negative_multiplier().0 < -1.0 {
            // Both past −1: the crossing lies before `lo`.
            let p = lo.0 - dir * step;
            let o = at(family, p, &lo.1.state)?;
            hi = std::mem::replace(&mut lo, (p, o));
        } else {
            let p = hi.0 + dir * step;
            let o = at(family, p, &hi.1.state)?;
            lo = std::mem::replace(&mut hi, (p, o));
        }
        widen += 1;
    }
    let (fa, fb) = (lo.1.det_i_plus_m(), hi.1.det_i_plus_m());
    let mut scratch =
        Cascade { doubling_points: vec![], brackets: vec![], periods: vec![], delta: vec![], rows: vec![] };
    let guess = lo.1.state.clone();
    let (point, bracket, _) = refine(family, (lo.0, lo.1, fa), (hi.0, hi.1, fb), opts, &mut scratch)?;
    // A smooth doubling has a multiplier passing −1 continuously: both ends of the final
    // bracket next to −1. A jump across it (a grazing contact, where the saltation matrix
    // changes discontinuously, or Newton landing on another orbit) is a sign change of
    // det(I + M) too, but no Floquet crossing.
    let ends: Vec<(f64, f64)> = [bracket.0, bracket.1]
        .iter()
        .map(|&p| at(family, p, &guess).map(|o| o.most_negative_multiplier()))
        .collect::<Result<_, _>>()?;
    let multipliers = (ends[0], ends[1]);
    let near = |m: (f64, f64)| m.1.abs() < 1e-9 && (m.0 + 1.0).abs() <= CROSSING_WINDOW;
    if !(near(ends[0]) && near(ends[1])) {
        return Err(AnalysisError::ContinuationFailed {
            param: point,
            reason: format!(
                "det(I + M) of the period-{m} orbit changes sign in [{}, {}], but its most negative multiplier \
                 jumps from {:.6}{:+.6}i to {:.6}{:+.6}i there: no smooth crossing of −1 (a grazing contact, or \
                 shooting found another orbit)",
                bracket.0, bracket.1, ends[0].0, ends[0].1, ends[1].0, ends[1].1
            ),
        });
    }
    Ok(Crossing { point, bracket, multipliers, orbits: orbits + scratch.rows.len() })
}
