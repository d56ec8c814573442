//! `gearvib cascade MODEL --param P --from A --to B`: the period-doubling points of the
//! attractor followed from A towards B, refined by bisection, with Feigenbaum's ratios.

use super::summary::Summary;
use super::sweep::{damping_reference, tolerances, PointLengths};
use super::{load_model_with_sets, CliError, ModelSource};
use gearvib::analysis::cascade::{Crossing, FEIGENBAUM_DELTA};
use gearvib::condensed::gearbox::GearboxOptions;
use gearvib::model::exact;
use gearvib::model::Model;
use gearvib::sweep::cascade::{
    follow, Boundary, CascadeRun, CascadeSettings, Evaluation, EvaluationKind, PeriodReading,
};
use gearvib::sweep::{self, Parameter, PointGearbox};
use gearvib_output::{Color, Figure, Legend, LineKind, MarkerShape, Panel, RefLine, Series, Table, VLine};
use serde::Serialize;
use std::path::PathBuf;

/// The ratio the seed paper prints for its cascade (§3.2).
pub const PAPER_DELTA: f64 = 4.66292;

/// Default bracket width relative to the range |B − A| (see `--tol`).
pub const DEFAULT_RELATIVE_TOL: f64 = 1e-5;

/// How each doubling bracket is refined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Refine {
    /// Bisection on the observed period only (works on every model).
    Bisection,
    /// Then shooting on the first mesh's stroboscopic map and the parameter where a Floquet
    /// multiplier of the period-m orbit crosses −1 (only where every excitation is periodic
    /// with the first mesh's period).
    Floquet,
    /// Then where the new subharmonic switches on: A² of the doubled orbit, fitted over the
    /// points evaluated past the boundary, extrapolated to zero (works where the drive is not
    /// exactly periodic; the periods followed must be drive periods).
    Subharmonic,
}

/// Which period `cascade` follows (`--period`): the first mesh's or the drive's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PeriodChoice {
    /// `strict` on a one-mesh drive, `cluster` on a drive with several meshes (whose other
    /// meshes blur the first one's Poincaré points).
    Auto,
    /// The samples repeat to --period-tolerance.
    Strict,
    /// Clusters of samples visited in a fixed order (docs/sweeps.md, "Cluster period").
    Cluster,
    /// The whole drive's period: every mesh sampled once per drive period, the common period
    /// of all meshes, and their combined state clustered (docs/sweeps.md, "Drive period");
    /// periods count drive periods, and --record must hold at least 4 of them.
    Drive,
}

impl PeriodChoice {
    /// The reading on `model`.
    pub fn reading(self, model: &Model) -> PeriodReading {
        match self {
            PeriodChoice::Strict => PeriodReading::Strict,
            PeriodChoice::Cluster => PeriodReading::Cluster,
            PeriodChoice::Drive => PeriodReading::Drive,
            PeriodChoice::Auto if model.meshes.len() > 1 => PeriodReading::Cluster,
            PeriodChoice::Auto => PeriodReading::Strict,
        }
    }
}

