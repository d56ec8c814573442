//! `gearvib sweep MODEL --param P --from A --to B --steps N`: bifurcation diagrams of the
//! gearing deformation over a parameter (the paper's Figs. 4–8).

use super::{load_model_with_sets, CliError, ModelSource};
use gearvib::condensed::gearbox::GearboxOptions;
use gearvib::model::{exact, Model};
use gearvib::sweep::store::{direction_of, Request, Store, StoredPoint};
use gearvib::sweep::{self, Direction, Parameter, PointGearbox, PointSettings, Range};
use gearvib_output::{BandStrip, Color, Figure, Legend, MarkerShape, Panel, RefLine, Series};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// Which directions to sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Directions {
    /// From --from to --to.
    Up,
    /// From --to to --from.
    Down,
    /// Both, as two warm-started chains side by side (hysteresis, jumps).
    Both,
}

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct SweepArgs {
    /// The model file (TOML, see docs/model-reference.md).
    pub model: PathBuf,
    /// The swept parameter: `rpm` (speed of the driving shaft, rpm), `load_twist` (static twist
    /// Δφ, rad: the model's operating.load_twist; `load` is still accepted), `damping:<mesh>` (damping ratio b/b_ref, see --damping-reference), `backlash:<mesh>`
    /// (m), `te:<mesh>` (scale of the transmission-error amplitudes, 1 = the model's), or any
    /// numeric model key by its path, e.g. `mesh.G1.single_pair_stiffness` or
    /// `bearing.B1.clearance` (array tables by name; see docs/model-reference.md, "Key paths");
    /// a key path condenses the model again at every point (the housing's modes come from the
    /// cache).
    #[arg(long)]
    pub param: String,
    /// First value of the range, in the parameter's unit.
    #[arg(long, allow_hyphen_values = true)]
    pub from: f64,
    /// Last value of the range (above --from).
    #[arg(long, allow_hyphen_values = true)]
    pub to: f64,
    /// Points per direction, equally spaced including both ends.
    #[arg(long)]
    pub steps: usize,
    /// up: from --from to --to; down: back; both: the two side by side. Each direction is a
    /// warm-started chain: a point starts from the previous point's end state with the
    /// excitation phase continuous.
    #[arg(long, value_enum, default_value = "up")]
    pub direction: Directions,
    /// Split each direction into this many contiguous chains (each from its own static state)
    /// so that a single direction can use several cores.
    #[arg(long, default_value_t = 1)]
    pub chains: usize,
    #[command(flatten)]
    pub point: PointArgs,
    /// Continue an interrupted sweep in --out: finished points are kept, each chain goes on
    /// from its last finished point; the model and every setting must be the same.
    #[arg(long)]
    pub resume: bool,
    /// Folder for sweep.csv (one row per point and direction), extrema.npy/.csv, poincare.npy/.csv,
    /// points/ (one file per finished point), timing.csv, bifurcation.png/.svg,
    /// drive_section.png/.svg (several meshes) and summary.json.
    #[arg(long, default_value = "gearvib-out/sweep")]
    pub out: PathBuf,
}

impl SweepArgs {
    /// The range and directions asked for (unchecked).
    pub(super) fn range(&self) -> Range {
        let directions = match self.direction {
            Directions::Up => vec![Direction::Up],
            Directions::Down => vec![Direction::Down],
            Directions::Both => vec![Direction::Up, Direction::Down],
        };
        Range { from: self.from, to: self.to, steps: self.steps, directions, chains_per_direction: self.chains }
    }
}

