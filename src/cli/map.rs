//! `gearvib map MODEL --x P1:A:B:N --y P2:C:D:M`: regime maps over a plane of two parameters
//! (issue 14, item 4): each row (fixed y) a warm-started sweep chain over x, rows in parallel.

use super::sweep::{period_category, readable, regime_category, PointArgs, Progress, Results, PERIODS, REGIMES};
use super::{CliError, ModelSource};
use gearvib::model::Model;
use gearvib::sweep::map::{row_chain, row_dir, Axis, AxisRecord, MapStore, PlaneGearbox};
use gearvib::sweep::store::StoredPoint;
use gearvib::sweep::{self, Parameter, PointSettings};
use gearvib_output::{Cell, Color, Figure, Legend, MarkerShape, Panel, Series};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct MapArgs {
    /// The model file (TOML, see docs/model-reference.md).
    pub model: PathBuf,
    /// The x axis, PARAMETER:FROM:TO:POINTS (FROM below TO, POINTS ≥ 1 equally spaced values
    /// including both ends), e.g. `rpm:1000:3000:21`. PARAMETER as `sweep --param` takes it:
    /// `rpm`, `load_twist` (Δφ, rad), `damping:<mesh>` (b/b_ref), `backlash:<mesh>` (m), `te:<mesh>`
    /// (transmission-error scale) or a numeric model key path such as `mesh.G1.damping`. Each
    /// row is a warm-started chain over x from FROM to TO, as `sweep --direction up` walks it.
    #[arg(long, allow_hyphen_values = true, value_name = "P:FROM:TO:N")]
    pub x: String,
    /// The y axis, PARAMETER:FROM:TO:POINTS like --x (another parameter): one row per value,
    /// each from its own static state, rows side by side on --threads.
    #[arg(long, allow_hyphen_values = true, value_name = "P:FROM:TO:M")]
    pub y: String,
    #[command(flatten)]
    pub point: PointArgs,
    /// Continue an interrupted map in --out: finished points are kept, each row goes on from
    /// its last finished point; the model and every setting must be the same.
    #[arg(long)]
    pub resume: bool,
    /// Folder for map.csv (one line per point, row by row), rows/row-NNNN/ (each row as a
    /// sweep folder: sweep.csv, points/), regime_<mesh>.png/.svg, motion_<mesh>.png/.svg
    /// (with --lyapunov also motion.png/.svg) and summary.json.
    #[arg(long, default_value = "gearvib-out/map")]
    pub out: PathBuf,
}

#[derive(Serialize)]
struct Settings<'a> {
    x: &'a AxisRecord,
    y: &'a AxisRecord,
    point: &'a PointSettings,
    /// b_ref of a damping ratio on x and on y, N s/m.
    damping_reference: [f64; 2],
    sets: &'a [String],
}

pub fn run(args: &MapArgs) -> Result<(), CliError> {
    let (model, source) = args.point.load_model(&args.model)?;
    super::stop_on_ctrl_c();
    run_model(args, &model, &source)
}