#[derive(Debug, clap::Args, Serialize)]
pub struct CascadeArgs {
    /// The model file (TOML, see docs/model-reference.md).
    pub model: PathBuf,
    /// Accept physically implausible models (see `sweep --no-plausibility`).
    #[arg(long)]
    pub no_plausibility: bool,
    /// The parameter, as `sweep --param`: `rpm`, `load_twist`, `damping:<mesh>`, `backlash:<mesh>`,
    /// `te:<mesh>` or a numeric model key path.
    #[arg(long)]
    pub param: String,
    /// Where the attractor is followed from (started from the static state there), in the
    /// parameter's unit.
    #[arg(long, allow_hyphen_values = true)]
    pub from: f64,
    /// Where the follow ends; below --from follows downwards (e.g. decreasing damping).
    #[arg(long, allow_hyphen_values = true)]
    pub to: f64,
    /// Width below which each doubling bracket is bisected, in the parameter's unit [default:
    /// 1e-5 × |to − from|]. Gaps between doublings shrink by δ ≈ 4.67 each, so the fourth gap
    /// is about 1/100 of the first (at most the range): 1e-5 of the range keeps the bisection's
    /// error below 1e-3 of it, far below what δ_k needs, at about log₂(step/tol) ≈ 11
    /// evaluations per point. Finer is pointless below the blur of the period test itself next
    /// to a doubling (docs/sweeps.md, "Period-doubling cascades").
    #[arg(long)]
    pub tol: Option<f64>,
    /// Chain step before the second doubling (afterwards the step follows the predicted gap
    /// g/δ to the next doubling), in the parameter's unit [default: |to − from| / 50].
    #[arg(long)]
    pub step: Option<f64>,
    /// Chain steps per predicted gap to the next doubling.
    #[arg(long, default_value_t = 4.0)]
    pub points_per_gap: f64,
    /// Stop after this many doubling points.
    #[arg(long, default_value_t = 6)]
    pub doublings: usize,
    /// Stop after this many point evaluations in all.
    #[arg(long, default_value_t = 2000)]
    pub max_evaluations: usize,
    /// Excitation periods (of the first mesh) before each point's record window; near a
    /// doubling the attractor converges slowly (its multiplier is near −1), hence longer than
    /// the sweep's default.
    #[arg(long, default_value_t = 300)]
    pub transient: u64,
    /// Excitation periods recorded at each point (the period test needs each Poincaré point
    /// twice: period up to --record / 2).
    #[arg(long, default_value_t = 128)]
    pub record: u64,
    /// Longest transient of the settling test, periods.
    #[arg(long, default_value_t = 2000)]
    pub max_transient: u64,
    /// Largest period detected (distinct Poincaré points of the first mesh; with --period
    /// drive, in drive periods, and at most --record / (2 × the drive period's mesh periods)).
    #[arg(long, default_value_t = 64)]
    pub max_period: usize,
    /// Poincaré points closer than this, relative to the size of the motion, are one point
    /// (as `sweep --period-tolerance`).
    #[arg(long, default_value_t = sweep::point::DEFAULT_PERIOD_TOLERANCE)]
    pub period_tolerance: f64,
    /// The period followed: `strict` (the samples repeat to --period-tolerance), `cluster`
    /// (clusters of samples visited in a fixed order: a period blurred by other excitations,
    /// docs/sweeps.md), `drive` (the whole drive's period, all meshes sampled once per common
    /// period of the meshes: on a drive with several meshes the true Poincaré section) or
    /// `auto` (strict with one mesh, cluster with several).
    #[arg(long, value_enum, default_value = "auto")]
    pub period: PeriodChoice,
    /// When a point's transient is long enough (as `sweep --settle`) [default: `strict` when
    /// the strict period is followed — next to a doubling the orbit converges slowly and only
    /// the strict period says when it has, up to --max-transient —, `stationary` when the
    /// cluster period is].
    #[arg(long, value_enum)]
    pub settle: Option<sweep::point::Settle>,
    /// b_ref of `damping:<mesh>`, N s/m (as `sweep --damping-reference`).
    #[arg(long)]
    pub damping_reference: Option<f64>,
    /// Relative tolerance of the integrator [default: analysis.rtol].
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the integrator [default: analysis.atol].
    #[arg(long)]
    pub atol: Option<f64>,
    /// Step attempts per integration segment before a point fails [default: 10⁷].
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// `bisection`: the doubling points are the bisection brackets' midpoints. `floquet`: each
    /// bracket is then refined where a Floquet multiplier of the period-m orbit crosses −1
    /// (det(I + M) changes sign; Newton shooting on the first mesh's stroboscopic map with the
    /// monodromy matrix and saltation at every contact switch, started from the bracket's
    /// attractor state, Illinois on the sign to --tol; the bracket widened where the crossing
    /// lies outside it). Refused unless the drive is exactly periodic with the first mesh's
    /// period (one mesh or meshes at integer frequency ratios, excitations at harmonics of it,
    /// no unbalance, no rolling bearing) and the parameter is not a model key path.
    /// `subharmonic`: each doubling m → 2m is then placed where the subharmonic of order 2m
    /// switches on — A² of the period-2m points evaluated past the boundary (not within 1/40 of
    /// the gap to the next doubling, not beyond half of it), fitted by a straight line and
    /// extrapolated to zero (docs/sweeps.md, "Subharmonics"); no extra evaluations, any drive
    /// with a drive period, but the periods followed must be drive periods (--period drive, or a
    /// drive whose drive period is one mesh period) and the doublings at most 8 → 16.
    #[arg(long, value_enum, default_value = "bisection")]
    pub refine: Refine,
    /// Set a numeric model key, `PATH=VALUE` (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Folder for cascade.csv (every evaluated point), summary.json (doubling_points, delta,
    /// the tolerances), cascade.png/.svg (stroboscopic GD samples versus the parameter, the
    /// doubling points marked) and, with two doublings or more, cascade-zoom.png/.svg (the
    /// cascade's interval, the samples of the upper branch of the first doubling).
    /// Every evaluated point is also kept in --out/evaluations/ as it finishes (a sweep folder:
    /// points/row-NNNNNN.json in evaluation order and a live sweep.csv), so an interrupted
    /// cascade loses nothing computed.
    #[arg(long, default_value = "gearvib-out/cascade")]
    pub out: PathBuf,
    /// Continue the cascade in --out: the stored evaluations are taken instead of computed
    /// again, and the follow goes on from where it stopped. The request (model, parameter,
    /// --from and every option that decides the points) must be the same; --doublings,
    /// --max-evaluations and --refine may change, and so may --to where --tol and --step are
    /// given (their defaults follow the range). The result is the same as an uninterrupted
    /// run's. A finished cascade is rewritten from its stored points.
    #[arg(long)]
    pub resume: bool,
    #[command(flatten)]
    pub cache: super::housing::CacheArgs,
    #[command(flatten)]
    pub memory: super::MemoryArgs,
}