/// What every point of a chain is run with, shared by `sweep` and `map` (one chain per
/// sweep direction, one per map row): the model's options, the point's transient, record
/// window, settling and period tests, the chaos indicators, tolerances and resources.
#[derive(Debug, clap::Args, serde::Serialize)]
pub struct PointArgs {
    /// Accept physically implausible models (contact ratio below 1, elements shorter than d/50,
    /// bearing seats off their shaft's axis, no operating speed): each refusal becomes a warning.
    /// For research models; see "Plausibility" in docs/model-reference.md.
    #[arg(long)]
    pub no_plausibility: bool,
    /// Excitation periods (mesh periods of the first mesh) integrated before each point's
    /// record window. The settling test then lengthens it, a record window at a time, while
    /// some mesh's Poincaré samples show no period, up to --max-transient.
    #[arg(long, default_value_t = sweep::point::DEFAULT_TRANSIENT_PERIODS)]
    pub transient: u64,
    /// Excitation periods recorded at each point.
    #[arg(long, default_value_t = sweep::point::DEFAULT_RECORD_PERIODS)]
    pub record: u64,
    /// Longest transient of the settling test, periods [default: 2 × --transient]; a point that
    /// still fails the settling test there is recorded with settled = 0.
    #[arg(long)]
    pub max_transient: Option<u64>,
    /// Largest period detected (distinct Poincaré points); longer cycles count as aperiodic
    /// (period 0). At most --record / 2.
    #[arg(long, default_value_t = sweep::point::DEFAULT_MAX_PERIOD)]
    pub max_period: usize,
    /// Poincaré points closer than this, relative to the size of the motion (GD range plus
    /// backlash, and that times the mesh frequency for dGD/dt), are one point.
    #[arg(long, default_value_t = sweep::point::DEFAULT_PERIOD_TOLERANCE)]
    pub period_tolerance: f64,
    /// When a point's transient is long enough. `stationary`: every mesh has a strict period,
    /// or else (compared with the window before, the first window with the transient's last
    /// --record periods) the same cluster period or GD's window statistics within 5 % of the
    /// motion's size; `strict`: only the strict period (an aperiodic point runs to
    /// --max-transient); `auto`: strict on a drive that can be exactly periodic (one mesh, no
    /// rolling bearing, no unbalance), stationary otherwise (the reference gearbox). Column
    /// settled_by says which criterion passed (docs/sweeps.md).
    #[arg(long, value_enum, default_value = "auto")]
    pub settle: sweep::point::Settle,
    /// Per point, after the record window: the largest Lyapunov exponent (1/s; variational
    /// equations with the saltation matrix at every located contact switch, renormalised
    /// every mesh period, over --lyapunov-periods), the 0–1 test for chaos on the first
    /// mesh's stroboscopic GD samples of the record window (needs --record ≥ 100; a few
    /// hundred for a clear answer; with fewer `chaos_01` is NaN), and the motion type
    /// (periodic-N, noisy-periodic-N, banded-N, periodic-long, quasi-periodic, not-chaotic,
    /// chaotic, unknown, decided only where λ₁ ± its uncertainty is clear of the thresholds;
    /// see docs/sweeps.md): columns lyapunov_1, lyapunov_1_stderr (its standard error),
    /// lyapunov_1_drift (second half of the window minus first), chaos_01 and motion in the
    /// table. The chain still continues from the record window's end, so every other column
    /// is as without it.
    #[arg(long)]
    pub lyapunov: bool,
    /// Mesh periods the Lyapunov exponent is averaged over (after a quarter as many more in
    /// which the tangent vector aligns with the leading direction). The estimate's error in
    /// λ₁·T is of order 1/this.
    #[arg(long, default_value_t = sweep::point::DEFAULT_LYAPUNOV_PERIODS, requires = "lyapunov")]
    pub lyapunov_periods: u64,
    /// Worker threads [default: $SLURM_CPUS_PER_TASK when set (inside a Slurm job), else all
    /// cores]; results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Compute only shard K of N (1 ≤ K ≤ N; a Slurm array task's id): a contiguous block of
    /// the chains (sweep directions, split by --chains; map rows), written into
    /// --out/shards/K/ exactly as a single run writes its folder; --resume continues that
    /// shard. `gearvib merge OUT` then writes OUT as the single run would. A chain is never
    /// split, so a run cannot have more shards than chains. See docs/cluster.md.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<gearvib::sweep::shard::Shard>,
    /// b_ref of `damping:<mesh>`, N s/m [default: the mesh's `damping_reference` in the model,
    /// else the paper's b₁^ref = 1.63e3].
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
    /// Set a numeric model key for this run, `PATH=VALUE` (repeatable), e.g.
    /// `--set mesh.G1.backlash=1.5e-5`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    #[command(flatten)]
    pub cache: super::housing::CacheArgs,
    #[command(flatten)]
    pub memory: super::MemoryArgs,
}

impl PointArgs {
    /// The model file with the `--set` keys, checked for plausibility unless refused.
    pub(super) fn load_model(&self, path: &std::path::Path) -> Result<(Model, ModelSource), CliError> {
        self.memory.apply();
        load_model_with_sets(path, &self.sets, !self.no_plausibility)
    }

    /// The point settings, every option checked before any work.
    pub(super) fn point_settings(&self, model: &Model) -> Result<PointSettings, CliError> {
        if self.lyapunov && self.lyapunov_periods == 0 {
            return Err(CliError::Usage("--lyapunov-periods must be at least 1".into()));
        }
        if let Some(b) = self.damping_reference.filter(|b| !(b.is_finite() && *b > 0.0)) {
            return Err(CliError::Usage(format!("--damping-reference must be positive, got {}", exact(b))));
        }
        let (rtol, atol) = tolerances(self.rtol, self.atol, model)?;
        let lengths = PointLengths {
            transient: self.transient,
            record: self.record,
            max_transient: self.max_transient,
            max_period: self.max_period,
            period_tolerance: self.period_tolerance,
            max_steps: self.max_steps,
            settle: self.settle.resolve(model),
        };
        let mut point = lengths.settings(rtol, atol)?;
        self.threads()?;
        point.lyapunov = self.lyapunov.then(|| sweep::LyapunovSettings::for_periods(self.lyapunov_periods));
        Ok(point)
    }

