//! `[[unbalance]]` (issue 12): the linear unbalance response of a simple rotor — Friswell's
//! two-disc rotor (examples/friswell-5.9.1.toml) on damped isotropic bearings with an unbalance
//! on its first disc — against an independent computation from the same matrices (the rotor's
//! physical M, K, B, G, solved as a real 2n×2n system), and its time response in `simulate`.

use faer::{c64, Mat};
use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::condensed::CouplingRow;
use gearvib::linear::response::{frequency_response, row_value, SourceKind};
use gearvib::model::Model;
use gearvib::simulate::{simulate, Probe, ProbeQuantity, SimulationOptions};
use std::f64::consts::PI;
use std::path::Path;

/// m·e = 2e-4 kg m at disc 1 (node 2), phase 0.4 rad; bearing damping 400 N s/m; every one of the
/// 42 modes kept, so that the condensed model is the rotor itself, not an approximation of it.
fn model() -> Model {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/friswell-5.9.1.toml"))
        .unwrap()
        .replace("kyy = 1e6                 # N/m\n", "kyy = 1e6\ncxx = 400.0\ncyy = 400.0\n")
        + "\n[[unbalance]]\nname = \"disc-1\"\nnode = \"rotor:2\"\nmagnitude = 2e-4\nphase = 0.4\n\n[analysis]\nmodes = 42\n";
    Model::from_toml_str(&text, "friswell-unbalance.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn condense(model: &Model) -> Gearbox {
    Gearbox::from_model(model, &GearboxOptions { shaft_modes: None, housing_modes: None, cache: None }).unwrap().0
}

/// The rotor's node `node` DOF `c` as a row of the condensed coordinates.
fn row(model: &Model, gearbox: &Gearbox, node: usize, c: usize) -> CouplingRow {
    let s = &gearvib::subsystem::from_model::build_subsystems(model)[0];
    let dof = s.dof_index(node, c).unwrap();
    let b = &gearbox.linear.blocks[0];
    CouplingRow { pieces: vec![(b.offset, (0..b.count()).map(|j| b.vectors[(dof, j)]).collect())] }
}

#[test]
fn the_unbalance_response_is_the_physical_rotors_to_1e_6() {
    let model = model();
    assert!(model
        .bearings
        .iter()
        .all(|b| matches!(&b.model, gearvib::model::BearingModel::Linear(l) if l.cxx == 400.0)));
    let gearbox = condense(&model);
    let rotor = &gearvib::subsystem::from_model::build_subsystems(&model)[0];
    let n = rotor.dof_count();
    let speeds = [500.0, 1500.0, 2600.0, 4000.0, 7000.0];
    let responses = frequency_response(&gearbox, &speeds).unwrap();
    for (rpm, hs) in speeds.iter().zip(&responses) {
        assert_eq!(hs.len(), 1);
        assert_eq!(hs[0].kind, SourceKind::Unbalance { shaft: 0 });
        let w = rpm * 2.0 * PI / 60.0;
        // Independent: (K − ω²M) q_r − ω(B + ΩG) q_i = f_r, ω(B + ΩG) q_r + (K − ω²M) q_i = f_i
        // with the rotating force m e Ω² (cos(Ωt + φ), sin(Ωt + φ)) at node 2: f_x = F e^{iφ},
        // f_y = −i F e^{iφ} (q = Re(q̂ e^{iΩt})), Ω = ω for the driving shaft.
        let f = 2e-4 * w * w;
        let (ix, iy) = (rotor.dof_index(2, 0).unwrap(), rotor.dof_index(2, 1).unwrap());
        let mut rhs = Mat::<f64>::zeros(2 * n, 1);
        rhs[(ix, 0)] = f * 0.4f64.cos();
        rhs[(n + ix, 0)] = f * 0.4f64.sin();
        rhs[(iy, 0)] = f * 0.4f64.sin();
        rhs[(n + iy, 0)] = -f * 0.4f64.cos();
        let a = Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| {
            let (ii, jj) = (i % n, j % n);
            let k = rotor.stiffness[(ii, jj)] - w * w * rotor.mass[(ii, jj)];
            let d = w * (rotor.damping[(ii, jj)] + w * rotor.gyroscopic[(ii, jj)]);
            match (i < n, j < n) {
                (true, true) | (false, false) => k,
                (true, false) => -d,
                (false, true) => d,
            }
        });
        let q = faer::linalg::solvers::Solve::solve(&a.partial_piv_lu(), &rhs);
        for (node, c) in [(2, 0), (2, 1), (4, 0), (4, 1), (6, 1)] {
            let i = rotor.dof_index(node, c).unwrap();
            let exact = c64::new(q[(i, 0)], q[(n + i, 0)]);
            let mine = row_value(&row(&model, &gearbox, node, c), &hs[0].x);
            let err = (mine - exact).norm() / exact.norm();
            eprintln!(
                "{rpm} rpm node {node} {c}: |q| = {:e} m, arg = {:.6} rad, relative difference {err:e}",
                exact.norm(),
                exact.im.atan2(exact.re)
            );
            // Both solve the same equations, in modal and in physical coordinates: the
            // difference is the round-off of the eigenvectors (≲ 1e-10 relative for this
            // shaft, src/modal/eigen.rs) times the conditioning of the dynamic stiffness near
            // the lightly damped resonances; 1e-6 is the bound.
            assert!(err < 1e-6, "{rpm} rpm node {node} component {c}: {mine} vs {exact} ({err:e})");
        }
    }
}

