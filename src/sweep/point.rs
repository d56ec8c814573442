//! One point of a sweep: a transient, a settling test, a record window, and what the paper's
//! diagrams read off it (SPEC §9).

use crate::condensed::gearbox::Gearbox;
use crate::simulate::{simulate, Extremum, ExtremumKind, Simulation, SimulationOptions, StroboscopicSample};
use gearvib_coupling::mesh::MeshRegime;

use super::period::{
    cluster_period, drive_period, periods_per_drive_period, section_subharmonics, stroboscopic_period, DriveReading,
    MeshSamples, CLUSTER_MAX_SPREAD, CLUSTER_SEPARATION,
};

/// Where a chain stands between points: `periods` mesh periods of the first mesh have
/// passed, and `state` is the state there. The time of that instant is `periods·T` at the
/// next point's speed, so every excitation whose frequency follows the speed (meshes, cages,
/// order excitations) keeps its phase when the speed changes.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainState {
    pub periods: u64,
    pub state: Vec<f64>,
    /// With `--lyapunov`: the previous point's aligned tangent vector, the next point's
    /// start ([`crate::analysis::LyapunovOptions::start`]): along a chain the alignment then
    /// accumulates over the points instead of starting afresh at each.
    pub tangent: Option<Vec<f64>>,
}

impl ChainState {
    /// `state` after `periods` mesh periods, with no tangent vector.
    pub fn at(periods: u64, state: Vec<f64>) -> Self {
        ChainState { periods, state, tangent: None }
    }
}

/// The sweep's default lengths and period test, shared by the CLI and the benchmark so that
/// "at the default transient and record lengths" means one thing. The transient is counted in
/// mesh periods of the first mesh and lengthened by the settling test where the Poincaré
/// samples show no period (up to twice the default); 64 recorded periods show a period of up
/// to 32 twice.
pub const DEFAULT_TRANSIENT_PERIODS: u64 = 100;
pub const DEFAULT_RECORD_PERIODS: u64 = 64;
pub const DEFAULT_MAX_PERIOD: usize = 32;
pub const DEFAULT_PERIOD_TOLERANCE: f64 = 1e-4;
/// Mesh periods a point's Lyapunov exponent is averaged over by default (`--lyapunov`):
/// error of order 1/200 in λ₁T, half the chaos threshold [`CHAOS_EXPONENT_PER_PERIOD`].
pub const DEFAULT_LYAPUNOV_PERIODS: u64 = 200;

/// Window statistics of GD (min, max, mean, standard deviation of the stroboscopic samples)
/// of two consecutive record windows that agree to this fraction of the motion's scale (GD
/// range plus backlash) make a point stationary ([`Settle::Stationary`]). On the reference
/// gearbox at 2300 and 2500 rpm the 64-period windows of a 920-period record differ by at most
/// 0.004 (G1) and 0.03 (G2's chaotic rattle, its minimum) of the scale from one window to the
/// next (docs/reference-gearbox.md); 0.05 accepts that and still catches a motion whose size
/// or offset changes by a twentieth between windows.
pub const STATIONARY_TOLERANCE: f64 = 0.05;

/// When a point's transient is long enough ([`run_point`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Settle {
    /// Only when every mesh's samples repeat to the period tolerance (the strict period): an
    /// aperiodic or noisy motion runs to the longest transient.
    Strict,
    /// Also when every mesh without a strict period has the same cluster period in this
    /// record window and the one before, or the same window statistics (to 5 %,
    /// `STATIONARY_TOLERANCE`); the window before the first is the transient's last
    /// record-length stretch (recorded, not integrated again).
    #[default]
    Stationary,
    /// `strict` where a strict period is attainable — one mesh, no rolling bearing (its cage and
    /// ball-pass frequencies are no harmonics of the mesh frequency) and no unbalance (it turns
    /// at a shaft speed) —, `stationary` otherwise (`Settle::resolve`). On a drive that can be
    /// exactly periodic, a slowly decaying transient near a bifurcation must not be cut short
    /// by window statistics that already agree to 5 %; on the reference gearbox no point has a
    /// strict period (rollers, two meshes), so waiting for one only doubles the cost.
    Auto,
}

impl Settle {
    /// The criterion used on `model` (`Auto` decided as documented there).
    pub fn resolve(self, model: &crate::model::Model) -> Settle {
        match self {
            Settle::Auto => {
                let rolling = model.bearings.iter().any(|b| matches!(b.model, crate::model::BearingModel::Rolling(_)));
                if model.meshes.len() == 1 && !rolling && model.unbalances.is_empty() {
                    Settle::Strict
                } else {
                    Settle::Stationary
                }
            }
            other => other,
        }
    }
}