    /// Worker threads (all cores unless given; at least one).
    pub(super) fn threads(&self) -> Result<usize, CliError> {
        let threads = self
            .threads
            .or_else(super::shard::slurm_cpus)
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        if threads == 0 {
            return Err(CliError::Usage("--threads must be at least 1".into()));
        }
        Ok(threads)
    }

    /// b_ref of a `damping:<mesh>` parameter: --damping-reference, else the mesh's own, else
    /// the paper's (the value is unused for other parameters).
    pub(super) fn damping_reference(&self, parameter: &Parameter, model: &Model) -> Result<f64, CliError> {
        damping_reference(self.damping_reference, parameter, model)
    }

    /// The folder's request for these points: the model as run, the settings that decide
    /// the results, and the table's layout (mesh and rolling-bearing names).
    pub(super) fn request(&self, model: &Model, settings: serde_json::Value, parameter: String) -> Request {
        request(model, settings, parameter).with_lyapunov(self.lyapunov)
    }

    pub(super) fn gearbox_options(&self) -> GearboxOptions {
        GearboxOptions { shaft_modes: None, housing_modes: None, cache: self.cache.cache() }
    }
}

/// The record of a sweep folder's request: the model as run, `settings` (everything else that
/// decides the points) and the table's mesh and rolling-bearing names.
pub(super) fn request(model: &Model, settings: serde_json::Value, parameter: String) -> Request {
    Request::new(
        &model.to_toml_string(),
        model.name.clone(),
        settings,
        model.meshes.iter().map(|m| m.name.clone()).collect(),
        model
            .bearings
            .iter()
            .filter(|b| matches!(b.model, gearvib::model::BearingModel::Rolling(_)))
            .map(|b| b.name.clone())
            .collect(),
        parameter,
    )
}

#[derive(Serialize)]
struct Settings<'a> {
    parameter: &'a str,
    range: &'a Range,
    point: &'a PointSettings,
    damping_reference: f64,
    sets: &'a [String],
}

/// The results block of `summary.json` of a run of chains (`sweep`, `map`).
#[derive(Serialize)]
pub(super) struct Results {
    pub points: usize,
    pub failed: usize,
    pub not_settled: usize,
    /// Points by the criterion that settled them (`period`, `cluster`, `statistics`, `none`).
    pub settled_by: std::collections::BTreeMap<String, usize>,
    pub regimes: Vec<(String, [usize; 3])>,
    pub wall_seconds: f64,
    pub points_per_minute: f64,
    /// Points of the plan; `points` is fewer when the run was interrupted (Ctrl-C).
    pub planned_points: usize,
    /// Every planned point is finished (ok or failed): false after an interrupt, whose
    /// finished points are kept (`--resume` computes the rest).
    pub completed: bool,
    /// Of `points`, how many this run computed (the rest were finished before a resume).
    #[serde(skip)]
    pub computed: usize,
}

impl Results {
    pub(super) fn new(points: &[StoredPoint], model: &Model, wall: f64, computed: usize, planned: usize) -> Self {
        Results {
            planned_points: planned,
            completed: points.len() >= planned,
            points: points.len(),
            failed: points.iter().filter(|p| !p.ok).count(),
            not_settled: points.iter().filter(|p| p.ok && !p.settled).count(),
            settled_by: points.iter().filter(|p| p.ok).fold(Default::default(), |mut m, p| {
                *m.entry(gearvib::sweep::store::settled_by(p)).or_insert(0) += 1;
                m
            }),
            regimes: regime_counts(points, model),
            wall_seconds: wall,
            points_per_minute: 60.0 * computed as f64 / wall.max(1e-9),
            computed,
        }
    }

    /// What this run computed and how fast, for the closing line.
    pub(super) fn rate(&self) -> String {
        if self.computed == 0 {
            "all finished before: nothing computed".to_string()
        } else {
            format!(
                "{} computed in {:.1} s, {:.1} points per minute",
                self.computed, self.wall_seconds, self.points_per_minute
            )
        }
    }

    /// Writes `model.toml` and `summary.json` of `command` (its arguments `args`) with
    /// `settings` and these results.
    pub(super) fn write_summary(
        &self,
        out: &std::path::Path,
        command: &'static str,
        source: &ModelSource,
        args: &impl Serialize,
        settings: serde_json::Value,
    ) -> Result<(), CliError> {
        super::summary::Summary::new(command, Some(source), args).settings(&settings).results(self).write(out)?;
        Ok(())
    }
}

pub fn run(args: &SweepArgs) -> Result<(), CliError> {
    let (model, source) = args.point.load_model(&args.model)?;
    super::stop_on_ctrl_c();
    run_model(args, &model, &source)?;
    super::stopped_by_interrupt("sweep", &args.out)
}