#[derive(Serialize)]
struct Results<'a> {
    /// p_k in the direction followed (the Floquet crossings with `--refine floquet` where
    /// they were found, else the bisection midpoints).
    doubling_points: Vec<f64>,
    /// The bisection brackets' midpoints.
    bisection_points: Vec<f64>,
    refine: Refine,
    /// Per doubling with `--refine floquet`: the crossing, or why it was not found.
    floquet: Vec<serde_json::Value>,
    /// Per doubling with `--refine subharmonic`: the onset fit, or why there is none.
    subharmonic: Vec<serde_json::Value>,
    /// Final bracket of each p_k (last value of the lower period, first of the doubled one).
    brackets: Vec<(f64, f64)>,
    /// Period on the near side of each p_k (in periods of the first mesh, or with --period
    /// drive in drive periods).
    periods_before: Vec<usize>,
    /// δ_k = (p_k − p_{k−1}) / (p_{k+1} − p_k), k = 2, …
    delta: Vec<f64>,
    feigenbaum_delta: f64,
    paper_delta: f64,
    /// Period changes that are not doublings (to chaos, a window, a halving).
    transitions: &'a [Boundary],
    /// Distinct periods of the chain in the order seen (0 = aperiodic).
    periods_seen: Vec<usize>,
    stop: &'a str,
    evaluations: usize,
    wall_seconds: f64,
}

pub fn run(args: &CascadeArgs) -> Result<(), CliError> {
    args.memory.apply();
    let (model, source) = load_model_with_sets(&args.model, &args.sets, !args.no_plausibility)?;
    run_model(args, &model, &source)
}