/// Which criterion settled a point (`settled_by` in sweep.csv).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SettledBy {
    /// Every mesh has a strict period.
    Period,
    /// Every mesh has a strict period or an unchanged cluster period.
    Cluster,
    /// Some mesh only by unchanged window statistics.
    Statistics,
    /// Not settled: the transient reached its limit.
    None,
}

impl SettledBy {
    pub fn name(self) -> &'static str {
        match self {
            SettledBy::Period => "period",
            SettledBy::Cluster => "cluster",
            SettledBy::Statistics => "statistics",
            SettledBy::None => "none",
        }
    }

    /// The criterion [`SettledBy::name`] names (`none` for an unknown name).
    pub fn from_name(name: &str) -> Self {
        match name {
            "period" => SettledBy::Period,
            "cluster" => SettledBy::Cluster,
            "statistics" => SettledBy::Statistics,
            _ => SettledBy::None,
        }
    }
}

/// How long and how accurately each point is integrated, and how its period is judged.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PointSettings {
    /// Excitation periods (of the first mesh) before the record window.
    pub transient_periods: u64,
    /// Excitation periods recorded.
    pub record_periods: u64,
    /// The settling test lengthens the transient, a record window at a time, while some
    /// mesh's Poincaré samples show no period, up to this many periods in all.
    pub max_transient_periods: u64,
    pub rtol: f64,
    pub atol: f64,
    pub max_steps: Option<u64>,
    /// Poincaré points closer than this (relative to the motion's size) are one point.
    pub period_tolerance: f64,
    /// Largest period detected; longer cycles count as aperiodic.
    pub max_period: usize,
    /// When the transient is long enough.
    pub settle: Settle,
    /// Lyapunov exponent and 0–1 test per point (`--lyapunov`); absent from the settings
    /// record when off, so that sweeps without it keep their hash and their files.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lyapunov: Option<LyapunovSettings>,
}

/// How the largest Lyapunov exponent of a point is estimated ([`point_lyapunov`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LyapunovSettings {
    /// Mesh periods (of the first mesh) averaged over, after the record window.
    pub periods: u64,
    /// Mesh periods integrated first, renormalised but not averaged: the random start vector
    /// turns into the leading Lyapunov direction (the others die out as `e^{(λⱼ−λ₁)t}`).
    pub align_periods: u64,
}

impl LyapunovSettings {
    /// Averaging over `periods` after a quarter as many (rounded up) of alignment: the rule
    /// of `--lyapunov-periods` everywhere (sweep, map, simulate, demo).
    pub fn for_periods(periods: u64) -> Self {
        LyapunovSettings { periods, align_periods: periods.div_ceil(4) }
    }
}

/// Fewest stroboscopic samples the 0–1 test accepts ([`crate::analysis::chaos01`]): with
/// fewer `chaos_01` is not computed (NaN in sweep.csv). Gottwald & Melbourne use `M(n)` for `n`
/// up to a tenth of the samples, so 100 samples give only 10 lags; a clear answer needs
/// several hundred to a few thousand.
pub const ZERO_ONE_MIN_SAMPLES: usize = 100;

/// The motion type of a point from its period, `λ₁` and `K` ([`motion_type`]).
///
/// Threshold on `λ₁·T` (the exponent per mesh period): a finite average over `N` periods
/// started from a random tangent vector has an error of order `1/N` in `λ₁T` (the alignment
/// transient and the spread of the local growth rates), ≈ 0.005 at the default 200
/// periods; 0.01 keeps a neutral direction (an undamped support mode, the rigid rotation,
/// a torus: `λ₁ = 0`) out of "chaotic" while a chaotic gear pair with impacts has `λ₁T` of
/// order 0.1 (the Kahraman–Singh case in tests/sweep_lyapunov.rs). Each point also gets the
/// estimate's own standard error, and [`classify_motion`] decides only outside `±2σ`.
pub const CHAOS_EXPONENT_PER_PERIOD: f64 = 0.01;
/// `K` above this (and `λ₁T` above [`CHAOS_EXPONENT_PER_PERIOD`]) is chaotic; the 0–1 test
/// gives `K` near 0 or near 1 with few values between for long series, so the midpoint.
pub const CHAOS_K: f64 = 0.5;
/// Standard errors on either side of λ₁ that the motion type requires to lie on one side of
/// a threshold ([`classify_motion`]): two, about 95 % where the estimate's error is normal
/// (on the Lorenz system the standard error matches the scatter of independent estimates:
/// tests/analysis.rs).
pub const UNCERTAINTY_SIGMAS: f64 = 2.0;