/// The sweep of `args` over `model` (`args.model`, `args.sets` and `args.no_plausibility` are
/// not read: the model is given, already set); `source` is what `summary.json` and `model.toml`
/// record of it. Returns
/// the finished points, so that `demo` reads its findings from the same table it writes.
pub fn run_model(args: &SweepArgs, model: &Model, source: &ModelSource) -> Result<Vec<StoredPoint>, CliError> {
    let usage = |m: String| CliError::Usage(m);
    let model = model.clone();
    let parameter = Parameter::parse(&args.param, &model).map_err(|e| usage(e.to_string()))?;
    let range = args.range();
    range.check().map_err(|e| usage(e.to_string()))?;
    for v in [args.from, args.to] {
        parameter.check(v, &model).map_err(|e| usage(e.to_string()))?;
    }
    if !matches!(parameter, Parameter::Rpm) {
        super::require_speed(&model, "--set operating.speed_rpm=...")?;
    }
    let point = args.point.point_settings(&model)?;
    let threads = args.point.threads()?;
    let damping_reference = args.point.damping_reference(&parameter, &model)?;
    let label = parameter.label(&model);
    let settings =
        Settings { parameter: &label, range: &range, point: &point, damping_reference, sets: &args.point.sets };
    let settings_json = serde_json::to_value(&settings).map_err(|e| usage(e.to_string()))?;
    let request = args.point.request(&model, settings_json, label.clone());
    let mut chains = range.plan();
    let share = super::shard::share(
        args.point.shard,
        &chains.iter().map(|c| (c[0].row, c.len())).collect::<Vec<_>>(),
        "chains",
        "--chains K splits each direction into K chains, as on one machine",
    )?;
    let out = super::shard::out_dir(&args.out, args.point.shard);
    // The folder is checked (a directory, writable) and locked against a second sweep before
    // any work, and temporary files of a killed sweep are removed from it. It is written in
    // place (every finished point at once), not staged: --resume and `kill -9` depend on that.
    let folder = gearvib_output::InPlaceDir::open(&out, &["points"])?;
    // Condensed (and a key path checked) before the folder's contents are touched.
    let gearboxes = super::progress::timed(super::progress::CONDENSING, || {
        PointGearbox::new_observed(
            &model,
            &parameter,
            args.point.gearbox_options(),
            damping_reference,
            &mut super::progress::housing_observer,
        )
    })
    .map_err(|e| usage(e.to_string()))?;
    let store = Store::open(&out, request, args.resume).map_err(|e| usage(e.to_string()))?;
    if let Some(share) = &share {
        share.record("sweep", store.request(), source, &out)?;
        chains = share.units.iter().map(|u| chains[u.index].clone()).collect();
    }
    let total: usize = chains.iter().map(|c| c.len()).sum();
    let done_before = store.points().len();
    say!(
        "sweep of {label} from {} to {} in {} steps ({} points in {} chains on {} threads{})",
        args.from,
        args.to,
        args.steps,
        total,
        chains.len(),
        threads.min(chains.len()),
        if done_before > 0 { format!(", {done_before} finished before") } else { String::new() }
    );

    let clock = std::time::Instant::now();
    let progress = Progress::new("sweep", total, done_before);
    let write_error = std::sync::Mutex::new(None::<String>);
    let cancel = AtomicBool::new(false);
    let sink = |p: &sweep::PlannedPoint, r: &sweep::PointResult| match store.record(p, r) {
        Ok(done) => {
            progress.point(done, &format!("{} {} = {}", p.direction.name(), p.step, readable(p.value)), r, &model)
        }
        Err(e) => {
            *write_error.lock().unwrap_or_else(|e| e.into_inner()) = Some(e.to_string());
            cancel.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    };
    let resume = |c: usize| store.resume_point(&chains[c]);
    sweep::run(&gearboxes, &chains, &point, threads, &resume, &sink, &cancel);
    progress.finish();
    if let Some(e) = write_error.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(usage(format!("writing the sweep failed: {e}; finished points are in {}", out.display())));
    }
    let wall = clock.elapsed().as_secs_f64();
    let shard = share.as_ref().map(|s| s.summary());
    let run = (threads, wall, done_before, total);
    let results = write_results(args, &store, &model, &parameter, source, run, shard)?;
    let rate = results.rate();
    say!(
        "{} points ({} failed, {} not settled; {rate}); wrote {}",
        results.points,
        results.failed,
        results.not_settled,
        out.display()
    );
    drop(folder);
    Ok(store.points())
}