/// The map of `args` over `model` (`args.model` and the point options' `--set` and
/// `--no-plausibility` are not read: the model is given, already set); `source` is what
/// `summary.json` and `model.toml` record of it. `gearvib demo` runs its map through this.
pub fn run_model(args: &MapArgs, model: &Model, source: &ModelSource) -> Result<(), CliError> {
    let usage = |m: String| CliError::Usage(m);
    let model = model.clone();
    let source = source.clone();
    let x = Axis::parse("--x", &args.x, &model).map_err(|e| usage(e.to_string()))?;
    let y = Axis::parse("--y", &args.y, &model).map_err(|e| usage(e.to_string()))?;
    if x.parameter == y.parameter {
        return Err(usage(format!(
            "--x and --y are both `{}`: a map needs two different parameters",
            x.parameter.label(&model)
        )));
    }
    if !matches!(x.parameter, Parameter::Rpm) && !matches!(y.parameter, Parameter::Rpm) {
        super::require_speed(&model, "--set operating.speed_rpm=...")?;
    }
    let point = args.point.point_settings(&model)?;
    let threads = args.point.threads()?;
    let damping_reference =
        [args.point.damping_reference(&x.parameter, &model)?, args.point.damping_reference(&y.parameter, &model)?];
    let (x_record, y_record) = (x.record(&model), y.record(&model));
    let settings = Settings { x: &x_record, y: &y_record, point: &point, damping_reference, sets: &args.point.sets };
    let settings_json = serde_json::to_value(&settings).map_err(|e| usage(e.to_string()))?;
    let y_values = y.values();
    // A row's request: the map's, its index and its y value (so a row folder says what it is).
    let rows: Vec<_> = y_values
        .iter()
        .enumerate()
        .map(|(r, &yv)| {
            let row = serde_json::json!({ "map": &settings_json, "row": r, "y": yv });
            args.point.request(&model, row, x_record.parameter.clone())
        })
        .collect();
    let request = args.point.request(&model, settings_json, format!("{} × {}", x_record.parameter, y_record.parameter));
    let share = super::shard::share(args.point.shard, &vec![(0, x.points); y.points], "rows", "a map shards by rows")?;
    // The rows this run computes: all, or the shard's.
    let mine: Vec<usize> = match &share {
        Some(s) => s.units.iter().map(|u| u.index).collect(),
        None => (0..y.points).collect(),
    };
    let out = super::shard::out_dir(&args.out, args.point.shard);
    // Checked and locked before any work; temporaries of a killed map removed from every row.
    let subfolders: Vec<String> = mine
        .iter()
        .flat_map(|&r| {
            let d = row_dir(std::path::Path::new(""), r);
            [d.display().to_string(), d.join("points").display().to_string()]
        })
        .collect();
    let subfolders: Vec<&str> = subfolders.iter().map(String::as_str).collect();
    let folder = gearvib_output::InPlaceDir::open(&out, &subfolders)?;
    let gearboxes = super::progress::timed(super::progress::CONDENSING, || {
        PlaneGearbox::new_observed(
            &model,
            &x,
            &y,
            args.point.gearbox_options(),
            (damping_reference[0], damping_reference[1]),
            &mut super::progress::housing_observer,
        )
    })
    .map_err(|e| usage(e.to_string()))?;
    let rows: Vec<(usize, _)> = rows.into_iter().enumerate().filter(|(r, _)| mine.contains(r)).collect();
    let store =
        MapStore::open_rows(&out, &request, rows, y_values.clone(), args.resume).map_err(|e| usage(e.to_string()))?;
    if let Some(share) = &share {
        share.record("map", &request, &source, &out)?;
    }
    // Chain c is row mine[c].
    let chain = row_chain(&x);
    let chains = vec![chain; mine.len()];
    let total = x.points * mine.len();
    let done_before = store.points().len();
    say!(
        "map of {} ({} to {}, {} points) × {} ({} to {}, {} rows): {total} points on {} threads{}",
        x_record.parameter,
        readable(x.from),
        readable(x.to),
        x.points,
        y_record.parameter,
        readable(y.from),
        readable(y.to),
        y.points,
        threads.min(mine.len()),
        if done_before > 0 { format!(", {done_before} finished before") } else { String::new() }
    );

    let clock = std::time::Instant::now();
    let progress = Progress::new("map", total, done_before);
    let write_error = std::sync::Mutex::new(None::<String>);
    let cancel = AtomicBool::new(false);
    // Counted here, not from the table: two rows finishing at once would both see the later
    // count there.
    let finished = std::sync::atomic::AtomicUsize::new(done_before);
    let sink = |c: usize, p: &sweep::PlannedPoint, result: &sweep::PointResult| match store.record(mine[c], p, result) {
        Ok(_) => {
            let done = finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            let r = mine[c];
            let at = format!("row {r} col {}: x = {}, y = {}", p.step, readable(p.value), readable(y_values[r]));
            progress.point(done, &at, result, &model)
        }
        Err(e) => {
            *write_error.lock().unwrap_or_else(|e| e.into_inner()) = Some(e.to_string());
            cancel.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    };
    let resume = |c: usize| store.row(mine[c]).map_or((0, None), |s| s.resume_point(&chains[c]));
    sweep::run_chains(&|c, v| gearboxes.at(mine[c], v), &chains, &point, threads, &resume, &sink, &cancel);
    progress.finish();
    if let Some(e) = write_error.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(usage(format!("writing the map failed: {e}; finished points are in {}", out.display())));
    }
    let wall = clock.elapsed().as_secs_f64();
    let plane = (&model, &x, &y, &request);
    let run = (threads, wall, done_before, total);
    let results = write_results(args, &store, &out, plane, &source, run, share.map(|s| s.summary()))?;
    let rate = results.rate();
    let missing = total - results.points;
    say!(
        "{} of {total} points ({} failed, {} not settled{}; {rate}); wrote {}",
        results.points,
        results.failed,
        results.not_settled,
        if missing > 0 { format!(", {missing} not run: --resume continues") } else { String::new() },
        out.display()
    );
    drop(folder);
    super::stopped_by_interrupt("map", &out)
}

