//! Period-doubling cascades of a followed attractor, from sweep points (`gearvib cascade`).
//!
//! The attractor is followed from `from` towards `to` as one warm-started chain of sweep
//! points ([`super::run_point`]: transient, settling test, record window), and its period is
//! read off the first mesh's stroboscopic samples ([`super::period::stroboscopic_period`], or
//! with [`PeriodReading::Cluster`] the cluster period [`super::period::cluster_period`]), or
//! with [`PeriodReading::Drive`] off all meshes' samples once per drive period
//! ([`super::period::drive_period`]).
//! Wherever the period changes from `m` between two chain points, the boundary is bisected:
//! each evaluation starts from the end state of the bracket's period-`m` end, so that it stays
//! on the attractor being followed (from a cold start a point may land on a coexisting one),
//! and the bracket shrinks to the tolerance. A boundary whose far side has period `2m` is a
//! period doubling; the bisection then goes on from the `2m` end towards the chain point if the
//! period there is higher still (several doublings inside one chain step). Any other change
//! (to an aperiodic motion, to `3m`, to `m/2`) is a transition, reported but not counted.
//!
//! Why bisection on the observed period and not only Floquet multipliers: it needs nothing but
//! what the sweeps already do, so it works on every model, including drives whose excitations
//! are not periodic with the first mesh's period (two meshes with different tooth numbers,
//! bearing cages), where the stroboscopic map of the first mesh is no exact Poincaré map and
//! shooting has no true fixed point. Its limit is the period test near the bifurcation: the
//! period-`2m` splitting grows as `√(p − p*)` and the period-`m` orbit attracts as `|μ|ⁿ` with
//! `μ → −1`, so within a distance of order `(period tolerance)²` (relative) of `p*` the observed
//! period is not yet the final one; the bracket is refined to the stated tolerance, which is
//! an upper bound of the bisection's part of the error, not of that blur.
//!
//! The follow is deterministic: the same request evaluates the same values from the same
//! states in the same order. That is what makes it resumable: [`follow`] is given the results
//! of an interrupted run's evaluations (`known`, in evaluation order) and takes each one in
//! place of computing it again as long as its value is the one asked for, so that a resumed
//! cascade computes exactly what an uninterrupted one does (`gearvib cascade --resume`).
//!
//! The chain steps adaptively: after doubling `k` at distance `g` from doubling `k − 1`, the
//! next gap is about `g/δ` (Feigenbaum's δ ≈ 4.669), so the step becomes
//! `g/(δ·points_per_gap)`; the follow stops when that predicted gap is within a few tolerances
//! (the cascade is beyond the resolution), when the next period would exceed `max_period`,
//! after `max_doublings`, or at `to`.

use super::{ChainState, PointGearbox, PointResult, PointSettings};
use crate::analysis::cascade::{delta_ratios, FEIGENBAUM_DELTA};

/// Which period the cascade follows: of the first mesh, or of the whole drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum PeriodReading {
    /// The strict period ([`super::period::stroboscopic_period`]): the samples repeat to the
    /// period tolerance.
    #[default]
    Strict,
    /// The cluster period ([`super::period::cluster_period`]): clusters of samples visited in
    /// a fixed order, for drives whose other excitations (a second mesh's rattle, roller
    /// passing) blur the first mesh's Poincaré points. Its doubling points are blurred on both
    /// sides of the bifurcation: past it the splitting must reach
    /// [`super::period::CLUSTER_SEPARATION`] × the blur, before it the slowly decaying
    /// alternation towards the period-m orbit (multiplier near −1) already looks like two
    /// clusters (docs/sweeps.md).
    Cluster,
    /// The drive period ([`super::period::drive_period`]): every mesh sampled once per common
    /// period of all meshes (a revolution of the driving shaft on the reference gearbox), the
    /// combined state clustered. The period counts drive periods; the record window must hold
    /// two cycles of the highest period to be seen.
    Drive,
}

