//! The linear limit (issue "Dynamics", Must show): zero backlash, constant mesh stiffness,
//! linear bearings and a small transmission error make the condensed gear drive linear, so after
//! the transient the simulated gearing deformation must be the steady-state response of the
//! linear condensed model, (K − Ω²I + iΩD) X = c (k̄ + iΩb) A, to 1e-4.

use faer::Mat;
use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::model::Model;
use gearvib::simulate::{simulate, ExtremumKind, SimulationOptions};

const MODEL: &str = r#"
name = "linear-pair"
[[material]]
name = "steel"
density = 7850.0
youngs_modulus = 2.1e11
poisson_ratio = 0.3
[[shaft]]
name = "pinion-shaft"
axis = [0.0, 0.0]
nodes = [0.0, 0.05, 0.10, 0.15, 0.20]
material = "steel"
damping = { modal_ratio = 0.05 }
[[shaft.section]]
from = 0
to = 4
outer_diameter = 0.04
[[shaft.gear]]
name = "pinion"
node = 2
teeth = 23
normal_module = 0.004
face_width = 0.03
bore_diameter = 0.04
[[shaft]]
name = "wheel-shaft"
axis = [0.15, 0.0]
nodes = [0.0, 0.05, 0.10, 0.15, 0.20]
material = "steel"
damping = { modal_ratio = 0.05 }
[[shaft.section]]
from = 0
to = 4
outer_diameter = 0.05
[[shaft.gear]]
name = "wheel"
node = 2
teeth = 52
normal_module = 0.004
face_width = 0.03
bore_diameter = 0.05
[[bearing]]
name = "B1"
inner = "pinion-shaft:0"
kind = "linear"
kxx = 2e8
kyy = 2e8
kzz = 1e8
[[bearing]]
name = "B2"
inner = "pinion-shaft:4"
kind = "linear"
kxx = 2e8
kyy = 2e8
[[bearing]]
name = "B3"
inner = "wheel-shaft:0"
kind = "linear"
kxx = 2e8
kyy = 2e8
kzz = 1e8
[[bearing]]
name = "B4"
inner = "wheel-shaft:4"
kind = "linear"
kxx = 2e8
kyy = 2e8
[[mesh]]
name = "G"
driving = "pinion"
driven = "wheel"
backlash = 0.0
mean_stiffness = 5e8
damping = 2e3
transmission_error = { amplitudes = [1e-7], phases = [0.3] }
[[coupling]]
name = "motor"
node = "pinion-shaft:0"
side = "drive"
torsional_stiffness = 2e4
[[coupling]]
name = "brake"
node = "wheel-shaft:4"
side = "brake"
torsional_stiffness = 4.5217391e4
[operating]
speed_rpm = 3000.0
load_twist = 0.005
[analysis]
modes = 20
"#;