impl PointSettings {
    /// The CLI's defaults (`--max-transient` = 2 × `--transient`) at the given tolerances.
    pub fn defaults(rtol: f64, atol: f64) -> Self {
        PointSettings {
            transient_periods: DEFAULT_TRANSIENT_PERIODS,
            record_periods: DEFAULT_RECORD_PERIODS,
            max_transient_periods: 2 * DEFAULT_TRANSIENT_PERIODS,
            rtol,
            atol,
            max_steps: None,
            period_tolerance: DEFAULT_PERIOD_TOLERANCE,
            max_period: DEFAULT_MAX_PERIOD,
            settle: Settle::default(),
            lyapunov: None,
        }
    }
}

/// What one point records per mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshPoint {
    /// Largest located maximum and smallest located minimum of GD in the record window, m.
    pub gd_max: f64,
    pub gd_min: f64,
    /// Constant mesh, interruption only, or with inverse mesh, from the located switches.
    pub regime: MeshRegime,
    /// Distinct Poincaré points (1, 2, 4, …), `None` for aperiodic (or above the limit).
    pub period: Option<usize>,
    /// Clusters of Poincaré points visited in a fixed order ([`cluster_period`]): the period a
    /// reader of the diagram sees where a small spread hides the strict one.
    pub cluster_period: Option<usize>,
    /// Largest cluster diameter over the motion's scale (the whole cloud's without a cluster
    /// period).
    pub cluster_spread: f64,
    /// GD's min and max (as `gd_min`, `gd_max`), the mean and standard deviation of the
    /// stroboscopic GD samples, and the motion's scale, all m: what [`Settle::Stationary`]
    /// compares between windows.
    pub window: [f64; 5],
    /// GD's amplitudes at 1/2, 1/4, 1/8 and 1/16 of the drive frequency on the drive section,
    /// m ([`super::period::section_subharmonics`]; NaN without a drive period or with fewer
    /// than 16 drive periods recorded).
    pub subharmonics: super::period::Subharmonics,
    /// Mesh frequency at this point, Hz.
    pub f_mesh_hz: f64,
    pub extrema: Vec<Extremum>,
    pub poincare: Vec<StroboscopicSample>,
}

/// Everything a finished point records.
#[derive(Debug, Clone, PartialEq)]
pub struct PointResult {
    /// `None` if it integrated to the end; otherwise why not (the sweep goes on).
    pub error: Option<String>,
    pub meshes: Vec<MeshPoint>,
    /// The period of the whole drive on its true Poincaré section, every mesh sampled once per
    /// drive period ([`drive_period`]; [`DriveReading::NONE`] without one).
    pub drive: DriveReading,
    /// Fewest rolling elements in contact per bearing in the record window.
    pub bearing_min_loaded: Vec<usize>,
    /// Periods of transient actually run (more than asked if the settling test extended it).
    pub transient_periods: u64,
    /// Whether the settling test passed within the transient limit.
    pub settled: bool,
    /// Which criterion passed.
    pub settled_by: SettledBy,
    pub steps: u64,
    pub rhs_evaluations: u64,
    pub rejected_steps: u64,
    pub wall_seconds: f64,
    /// Where the chain continues from (`None` after a failure: the next point starts from
    /// its own static state).
    pub end: Option<ChainState>,
    /// With [`PointSettings::lyapunov`]: the point's exponent and 0–1 test.
    pub lyapunov: Option<PointLyapunov>,
}

/// The chaos indicators of one point (stored as they are in a sweep's point files).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PointLyapunov {
    /// Largest Lyapunov exponent, 1/s (`None` if its run failed; see `error`).
    pub lyapunov_1: Option<f64>,
    /// Its standard error, 1/s (from the spread of the tangent vector's growth over
    /// sub-windows, [`crate::analysis::LyapunovResult::stderr`]); the motion type counts λ₁ only where
    /// `λ₁ ± 2σ` lies on one side of a threshold. `None` in files written before it was stored.
    #[serde(default)]
    pub lyapunov_1_stderr: Option<f64>,
    /// λ₁ over the second half of the window minus λ₁ over the first, 1/s: a drift beyond 4σ
    /// is an estimate still converging, and the motion type widens its interval to it
    /// ([`uncertainty`]). `None` in files written before it was stored.
    #[serde(default)]
    pub lyapunov_1_drift: Option<f64>,
    /// K of the 0–1 test on the first mesh's stroboscopic GD samples of the record window
    /// (`None` with fewer than [`ZERO_ONE_MIN_SAMPLES`]).
    pub chaos_01: Option<f64>,
    /// `periodic-N`, `noisy-periodic-C`, `banded-C`, `periodic-long`, `quasi-periodic`,
    /// `not-chaotic`, `chaotic` or `unknown` ([`classify_motion`]).
    pub motion: String,
    /// Why the exponent is missing, if it is.
    pub error: Option<String>,
}

