//! One point of a sweep: a transient, a settling test, a record window, and what the paper's
//! diagrams read off it (SPEC §9).

use crate::condensed::gearbox::Gearbox;
use crate::simulate::{simulate, Extremum, ExtremumKind, Simulation, SimulationOptions, StroboscopicSample};
use gearvib_coupling::mesh::MeshRegime;

use super::period::stroboscopic_period;

/// Where a chain stands between points: `periods` mesh periods of the first mesh have
/// passed, and `state` is the state there. The time of that instant is `periods·T` at the
/// next point's speed, so every excitation whose frequency follows the speed (meshes, cages,
/// order excitations) keeps its phase when the speed changes.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainState {
    pub periods: u64,
    pub state: Vec<f64>,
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
}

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
    /// Fewest rolling elements in contact per bearing in the record window.
    pub bearing_min_loaded: Vec<usize>,
    /// Periods of transient actually run (more than asked if the settling test extended it).
    pub transient_periods: u64,
    /// Whether every mesh showed a period within the transient limit.
    pub settled: bool,
    pub steps: u64,
    pub rhs_evaluations: u64,
    pub rejected_steps: u64,
    pub wall_seconds: f64,
    /// Where the chain continues from (`None` after a failure: the next point starts from
    /// its own static state).
    pub end: Option<ChainState>,
}

impl PointResult {
    /// A point that did not integrate, with nothing computed (counters zero).
    pub fn failed(error: String) -> Self {
        PointResult {
            error: Some(error),
            meshes: Vec::new(),
            bearing_min_loaded: Vec::new(),
            transient_periods: 0,
            settled: false,
            steps: 0,
            rhs_evaluations: 0,
            rejected_steps: 0,
            wall_seconds: 0.0,
            end: None,
        }
    }
}

/// Runs one point of `gearbox` from `start`.
pub fn run_point(gearbox: &Gearbox, start: &ChainState, settings: &PointSettings) -> PointResult {
    let clock = std::time::Instant::now();
    let period = gearbox.meshes[0].mesh.period();
    let mut counters = [0u64; 3];
    let segment = |from: u64, length: u64, y: &[f64], record: bool, counters: &mut [u64; 3]| -> Simulation {
        let (t0, t1) = (from as f64 * period, (from + length) as f64 * period);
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
                record_from: Some(if record { t0 } else { f64::INFINITY }),
                stroboscopic: record,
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
    let transient = segment(at, settings.transient_periods, &start.state, false, &mut counters);
    if transient.error.is_some() {
        return failed(&transient, counters, settings.transient_periods);
    }
    at += settings.transient_periods;
    let mut state = transient.final_state;
    let mut transient_periods = settings.transient_periods;
    loop {
        let record = segment(at, settings.record_periods, &state, true, &mut counters);
        if record.error.is_some() {
            return failed(&record, counters, transient_periods);
        }
        at += settings.record_periods;
        let meshes = summarise(gearbox, &record, settings);
        let settled = meshes.iter().all(|m| m.period.is_some());
        if settled || transient_periods + settings.record_periods > settings.max_transient_periods {
            return PointResult {
                error: None,
                meshes,
                bearing_min_loaded: record.bearing_min_loaded,
                transient_periods,
                settled,
                steps: counters[0],
                rhs_evaluations: counters[1],
                rejected_steps: counters[2],
                wall_seconds: clock.elapsed().as_secs_f64(),
                end: Some(ChainState { periods: at, state: record.final_state }),
            };
        }
        // Not settled yet: this window becomes transient, and another is recorded.
        transient_periods += settings.record_periods;
        state = record.final_state;
    }
}

/// The diagram's quantities per mesh from a record window.
fn summarise(gearbox: &Gearbox, sim: &Simulation, settings: &PointSettings) -> Vec<MeshPoint> {
    gearbox
        .meshes
        .iter()
        .enumerate()
        .map(|(k, mc)| {
            let extrema = sim.extrema[k].clone();
            let poincare = sim.stroboscopic[k].clone();
            let of_kind = |kind| extrema.iter().filter(move |e| e.kind == kind).map(|e| e.value);
            // A motion without extrema (GD constant or monotone) still has its samples.
            let samples = poincare.iter().map(|s| s.gd);
            let gd_max = of_kind(ExtremumKind::Maximum).chain(samples.clone()).fold(f64::NEG_INFINITY, f64::max);
            let gd_min = of_kind(ExtremumKind::Minimum).chain(samples).fold(f64::INFINITY, f64::min);
            let backlash = mc.mesh.law().backlash();
            let scale = (gd_max - gd_min).max(0.0) + backlash.max(1e-9);
            let omega = 2.0 * std::f64::consts::PI / mc.mesh.period();
            MeshPoint {
                gd_max,
                gd_min,
                regime: sim.regimes_seen[k].summary(),
                period: stroboscopic_period(&poincare, settings.max_period, settings.period_tolerance, scale, omega),
                f_mesh_hz: 1.0 / mc.mesh.period(),
                extrema,
                poincare,
            }
        })
        .collect()
}