/// What a map folder holds besides its rows, once its points are finished (a run's, a
/// shard's, or those `gearvib merge` gathered): `map.csv`, the maps and `summary.json` (with
/// `extra` added to its settings); `run` is the threads, wall time, the points finished
/// before this run and the points planned (fewer finished: `completed` false).
pub(super) fn write_results(
    args: &MapArgs,
    store: &MapStore,
    out: &std::path::Path,
    (model, x, y, request): (&Model, &Axis, &Axis, &gearvib::sweep::store::Request),
    source: &ModelSource,
    (threads, wall, done_before, planned): (usize, f64, usize, usize),
    extra: Option<(&str, serde_json::Value)>,
) -> Result<Results, CliError> {
    let usage = |m: String| CliError::Usage(m);
    // Also when nothing was left to compute: the table of what the rows hold.
    store.write_table().map_err(|e| usage(e.to_string()))?;
    let points = store.points();
    for figure in figures(&points, model, x, y, args.point.lyapunov) {
        figure.1.write_all(out, &figure.0).map_err(|e| usage(e.to_string()))?;
    }
    let stored: Vec<StoredPoint> = points.iter().map(|(_, _, p)| p.clone()).collect();
    let results = Results::new(&stored, model, wall, points.len() - done_before, planned);
    let mut summary_settings = serde_json::json!({
        "model_hash": request.hash,
        "map": &request.settings,
        "threads": threads,
    });
    if let Some((key, value)) = extra {
        summary_settings[key] = value;
    }
    results.write_summary(out, "map", source, args, summary_settings)?;
    Ok(results)
}

/// Cell edges of equally spaced values: half-way to the neighbours, and the outer edges at the
/// first and last value, so that the map covers exactly the requested range (a cell reaching
/// half a step beyond it would put values on the axis that were never asked for, e.g. a
/// negative load twist). A single value gets a cell of ±5 % of its size (±0.5 at zero), so
/// that a 1-D map still shows as a strip.
fn edges(values: &[f64]) -> Vec<(f64, f64)> {
    let n = values.len();
    (0..n)
        .map(|i| {
            if n == 1 {
                let h = if values[0] == 0.0 { 0.5 } else { 0.05 * values[0].abs() };
                return (values[0] - h, values[0] + h);
            }
            let lo = if i == 0 { values[0] } else { 0.5 * (values[i - 1] + values[i]) };
            let hi = if i + 1 == n { values[n - 1] } else { 0.5 * (values[i] + values[i + 1]) };
            (lo, hi)
        })
        .collect()
}

/// The motion classes of `--lyapunov` (the `motion` column), with their colours.
const MOTIONS: [(&str, Color); 12] = [
    ("periodic-1", Color::Rgb(199, 233, 192)),
    ("periodic-2", Color::Rgb(116, 196, 118)),
    ("periodic-4", Color::Rgb(35, 139, 69)),
    ("periodic-8", Color::Rgb(0, 68, 27)),
    ("periodic, other", Color::Rgb(158, 154, 200)),
    ("periodic-long", Color::Rgb(198, 219, 239)),
    ("quasi-periodic", Color::Rgb(253, 174, 97)),
    ("chaotic", Color::Rgb(215, 25, 28)),
    // A cluster period without a strict one (docs/sweeps.md, "Cluster period").
    ("noisy-periodic", Color::Rgb(186, 228, 179)),
    ("banded", Color::Rgb(244, 109, 67)),
    ("unknown", Color::Rgb(120, 120, 120)),
    // λ₁'s interval below the chaos threshold but across −0.01 (docs/sweeps.md).
    ("not-chaotic", Color::Rgb(255, 237, 160)),
];

fn motion_category(motion: &str) -> Option<usize> {
    if let Some(i) = MOTIONS.iter().position(|m| m.0 == motion) {
        return Some(i);
    }
    let numbered = |prefix: &str| motion.strip_prefix(prefix).is_some_and(|n| n.parse::<usize>().is_ok());
    if numbered("noisy-periodic-") {
        Some(8)
    } else if numbered("banded-") {
        Some(9)
    } else {
        numbered("periodic-").then_some(4)
    }
}

/// A point that failed: its own colour in every map.
const FAILED: (&str, Color) = ("failed", Color::Rgb(40, 40, 40));