/// What a sweep folder holds besides its points and `sweep.csv`, once its points are
/// finished (a run's, a shard's, or those `gearvib merge` gathered): extrema and Poincaré
/// samples, the bifurcation diagram and `summary.json` (with `extra` added to its
/// settings); `run` is the threads, wall time, the points finished before this run and the points
/// planned (fewer finished: `completed` false).
pub(super) fn write_results(
    args: &SweepArgs,
    store: &Store,
    model: &Model,
    parameter: &Parameter,
    source: &ModelSource,
    run: (usize, f64, usize, usize),
    extra: Option<(&str, serde_json::Value)>,
) -> Result<Results, CliError> {
    let usage = |m: String| CliError::Usage(m);
    let (threads, wall, done_before, planned) = run;
    store.write_samples().map_err(|e| usage(e.to_string()))?;
    let points = store.points();
    bifurcation_figure(&points, model, parameter)
        .write_all(store.dir(), "bifurcation")
        .map_err(|e| usage(e.to_string()))?;
    if let Some(figure) = drive_section_figure(&points, model, parameter) {
        figure.write_all(store.dir(), "drive_section").map_err(|e| usage(e.to_string()))?;
    }
    let results = Results::new(&points, model, wall, points.len() - done_before, planned);
    let mut summary_settings = serde_json::json!({
        "model_hash": store.request().hash,
        "sweep": &store.request().settings,
        "threads": threads,
    });
    if let Some((key, value)) = extra {
        summary_settings[key] = value;
    }
    results.write_summary(store.dir(), "sweep", source, args, summary_settings)?;
    Ok(results)
}

/// Per mesh, how many points are in constant mesh, interruption and inverse mesh.
pub(super) fn regime_counts(points: &[StoredPoint], model: &Model) -> Vec<(String, [usize; 3])> {
    model
        .meshes
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let count =
                |name: &str| points.iter().filter(|p| p.meshes.get(k).is_some_and(|x| x.regime == name)).count();
            (m.name.clone(), [count("constant"), count("interruption"), count("inverse")])
        })
        .collect()
}

/// The per-point lengths and period test of `sweep` and `cascade`, as given on the command line.
pub(super) struct PointLengths {
    pub transient: u64,
    pub record: u64,
    /// `None`: twice the transient.
    pub max_transient: Option<u64>,
    pub max_period: usize,
    pub period_tolerance: f64,
    pub max_steps: Option<u64>,
    pub settle: sweep::point::Settle,
}

impl PointLengths {
    /// Checks the lengths and makes the point settings (no Lyapunov exponent).
    pub(super) fn settings(&self, rtol: f64, atol: f64) -> Result<PointSettings, CliError> {
        let usage = |m: String| Err(CliError::Usage(m));
        if self.transient == 0 || self.record == 0 {
            return usage(format!(
                "--transient ({}) and --record ({}) must each be at least one excitation period",
                self.transient, self.record
            ));
        }
        if self.max_period == 0 || 2 * self.max_period > self.record as usize {
            return usage(format!(
                "--max-period {} must lie between 1 and --record / 2 = {} (each Poincaré point must be seen twice)",
                self.max_period,
                self.record / 2
            ));
        }
        if !(self.period_tolerance > 0.0 && self.period_tolerance < 1.0) {
            return usage(format!("--period-tolerance must lie in (0, 1), got {}", exact(self.period_tolerance)));
        }
        let max_transient = self.max_transient.unwrap_or(2 * self.transient);
        if max_transient < self.transient {
            return usage(format!("--max-transient {max_transient} is below --transient {}", self.transient));
        }
        Ok(PointSettings {
            transient_periods: self.transient,
            record_periods: self.record,
            max_transient_periods: max_transient,
            rtol,
            atol,
            max_steps: self.max_steps,
            period_tolerance: self.period_tolerance,
            max_period: self.max_period,
            settle: self.settle,
            lyapunov: None,
        })
    }
}

/// b_ref of a damping-ratio parameter: `--damping-reference`, else the mesh's
/// `damping_reference` in the model, else the paper's b₁^ref.
pub(super) fn damping_reference(
    given: Option<f64>,
    parameter: &Parameter,
    model: &gearvib::model::Model,
) -> Result<f64, CliError> {
    Ok(match (given, parameter) {
        (Some(b), _) if !(b.is_finite() && b > 0.0) => {
            return Err(CliError::Usage(format!("--damping-reference must be positive, got {}", exact(b))));
        }
        (Some(b), _) => b,
        (None, Parameter::Damping { mesh }) => {
            model.meshes[*mesh].damping_reference.unwrap_or(sweep::PAPER_DAMPING_REFERENCE)
        }
        (None, _) => sweep::PAPER_DAMPING_REFERENCE,
    })
}