/// The cascade of `args` over `model` (`args.model`, `args.sets` and `args.no_plausibility`
/// are not read: the model is given, already set); `source` is what `summary.json` and
/// `model.toml` record of it. `gearvib demo` runs its cascade through this.
pub fn run_model(args: &CascadeArgs, model: &Model, source: &ModelSource) -> Result<(), CliError> {
    let usage = |m: String| CliError::Usage(m);
    let model = model.clone();
    let source = source.clone();
    let parameter = Parameter::parse(&args.param, &model).map_err(|e| usage(e.to_string()))?;
    if !(args.from.is_finite() && args.to.is_finite()) || args.from == args.to {
        return Err(usage(format!(
            "--from {} and --to {} must be finite and differ (the range is empty otherwise)",
            exact(args.from),
            exact(args.to)
        )));
    }
    for v in [args.from, args.to] {
        parameter.check(v, &model).map_err(|e| usage(e.to_string()))?;
    }
    if !matches!(parameter, Parameter::Rpm) {
        super::require_speed(&model, "--set operating.speed_rpm=...")?;
    }
    let span = (args.to - args.from).abs();
    let tol = args.tol.unwrap_or(DEFAULT_RELATIVE_TOL * span);
    let step = args.step.unwrap_or(span / 50.0);
    if !(tol.is_finite() && tol > 0.0 && tol < span) {
        return Err(usage(format!("--tol must be positive and below |--to − --from| = {span}, got {}", exact(tol))));
    }
    if !(step.is_finite() && step >= tol) {
        return Err(usage(format!("--step must be at least --tol ({}), got {}", exact(tol), exact(step))));
    }
    if args.points_per_gap.is_nan() || args.points_per_gap < 1.0 || args.doublings == 0 || args.max_evaluations == 0 {
        return Err(usage("--points-per-gap must be at least 1, --doublings and --max-evaluations positive".into()));
    }
    let damping_reference = damping_reference(args.damping_reference, &parameter, &model)?;
    let (rtol, atol) = tolerances(args.rtol, args.atol, &model)?;
    let point = PointLengths {
        transient: args.transient,
        record: args.record,
        max_transient: Some(args.max_transient),
        max_period: args.max_period,
        period_tolerance: args.period_tolerance,
        max_steps: args.max_steps,
        settle: args.settle.unwrap_or(match args.period.reading(&model) {
            PeriodReading::Strict => sweep::point::Settle::Strict,
            PeriodReading::Cluster | PeriodReading::Drive => sweep::point::Settle::Stationary,
        }),
    }
    .settings(rtol, atol)?;
    let settings = CascadeSettings {
        point,
        tol,
        first_step: step,
        points_per_gap: args.points_per_gap,
        max_doublings: args.doublings,
        max_evaluations: args.max_evaluations,
        reading: args.period.reading(&model),
    };
    // Written in place, every evaluation as it finishes (not staged): --resume and `kill -9`
    // depend on that. Checked and locked before any work.
    let folder = gearvib_output::InPlaceDir::open(&args.out, &[EVALUATIONS, &format!("{EVALUATIONS}/points")])?;
    let dir = folder.path().to_path_buf();
    let options = GearboxOptions { shaft_modes: None, housing_modes: None, cache: args.cache.cache() };
    let gearboxes = super::progress::timed(super::progress::CONDENSING, || {
        PointGearbox::new_observed(
            &model,
            &parameter,
            options,
            damping_reference,
            &mut super::progress::housing_observer,
        )
    })
    .map_err(|e| usage(e.to_string()))?;
    // First-mesh periods per drive period, with the drive reading.
    let every = match settings.reading {
        PeriodReading::Drive => gearboxes.at(args.from).map_err(usage)?.drive_period(),
        _ => None,
    };
    if settings.reading == PeriodReading::Drive {
        let Some(n) = every else {
            return Err(usage(format!(
                "--period drive: the excitations of {} have no common period within {} periods of the first mesh \
                 (an excitation at a fixed frequency?); use --period cluster",
                model.name,
                gearvib::condensed::gearbox::Gearbox::MAX_DRIVE_PERIOD
            )));
        };
        if args.record < 4 * n as u64 {
            return Err(usage(format!(
                "--period drive: one drive period is {n} periods of the first mesh, so --record {} holds {} drive \
                 periods; a period of P drive periods needs 2·P of them: give --record {} or more (period 2), {} \
                 (period 4), {} (period 8)",
                args.record,
                args.record / n as u64,
                4 * n,
                8 * n,
                16 * n
            )));
        }
        if args.refine == Refine::Floquet && n != 1 {
            return Err(usage(format!(
                "--refine floquet with --period drive: the drive period is {n} periods of the first mesh, and the \
                 shooting follows orbits in periods of the first mesh; use --refine bisection (the default)"
            )));
        }
    }
    if args.refine == Refine::Subharmonic {
        let n = gearboxes.at(args.from).map_err(usage)?.drive_period();
        if n.is_none() || (settings.reading != PeriodReading::Drive && n != Some(1)) {
            return Err(usage(format!(
                "--refine subharmonic reads the subharmonics of the drive period, and {}: use --period drive{}",
                match n {
                    None => "this drive has none (an excitation at a fixed frequency?)".to_string(),
                    Some(n) => format!("it is {n} periods of the first mesh, whose period this cascade follows"),
                },
                if n.is_none() { " on a drive with a drive period, or --refine bisection" } else { "" }
            )));
        }
    }
    if args.refine == Refine::Floquet {
        if parameter.recondenses() {
            return Err(usage(format!(
                "--refine floquet: the parameter {} is a model key, which needs a new condensation per value; \
                 the shooting follows operating-point parameters only (rpm, load, damping:, backlash:, te:)",
                args.param
            )));
        }
        for v in [args.from, args.to] {
            let g = gearboxes.at(v).map_err(usage)?;
            gearvib::analysis::gearbox::exactly_periodic(&g, &model).map_err(|why| {
                usage(format!(
                    "--refine floquet needs a drive that is exactly periodic with the first mesh's period, and at \
                     {} = {} it is not: {why}. Use --refine bisection (the default)",
                    args.param,
                    exact(v)
                ))
            })?;
        }
    }
    let label = parameter.label(&model);
    say!(
        "cascade of {label} from {} to {}: chain step {}, brackets below {}",
        exact(args.from),
        exact(args.to),
        exact(step),
        exact(tol)
    );
    let store = open_evaluations(&dir, args, &model, &label, &settings, damping_reference)?;
    // The stored evaluations of an interrupted run, in evaluation order up to the first gap.
    let known: Vec<(f64, sweep::PointResult)> = store
        .points()
        .iter()
        .enumerate()
        .take_while(|(i, p)| p.row == *i)
        .map(|(_, p)| (p.value, p.result()))
        .collect();
    if args.resume {
        say!("resuming: {} evaluations stored in {}", known.len(), dir.join(EVALUATIONS).display());
    }
    let clock = std::time::Instant::now();
    faer::set_global_parallelism(faer::Par::Seq);
    super::stop_on_ctrl_c();
    let mut write_error = None;
    let mut index = 0;
    let mut progress = |e: &Evaluation, replayed: bool| {
        let mesh = e.result.meshes.first();
        eprintln!(
            "  {:9} {label} = {}: period {}{}{}",
            e.kind.name(),
            readable(e.value),
            e.period().map_or("aperiodic".to_string(), |p| p.to_string()),
            match (&e.result.error, mesh) {
                (Some(err), _) => format!(" (failed: {})", err.chars().take(120).collect::<String>()),
                (None, Some(m)) => format!(", GD [{:.4}, {:.4}] µm", m.gd_min * 1e6, m.gd_max * 1e6),
                _ => String::new(),
            },
            if replayed { " (stored)" } else { "" }
        );
        let planned = sweep::PlannedPoint { row: index, direction: sweep::Direction::Up, step: index, value: e.value };
        if !replayed && write_error.is_none() {
            write_error = store.record(&planned, &e.result).err();
        }
        index += 1;
    };
    let run =
        follow(&gearboxes, args.from, args.to, &settings, &known, &mut progress).map_err(|e| usage(e.to_string()))?;
    let wall = clock.elapsed().as_secs_f64();
    if let Some(e) = write_error {
        return Err(usage(format!("writing the cascade's evaluations failed: {e}")));
    }
    if run.replayed < known.len() && run.replayed < run.evaluations.len() {
        // The stored points stopped matching (another gearvib?): the ones past this run's are
        // of another follow.
        say!(
            "the stored evaluations differ from this run's from evaluation {} on; those were computed again",
            run.replayed
        );
        store.forget_from(run.evaluations.len()).map_err(|e| usage(e.to_string()))?;
    }
    super::stopped_by_interrupt("cascade", &dir)?;
    // A resumed cascade rewrites its results: none of an earlier run's may stay beside them (a
    // zoom where there is now one doubling, a summary where there is now none).
    for stale in ["summary.json", "cascade-zoom.png", "cascade-zoom.svg"] {
        match std::fs::remove_file(dir.join(stale)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(usage(format!("{}: cannot replace it: {e}", dir.join(stale).display())))
            }
            _ => {}
        }
    }
    cascade_table(&run).write_csv(dir.join("cascade.csv"))?;
    // With the drive period the diagram shows the first mesh at the drive instants only, the
    // section the period is read on.
    cascade_figure(&run, &model, &parameter, None, every).write_all(&dir, "cascade")?;
    if let [.., a, b] = &run.doublings[..] {
        // The cascade itself, from half the first gap before p₁ to one last gap past the end.
        let first = run.doublings[0].point;
        let before = (run.doublings.get(1).map_or(b.point, |d| d.point) - first).abs() / 2.0;
        let window = (first - before * dir_sign(args), b.point + (b.point - a.point));
        cascade_figure(&run, &model, &parameter, Some(window), every).write_all(&dir, "cascade-zoom")?;
    }
    let seen: Vec<usize> = run.periods_seen().iter().map(|p| p.unwrap_or(0)).collect();
    if run.doublings.is_empty() {
        let written = &dir;
        let shown: Vec<String> =
            run.periods_seen().iter().map(|p| p.map_or("aperiodic".to_string(), |p| p.to_string())).collect();
        return Err(usage(format!(
            "no period doubling of the followed attractor ({}) between {label} = {} and {}: the periods seen were {} \
             ({}; the table of the {} evaluated points is in {})",
            match settings.reading {
                PeriodReading::Strict => "the first mesh's strict period",
                PeriodReading::Cluster => "the first mesh's cluster period",
                PeriodReading::Drive => "the drive period, in drive periods",
            },
            exact(args.from),
            exact(args.to),
            shown.join(" → "),
            run.stop,
            run.evaluations.len(),
            written.display()
        )));
    }
    let floquet = match args.refine {
        Refine::Floquet => floquet_refine(&run, &gearboxes, &parameter, damping_reference, &settings),
        _ => Vec::new(),
    };
    let onsets = match args.refine {
        Refine::Subharmonic => gearvib::sweep::cascade::subharmonic_onsets(&run, &settings),
        _ => Vec::new(),
    };
    for (k, o) in onsets.iter().enumerate() {
        match o {
            Ok(o) => say!(
                "p{} by the subharmonic's onset: {} (A{}² over {} points {:.3e}–{:.3e} past the boundary, residual {:.2})",
                k + 1,
                o.point,
                o.order,
                o.points.len(),
                o.window.0,
                o.window.1,
                o.residual
            ),
            Err(e) => say!("p{} by the subharmonic's onset: none: {e}", k + 1),
        }
    }
    // The refined points where the refinement found one (none with bisection).
    let refined: Vec<Option<f64>> = match args.refine {
        Refine::Bisection => Vec::new(),
        Refine::Floquet => floquet.iter().map(|f| f.as_ref().ok().map(|c| c.point)).collect(),
        Refine::Subharmonic => onsets.iter().map(|o| o.as_ref().ok().map(|o| o.point)).collect(),
    };
    let results = Results {
        doubling_points: run
            .doublings
            .iter()
            .enumerate()
            .map(|(k, d)| refined.get(k).copied().flatten().unwrap_or(d.point))
            .collect(),
        bisection_points: run.doublings.iter().map(|d| d.point).collect(),
        refine: args.refine,
        floquet: outcomes(&floquet),
        subharmonic: outcomes(&onsets),
        brackets: run.doublings.iter().map(|d| d.bracket).collect(),
        periods_before: run.doublings.iter().map(|d| d.before).collect(),
        delta: delta_of(&run, &refined),
        feigenbaum_delta: FEIGENBAUM_DELTA,
        paper_delta: PAPER_DELTA,
        transitions: &run.transitions,
        periods_seen: seen,
        stop: &run.stop,
        evaluations: run.evaluations.len(),
        wall_seconds: wall,
    };
    let summary_settings = serde_json::json!({
        "parameter": label,
        "from": args.from,
        "to": args.to,
        "tol": tol,
        "tol_default": args.tol.is_none(),
        "method": format!(
            "bisection on {}{}",
            match settings.reading {
                PeriodReading::Strict => "the first mesh's stroboscopic period",
                PeriodReading::Cluster => "the first mesh's cluster period",
                PeriodReading::Drive => "the drive period's cluster period (all meshes sampled once per drive period)",
            },
            match args.refine {
                Refine::Bisection => "",
                Refine::Floquet => ", then the Floquet multiplier crossing −1",
                Refine::Subharmonic => ", then the onset of the new subharmonic (A² extrapolated to zero)",
            }
        ),
        "cascade": &settings,
        "damping_reference": damping_reference,
    });
    Summary::new("cascade", Some(&source), args).settings(&summary_settings).results(&results).write(&dir)?;
    for (k, d) in run.doublings.iter().enumerate() {
        say!(
            "p{} = {} (period {} → {}, bracket [{}, {}])",
            k + 1,
            d.point,
            d.before,
            2 * d.before,
            d.bracket.0,
            d.bracket.1
        );
    }
    for (k, d) in results.delta.iter().enumerate() {
        say!("δ{} = {d:.5} (Feigenbaum {FEIGENBAUM_DELTA:.9}, the paper {PAPER_DELTA})", k + 2);
    }
    say!("{} ({} points in {wall:.1} s)", run.stop, run.evaluations.len());
    say!("wrote {}", dir.display());
    drop(folder);
    Ok(())
}