#[test]
fn linear_limit_matches_the_frequency_response() {
    let model = Model::from_toml_str(MODEL, "linear-pair.toml").unwrap_or_else(|e| panic!("{e}"));
    let (gearbox, state) =
        Gearbox::from_model(&model, &GearboxOptions { shaft_modes: None, housing_modes: None, cache: None }).unwrap();
    let m = gearbox.size();
    let mesh = &gearbox.meshes[0];
    let period = mesh.mesh.period();
    let omega = 2.0 * std::f64::consts::PI / period;
    // Linear steady state: real form of (K − Ω²I + iΩD) X = (k̄ + iΩb) A c e^{iφ}.
    let (k_bar, b) = (mesh.mesh.mean_stiffness(), mesh.mesh.law().damping());
    let (amp, phase): (f64, f64) = (1e-7, 0.3);
    let mut c = vec![0.0; m];
    for (o, piece) in &mesh.row.pieces {
        c[*o..*o + piece.len()].copy_from_slice(piece);
    }
    let a = Mat::from_fn(2 * m, 2 * m, |i, j| {
        let (bi, bj) = (i / m, j / m);
        let (ii, jj) = (i % m, j % m);
        let k = gearbox.stiffness[(ii, jj)] - if ii == jj { omega * omega } else { 0.0 };
        let d = omega * gearbox.damping[(ii, jj)];
        match (bi, bj) {
            (0, 0) | (1, 1) => k,
            (0, 1) => -d,
            _ => d,
        }
    });
    // Forcing amplitude F = c (k̄ + iΩb) A e^{iφ} for Δ = Im(A e^{i(Ωt + φ)}).
    let (fr, fi) = {
        let (cr, ci) = (phase.cos(), phase.sin());
        let (zr, zi) = (k_bar * amp, omega * b * amp);
        (zr * cr - zi * ci, zr * ci + zi * cr)
    };
    let rhs = Mat::from_fn(2 * m, 1, |i, _| if i < m { c[i] * fr } else { c[i - m] * fi });
    let x = faer::linalg::solvers::Solve::solve(&a.partial_piv_lu(), &rhs);
    let (dr, di): (f64, f64) = ((0..m).map(|i| c[i] * x[(i, 0)]).sum(), (0..m).map(|i| c[i] * x[(m + i, 0)]).sum());
    // GD = d − Δ: complex amplitude G = c·X − A e^{iφ}; GD(t) = Im(G e^{iΩt}) = Re G sin + Im G cos.
    let (gr, gi) = (dr - amp * phase.cos(), di - amp * phase.sin());

    let mut y0 = vec![0.0; 2 * m];
    y0[..m].copy_from_slice(&state.x);
    let periods = 500.0;
    let options = SimulationOptions {
        t_end: periods * period,
        rtol: 1e-10,
        atol: 1e-16,
        points_per_mesh_period: 32,
        record_from: Some((periods - 20.0) * period),
        ..Default::default()
    };
    let sim = simulate(&gearbox, &y0, &options);
    assert!(sim.error.is_none(), "{:?}", sim.error);
    // Least-squares fit GD ≈ g₀ + s sin Ωt + q cos Ωt over the last 20 of 500 mesh periods
    // (0.42 s): every elastic mode has ζ = 5 %, so a mode at f has decayed by
    // exp(−2π·0.05·f·0.4), below 1e-5 for f > 90 Hz, and the lowest elastic modes here (torsion
    // against the couplings) lie far above; measured agreement 9e-13. The 1e-4 of the issue is
    // the acceptance bound.
    let gd = &sim.gearing_deformation[0];
    let start = sim.t.iter().position(|&t| t >= (periods - 20.0) * period).unwrap();
    let mut ata = [[0.0f64; 3]; 3];
    let mut atb = [0.0f64; 3];
    for i in start..sim.t.len() {
        let row = [1.0, (omega * sim.t[i]).sin(), (omega * sim.t[i]).cos()];
        for p in 0..3 {
            atb[p] += row[p] * gd[i];
            for q in 0..3 {
                ata[p][q] += row[p] * row[q];
            }
        }
    }
    let ata_m = Mat::from_fn(3, 3, |p, q| ata[p][q]);
    let fit = faer::linalg::solvers::Solve::solve(&ata_m.partial_piv_lu(), &Mat::from_fn(3, 1, |p, _| atb[p]));
    let (s, q) = (fit[(1, 0)], fit[(2, 0)]);
    let err = ((s - gr).powi(2) + (q - gi).powi(2)).sqrt() / (gr * gr + gi * gi).sqrt();
    eprintln!(
        "linear limit: simulated ({s:e}, {q:e}), frequency response ({gr:e}, {gi:e}), relative difference {err:e}"
    );
    assert!(err < 1e-4, "relative difference {err:e}");

    // The located extrema of the steady state (last 20 periods) are g₀ ± |G| of the frequency
    // response: one maximum and one minimum per period, independent of the output grid. Same
    // bound as above: the fitted mean g₀ carries the decayed transient (< 1e-5) and the
    // integration error (rtol 1e-10).
    let amplitude = (gr * gr + gi * gi).sqrt();
    let g0 = fit[(0, 0)];
    let extrema = &sim.extrema[0];
    let maxima: Vec<f64> = extrema.iter().filter(|e| e.kind == ExtremumKind::Maximum).map(|e| e.value).collect();
    let minima: Vec<f64> = extrema.iter().filter(|e| e.kind == ExtremumKind::Minimum).map(|e| e.value).collect();
    assert!((19..=21).contains(&maxima.len()) && (19..=21).contains(&minima.len()), "{extrema:?}");
    for (values, expected) in [(&maxima, g0 + amplitude), (&minima, g0 - amplitude)] {
        for v in values {
            assert!((v - expected).abs() < 1e-4 * amplitude, "extremum {v:e}, expected {expected:e}");
        }
    }
    // dGD/dt vanishes at each: GD there is stationary, so the samples around it are no larger.
    for e in extrema {
        let i = sim.t.partition_point(|&t| t < e.t);
        for j in [i.saturating_sub(1), i.min(sim.t.len() - 1)] {
            let sample = sim.gearing_deformation[0][j];
            match e.kind {
                ExtremumKind::Maximum => assert!(sample <= e.value + 1e-12 * amplitude),
                ExtremumKind::Minimum => assert!(sample >= e.value - 1e-12 * amplitude),
            }
        }
    }
}