/// `--rtol` and `--atol` (default: the model's `analysis` values), checked.
pub(super) fn tolerances(
    rtol: Option<f64>,
    atol: Option<f64>,
    model: &gearvib::model::Model,
) -> Result<(f64, f64), CliError> {
    let rtol = rtol.unwrap_or(model.analysis.rtol);
    let atol = atol.unwrap_or(model.analysis.atol);
    if !(rtol > 0.0 && rtol < 1.0 && atol.is_finite() && atol > 0.0) {
        return Err(CliError::Usage(format!(
            "--rtol must lie in (0, 1) and --atol be positive, got {} and {}",
            exact(rtol),
            exact(atol)
        )));
    }
    Ok((rtol, atol))
}

/// Progress: a bar with rate and time left on a terminal, one line per point otherwise.
pub(super) struct Progress {
    /// The command (`sweep`, `map`): the stage name of the published progress.
    command: &'static str,
    total: usize,
    before: usize,
    start: std::time::Instant,
    terminal: bool,
}

impl Progress {
    pub(super) fn new(command: &'static str, total: usize, before: usize) -> Self {
        use std::io::IsTerminal;
        super::progress::publish(command, Some(before as f64 / total.max(1) as f64), &points(before, total));
        Progress { command, total, before, start: std::time::Instant::now(), terminal: std::io::stderr().is_terminal() }
    }

    /// Reports a finished point, `at` saying where it lies (`up 3 = 2500`).
    pub(super) fn point(&self, done: usize, at: &str, r: &sweep::PointResult, model: &Model) {
        use std::io::Write;
        super::progress::publish(self.command, Some(done as f64 / self.total.max(1) as f64), &points(done, self.total));
        let elapsed = self.start.elapsed().as_secs_f64();
        let new = (done - self.before).max(1) as f64;
        let rate = new / elapsed.max(1e-9);
        let left = (self.total - done) as f64 / rate;
        let mut err = std::io::stderr();
        if self.terminal {
            let width = 30;
            let filled = width * done / self.total.max(1);
            let _ = write!(
                err,
                "\r  [{}{}] {done}/{} points, {:.1}/min, {} left   ",
                "#".repeat(filled),
                "-".repeat(width - filled),
                self.total,
                60.0 * rate,
                clock(left)
            );
        } else {
            let what: Vec<String> = if let Some(e) = &r.error {
                vec![format!("failed: {}", e.chars().take(120).collect::<String>())]
            } else {
                model
                    .meshes
                    .iter()
                    .zip(&r.meshes)
                    .map(|(m, x)| {
                        format!(
                            "{} {} period {} (clusters {}, spread {:.3}) GD [{:.3}, {:.3}] µm",
                            m.name,
                            gearvib::sweep::store::regime_name(x.regime),
                            x.period.unwrap_or(0),
                            x.cluster_period.unwrap_or(0),
                            x.cluster_spread,
                            x.gd_min * 1e6,
                            x.gd_max * 1e6
                        )
                    })
                    .chain((r.drive.samples > 0 && r.meshes.len() > 1).then(|| {
                        format!("drive period {} (spread {:.3})", r.drive.period.unwrap_or(0), r.drive.spread)
                    }))
                    .collect()
            };
            let _ = writeln!(
                err,
                "point {done}/{} ({at}): {} ({:.1} s; {} left)",
                self.total,
                what.join("; "),
                r.wall_seconds,
                clock(left)
            );
        }
    }

    pub(super) fn finish(&self) {
        if self.terminal {
            eprintln!();
        }
    }
}

fn points(done: usize, total: usize) -> String {
    format!("{done}/{total} points")
}

/// A parameter value for people: 12 significant digits, so that 0.001 + 15·0.003 reads 0.046
/// and not 0.046000000000000006 (the table keeps every digit).
pub(crate) fn readable(value: f64) -> String {
    let text = format!("{value:.11e}");
    text.parse::<f64>().map_or(text, |v| v.to_string())
}

use super::progress::clock;

/// The mesh regimes as stored, their names in figures and their colours (bifurcation bands,
/// regime maps).
pub(super) const REGIMES: [(&str, &str, Color); 3] = [
    ("constant", "constant mesh", Color::Rgb(166, 206, 227)),
    ("interruption", "interruption", Color::Rgb(253, 191, 111)),
    ("inverse", "inverse mesh", Color::Rgb(227, 26, 28)),
];

/// The index in [`REGIMES`] of a stored regime name.
pub(super) fn regime_category(regime: &str) -> Option<usize> {
    REGIMES.iter().position(|r| r.0 == regime)
}

/// The period classes of figures: 1, 2, 4, 8 (a cascade's), any other period, aperiodic.
pub(super) const PERIODS: [(&str, Color); 6] = [
    ("1", Color::Rgb(199, 233, 192)),
    ("2", Color::Rgb(116, 196, 118)),
    ("4", Color::Rgb(35, 139, 69)),
    ("8", Color::Rgb(0, 68, 27)),
    ("other", Color::Rgb(158, 154, 200)),
    ("aperiodic", Color::Rgb(120, 120, 120)),
];