/// What every map of a run shows: the finished points on the two axes.
#[derive(Clone, Copy)]
struct Plane<'a> {
    points: &'a [(usize, f64, StoredPoint)],
    x: &'a Axis,
    y: &'a Axis,
    model: &'a Model,
}

/// One map: a cell per finished point, coloured by `category` (an index into `categories`;
/// `None` for a failed point), with a legend of the categories that occur; with
/// `mark_unsettled` a dot on every point whose settling test ran out (settled = 0).
fn map_figure(
    title: String,
    plane: &Plane,
    categories: &[(&str, Color)],
    category: &dyn Fn(&StoredPoint) -> Option<usize>,
    mark_unsettled: bool,
) -> Figure {
    let Plane { points, x, y, model } = *plane;
    let (sx, sy) = (x.parameter.axis_scale(), y.parameter.axis_scale());
    let (xe, ye) = (edges(&x.values()), edges(&y.values()));
    let mut panel = Panel::new(y.parameter.axis_label(model)).with_legend(Legend::Outside);
    let mut used = vec![false; categories.len()];
    let mut failed = false;
    for (r, _, p) in points {
        let c = if p.ok { category(p) } else { None };
        let color = match c {
            Some(i) => {
                used[i] = true;
                categories[i].1
            }
            None => {
                failed = true;
                FAILED.1
            }
        };
        let ((x0, x1), (y0, y1)) = (xe[p.step], ye[*r]);
        panel = panel.with_cell(Cell { x0: x0 * sx, x1: x1 * sx, y0: y0 * sy, y1: y1 * sy, color });
    }
    // The legend names the categories that occur, in the table's fixed order (the same on
    // every map).
    for (i, (label, color)) in categories.iter().enumerate() {
        if used[i] {
            panel = panel.with_series(Series::swatch(*label, *color));
        }
    }
    if failed {
        panel = panel.with_series(Series::swatch(FAILED.0, FAILED.1));
    }
    if mark_unsettled {
        // The period of these points is that of a transient cut at --max-transient.
        let unsettled: Vec<(f64, f64)> = points
            .iter()
            .filter(|(_, _, p)| p.ok && !p.settled)
            .map(|(r, _, p)| (0.5 * (xe[p.step].0 + xe[p.step].1) * sx, 0.5 * (ye[*r].0 + ye[*r].1) * sy))
            .collect();
        if !unsettled.is_empty() {
            let (xs, ys) = unsettled.into_iter().unzip();
            panel = panel.with_series(Series::markers("not settled", xs, ys, MarkerShape::Circle, 5.0, Color::Orange));
        }
    }
    let (xa, xb) = (xe[0].0 * sx, xe[xe.len() - 1].1 * sx);
    let (ya, yb) = (ye[0].0 * sy, ye[ye.len() - 1].1 * sy);
    let mut figure = Figure::panels(title, x.parameter.axis_label(model), vec![panel]).with_x_range(xa, xb);
    figure = figure.with_y_range(ya, yb).with_size(1200, 900);
    figure.grid = false;
    figure
}

/// The cluster periods (docs/sweeps.md, "Cluster period") of points without a strict period,
/// in warm colours apart from the strict periods' greens: on a drive whose Poincaré points are
/// all blurred (the reference gearbox's rollers) the strict map is one grey, and these are
/// what a reader of the paper's bifurcation diagrams sees as period 1, 2, 4.
const CLUSTER_PERIODS: [(&str, Color); 5] = [
    ("≈1 (clusters)", Color::Rgb(254, 224, 144)),
    ("≈2 (clusters)", Color::Rgb(253, 174, 97)),
    ("≈4 (clusters)", Color::Rgb(244, 109, 67)),
    ("≈8 (clusters)", Color::Rgb(215, 48, 39)),
    ("≈other (clusters)", Color::Rgb(171, 217, 233)),
];

/// The index in the period map's categories (strict [`PERIODS`] without "aperiodic", then
/// [`CLUSTER_PERIODS`], then "aperiodic") of a point's strict and cluster period (0 = none).
fn period_or_cluster_category(period: usize, cluster: usize) -> usize {
    let strict = PERIODS.len() - 1;
    match (period, cluster) {
        (0, 0) => strict + CLUSTER_PERIODS.len(),
        (0, c) => strict + period_category(c),
        (p, _) => period_category(p),
    }
}