/// Settings of [`follow`].
#[derive(Debug, Clone, serde::Serialize)]
pub struct CascadeSettings {
    /// How each point is integrated and its period judged.
    pub point: PointSettings,
    /// Each doubling bracket is bisected until narrower than this (parameter's unit).
    pub tol: f64,
    /// Chain step before the second doubling (and the largest), parameter's unit.
    pub first_step: f64,
    /// Chain steps per predicted gap to the next doubling.
    pub points_per_gap: f64,
    /// Stop after this many doubling points.
    pub max_doublings: usize,
    /// Stop after this many point evaluations in all (a guard against a range that never ends).
    pub max_evaluations: usize,
    /// The period followed.
    pub reading: PeriodReading,
}

/// What an evaluation was for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EvaluationKind {
    /// A step of the followed chain.
    Chain,
    /// A point inside a bracket.
    Bisection,
}

impl EvaluationKind {
    pub fn name(self) -> &'static str {
        match self {
            EvaluationKind::Chain => "chain",
            EvaluationKind::Bisection => "bisection",
        }
    }
}

/// One evaluated point.
#[derive(Debug, Clone)]
pub struct Evaluation {
    pub value: f64,
    pub kind: EvaluationKind,
    pub result: PointResult,
    /// Which period [`Evaluation::period`] reads.
    pub reading: PeriodReading,
}

impl Evaluation {
    /// The first mesh's period as read by `reading` (`None`: aperiodic, above the limit, or
    /// the point failed).
    pub fn period(&self) -> Option<usize> {
        if self.result.error.is_some() {
            return None;
        }
        let mesh = self.result.meshes.first()?;
        match self.reading {
            PeriodReading::Strict => mesh.period,
            PeriodReading::Cluster => mesh.cluster_period,
            PeriodReading::Drive => self.result.drive.period,
        }
    }
}

/// A change of the period between `bracket.0` (period `before`) and `bracket.1` (period
/// `after`), the bracket in the direction followed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Boundary {
    /// Midpoint of the final bracket.
    pub point: f64,
    /// Last value with period `before`, first value with `after` (in the direction followed).
    pub bracket: (f64, f64),
    pub before: usize,
    /// `None`: aperiodic (or a period above the limit), or the point failed.
    pub after: Option<usize>,
    /// The end state of the point at `bracket.0` (on the period-`before` attractor): where a
    /// Floquet refinement starts its shooting.
    #[serde(skip)]
    pub near: ChainState,
}

impl Boundary {
    pub fn width(&self) -> f64 {
        (self.bracket.1 - self.bracket.0).abs()
    }
    pub fn is_doubling(&self) -> bool {
        self.after == Some(2 * self.before)
    }
}

/// The result of [`follow`].
#[derive(Debug, Clone)]
pub struct CascadeRun {
    /// Every evaluated point, in the order evaluated.
    pub evaluations: Vec<Evaluation>,
    /// The doubling points `p₁, p₂, …` in the direction followed.
    pub doublings: Vec<Boundary>,
    /// Period changes that are not doublings.
    pub transitions: Vec<Boundary>,
    /// `δ_k` for `k = 2, …, K − 1` (first entry δ₂).
    pub delta: Vec<f64>,
    /// Why the follow ended.
    pub stop: String,
    /// How many leading evaluations were taken from `known` instead of computed.
    pub replayed: usize,
}

impl CascadeRun {
    /// The distinct periods of the chain points, in the order seen (`None` = aperiodic).
    pub fn periods_seen(&self) -> Vec<Option<usize>> {
        let mut seen: Vec<Option<usize>> = Vec::new();
        for e in self.evaluations.iter().filter(|e| e.kind == EvaluationKind::Chain) {
            let p = e.period();
            if seen.last() != Some(&p) {
                seen.push(p);
            }
        }
        seen
    }
}

/// Why a cascade could not be followed at all.
#[derive(Debug, thiserror::Error)]
pub enum CascadeError {
    #[error("{0}")]
    Settings(String),
}