/// The index in [`PERIODS`] of a stored period (0 = aperiodic).
pub(super) fn period_category(period: usize) -> usize {
    match period {
        1 => 0,
        2 => 1,
        4 => 2,
        8 => 3,
        0 => 5,
        _ => 4,
    }
}

/// Whether both an up and a down chain ran (the figures then tell them apart).
fn both_directions(points: &[StoredPoint]) -> bool {
    points.iter().any(|p| direction_of(p) == Direction::Down) && points.iter().any(|p| direction_of(p) == Direction::Up)
}

/// `panel` with the lines where a mesh's contact changes: GD = 0 (the front flanks separate)
/// and GD = −c (the back flanks touch), `backlash` c in m, the panel in µm.
pub(crate) fn with_contact_lines(panel: Panel, backlash: f64) -> Panel {
    let c = backlash * 1e6;
    panel.with_ref_line(RefLine::new(0.0, "GD = 0", Color::Blue)).with_ref_line(RefLine::new(-c, "GD = −c", Color::Red))
}

/// The paper's bifurcation diagram: every GD maximum (grey) and minimum (black) versus the
/// parameter, one panel per mesh, with GD = 0 and GD = −c; the down sweep in other colours
/// and markers where both directions ran; beneath, the mesh regime and the period of each
/// point, per direction.
pub(crate) fn bifurcation_figure(
    points: &[StoredPoint],
    model: &gearvib::model::Model,
    parameter: &Parameter,
) -> Figure {
    let scale = parameter.axis_scale();
    let both = both_directions(points);
    let mut panels = Vec::new();
    for (k, mesh) in model.meshes.iter().enumerate() {
        let mut panel = Panel::new(format!("GD {} [µm]", mesh.name)).with_legend(Legend::Outside);
        // Where both directions ran, up points are triangles pointing up and down points
        // triangles pointing down, so that where the branches coincide both stay visible.
        let (up_shape, down_shape, size) = if both {
            (MarkerShape::TriangleUp, MarkerShape::TriangleDown, 2.0)
        } else {
            (MarkerShape::Circle, MarkerShape::Circle, 1.5)
        };
        for (direction, colours, tag, shape) in [
            (Direction::Up, (Color::LightGrey, Color::Black), if both { " (up)" } else { "" }, up_shape),
            (Direction::Down, (Color::Rgb(0xf4, 0xa5, 0x82), Color::Rgb(0xb2, 0x18, 0x2b)), " (down)", down_shape),
        ] {
            let mut xs = [Vec::new(), Vec::new()];
            let mut ys = [Vec::new(), Vec::new()];
            for p in points.iter().filter(|p| direction_of(p) == direction) {
                let Some(m) = p.meshes.get(k) else { continue };
                for e in &m.extrema {
                    let i = usize::from(e[2] < 0.0);
                    xs[i].push(p.value * scale);
                    ys[i].push(e[1] * 1e6);
                }
            }
            if xs[0].is_empty() && xs[1].is_empty() {
                continue;
            }
            let [x_max, x_min] = xs;
            let [y_max, y_min] = ys;
            panel = panel
                .with_series(Series::markers(format!("maxima{tag}"), x_max, y_max, shape, size, colours.0))
                .with_series(Series::markers(format!("minima{tag}"), x_min, y_min, shape, size, colours.1));
        }
        panels.push(with_contact_lines(panel, mesh.backlash));
    }
    let mut figure = Figure::panels(
        format!("GD bifurcation diagram over {} (cf. the paper's Figs. 4–8)", parameter.label(model)),
        parameter.axis_label(model),
        panels,
    );
    // Beneath: per mesh its regime and then its period, for each direction that ran (the
    // hysteresis shows as bands that differ between up and down).
    let directions: Vec<Direction> =
        [Direction::Up, Direction::Down].into_iter().filter(|d| points.iter().any(|p| direction_of(p) == *d)).collect();
    for (k, mesh) in model.meshes.iter().enumerate() {
        for quantity in ["mesh regime", "period"] {
            for &direction in &directions {
                let chain: Vec<&StoredPoint> = points.iter().filter(|p| direction_of(p) == direction && p.ok).collect();
                let x: Vec<f64> = chain.iter().map(|p| p.value * scale).collect();
                let tag = if both { format!(" ({})", direction.name()) } else { String::new() };
                let band = BandStrip::new(format!("{quantity} {}{tag}", mesh.name));
                figure = figure.with_band(if quantity == "mesh regime" {
                    let regime: Vec<Option<usize>> =
                        chain.iter().map(|p| p.meshes.get(k).and_then(|m| regime_category(&m.regime))).collect();
                    REGIMES.iter().fold(band, |b, &(_, label, c)| b.with_category(label, c)).with_samples(&x, &regime)
                } else {
                    let period: Vec<Option<usize>> =
                        chain.iter().map(|p| p.meshes.get(k).map(|m| period_category(m.period))).collect();
                    PERIODS.iter().fold(band, |b, &(label, c)| b.with_category(label, c)).with_samples(&x, &period)
                });
            }
        }
    }
    figure
}