impl PointResult {
    /// A point that did not integrate, with nothing computed (counters zero).
    pub fn failed(error: String) -> Self {
        PointResult {
            error: Some(error),
            meshes: Vec::new(),
            drive: DriveReading::NONE,
            bearing_min_loaded: Vec::new(),
            transient_periods: 0,
            settled: false,
            settled_by: SettledBy::None,
            steps: 0,
            rhs_evaluations: 0,
            rejected_steps: 0,
            wall_seconds: 0.0,
            end: None,
            lyapunov: None,
        }
    }
}

/// Runs one point of `gearbox` from `start`.
pub fn run_point(gearbox: &Gearbox, start: &ChainState, settings: &PointSettings) -> PointResult {
    let clock = std::time::Instant::now();
    let period = gearbox.meshes[0].mesh.period();
    let mut counters = [0u64; 3];
    // `record`: periods at the segment's end that are recorded (extrema, samples, regimes); the
    // step sequence does not depend on it, so a recorded stretch is the same trajectory.
    let segment = |from: u64, length: u64, y: &[f64], record: u64, counters: &mut [u64; 3]| -> Simulation {
        let (t0, t1) = (from as f64 * period, (from + length) as f64 * period);
        let record_from = (from + length - record.min(length)) as f64 * period;
        let sim = simulate(
            gearbox,
            y,
            &SimulationOptions {
                t_start: t0,
                t_end: t1,
                rtol: settings.rtol,
                atol: settings.atol,
                points_per_mesh_period: 0,
                probes: Vec::new(),
                max_steps: settings.max_steps,
                record_from: Some(if record > 0 { record_from } else { f64::INFINITY }),
                stroboscopic: record > 0,
            },
        );
        counters[0] += sim.steps;
        counters[1] += sim.rhs_evaluations;
        counters[2] += sim.solver_stats.rejected;
        sim
    };
    let failed = |sim: &Simulation, counters: [u64; 3], transient| PointResult {
        transient_periods: transient,
        steps: counters[0],
        rhs_evaluations: counters[1],
        rejected_steps: counters[2],
        wall_seconds: clock.elapsed().as_secs_f64(),
        ..PointResult::failed(sim.failure_report(gearbox).unwrap_or_default())
    };

    let mut at = start.periods;
    // The stationarity test compares a window with the one before; the first record window's
    // predecessor is the transient's tail, recorded on the way — unless the transient cannot
    // be lengthened anyway (`--max-transient` below transient + record: `demo --quick`), where
    // settling early saves nothing and the recording would only cost.
    let stationary = settings.settle != Settle::Strict
        && settings.transient_periods + settings.record_periods <= settings.max_transient_periods;
    let tail = if stationary { settings.record_periods } else { 0 };
    let transient = segment(at, settings.transient_periods, &start.state, tail, &mut counters);
    if transient.error.is_some() {
        return failed(&transient, counters, settings.transient_periods);
    }
    at += settings.transient_periods;
    let mut before = stationary.then(|| summarise(gearbox, &transient, settings));
    let mut state = transient.final_state;
    let mut transient_periods = settings.transient_periods;
    loop {
        let record = segment(at, settings.record_periods, &state, settings.record_periods, &mut counters);
        if record.error.is_some() {
            return failed(&record, counters, transient_periods);
        }
        at += settings.record_periods;
        let meshes = summarise(gearbox, &record, settings);
        let settled_by = settled_by(&meshes, before.as_deref());
        let settled = settled_by != SettledBy::None;
        if settled || transient_periods + settings.record_periods > settings.max_transient_periods {
            let mut end = ChainState::at(at, record.final_state);
            let t_end = end.periods as f64 * period;
            let lyapunov = settings.lyapunov.map(|l| {
                let (l, tangent) =
                    point_lyapunov(gearbox, t_end, &end.state, &meshes, settings, &l, start.tangent.as_deref());
                end.tangent = tangent;
                l
            });
            let mut meshes = meshes;
            let drive = read_drive(gearbox, &mut meshes, settings);
            return PointResult {
                error: None,
                drive,
                meshes,
                bearing_min_loaded: record.bearing_min_loaded,
                transient_periods,
                settled,
                settled_by,
                steps: counters[0],
                rhs_evaluations: counters[1],
                rejected_steps: counters[2],
                wall_seconds: clock.elapsed().as_secs_f64(),
                end: Some(end),
                lyapunov,
            };
        }
        // Not settled yet: this window becomes transient, and another is recorded.
        transient_periods += settings.record_periods;
        state = record.final_state;
        if stationary {
            before = Some(meshes);
        }
    }
}