/// The point at `value` of `gearboxes`, started from `start` (its static state at rest when
/// `None` or of another size): what every sweep chain does per point.
pub fn point_at(
    gearboxes: &PointGearbox,
    value: f64,
    start: Option<ChainState>,
    settings: &PointSettings,
) -> PointResult {
    super::point_on(gearboxes.at(value), start, settings)
}

/// Follows the attractor of `gearboxes` from `from` (started from the static state) towards
/// `to` and refines every period change by bisection; `progress` sees every evaluation, with
/// `true` for one taken from `known`.
///
/// `known` holds the results of an earlier run of the same request, evaluation by evaluation
/// with their values (empty for a new cascade). Evaluation `i` takes `known[i]` instead of
/// computing the point when its value is bit for bit the one asked for; from the first that
/// is not, everything is computed ([`CascadeRun::replayed`] says how many were taken).
pub fn follow(
    gearboxes: &PointGearbox,
    from: f64,
    to: f64,
    settings: &CascadeSettings,
    known: &[(f64, PointResult)],
    progress: &mut dyn FnMut(&Evaluation, bool),
) -> Result<CascadeRun, CascadeError> {
    let bad = |m: String| Err(CascadeError::Settings(m));
    if !(from.is_finite() && to.is_finite() && from != to) {
        return bad(format!("the range {from} … {to} is empty or not finite"));
    }
    if !(settings.tol > 0.0 && settings.first_step > 0.0 && settings.points_per_gap >= 1.0) {
        return bad("the tolerance and the first step must be positive and points per gap at least 1".into());
    }
    let dir = (to - from).signum();
    let mut run = CascadeRun {
        evaluations: Vec::new(),
        doublings: Vec::new(),
        transitions: Vec::new(),
        delta: Vec::new(),
        stop: String::new(),
        replayed: 0,
    };
    let mut evaluate = |run: &mut CascadeRun, value: f64, start: Option<ChainState>, kind| -> Option<Evaluation> {
        let i = run.evaluations.len();
        let stored = match known.get(i) {
            Some((v, r)) if run.replayed == i && v.to_bits() == value.to_bits() => Some(r.clone()),
            _ => None,
        };
        let replayed = stored.is_some();
        if replayed {
            run.replayed += 1;
        }
        let result = stored.unwrap_or_else(|| point_at(gearboxes, value, start, &settings.point));
        // A point that an interrupt cut short is dropped, not recorded (crate::interrupt).
        if !replayed && crate::interrupt::requested() {
            return None;
        }
        let e = Evaluation { value, kind, result, reading: settings.reading };
        progress(&e, replayed);
        run.evaluations.push(e.clone());
        Some(e)
    };
    const INTERRUPTED: &str = "interrupted (a stop was requested)";
    let Some(mut current) = evaluate(&mut run, from, None, EvaluationKind::Chain) else {
        run.stop = INTERRUPTED.into();
        return Ok(run);
    };
    let mut step = settings.first_step.min((to - from).abs());
    run.stop = loop {
        if let Some(e) = &current.result.error {
            break format!("the point at {} failed: {e}", current.value);
        }
        if run.doublings.len() >= settings.max_doublings {
            break format!("found the {} doubling points asked for", settings.max_doublings);
        }
        if (to - current.value) * dir <= 0.0 {
            break format!("reached the end of the range at {to}");
        }
        if run.evaluations.len() >= settings.max_evaluations {
            break format!("evaluated {} points, the limit", settings.max_evaluations);
        }
        let value = if (to - (current.value + dir * step)) * dir <= 0.0 { to } else { current.value + dir * step };
        let Some(next) = evaluate(&mut run, value, current.result.end.clone(), EvaluationKind::Chain) else {
            break INTERRUPTED.into();
        };
        if let (Some(m), Some(start)) = (current.period(), current.result.end.clone()) {
            if next.period() != Some(m) {
                // Refine the boundary (or boundaries) between the two chain points.
                let mut low = (current.value, m, start);
                let mut ended = None;
                loop {
                    let Some((boundary, far_state)) =
                        bisect(&mut run, &mut evaluate, low, (&next, value), settings.tol)
                    else {
                        ended = Some(INTERRUPTED.to_string());
                        break;
                    };
                    if !boundary.is_doubling() {
                        run.transitions.push(boundary);
                        break;
                    }
                    let m = boundary.before;
                    let gap = run.doublings.last().map(|q: &Boundary| (boundary.point - q.point).abs());
                    let far = boundary.bracket.1;
                    run.doublings.push(boundary);
                    if let Some(g) = gap {
                        let predicted = g / FEIGENBAUM_DELTA;
                        step = step.min(predicted / settings.points_per_gap);
                        if predicted < 4.0 * settings.tol {
                            ended = Some(format!(
                                "the next doubling is predicted {predicted:.3e} past the last one, within 4 × the tolerance"
                            ));
                        }
                    }
                    if ended.is_none() && 4 * m > settings.point.max_period {
                        ended = Some(format!(
                            "the next period, {}, would exceed the largest period detected ({})",
                            4 * m,
                            settings.point.max_period
                        ));
                    }
                    if run.doublings.len() >= settings.max_doublings || ended.is_some() {
                        break;
                    }
                    // More doublings inside this chain step: go on from the 2m end.
                    match far_state {
                        Some(state) if next.period() != Some(2 * m) && far != value => low = (far, 2 * m, state),
                        _ => break,
                    }
                }
                if let Some(reason) = ended {
                    break reason;
                }
            }
        }
        current = next;
    };
    run.delta = delta_ratios(&run.doublings.iter().map(|d| d.point).collect::<Vec<_>>());
    Ok(run)
}

