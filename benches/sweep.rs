//! Benchmark (not a test): sweep points per minute on the reference gearbox at the sweep's
//! default transient and record lengths, with 1 and with 2 threads, and the time that gives
//! for a 1 000-point rpm bifurcation diagram (500 steps up and 500 down, 1000–4000 rpm).
//!
//! The sample is an rpm sweep over the same range with both directions (two warm-started
//! chains, so two threads have work), `GEARVIB_BENCH_SWEEP_STEPS` points per direction (6 by
//! default). A point's cost is its simulated time (a fixed number of mesh periods, so ∝ 1/rpm)
//! times the steps per simulated second, so the sample must span the range evenly, as it does;
//! the settling test lengthens the transient to twice the default wherever the Poincaré samples
//! show no period (everywhere on this gearbox: its G2 idler rattles aperiodically), and the
//! sample contains that too. Run with `cargo bench --bench sweep`.

use gearvib::condensed::gearbox::GearboxOptions;
use gearvib::modal::cache::ModeCache;
use gearvib::model::Model;
use gearvib::sweep::{self, Direction, Parameter, PointGearbox, PointResult, PointSettings, Range};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;
use std::time::Instant;

const DIAGRAM_POINTS: f64 = 1000.0;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let model = Model::from_path(&root.join("examples/reference-gearbox.toml")).expect("reference gearbox");
    let steps: usize = std::env::var("GEARVIB_BENCH_SWEEP_STEPS").ok().and_then(|s| s.parse().ok()).unwrap_or(6);
    let options = GearboxOptions {
        shaft_modes: None,
        housing_modes: None,
        cache: Some(ModeCache::new(ModeCache::default_dir())),
    };
    let gearboxes = PointGearbox::new(&model, &Parameter::Rpm, options, sweep::PAPER_DAMPING_REFERENCE)
        .expect("condensed reference gearbox");
    let range = Range {
        from: 1000.0,
        to: 4000.0,
        steps,
        directions: vec![Direction::Up, Direction::Down],
        chains_per_direction: 1,
    };
    let chains = range.plan();
    let settings = PointSettings::defaults(model.analysis.rtol, model.analysis.atol);
    println!(
        "reference gearbox, rpm sweep 1000–4000, {} directions × {steps} points, transient {} (up to {}) + record {} mesh periods, rtol {:e}",
        range.directions.len(),
        settings.transient_periods,
        settings.max_transient_periods,
        settings.record_periods,
        settings.rtol
    );

    let run = |threads: usize| {
        let results = Mutex::new(Vec::<(usize, PointResult)>::new());
        let clock = Instant::now();
        sweep::run(
            &gearboxes,
            &chains,
            &settings,
            threads,
            &|_| (0, None),
            &|p, r| results.lock().unwrap().push((p.row, r.clone())),
            &AtomicBool::new(false),
        );
        let wall = clock.elapsed().as_secs_f64();
        let mut results = results.into_inner().unwrap();
        results.sort_by_key(|(row, _)| *row);
        (wall, results)
    };

    let mut rates = Vec::new();
    let mut tables = Vec::new();
    for threads in [1, 2] {
        let (wall, results) = run(threads);
        let n = results.len();
        let failed = results.iter().filter(|(_, r)| r.error.is_some()).count();
        let rhs: u64 = results.iter().map(|(_, r)| r.rhs_evaluations).sum();
        let point_wall: f64 = results.iter().map(|(_, r)| r.wall_seconds).sum();
        let rate = n as f64 / wall * 60.0;
        println!(
            "{threads} thread{}: {n} points ({failed} failed) in {wall:.1} s, {rate:.1} points per minute ({:.2} s and {:.0} k right-hand sides per point)",
            if threads == 1 { "" } else { "s" },
            point_wall / n as f64,
            rhs as f64 / n as f64 / 1e3
        );
        rates.push(rate);
        tables.push(results.into_iter().map(|(row, r)| (row, r.meshes, r.error)).collect::<Vec<_>>());
    }
    // The sweep's contract, checked on the way: the thread count changes nothing.
    assert!(tables[0] == tables[1], "1 and 2 threads gave different points");
    println!("sweep points per minute: 1 thread {:.1}, 2 threads {:.1}", rates[0], rates[1]);
    println!(
        "1 000-point rpm diagram (500 steps × 2 directions) at the default lengths: {:.1} min on 1 thread, {:.1} min on 2 threads",
        DIAGRAM_POINTS / rates[0],
        DIAGRAM_POINTS / rates[1]
    );
}