/// Per mesh the regime map and the period map; with --lyapunov the motion map.
fn figures(
    points: &[(usize, f64, StoredPoint)],
    model: &Model,
    x: &Axis,
    y: &Axis,
    lyapunov: bool,
) -> Vec<(String, Figure)> {
    let over = format!("over {} and {}", x.parameter.label(model), y.parameter.label(model));
    let regimes: Vec<(&str, Color)> = REGIMES.iter().map(|&(_, label, c)| (label, c)).collect();
    // The strict periods, then the cluster periods of points without one, then aperiodic.
    let strict = &PERIODS[..PERIODS.len() - 1];
    let periods: Vec<(&str, Color)> =
        strict.iter().chain(&CLUSTER_PERIODS).chain(&PERIODS[PERIODS.len() - 1..]).map(|&(l, c)| (l, c)).collect();
    let plane = Plane { points, x, y, model };
    let mut out = Vec::new();
    for (k, mesh) in model.meshes.iter().enumerate() {
        let regime = |p: &StoredPoint| p.meshes.get(k).and_then(|m| regime_category(&m.regime));
        let title = format!("Mesh regime of {} {over}", mesh.name);
        out.push((format!("regime_{}", mesh.name), map_figure(title, &plane, &regimes, &regime, false)));
        let period = |p: &StoredPoint| p.meshes.get(k).map(|m| period_or_cluster_category(m.period, m.cluster_period));
        let title = format!("Period of {} in mesh periods (strict, or ≈ from clusters) {over}", mesh.name);
        out.push((format!("motion_{}", mesh.name), map_figure(title, &plane, &periods, &period, true)));
    }
    if model.meshes.len() > 1 {
        // The whole drive's period (docs/sweeps.md, "Drive period"): 0 where it has none, as
        // a cluster period without a strict one.
        let drive = |p: &StoredPoint| Some(period_or_cluster_category(0, p.drive_period));
        let title = format!("Period of the drive in drive periods (≈ from clusters) {over}");
        out.push(("motion_drive".to_string(), map_figure(title, &plane, &periods, &drive, true)));
    }
    if lyapunov {
        let motion = |p: &StoredPoint| p.lyapunov.as_ref().and_then(|l| motion_category(&l.motion));
        let title = format!("Motion type (period, λ₁, 0–1 test) {over}");
        out.push(("motion".to_string(), map_figure(title, &plane, &MOTIONS, &motion, true)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::{edges, motion_category, period_or_cluster_category, CLUSTER_PERIODS, PERIODS};

    #[test]
    fn a_strict_period_wins_and_a_cluster_period_fills_in() {
        let strict = PERIODS.len() - 1;
        assert_eq!(period_or_cluster_category(2, 0), 1);
        assert_eq!(period_or_cluster_category(2, 4), 1, "the strict period decides where there is one");
        assert_eq!(period_or_cluster_category(0, 1), strict);
        assert_eq!(period_or_cluster_category(0, 4), strict + 2);
        assert_eq!(period_or_cluster_category(0, 3), strict + 4, "other cluster periods");
        assert_eq!(period_or_cluster_category(0, 0), strict + CLUSTER_PERIODS.len(), "aperiodic last");
    }

    #[test]
    fn cells_tile_the_axis_and_a_single_value_gets_a_strip() {
        assert_eq!(edges(&[1.0, 2.0, 3.0]), vec![(1.0, 1.5), (1.5, 2.5), (2.5, 3.0)]);
        // A load axis from 0.005 rad in steps of 0.023 rad starts at 0.005, not below zero.
        assert!(edges(&[0.005, 0.028, 0.051]).iter().all(|&(lo, hi)| lo >= 0.005 && hi <= 0.051 && lo < hi));
        assert_eq!(edges(&[200.0]), vec![(190.0, 210.0)]);
        assert_eq!(edges(&[0.0]), vec![(-0.5, 0.5)]);
    }

    #[test]
    fn motions_fall_into_their_classes() {
        assert_eq!(motion_category("periodic-2"), Some(1));
        assert_eq!(motion_category("periodic-3"), Some(4));
        assert_eq!(motion_category("periodic-long"), Some(5));
        assert_eq!(motion_category("chaotic"), Some(7));
        assert_eq!(motion_category("noisy-periodic-2"), Some(8));
        assert_eq!(motion_category("banded-4"), Some(9));
        assert_eq!(motion_category("unknown"), Some(10));
        assert_eq!(motion_category("not-chaotic"), Some(11));
        assert_eq!(motion_category(""), None);
    }
}