/// Evaluates the point at a value from a start state, recording it in the run (`None`: an
/// interrupt cut it short).
type Evaluate<'a> = dyn FnMut(&mut CascadeRun, f64, Option<ChainState>, EvaluationKind) -> Option<Evaluation> + 'a;

/// Bisects between `low` (value, period `m`, the end state there) and the chain point
/// `high` (at `high_value`, period ≠ m) until the bracket is below `tol`; every evaluation
/// starts from the `m` end's state. Returns the boundary and the end state at its far end
/// (`None`: interrupted).
fn bisect(
    run: &mut CascadeRun,
    evaluate: &mut Evaluate<'_>,
    low: (f64, usize, ChainState),
    high: (&Evaluation, f64),
    tol: f64,
) -> Option<(Boundary, Option<ChainState>)> {
    let (mut lo, m, mut lo_state) = low;
    let (mut hi, mut hi_period, mut hi_state) = (high.1, high.0.period(), high.0.result.end.clone());
    while (hi - lo).abs() > tol {
        let c = 0.5 * (lo + hi);
        if c == lo || c == hi {
            break;
        }
        let e = evaluate(run, c, Some(lo_state.clone()), EvaluationKind::Bisection)?;
        match (e.period(), e.result.end) {
            (Some(p), Some(end)) if p == m => {
                lo = c;
                lo_state = end;
            }
            (p, end) => {
                hi = c;
                hi_period = p;
                hi_state = end;
            }
        }
    }
    Some((
        Boundary { point: 0.5 * (lo + hi), bracket: (lo, hi), before: m, after: hi_period, near: lo_state },
        hi_state,
    ))
}

/// A doubling point located by the onset of its subharmonic ([`subharmonic_onsets`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Onset {
    /// Where the fitted A² reaches zero (parameter's unit).
    pub point: f64,
    /// The subharmonic's order m (the new period, in drive periods).
    pub order: usize,
    /// The distances past the bisected boundary, in the direction followed, that the fit used.
    pub window: (f64, f64),
    /// The points fitted: value and A² summed over the meshes, m².
    pub points: Vec<(f64, f64)>,
    /// dA²/dp of the fit, m² per unit of the parameter.
    pub slope: f64,
    /// Largest residual of the fit over the largest A² fitted.
    pub residual: f64,
}