/// The same drive across a speed range (issue 12): `gearvib::linear::response` — the linear
/// operator's steady state per harmonic, moved by `set_driving_speed` — against `simulate` at
/// each speed, for the gearing deformation GD and one node DOF (the pinion's uy, which the
/// mesh excites through its line of action). Below, at and above the lowest mesh-excited
/// resonances, with different TE phases relative to the response.
#[test]
fn the_frequency_response_matches_simulate_across_speeds() {
    use gearvib::linear::response::{frequency_response, row_value, te_amplitude, SourceKind};
    use gearvib::simulate::{Probe, ProbeQuantity};
    let model = Model::from_toml_str(MODEL, "linear-pair.toml").unwrap_or_else(|e| panic!("{e}"));
    let (base, state) =
        Gearbox::from_model(&model, &GearboxOptions { shaft_modes: None, housing_modes: None, cache: None }).unwrap();
    let m = base.size();
    // The pinion's node 2 uy as a row of V (block 0 is the pinion shaft).
    let subsystems = gearvib::subsystem::from_model::build_subsystems(&model);
    let dof = subsystems[0].dof_index(2, 1).unwrap();
    let block = &base.linear.blocks[0];
    let row = gearvib::condensed::CouplingRow {
        pieces: vec![(block.offset, (0..block.count()).map(|j| block.vectors[(dof, j)]).collect())],
    };
    let speeds = [1200.0, 2300.0, 3300.0, 4700.0];
    let responses = frequency_response(&base, &speeds).unwrap();
    let mut gearbox = base.clone();
    for (rpm, hs) in speeds.iter().zip(&responses) {
        assert_eq!(hs.len(), 1, "one source: the TE's first harmonic");
        let h = &hs[0];
        assert_eq!(h.kind, SourceKind::TransmissionError { mesh: 0, harmonic: 1 });
        gearbox.set_driving_speed(rpm * 2.0 * std::f64::consts::PI / 60.0).unwrap();
        let mesh = &gearbox.meshes[0];
        let (period, omega) = (mesh.mesh.period(), 2.0 * std::f64::consts::PI / mesh.mesh.period());
        assert!((h.frequency_hz * period - 1.0).abs() < 1e-12);
        // Complex amplitudes (q = Re(q̂ e^{iωt})) of GD = c·x − Δ and of the DOF.
        let gd = row_value(&mesh.row, &h.x) - te_amplitude(1e-7, 0.3);
        let uy = row_value(&row, &h.x);
        // The mesh force k̄ GD + b dGD/dt as reported.
        let force = faer::c64::new(mesh.mesh.mean_stiffness(), omega * mesh.mesh.law().damping()) * gd;
        assert!((h.mesh_forces[0] - force).norm() < 1e-12 * force.norm());

        // The simulation from the static state: the slowest elastic mode (ζ = 5 %) decays to
        // below 1e-5 within 0.4 s as in the test above; 0.45 s and a fit over the last 20 mesh
        // periods, at any of these speeds.
        let t_end = (0.45 / period).ceil() * period;
        let mut y0 = vec![0.0; 2 * m];
        y0[..m].copy_from_slice(&state.x);
        let options = SimulationOptions {
            t_end,
            rtol: 1e-10,
            atol: 1e-16,
            points_per_mesh_period: 32,
            record_from: Some(t_end - 20.0 * period),
            probes: vec![Probe { row: row.clone(), quantity: ProbeQuantity::Displacement }],
            ..Default::default()
        };
        let sim = simulate(&gearbox, &y0, &options);
        assert!(sim.error.is_none(), "{rpm} rpm: {:?}", sim.error);
        let start = sim.t.iter().position(|&t| t >= t_end - 20.0 * period).unwrap();
        // Least squares q ≈ q₀ + a cos ωt + b sin ωt: q̂ = a − i b.
        let fit = |q: &[f64]| {
            let mut ata = [[0.0f64; 3]; 3];
            let mut atb = [0.0f64; 3];
            for i in start..sim.t.len() {
                let r = [1.0, (omega * sim.t[i]).cos(), (omega * sim.t[i]).sin()];
                for p in 0..3 {
                    atb[p] += r[p] * q[i];
                    for s in 0..3 {
                        ata[p][s] += r[p] * r[s];
                    }
                }
            }
            let a = Mat::from_fn(3, 3, |p, s| ata[p][s]);
            let x = faer::linalg::solvers::Solve::solve(&a.partial_piv_lu(), &Mat::from_fn(3, 1, |p, _| atb[p]));
            faer::c64::new(x[(1, 0)], -x[(2, 0)])
        };
        let (gd_sim, uy_sim) = (fit(&sim.gearing_deformation[0]), fit(&sim.probe_values[0]));
        let (e_gd, e_uy) = ((gd_sim - gd).norm() / gd.norm(), (uy_sim - uy).norm() / uy.norm());
        eprintln!(
            "{rpm} rpm: |GD| = {:e} m, |uy| = {:e} m, relative differences {e_gd:e}, {e_uy:e}",
            gd.norm(),
            uy.norm()
        );
        // The bound of the one-speed test above (decayed transient < 1e-5, integration error at
        // rtol 1e-10 far below); the issue's acceptance bound is 1e-4. Measured 2e-13–1e-12.
        assert!(e_gd < 1e-4 && e_uy < 1e-4, "{rpm} rpm: GD {e_gd:e}, uy {e_uy:e}");
    }
}