/// The largest Lyapunov exponent from the end of the record window, over
/// `align_periods + periods` more mesh periods (variational equations with saltation at every
/// located switch, renormalised every mesh period: [`crate::analysis::lyapunov_spectrum`]),
/// and the 0–1 test on the first mesh's stroboscopic GD samples of the record window. The
/// chain continues from the record window's end, not from here: the flag adds columns and
/// changes no other number of the sweep.
///
/// `t0` and `state` are where the record window ended, `meshes` its summary.
pub fn point_lyapunov(
    gearbox: &Gearbox,
    t0: f64,
    state: &[f64],
    meshes: &[MeshPoint],
    settings: &PointSettings,
    lyapunov: &LyapunovSettings,
    start_tangent: Option<&[f64]>,
) -> (PointLyapunov, Option<Vec<f64>>) {
    use crate::analysis::{lyapunov_spectrum, zero_one_test, LyapunovOptions};
    let period = gearbox.meshes[0].mesh.period();
    // Per-component tolerances (the same values as the sweep's), so that the propagator
    // controls the tangent vector's entry (i, j) with atol/(atol/rtol) = rtol: a unit
    // direction to rtol. With the scalar atol applied to the tangent as it is, its small
    // entries were held to 1e-16 absolute, and the step control chased the rounding of the
    // differenced Jacobian — 17 times the steps on the Kahraman–Singh pair for λ₁ equal to 7
    // digits.
    let n = state.len();
    let integration = gearvib_ode::Options {
        rtol: gearvib_ode::Tolerance::Vector(vec![settings.rtol; n]),
        atol: gearvib_ode::Tolerance::Vector(vec![settings.atol; n]),
        max_steps: settings.max_steps.unwrap_or(gearvib_ode::Options::default().max_steps),
        ..gearvib_ode::Options::default()
    };
    let opts = LyapunovOptions {
        interval: Some(period),
        start: start_tangent.map(<[f64]>::to_vec),
        ..LyapunovOptions::new(integration, lyapunov.align_periods as f64 * period, lyapunov.periods as f64 * period)
    };
    let mut sys = crate::simulate::GearboxSystem::new(gearbox, t0, state);
    let (lyapunov_1, lyapunov_1_stderr, lyapunov_1_drift, tangent, error) =
        match lyapunov_spectrum(&mut sys, t0, state, &opts) {
            Ok(r) => (
                r.exponents.first().copied().filter(|x| x.is_finite()),
                r.stderr.filter(|x| x.is_finite()),
                r.halves.map(|(a, b)| b - a).filter(|x| x.is_finite()),
                Some(r.tangent),
                None,
            ),
            Err(e) => (None, None, None, None, Some(e.to_string())),
        };
    // The test is scale-free: on a periodic orbit whose samples still creep by less than the
    // period tolerance (a slow mode's decay, the integration error) K measures that creep
    // and can come out anywhere in [−1, 1]. The samples are therefore read at the resolution
    // the period test uses, `period_tolerance × (GD range + backlash)`: a periodic orbit's
    // samples then repeat exactly (K = 0), while a chaotic spread of micrometres is untouched
    // by a grid of a ten-thousandth of it.
    let samples: Vec<f64> = meshes.first().map_or(Vec::new(), |m| {
        let backlash = gearbox.meshes[0].mesh.law().backlash();
        let q = settings.period_tolerance * ((m.gd_max - m.gd_min).max(0.0) + backlash.max(1e-9));
        m.poincare.iter().map(|s| (s.gd / q).round() * q).collect()
    });
    let chaos_01 = if samples.len() >= ZERO_ONE_MIN_SAMPLES { zero_one_test(&samples).ok() } else { None };
    let first = meshes.first();
    let motion = classify_motion(
        first.and_then(|m| m.period),
        first.and_then(|m| m.cluster_period),
        lyapunov_1.map(|l| l * period),
        uncertainty(lyapunov_1_stderr, lyapunov_1_drift) * period,
        chaos_01,
    );
    (PointLyapunov { lyapunov_1, lyapunov_1_stderr, lyapunov_1_drift, chaos_01, motion, error }, tangent)
}