/// The sub-folder of a cascade's folder that keeps every evaluation as it finishes.
const EVALUATIONS: &str = "evaluations";

/// Opens the store of evaluated points in `dir` for this request: new (the folder must hold
/// no cascade), or with --resume the stored points of the same request. What decides each
/// evaluated point is hashed: the model, the parameter, where the follow starts, the bracket
/// tolerance, the chain's step rule, the period reading and the point settings. The end of
/// the range, the limits and the refinement only decide where the follow stops and what is
/// done with its brackets; a resume may change them (a follow stopped by a limit goes on), and
/// the replay takes stored points only while their values are the ones asked for.
fn open_evaluations(
    dir: &std::path::Path,
    args: &CascadeArgs,
    model: &Model,
    label: &str,
    settings: &CascadeSettings,
    damping_reference: f64,
) -> Result<sweep::store::Store, CliError> {
    let record = dir.join(EVALUATIONS).join("sweep.json");
    if !record.exists() && ["cascade.csv", "summary.json"].iter().any(|f| dir.join(f).exists()) {
        return Err(CliError::Usage(format!(
            "{} holds results without the record of their evaluations (another command's, or a cascade of an \
             earlier gearvib that cannot be resumed); choose another --out",
            dir.display()
        )));
    }
    let decides = serde_json::json!({
        "command": "cascade",
        "parameter": label,
        "from": args.from,
        "tol": settings.tol,
        "first_step": settings.first_step,
        "points_per_gap": settings.points_per_gap,
        "reading": settings.reading,
        "point": &settings.point,
        "damping_reference": damping_reference,
    });
    let request = super::sweep::request(model, decides, label.to_string());
    sweep::store::Store::open(&dir.join(EVALUATIONS), request, args.resume).map_err(|e| {
        CliError::Usage(match e {
            sweep::store::StoreError::Exists { points, .. } => format!(
                "{} already holds a cascade ({points} evaluated points); add --resume to continue it (a finished \
                 one is rewritten from its points), or choose another --out",
                dir.display()
            ),
            sweep::store::StoreError::Mismatch { .. } => format!(
                "{} holds a cascade of another model or other settings; --resume needs the same model, \
                 --param, --from, --tol, --step, --points-per-gap, --period and point options (only --to, \
                 --doublings, --max-evaluations and --refine may change; --to only where --tol and --step \
                 were given, as their defaults follow the range), or choose another --out",
                dir.display()
            ),
            e => e.to_string(),
        })
    })
}

