//! Benchmark (not a test): the right-hand side of the condensed reference gearbox (m = 160:
//! 30 + 30 shaft modes and 100 housing modes, 2 meshes, 4 bearings × 20 rollers) in µs per
//! evaluation, beside two bare dense m×m matrix-vector products (the floor of a dense linear
//! part), the same right-hand side through the dense operator, and simulated seconds per
//! wall-clock second of a 0.03 s run. Run with
//! `cargo bench --bench rhs`; `GEARVIB_BENCH_MODEL=FILE` benchmarks another model (e.g.
//! `benches/reference-gearbox-precalibration.toml`), `GEARVIB_BENCH_SKIP_ACCURACY=1` leaves out
//! the tight reference run (counts only, while tuning).

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::modal::cache::ModeCache;
use gearvib::model::Model;
use gearvib::simulate::{simulate, SimulationOptions};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // GEARVIB_BENCH_MODEL: another model file (relative to the repository root), e.g. the
    // pre-calibration reference gearbox that issue 13's baseline was measured on.
    let model_path = std::env::var("GEARVIB_BENCH_MODEL").unwrap_or_else(|_| "examples/reference-gearbox.toml".into());
    let model = Model::from_path(&root.join(&model_path)).expect("bench model");
    println!("model: {model_path}");
    let options = GearboxOptions {
        shaft_modes: None,
        housing_modes: None,
        cache: Some(ModeCache::new(ModeCache::default_dir())),
    };
    let (gearbox, state) = Gearbox::from_model(&model, &options).expect("condensed gearbox");
    let m = gearbox.size();
    let mut y = vec![0.0; 2 * m];
    y[..m].copy_from_slice(&state.x);
    for (i, v) in y[m..].iter_mut().enumerate() {
        *v = 1e-4 * ((i as f64) * 0.37).sin();
    }
    let mut dy = vec![0.0; 2 * m];
    let n = 20_000;
    // Warm-up, then timing.
    for k in 0..1000 {
        gearbox.rhs(1e-6 * k as f64, &y, &mut dy);
    }
    // Each figure is the best of 7 rounds: this is a shared 2-core machine, and the minimum is
    // the figure least disturbed by other work.
    let best = |f: &mut dyn FnMut(usize)| {
        (0..7)
            .map(|_| {
                let t0 = Instant::now();
                for k in 0..n / 4 {
                    f(k);
                }
                t0.elapsed().as_secs_f64() / (n / 4) as f64 * 1e6
            })
            .fold(f64::INFINITY, f64::min)
    };
    let rhs_us = best(&mut |k| {
        gearbox.rhs(black_box(1e-6 * k as f64), black_box(&y), &mut dy);
        black_box(&dy);
    });
    // The same function through the assembled dense operator (the textbook form of eq. 14).
    let dense_us = best(&mut |k| {
        gearbox.rhs_dense(black_box(1e-6 * k as f64), black_box(&y), &mut dy);
        black_box(&dy);
    });

    let a = Mat::<f64>::from_fn(m, m, |i, j| ((i * 7 + j * 3) % 11) as f64);
    let b = Mat::<f64>::from_fn(m, m, |i, j| ((i * 5 + j) % 13) as f64);
    let x = y[..m].to_vec();
    let v = y[m..].to_vec();
    let mut out = vec![0.0; m];
    let floor_us = best(&mut |_| {
        let mut o = MatMut::from_column_major_slice_mut(&mut out, m, 1);
        matmul(
            o.as_mut(),
            Accum::Replace,
            a.as_ref(),
            MatRef::from_column_major_slice(black_box(&x), m, 1),
            1.0,
            Par::Seq,
        );
        matmul(o.as_mut(), Accum::Add, b.as_ref(), MatRef::from_column_major_slice(black_box(&v), m, 1), 1.0, Par::Seq);
        black_box(&out);
    });
    let rollers: usize = gearbox.bearings.iter().map(|b| b.bearing.element_count()).sum();
    println!(
        "reference gearbox: m = {m}, {} meshes, {} bearings ({rollers} rolling elements)",
        gearbox.meshes.len(),
        gearbox.bearings.len()
    );
    println!("right-hand side (structured): {rhs_us:.2} µs per evaluation");
    println!("right-hand side through the dense K and D: {dense_us:.2} µs per evaluation");
    println!("two dense {m}×{m} matrix-vector products: {floor_us:.2} µs  (ratio {:.2})", rhs_us / floor_us);

    // Simulated seconds per wall-clock second: 0.03 s from the static state at the model's
    // operating point and tolerances, every switch located.
    let mut y0 = vec![0.0; 2 * m];
    y0[..m].copy_from_slice(&state.x);
    let options =
        SimulationOptions { t_end: 0.03, rtol: model.analysis.rtol, atol: model.analysis.atol, ..Default::default() };
    let t2 = Instant::now();
    let sim = simulate(&gearbox, &y0, &options);
    let wall = t2.elapsed().as_secs_f64();
    assert!(sim.error.is_none(), "{:?}", sim.error);
    println!(
        "simulation: {:.3} simulated s per wall s (0.03 s in {wall:.2} s: {} steps, {} RHS, {} mesh and {} bearing switches)",
        0.03 / wall,
        sim.steps,
        sim.rhs_evaluations,
        sim.mesh_switches,
        sim.bearing_switches
    );
    let attempts = sim.solver_stats.accepted + sim.solver_stats.rejected;
    let per_rhs = wall / sim.rhs_evaluations as f64 * 1e6;
    println!(
        "per simulated second: {:.0} k RHS; rejected step attempts {:.1} %; per RHS {per_rhs:.2} µs in all, of which integrator and events {:.2} µs",
        sim.rhs_evaluations as f64 / 0.03 / 1e3,
        100.0 * sim.solver_stats.rejected as f64 / attempts.max(1) as f64,
        per_rhs - rhs_us
    );
    let st = &sim.solver_stats;
    println!(
        "events: {} restarts, {} rejected first steps after them; {} retries cut at a predicted switch; {} dense outputs; {} graze searches, {} double sign changes found",
        st.restarts, st.restart_rejected, st.switch_cuts, st.dense_outputs, st.graze_searches, st.grazes_found
    );
    println!(
        "simulated s per wall s × dense mat-vec time: {:.2} (machine-independent figure of merit)",
        0.03 / wall * floor_us
    );

    if std::env::var_os("GEARVIB_BENCH_SKIP_ACCURACY").is_some() {
        return; // quick counts while tuning; the accuracy check is part of every reported run
    }
    // Accuracy at this tolerance: GD of every mesh on the output grid against a tight run
    // (rtol 1e-12, atol 1e-16), which locates the same switches (same counts checked).
    let tight = simulate(&gearbox, &y0, &SimulationOptions { rtol: 1e-12, atol: 1e-16, ..options });
    assert!(tight.error.is_none(), "{:?}", tight.error);
    let same_switches = tight.mesh_switches == sim.mesh_switches && tight.bearing_switches == sim.bearing_switches;
    let errors: Vec<String> = sim
        .gearing_deformation
        .iter()
        .zip(&tight.gearing_deformation)
        .zip(&gearbox.meshes)
        .map(|((a, b), mc)| {
            let e = a.iter().zip(b).fold(0.0f64, |w, (p, q)| w.max((p - q).abs()));
            format!("{} {e:.2e} m", mc.name)
        })
        .collect();
    println!(
        "accuracy: max |GD − GD(rtol 1e-12)| on the output grid: {} ({} switches as the tight run)",
        errors.join(", "),
        if same_switches { "the same" } else { "NOT the same" }
    );
}