/// The samples of `mesh` (stored) that lie on the drive's section: those at the multiples of
/// the drive period, `drive_mesh_periods` first-mesh periods (`first_hz` the first mesh's
/// frequency).
fn on_drive_section<'a>(
    mesh: &'a gearvib::sweep::store::StoredMesh,
    first_hz: f64,
    drive_mesh_periods: usize,
) -> impl Iterator<Item = &'a [f64; 3]> + 'a {
    use gearvib::sweep::period::{drive_cycle, periods_per_drive_period};
    let (period, first) = (1.0 / mesh.f_mesh_hz, 1.0 / first_hz);
    let per = periods_per_drive_period(drive_mesh_periods, first, period);
    mesh.poincare.iter().filter(move |s| drive_cycle(s[0], period, per).is_some())
}

/// On a drive with several meshes: every mesh's GD once per drive period (the drive's true
/// Poincaré section, docs/sweeps.md "Drive period") versus the parameter, up and down chains
/// in their own colours, and beneath the drive period of each point. `None` on a one-mesh
/// drive (its section is the bifurcation diagram's) or where no point holds two drive periods.
fn drive_section_figure(points: &[StoredPoint], model: &Model, parameter: &Parameter) -> Option<Figure> {
    let usable = |p: &&StoredPoint| p.ok && p.drive_mesh_periods > 0 && !p.meshes.is_empty();
    if model.meshes.len() < 2
        || !points.iter().filter(usable).any(|p| p.meshes[0].poincare.len() >= 2 * p.drive_mesh_periods)
    {
        return None;
    }
    let scale = parameter.axis_scale();
    let both = both_directions(points);
    let mut panels = Vec::new();
    for (k, mesh) in model.meshes.iter().enumerate() {
        let mut panel = Panel::new(format!("GD {} [µm]", mesh.name)).with_legend(Legend::Outside);
        for (direction, colour, tag, shape) in [
            (Direction::Up, Color::Black, if both { " (up)" } else { "" }, MarkerShape::TriangleUp),
            (Direction::Down, Color::Rgb(0xb2, 0x18, 0x2b), " (down)", MarkerShape::TriangleDown),
        ] {
            let (mut x, mut y) = (Vec::new(), Vec::new());
            for p in points.iter().filter(usable).filter(|p| direction_of(p) == direction) {
                let Some(m) = p.meshes.get(k) else { continue };
                for s in on_drive_section(m, p.meshes[0].f_mesh_hz, p.drive_mesh_periods) {
                    x.push(p.value * scale);
                    y.push(s[1] * 1e6);
                }
            }
            if !x.is_empty() {
                let shape = if both { shape } else { MarkerShape::Circle };
                panel = panel.with_series(Series::markers(format!("samples{tag}"), x, y, shape, 2.0, colour));
            }
        }
        panels.push(with_contact_lines(panel, mesh.backlash));
    }
    let n = points.iter().find(usable).map_or(0, |p| p.drive_mesh_periods);
    let mut figure = Figure::panels(
        format!("GD once per drive period ({n} periods of {}) over {}", model.meshes[0].name, parameter.label(model)),
        parameter.axis_label(model),
        panels,
    );
    for direction in [Direction::Up, Direction::Down] {
        let chain: Vec<&StoredPoint> = points.iter().filter(|p| direction_of(p) == direction && p.ok).collect();
        if chain.is_empty() {
            continue;
        }
        let x: Vec<f64> = chain.iter().map(|p| p.value * scale).collect();
        let period: Vec<Option<usize>> = chain.iter().map(|p| Some(period_category(p.drive_period))).collect();
        let tag = if both { format!(" ({})", direction.name()) } else { String::new() };
        let band = BandStrip::new(format!("drive period{tag}"));
        figure = figure
            .with_band(PERIODS.iter().fold(band, |b, &(label, c)| b.with_category(label, c)).with_samples(&x, &period));
    }
    Some(figure)
}

#[cfg(test)]
mod tests {
    use super::readable;

    #[test]
    fn parameter_values_are_shown_without_round_off_noise() {
        assert_eq!(readable(0.001 + 15.0 * 0.003), "0.046");
        assert_eq!(readable(0.04000000000000001), "0.04");
        assert_eq!(readable(2300.0), "2300");
        assert_eq!(readable(1.63e3 * 0.123456789012345), "201.23456609");
        assert_eq!(readable(-1e-12), "-0.000000000001");
        assert_eq!(readable(1e300), (1e300f64).to_string());
    }
}