/// Each refinement's result as `summary.json` holds it: the value, or `{"error": why}`.
fn outcomes<T: Serialize>(list: &[Result<T, String>]) -> Vec<serde_json::Value> {
    list.iter()
        .map(|o| match o {
            Ok(v) => serde_json::to_value(v).unwrap_or_default(),
            Err(e) => serde_json::json!({ "error": e }),
        })
        .collect()
}

/// δ_k of the reported points (the refined ones where every point has one).
fn delta_of(run: &CascadeRun, refined: &[Option<f64>]) -> Vec<f64> {
    match refined.iter().copied().collect::<Option<Vec<f64>>>() {
        Some(points) if !points.is_empty() => gearvib::analysis::cascade::delta_ratios(&points),
        _ => run.delta.clone(),
    }
}

/// Refines each doubling bracket on the Floquet multiplier of the period-m orbit
/// ([`gearvib::analysis::cascade::refine_crossing`]), shooting from the bracket's attractor
/// state at phase 0 (the drive is periodic with the first mesh's period, checked before).
fn floquet_refine(
    run: &CascadeRun,
    gearboxes: &PointGearbox,
    parameter: &Parameter,
    damping_reference: f64,
    settings: &CascadeSettings,
) -> Vec<Result<Crossing, String>> {
    use gearvib::analysis::{cascade::refine_crossing, gearbox::GearboxFamily, CascadeOptions, ShootingOptions};
    let PointGearbox::Operating { base, .. } = gearboxes else {
        return vec![Err("a model key parameter (refused before)".into()); run.doublings.len()];
    };
    let mut family = match GearboxFamily::new((**base).clone(), parameter.clone(), damping_reference) {
        Ok(f) => f,
        Err(e) => return vec![Err(e.to_string()); run.doublings.len()],
    };
    let p = &settings.point;
    let n = run.doublings.first().map_or(0, |d| d.near.state.len());
    let integration = gearvib_ode::Options {
        rtol: gearvib_ode::Tolerance::Vector(vec![p.rtol; n]),
        atol: gearvib_ode::Tolerance::Vector(vec![p.atol; n]),
        max_steps: p.max_steps.unwrap_or(gearvib_ode::Options::default().max_steps),
        ..gearvib_ode::Options::default()
    };
    // Newton to 100 × rtol relative: the period map itself is only that accurate.
    let shooting = ShootingOptions { tol: (100.0 * p.rtol).max(1e-11), ..ShootingOptions::new(integration) };
    let opts = CascadeOptions { tol_param: settings.tol, ..CascadeOptions::new(shooting) };
    run.doublings
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let c = refine_crossing(&mut family, d.before, d.bracket, 0.0, &d.near.state, &opts, 12)
                .map_err(|e| e.to_string());
            match &c {
                Ok(c) => say!(
                    "p{} by Floquet: {} (bracket [{}, {}], multipliers {:.6} and {:.6}, {} orbits)",
                    k + 1,
                    c.point,
                    c.bracket.0,
                    c.bracket.1,
                    c.multipliers.0 .0,
                    c.multipliers.1 .0,
                    c.orbits
                ),
                Err(e) => say!("p{} by Floquet: failed: {e}", k + 1),
            }
            c
        })
        .collect()
}