/// [`point_lyapunov`] for a single run (`gearvib simulate --analysis --lyapunov`): the periods
/// and the 0–1 test read from the run's samples and extrema at `t ≥ from` (its steady part),
/// the exponent from the run's end state on. Needs a run that reached its end.
pub fn window_lyapunov(
    gearbox: &Gearbox,
    sim: &Simulation,
    from: f64,
    settings: &PointSettings,
    lyapunov: &LyapunovSettings,
) -> PointLyapunov {
    let meshes = summarise_from(gearbox, sim, settings, from);
    point_lyapunov(gearbox, sim.final_time, &sim.final_state, &meshes, settings, lyapunov, None).0
}

/// The motion type from the first mesh's detected period, its cluster period, `λ₁T` (per
/// mesh period) and K:
///
/// * a detected period N (the samples repeat to the period tolerance over the whole record
///   window) is `periodic-N`, whatever λ₁ (a periodic attractor's λ₁ is ≤ 0 up to the
///   estimate's error; a neutral mode makes it ≈ 0);
/// * no strict period but a cluster period C: `banded-C` where the exponent says chaotic
///   (`λ₁T > CHAOS_EXPONENT_PER_PERIOD` and K does not veto: the samples stay in C narrow bands
///   visited in turn while the drive is chaotic — on a two-mesh drive often another mesh's
///   chaos seen through the shafts), else `noisy-periodic-C` (a C-cycle blurred by an
///   excitation incommensurate with the mesh, such as roller passing, or by a slow decay);
/// * no period and `λ₁T > CHAOS_EXPONENT_PER_PERIOD` is `chaotic`, unless the 0–1 test ran
///   and gave `K < CHAOS_K` (the two disagree: `unknown`);
/// * no period and `|λ₁T| ≤ CHAOS_EXPONENT_PER_PERIOD`: `quasi-periodic` (a torus has
///   λ₁ = 0: neither contracting to a cycle nor stretching), unless K says chaotic (`unknown`);
/// * no period and `λ₁T < −CHAOS_EXPONENT_PER_PERIOD`: `periodic-long`, a contracting
///   motion that is a cycle longer than `--max-period` or has not settled in the window;
/// * no exponent (its run failed): `unknown`.
///
/// This is the rule for an exact `λ₁T`; [`classify_motion`] applies it to an estimate with
/// its uncertainty.
pub fn motion_type(
    period: Option<usize>,
    cluster: Option<usize>,
    lyapunov_per_period: Option<f64>,
    k: Option<f64>,
) -> String {
    classify_motion(period, cluster, lyapunov_per_period, 0.0, k)
}

/// The half-width in 1/s of the interval [`classify_motion`] gives λ₁: two standard errors
/// (`UNCERTAINTY_SIGMAS`), or the drift between the window's halves where that is
/// significant. Each half's estimate has about √2 σ of spread, so without a trend the
/// drift scatters with 2σ; beyond twice that (4σ) it is taken as a trend, an estimate still
/// converging, and the interval widened to it. Without a standard error (fewer than eight
/// intervals) the exponent is taken as it is.
pub fn uncertainty(stderr: Option<f64>, drift: Option<f64>) -> f64 {
    let Some(sigma) = stderr else { return 0.0 };
    let band = UNCERTAINTY_SIGMAS * sigma;
    let drift = drift.unwrap_or(0.0).abs();
    if drift > 2.0 * band {
        drift
    } else {
        band
    }
}

/// [`motion_type`]'s thresholds applied to `λ₁T ± half_width` (both per mesh period): an
/// exponent counts as above, within or below `±CHAOS_EXPONENT_PER_PERIOD` only if the whole
/// interval is. Without a strict period, an interval across `−CHAOS_EXPONENT_PER_PERIOD`
/// but below `+CHAOS_EXPONENT_PER_PERIOD` is `not-chaotic` (neither chaotic nor decided
/// between `periodic-long` and `quasi-periodic`), one across `+CHAOS_EXPONENT_PER_PERIOD` is
/// `unknown`; with a cluster period it is `noisy-periodic-C`, not `banded-C`.
pub fn classify_motion(
    period: Option<usize>,
    cluster: Option<usize>,
    lyapunov_per_period: Option<f64>,
    half_width: f64,
    k: Option<f64>,
) -> String {
    if let Some(n) = period {
        return format!("periodic-{n}");
    }
    let u = half_width.max(0.0);
    let k_chaotic = k.map(|k| k > CHAOS_K);
    if let Some(c) = cluster {
        let chaotic =
            lyapunov_per_period.is_some_and(|l| l - u > CHAOS_EXPONENT_PER_PERIOD) && k_chaotic != Some(false);
        return if chaotic { format!("banded-{c}") } else { format!("noisy-periodic-{c}") };
    }
    let Some(l) = lyapunov_per_period else { return "unknown".into() };
    if l - u > CHAOS_EXPONENT_PER_PERIOD {
        if k_chaotic == Some(false) { "unknown" } else { "chaotic" }.into()
    } else if l - u >= -CHAOS_EXPONENT_PER_PERIOD && l + u <= CHAOS_EXPONENT_PER_PERIOD {
        if k_chaotic == Some(true) { "unknown" } else { "quasi-periodic" }.into()
    } else if l + u < -CHAOS_EXPONENT_PER_PERIOD {
        "periodic-long".into()
    } else if l + u <= CHAOS_EXPONENT_PER_PERIOD {
        if k_chaotic == Some(true) { "unknown" } else { "not-chaotic" }.into()
    } else {
        "unknown".into()
    }
}