/// `simulate` with the unbalance as a rotating force, started on the linear steady state
/// (x = Re X̂, ẋ = Re(iΩX̂) at t = 0), stays on it: a wrong sense, phase or magnitude of the
/// rotating force would start a transient of the size of the response itself.
#[test]
fn simulate_turns_the_unbalance_with_its_shaft() {
    let model = model();
    let gearbox = condense(&model);
    let m = gearbox.size();
    let rpm = model.operating.speed_rpm;
    let h = &frequency_response(&gearbox, &[rpm]).unwrap()[0][0];
    let w = rpm * 2.0 * PI / 60.0;
    let mut y0 = vec![0.0; 2 * m];
    for i in 0..m {
        y0[i] = h.x[i].re;
        y0[m + i] = -w * h.x[i].im;
    }
    let probes: Vec<Probe> = [(2, 0), (2, 1), (4, 1)]
        .iter()
        .map(|&(node, c)| Probe { row: row(&model, &gearbox, node, c), quantity: ProbeQuantity::Displacement })
        .collect();
    let options = SimulationOptions {
        t_end: 0.06,
        rtol: 1e-10,
        atol: 1e-16,
        points_per_mesh_period: 2,
        probes,
        ..Default::default()
    };
    let sim = simulate(&gearbox, &y0, &options);
    assert!(sim.error.is_none(), "{:?}", sim.error);
    // Without the unbalance the same start is a free vibration that leaves the steady state at
    // once: the comparison below can tell.
    let mut free = gearbox.clone();
    free.unbalances.clear();
    let unforced = simulate(&free, &y0, &options);
    let xhat = row_value(&row(&model, &gearbox, 2, 0), &h.x);
    let off = sim
        .t
        .iter()
        .zip(&unforced.probe_values[0])
        .fold(0.0f64, |a, (t, v)| a.max((v - (xhat.re * (w * t).cos() - xhat.im * (w * t).sin())).abs()));
    assert!(off > 0.1 * xhat.norm(), "unforced deviation {off:e}");
    for (p, &(node, c)) in [(2, 0), (2, 1), (4, 1)].iter().enumerate() {
        let xhat = row_value(&row(&model, &gearbox, node, c), &h.x);
        let mut worst: f64 = 0.0;
        for (t, v) in sim.t.iter().zip(&sim.probe_values[p]) {
            let exact = xhat.re * (w * t).cos() - xhat.im * (w * t).sin();
            worst = worst.max((v - exact).abs());
        }
        eprintln!("node {node} {c}: |x| = {:e} m, largest deviation over 4 turns {worst:e} m", xhat.norm());
        // The steady state is the solution: the difference is integration error (rtol 1e-10
        // over 4 turns) and the round-off of X̂ (1e-12); 1e-6 of the amplitude is far above
        // both and far below any error of the force (a wrong sense alone doubles it).
        assert!(worst < 1e-6 * xhat.norm(), "node {node} component {c}: {worst:e}");
    }
}
