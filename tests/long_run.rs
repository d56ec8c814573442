//! Long runs (issue "Dynamics", Must show): the reference gearbox at the paper's operating point
//! (2300 rpm, Δφ = 0.03 rad) runs 10⁴ mesh periods of G1 (11.3 s simulated) and stays
//! bounded — where the paper's own integration went unstable after 0.076 s. Measured 547 s on
//! the shared 2-core machine since the calibration (impacts in G1 and G2 throughout); sampled
//! once per mesh period.

mod common;

use gearvib::simulate::{simulate, SimulationOptions};

#[test]
fn reference_gearbox_runs_ten_thousand_mesh_periods_and_stays_bounded() {
    let (gearbox, state) = common::reference_gearbox();
    let model = common::reference_model();
    let period = gearbox.meshes[0].mesh.period();
    let options = SimulationOptions {
        t_end: 1e4 * period,
        rtol: model.analysis.rtol,
        atol: model.analysis.atol,
        points_per_mesh_period: 1,
        ..Default::default()
    };
    let start = std::time::Instant::now();
    let sim = simulate(&gearbox, &common::at_rest(&state.x), &options);
    let wall = start.elapsed().as_secs_f64();
    eprintln!(
        "10⁴ periods ({:.3} s) in {wall:.1} s: {} steps, {} mesh and {} bearing switches, error {:?}",
        options.t_end, sim.steps, sim.mesh_switches, sim.bearing_switches, sim.error
    );
    assert!(sim.error.is_none(), "{:?}", sim.failure_report(&gearbox));
    assert!((sim.final_time - options.t_end).abs() < 1e-12 * options.t_end);
    assert!(sim.t.len() >= 10_000);
    for (k, gd) in sim.gearing_deformation.iter().enumerate() {
        let (lo, hi) = gd.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let c = gearbox.meshes[k].mesh.law().backlash();
        eprintln!("mesh {k}: GD in [{:.3}, {:.3}] µm", lo * 1e6, hi * 1e6);
        // Bounded: within two backlashes of the flanks on either side. An unstable integration
        // leaves this band within a few periods (and then grows without limit).
        assert!(lo > -3.0 * c && hi < 2.0 * c, "mesh {k}: GD in [{lo:e}, {hi:e}] m");
    }
    // And it keeps doing what it does at this point since the calibration of the reference
    // gearbox (docs/reference-gearbox.md; the paper's Fig. 4 has interruption at this load):
    // G1 loses contact again and again to the end, and G2's free gear keeps striking its
    // flanks (the old model's G1 stayed in contact and its free gear came to rest in its gap
    // after ~20 ms).
    // (Located contact switches, not the once-per-period samples, which may miss a short loss.)
    let late_switches = |k: usize| sim.mesh_events.iter().filter(|e| e.1 == k && e.0 > 0.9 * options.t_end).count();
    assert!(late_switches(0) > 0, "G1 loses and regains contact in the last tenth");
    assert!(late_switches(1) > 0, "G2's free gear still strikes its flanks at the end");
}