/// Which criterion settles a point with the record window `now` and the window `before` it
/// (`None`: only the strict period may, [`Settle::Strict`]).
fn settled_by(now: &[MeshPoint], before: Option<&[MeshPoint]>) -> SettledBy {
    if now.iter().all(|m| m.period.is_some()) {
        return SettledBy::Period;
    }
    let Some(before) = before.filter(|b| b.len() == now.len()) else { return SettledBy::None };
    let mut by = SettledBy::Cluster;
    for (a, b) in now.iter().zip(before) {
        if a.period.is_some() || (a.cluster_period.is_some() && a.cluster_period == b.cluster_period) {
            continue;
        }
        // Both windows' statistics over the larger of their scales.
        let scale = a.window[4].max(b.window[4]);
        let same = (0..4).all(|i| (a.window[i] - b.window[i]).abs() <= STATIONARY_TOLERANCE * scale);
        if !same {
            return SettledBy::None;
        }
        by = SettledBy::Statistics;
    }
    by
}

/// The drive period's reading of a record window ([`drive_period`]), and each mesh's
/// subharmonics on the drive section ([`section_subharmonics`]) filled in.
fn read_drive(gearbox: &Gearbox, meshes: &mut [MeshPoint], settings: &PointSettings) -> DriveReading {
    let Some(n) = gearbox.drive_period() else { return DriveReading::NONE };
    let first = gearbox.meshes[0].mesh.period();
    let per_mesh: Vec<MeshSamples> = gearbox
        .meshes
        .iter()
        .zip(meshes.iter())
        .map(|(mc, m)| {
            let period = mc.mesh.period();
            let per_drive_period = periods_per_drive_period(n, first, period);
            MeshSamples { samples: &m.poincare, period, scale: m.window[4], per_drive_period }
        })
        .collect();
    let subharmonics: Vec<super::period::Subharmonics> = per_mesh.iter().map(section_subharmonics).collect();
    let reading = drive_period(&per_mesh, settings.max_period, CLUSTER_SEPARATION, CLUSTER_MAX_SPREAD);
    for (m, a) in meshes.iter_mut().zip(subharmonics) {
        m.subharmonics = a;
    }
    reading
}

/// The diagram's quantities per mesh from a record window.
fn summarise(gearbox: &Gearbox, sim: &Simulation, settings: &PointSettings) -> Vec<MeshPoint> {
    summarise_from(gearbox, sim, settings, f64::NEG_INFINITY)
}