/// A row of cascade.csv.
struct Row {
    param: f64,
    kind: &'static str,
    period: f64,
    gd_min: f64,
    gd_max: f64,
    regime: String,
    transient: f64,
    settled: f64,
    bracket: (f64, f64),
    error: String,
}

/// One row per evaluated point (in evaluation order), then one per doubling point.
fn cascade_table(run: &CascadeRun) -> Table {
    let nan = f64::NAN;
    let mut rows: Vec<Row> = run
        .evaluations
        .iter()
        .map(|e| {
            let mesh = e.result.meshes.first();
            Row {
                param: e.value,
                kind: e.kind.name(),
                period: e.period().unwrap_or(0) as f64,
                gd_min: mesh.map_or(nan, |m| m.gd_min),
                gd_max: mesh.map_or(nan, |m| m.gd_max),
                regime: mesh.map_or(String::new(), |m| gearvib::sweep::store::regime_name(m.regime).to_string()),
                transient: e.result.transient_periods as f64,
                settled: if e.result.settled { 1.0 } else { 0.0 },
                bracket: (nan, nan),
                error: e.result.error.clone().unwrap_or_default().replace([',', '\n'], ";"),
            }
        })
        .collect();
    rows.extend(run.doublings.iter().map(|d| Row {
        param: d.point,
        kind: "doubling",
        period: (2 * d.before) as f64,
        gd_min: nan,
        gd_max: nan,
        regime: String::new(),
        transient: nan,
        settled: nan,
        bracket: d.bracket,
        error: String::new(),
    }));
    let col = |f: fn(&Row) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    Table::new()
        .with_column("param", col(|r| r.param))
        .with_text_column("kind", rows.iter().map(|r| r.kind.to_string()).collect())
        .with_column("period", col(|r| r.period))
        .with_column("gd_min_m", col(|r| r.gd_min))
        .with_column("gd_max_m", col(|r| r.gd_max))
        .with_text_column("regime", rows.iter().map(|r| r.regime.clone()).collect())
        .with_column("transient_periods", col(|r| r.transient))
        .with_column("settled", col(|r| r.settled))
        .with_column("bracket_lo", col(|r| r.bracket.0))
        .with_column("bracket_hi", col(|r| r.bracket.1))
        .with_text_column("error", rows.iter().map(|r| r.error.clone()).collect())
}