/// Each doubling m → 2m of `run` located where the subharmonic of order 2m switches on: past a
/// doubling its amplitude A grows as √(p − p*), so A² (summed over the meshes) of the period-2m
/// points evaluated past the bisected boundary, fitted by a straight line, is zero at p*
/// (docs/sweeps.md, "Subharmonics"). The points are the ones the follow evaluated anyway (the
/// bisection's far side and the chain beyond): those within `w/20` of the boundary are left out
/// (there the orbit converges too slowly for either period test, the blur of the bisection
/// itself), and those beyond `w` too (the √ law is the leading term only), with `w` half the gap
/// to the next doubling (or, for the last, the last gap over δ, or the first chain step). On
/// examples/ks-cascade.toml p₁ so found is within 7e-4 rpm of the Floquet crossing, where the
/// bisection is 0.03 rpm late (tests/cascade.rs).
///
/// The subharmonic orders are in drive periods (one mesh period on a one-mesh drive): the
/// periods followed must be too (the caller checks).
pub fn subharmonic_onsets(run: &CascadeRun, settings: &CascadeSettings) -> Vec<Result<Onset, String>> {
    use super::period::SUBHARMONIC_ORDERS;
    let points: Vec<f64> = run.doublings.iter().map(|d| d.point).collect();
    run.doublings
        .iter()
        .enumerate()
        .map(|(k, d)| {
            // The bracket runs in the direction followed.
            let dir = (d.bracket.1 - d.bracket.0).signum();
            let order = 2 * d.before;
            let Some(index) = SUBHARMONIC_ORDERS.iter().position(|&m| m == order) else {
                return Err(format!(
                    "no subharmonic of order {order} is read (orders {SUBHARMONIC_ORDERS:?} of the drive period)"
                ));
            };
            let gap = match (points.get(k + 1), k.checked_sub(1).and_then(|j| points.get(j))) {
                (Some(next), _) => (next - d.point).abs(),
                (None, Some(previous)) => (d.point - previous).abs() / FEIGENBAUM_DELTA,
                (None, None) => settings.first_step,
            };
            let window = (gap / 40.0, gap / 2.0);
            let fit: Vec<(f64, f64)> = run
                .evaluations
                .iter()
                .filter(|e| e.period() == Some(order))
                .filter(|e| {
                    let past = (e.value - d.point) * dir;
                    past >= window.0 && past <= window.1
                })
                .filter_map(|e| {
                    let a2: f64 = e.result.meshes.iter().map(|m| m.subharmonics[index].powi(2)).sum();
                    a2.is_finite().then_some((e.value, a2))
                })
                .collect();
            if fit.len() < 3 {
                return Err(format!(
                    "{} period-{order} points with a reading between {:.3e} and {:.3e} past the boundary; 3 are needed \
                     (a finer --step or --points-per-gap gives more)",
                    fit.len(),
                    window.0,
                    window.1
                ));
            }
            let n = fit.len() as f64;
            let (mx, my) = (fit.iter().map(|f| f.0).sum::<f64>() / n, fit.iter().map(|f| f.1).sum::<f64>() / n);
            let sxx: f64 = fit.iter().map(|f| (f.0 - mx).powi(2)).sum();
            let slope = fit.iter().map(|f| (f.0 - mx) * (f.1 - my)).sum::<f64>() / sxx;
            if slope.is_nan() || slope * dir <= 0.0 {
                return Err(format!(
                    "the subharmonic of order {order} does not grow past the boundary (dA²/dp = {slope:.3e})"
                ));
            }
            let point = mx - my / slope;
            let top = fit.iter().map(|f| f.1).fold(0.0, f64::max);
            let residual = fit.iter().map(|f| (f.1 - (my + slope * (f.0 - mx))).abs()).fold(0.0, f64::max) / top;
            Ok(Onset { point, order, window, points: fit, slope, residual })
        })
        .collect()
}