/// [`summarise`] over the extrema and samples at `t ≥ from` (the regime is the whole
/// recorded run's).
fn summarise_from(gearbox: &Gearbox, sim: &Simulation, settings: &PointSettings, from: f64) -> Vec<MeshPoint> {
    gearbox
        .meshes
        .iter()
        .enumerate()
        .map(|(k, mc)| {
            let extrema: Vec<Extremum> = sim.extrema[k].iter().filter(|e| e.t >= from).cloned().collect();
            let poincare: Vec<StroboscopicSample> =
                sim.stroboscopic[k].iter().filter(|s| s.t >= from).copied().collect();
            let of_kind = |kind| extrema.iter().filter(move |e| e.kind == kind).map(|e| e.value);
            // A motion without extrema (GD constant or monotone) still has its samples.
            let samples = poincare.iter().map(|s| s.gd);
            let gd_max = of_kind(ExtremumKind::Maximum).chain(samples.clone()).fold(f64::NEG_INFINITY, f64::max);
            let gd_min = of_kind(ExtremumKind::Minimum).chain(samples).fold(f64::INFINITY, f64::min);
            let backlash = mc.mesh.law().backlash();
            let scale = (gd_max - gd_min).max(0.0) + backlash.max(1e-9);
            let omega = 2.0 * std::f64::consts::PI / mc.mesh.period();
            let clusters =
                cluster_period(&poincare, settings.max_period, scale, omega, CLUSTER_SEPARATION, CLUSTER_MAX_SPREAD);
            let gd: Vec<f64> = poincare.iter().map(|s| s.gd).collect();
            let mean = gd.iter().sum::<f64>() / gd.len().max(1) as f64;
            let std = (gd.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / gd.len().max(1) as f64).sqrt();
            MeshPoint {
                gd_max,
                gd_min,
                regime: sim.regimes_seen[k].summary(),
                period: stroboscopic_period(&poincare, settings.max_period, settings.period_tolerance, scale, omega),
                cluster_period: clusters.period,
                cluster_spread: clusters.spread,
                window: [gd_min, gd_max, mean, std, scale],
                subharmonics: [f64::NAN; 4],
                f_mesh_hz: 1.0 / mc.mesh.period(),
                extrema,
                poincare,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{classify_motion, motion_type};

    #[test]
    fn motion_types_follow_the_documented_thresholds() {
        // A detected period wins, whatever λ₁ and K say.
        assert_eq!(motion_type(Some(2), None, Some(0.3), Some(0.9)), "periodic-2");
        assert_eq!(motion_type(Some(1), None, None, None), "periodic-1");
        // No period: λ₁T decides, K may veto.
        assert_eq!(motion_type(None, None, Some(0.2), Some(0.95)), "chaotic");
        assert_eq!(motion_type(None, None, Some(0.2), None), "chaotic");
        assert_eq!(motion_type(None, None, Some(0.2), Some(0.1)), "unknown");
        assert_eq!(motion_type(None, None, Some(0.005), Some(0.05)), "quasi-periodic");
        assert_eq!(motion_type(None, None, Some(-0.005), None), "quasi-periodic");
        assert_eq!(motion_type(None, None, Some(0.005), Some(0.9)), "unknown");
        assert_eq!(motion_type(None, None, Some(-0.05), Some(0.0)), "periodic-long");
        assert_eq!(motion_type(None, None, None, Some(0.9)), "unknown");
        // No strict period but clusters: banded where the exponent says chaotic (K may veto),
        // noisy-periodic otherwise; the strict period still wins.
        assert_eq!(motion_type(None, Some(4), Some(0.2), Some(0.9)), "banded-4");
        assert_eq!(motion_type(None, Some(4), Some(0.2), None), "banded-4");
        assert_eq!(motion_type(None, Some(4), Some(0.2), Some(0.1)), "noisy-periodic-4");
        assert_eq!(motion_type(None, Some(1), Some(-0.05), None), "noisy-periodic-1");
        assert_eq!(motion_type(None, Some(2), None, None), "noisy-periodic-2");
        assert_eq!(motion_type(Some(2), Some(2), Some(0.3), None), "periodic-2");
    }

    #[test]
    fn an_uncertain_exponent_decides_only_where_its_interval_is_on_one_side() {
        // Clear of the thresholds: as the exact rule.
        assert_eq!(classify_motion(None, None, Some(0.2), 0.05, None), "chaotic");
        assert_eq!(classify_motion(None, None, Some(-0.05), 0.02, None), "periodic-long");
        assert_eq!(classify_motion(None, None, Some(0.002), 0.005, None), "quasi-periodic");
        // Straddling +0.01 or −0.01: undecided.
        assert_eq!(classify_motion(None, None, Some(0.02), 0.015, None), "unknown");
        assert_eq!(classify_motion(None, None, Some(0.005), 0.01, Some(0.0)), "unknown");
        // Across −0.01 only: not chaotic, but not decided between contracting and neutral
        // (unless K says chaotic).
        assert_eq!(classify_motion(None, None, Some(-0.019), 0.012, None), "not-chaotic");
        assert_eq!(classify_motion(None, None, Some(-0.019), 0.012, Some(0.9)), "unknown");
        // The half-width: two standard errors, or the drift where it is significant (> 4σ).
        assert_eq!(super::uncertainty(Some(0.01), Some(-0.05)), 0.05);
        assert_eq!(super::uncertainty(Some(0.01), Some(0.005)), 0.02);
        assert_eq!(super::uncertainty(Some(0.01), Some(0.03)), 0.02);
        assert_eq!(super::uncertainty(None, Some(0.3)), 0.0);
        // A cluster period with an uncertain exponent is not banded.
        assert_eq!(classify_motion(None, Some(2), Some(0.02), 0.015, Some(0.9)), "noisy-periodic-2");
        assert_eq!(classify_motion(None, Some(2), Some(0.05), 0.015, Some(0.9)), "banded-2");
        // The strict period still wins.
        assert_eq!(classify_motion(Some(1), None, Some(0.02), 0.015, None), "periodic-1");
    }
}