/// The stroboscopic GD samples of the first mesh at every evaluated point versus the
/// parameter (the cascade's bifurcation diagram), the doubling points as vertical lines; with
/// `every` = n only the samples at the multiples of n mesh periods (the drive period's).
fn cascade_figure(
    run: &CascadeRun,
    model: &gearvib::model::Model,
    parameter: &Parameter,
    window: Option<(f64, f64)>,
    every: Option<usize>,
) -> Figure {
    let (lo, hi) = window.map_or((f64::NEG_INFINITY, f64::INFINITY), |(a, b)| (a.min(b), a.max(b)));
    let scale = parameter.axis_scale();
    let mesh = &model.meshes[0];
    let what = match (window.is_some(), every) {
        (true, _) => "(upper branch)".to_string(),
        (false, None) => "samples".to_string(),
        (false, Some(n)) => format!("once per drive period ({n} mesh periods)"),
    };
    let mut panel = Panel::new(format!("GD {} {what} [µm]", mesh.name)).with_legend(Legend::Outside);
    for (kind, colour, label) in [
        (EvaluationKind::Chain, Color::Black, "chain points"),
        (EvaluationKind::Bisection, Color::Rgb(0x21, 0x66, 0xac), "bisection points"),
    ] {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for e in run.evaluations.iter().filter(|e| e.kind == kind && e.value >= lo && e.value <= hi) {
            let at_section = |m: &gearvib::sweep::MeshPoint, t: f64| {
                every.is_none_or(|n| gearvib::sweep::period::drive_cycle(t, 1.0 / m.f_mesh_hz, n).is_some())
            };
            let samples: Vec<f64> = e
                .result
                .meshes
                .first()
                .map_or(Vec::new(), |m| m.poincare.iter().filter(|s| at_section(m, s.t)).map(|s| s.gd).collect());
            // The zoom shows the samples above the middle of each point's range: one branch of
            // the first doubling, whose later splittings are far smaller than the first.
            let cut = if window.is_some() { middle(&samples) } else { f64::NEG_INFINITY };
            for v in samples.into_iter().filter(|v| *v >= cut) {
                x.push(e.value * scale);
                y.push(v * 1e6);
            }
        }
        panel = panel.with_series(Series::markers(label, x, y, MarkerShape::Circle, 1.5, colour));
    }
    for (k, d) in run.doublings.iter().enumerate().filter(|(_, d)| d.point >= lo && d.point <= hi) {
        panel = panel.with_v_line(
            VLine::new(d.point * scale, format!("p{} ({}→{})", k + 1, d.before, 2 * d.before), Color::Red)
                .with_line(LineKind::Dashed),
        );
    }
    if window.is_none() {
        panel = panel.with_ref_line(RefLine::new(0.0, "GD = 0", Color::Blue));
    }
    let deltas: Vec<String> = run.delta.iter().enumerate().map(|(k, d)| format!("δ{} = {d:.3}", k + 2)).collect();
    let figure = Figure::panels(
        format!(
            "Cascade over {}{}{}",
            parameter.label(model),
            if window.is_some() { " (zoom)" } else { "" },
            if deltas.is_empty() { String::new() } else { format!(": {}", deltas.join(", ")) }
        ),
        parameter.axis_label(model),
        vec![panel],
    );
    match window {
        Some(_) => figure.with_x_range(lo * scale, hi * scale),
        None => figure,
    }
}

fn middle(values: &[f64]) -> f64 {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    0.5 * (lo + hi)
}

/// +1 when the follow goes upwards, −1 downwards.
fn dir_sign(args: &CascadeArgs) -> f64 {
    (args.to - args.from).signum()
}

/// A chain value for the progress line, rounded to 12 significant digits: the chain adds
/// its step again and again, so 0.05 − 3 · 0.0025 prints as 0.042499999999999996 in full.
fn readable(x: f64) -> f64 {
    format!("{x:.11e}").parse().unwrap_or(x)
}

#[cfg(test)]
mod tests {
    use super::readable;

    #[test]
    fn chain_values_print_without_the_sums_rounding() {
        let mut v = 0.05;
        for _ in 0..3 {
            v -= 0.0025;
        }
        assert_ne!(v.to_string(), "0.0425");
        assert_eq!(readable(v).to_string(), "0.0425");
        // Bisection midpoints keep their digits.
        assert_eq!(readable(2315.3125).to_string(), "2315.3125");
        assert_eq!(readable(1.0e-7 + 2.0e-19).to_string(), "0.0000001");
    }
}
