//! External harmonic excitation f_E(t) (`[[excitation]]`, seed eq. (1)): a force or torque
//! A cos(ω t + φ) on a node DOF enters the condensed model as its endpoint row of V. Checked
//! against closed forms: a mass on a spring reaches the textbook steady state, a shaft on
//! linear bearings the frequency response of its condensed linear model; an excitation by
//! order follows `Gearbox::set_driving_speed`; every form of the right-hand side adds the
//! same load, and the static state ignores it.

mod common;

use faer::Mat;
use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::condensed::CouplingRow;
use gearvib::model::Model;
use gearvib::simulate::{simulate, Probe, ProbeQuantity, SimulationOptions};
use std::f64::consts::PI;

fn condense(text: &str, label: &str) -> (Gearbox, gearvib::condensed::gearbox::StaticState) {
    let model = Model::from_toml_str(text, label).unwrap_or_else(|e| panic!("{e}"));
    Gearbox::from_model(&model, &GearboxOptions { shaft_modes: None, housing_modes: None, cache: None }).unwrap()
}

/// Least-squares fit of `values(t)` by `c₀ + Σ_k (p_k cos ω_k t + q_k sin ω_k t)`; returns the
/// (p_k, q_k).
fn fit(t: &[f64], values: &[f64], omegas: &[f64]) -> Vec<(f64, f64)> {
    let n = 1 + 2 * omegas.len();
    let basis = |t: f64| {
        let mut row = vec![1.0];
        for w in omegas {
            row.push((w * t).cos());
            row.push((w * t).sin());
        }
        row
    };
    let mut ata = Mat::<f64>::zeros(n, n);
    let mut atb = Mat::<f64>::zeros(n, 1);
    for (&ti, &v) in t.iter().zip(values) {
        let row = basis(ti);
        for p in 0..n {
            atb[(p, 0)] += row[p] * v;
            for q in 0..n {
                ata[(p, q)] += row[p] * row[q];
            }
        }
    }
    let c = faer::linalg::solvers::Solve::solve(&ata.partial_piv_lu(), &atb);
    (0..omegas.len()).map(|k| (c[(1 + 2 * k, 0)], c[(2 + 2 * k, 0)])).collect()
}

const SDOF: &str = r#"
name = "sdof"
[[body]]
name = "block"
position = [0.0, 0.0, 0.0]
mass = 2.0
inertia = [1.0, 1.0, 1.0]
[[spring]]
node = "block:0"
stiffness = [0.0, 0.0, 8e5, 0.0, 0.0, 0.0]
damping = [0.0, 0.0, 400.0, 0.0, 0.0, 0.0]
[[excitation]]
name = "shaker"
node = "block:0"
component = "uz"
amplitude = 50.0
phase = 0.7
frequency_hz = 80.0
[analysis]
modes = 6
"#;

#[test]
fn a_harmonic_force_drives_a_mass_on_a_spring_to_the_textbook_steady_state() {
    let (gearbox, state) = condense(SDOF, "sdof.toml");
    // The static state (16) ignores the zero-mean excitation: nothing else loads the block.
    assert!(state.x.iter().all(|&v| v == 0.0), "static state {:?}", state.x);
    let load = &gearbox.excitations[0];
    let (m, k, c, a, phase): (f64, f64, f64, f64, f64) = (2.0, 8e5, 400.0, 50.0, 0.7);
    let w = 2.0 * PI * 80.0;
    assert!((load.angular_frequency() - w).abs() < 1e-12 * w);
    // m ü + c u̇ + k u = A cos(ωt + φ): u = Re(U e^{iωt}), U = A e^{iφ} / (k − mω² + icω).
    let (dr, di) = (k - m * w * w, c * w);
    let den = dr * dr + di * di;
    let (fr, fi) = (a * phase.cos(), a * phase.sin());
    let (ur, ui) = ((fr * dr + fi * di) / den, (fi * dr - fr * di) / den);

    let size = gearbox.size();
    let options = SimulationOptions {
        t_end: 0.3,
        rtol: 1e-11,
        atol: 1e-16,
        points_per_mesh_period: 50,
        probes: vec![Probe { row: load.row.clone(), quantity: ProbeQuantity::Displacement }],
        ..Default::default()
    };
    let sim = simulate(&gearbox, &vec![0.0; 2 * size], &options);
    assert!(sim.error.is_none(), "{:?}", sim.error);
    // The free response decays as e^{−(c/2m) t} = e^{−100 t}: 1e-11 of its start after 0.25 s;
    // fit the last 50 ms (4 periods).
    let start = sim.t.iter().position(|&t| t >= 0.25).unwrap();
    let (p, q) = fit(&sim.t[start..], &sim.probe_values[0][start..], &[w])[0];
    // u = Re U cos ωt − Im U sin ωt.
    let err = ((p - ur).powi(2) + (q + ui).powi(2)).sqrt() / ur.hypot(ui);
    eprintln!("mass on a spring: |U| = {:e} m, simulated ({p:e}, {:e}), relative difference {err:e}", ur.hypot(ui), -q);
    // What is left of the transient (1e-11) and the integrator's error (rtol 1e-11 over 24
    // periods) are both ~1e-11 (measured 5e-12): 1e-9 is a wide margin above them, and a wrong
    // amplitude, phase or frequency would be off by O(1).
    assert!(err < 1e-9, "relative difference {err:e}");
}

/// A shaft on linear bearings at 3000 rpm (the pinion shaft of tests/linear_limit.rs, with the
/// motor coupling), with a lateral force of order 2 and a torque at a fixed 210 Hz on its gear
/// node.
const SHAFT: &str = r#"
name = "shaft-on-bearings"
[[material]]
name = "steel"
density = 7850.0
youngs_modulus = 2.1e11
poisson_ratio = 0.3
[[shaft]]
name = "rotor"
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
[[bearing]]
name = "B1"
inner = "rotor:0"
kind = "linear"
kxx = 2e8
kyy = 2e8
kzz = 1e8
[[bearing]]
name = "B2"
inner = "rotor:4"
kind = "linear"
kxx = 2e8
kyy = 2e8
[[coupling]]
name = "motor"
node = "rotor:0"
side = "drive"
torsional_stiffness = 2e4
[[excitation]]
name = "unbalance-like"
node = "rotor:2"
component = "uy"
amplitude = 100.0
phase = 0.3
order = 2.0
[[excitation]]
name = "torque"
node = "rotor:2"
component = "rz"
amplitude = 5.0
phase = -1.1
frequency_hz = 210.0
[operating]
speed_rpm = 3000.0
[analysis]
modes = 12
"#;

#[test]
fn a_shaft_reaches_the_frequency_response_of_its_condensed_model_after_a_speed_change() {
    let (mut gearbox, state) = condense(SHAFT, "shaft.toml");
    assert!(state.x.iter().all(|&v| v == 0.0));
    // Order 2 at 3000 rpm is 100 Hz; moved to 4200 rpm it is 140 Hz, as a model condensed at
    // 4200 rpm has it; the 210 Hz torque stays.
    assert!((gearbox.excitations[0].frequency_hz() - 100.0).abs() < 1e-12);
    gearbox.set_driving_speed(4200.0 * 2.0 * PI / 60.0).unwrap();
    let (direct, _) = condense(&SHAFT.replace("speed_rpm = 3000.0", "speed_rpm = 4200.0"), "shaft-4200.toml");
    for (a, b) in gearbox.excitations.iter().zip(&direct.excitations) {
        assert!((a.angular_frequency() - b.angular_frequency()).abs() < 1e-12 * b.angular_frequency());
    }
    let omegas = [2.0 * PI * 140.0, 2.0 * PI * 210.0];
    assert!((gearbox.excitations[0].angular_frequency() - omegas[0]).abs() < 1e-9);
    let m = gearbox.size();
    let lowest = gearbox.linear.blocks[0].eigenvalues[0].sqrt() / (2.0 * PI);
    assert!((lowest - 483.15).abs() < 0.01, "the decay estimate below assumes the 483 Hz mode: {lowest}");

    // Steady state of ẍ + (D + ω₀G) ẋ + K x = Σ_k r_k A_k cos(ω_k t + φ_k), per frequency:
    // (K − ω²I + iωD) X = r A e^{iφ} in real form.
    let response = |k: usize| -> (Vec<f64>, Vec<f64>) {
        let (w, e) = (omegas[k], &gearbox.excitations[k]);
        let a = Mat::from_fn(2 * m, 2 * m, |i, j| {
            let (ii, jj) = (i % m, j % m);
            let kk = gearbox.stiffness[(ii, jj)] - if ii == jj { w * w } else { 0.0 };
            let d = w * gearbox.damping[(ii, jj)];
            match (i / m, j / m) {
                (0, 0) | (1, 1) => kk,
                (0, 1) => -d,
                _ => d,
            }
        });
        let mut f = vec![0.0; m];
        for (o, piece) in &e.row.pieces {
            f[*o..*o + piece.len()].copy_from_slice(piece);
        }
        let rhs = Mat::from_fn(2 * m, 1, |i, _| {
            let s = if i < m { e.phase.cos() } else { e.phase.sin() };
            e.amplitude * f[i % m] * s
        });
        let x = faer::linalg::solvers::Solve::solve(&a.partial_piv_lu(), &rhs);
        ((0..m).map(|i| x[(i, 0)]).collect(), (0..m).map(|i| x[(m + i, 0)]).collect())
    };
    let xs = [response(0), response(1)];

    // Probes: the gear node's uy and rz (the excited DOFs) and its ux (moved only through the
    // gyroscopic coupling of the bending planes).
    let ux = {
        let block = &gearbox.linear.blocks[0];
        let model = Model::from_toml_str(SHAFT, "shaft.toml").unwrap();
        let dof = gearvib::subsystem::from_model::build_subsystems(&model)[0].dof_index(2, 0).unwrap();
        CouplingRow { pieces: vec![(block.offset, (0..block.count()).map(|j| block.vectors[(dof, j)]).collect())] }
    };
    let probes: Vec<CouplingRow> = vec![gearbox.excitations[0].row.clone(), gearbox.excitations[1].row.clone(), ux];
    let options = SimulationOptions {
        t_end: 0.5,
        rtol: 1e-11,
        atol: 1e-18,
        points_per_mesh_period: 20,
        probes: probes.iter().map(|r| Probe { row: r.clone(), quantity: ProbeQuantity::Displacement }).collect(),
        ..Default::default()
    };
    let sim = simulate(&gearbox, &vec![0.0; 2 * m], &options);
    assert!(sim.error.is_none(), "{:?}", sim.error);
    // Fit the last 1/7 s: 20 periods of 140 Hz and 30 of 210 Hz.
    let start = sim.t.iter().position(|&t| t >= 0.5 - 1.0 / 7.0).unwrap();
    for (p, probe) in probes.iter().enumerate() {
        let fitted = fit(&sim.t[start..], &sim.probe_values[p][start..], &omegas);
        for (k, (xr, xi)) in xs.iter().enumerate() {
            // Response Re(P X e^{iωt}) = (P·X_r) cos ωt − (P·X_i) sin ωt.
            let (pr, pi) = (probe.value(xr), probe.value(xi));
            let (fc, fs) = fitted[k];
            let size = pr.hypot(pi);
            let err = ((fc - pr).powi(2) + (fs + pi).powi(2)).sqrt();
            eprintln!("probe {p}, {:.0} Hz: frequency response {size:e}, difference {err:e}", omegas[k] / (2.0 * PI));
            // The slowest free mode (torsion, 483 Hz, ζ = 0.05) has decayed by e^{−152/s·0.36 s}
            // = 3e-24 when the fit starts; the integrator (rtol 1e-11, ~70 periods) leaves
            // ~1e-12 (measured 3e-14). 1e-9 of the probe's largest response (a frequency that
            // does not move a DOF, the torque's uy, has a response of round-off size) is far
            // above both and far below any wrong load, phase or frequency.
            let scale = xs.iter().map(|(r, i)| probe.value(r).hypot(probe.value(i))).fold(0.0, f64::max);
            assert!(err < 1e-9 * scale, "probe {p}, {:.0} Hz: difference {err:e} of {scale:e}", omegas[k] / (2.0 * PI));
        }
    }
}

/// A loaded 20/40 spur pair (the torsional fixture of tests/common) with a torque of the mesh
/// order on the pinion and a lateral force at a fixed frequency on the wheel.
fn gear_pair() -> String {
    format!(
        r#"{}
[[mesh]]
name = "G"
driving = "pinion"
driven = "wheel"
backlash = 20e-6
mean_stiffness = 2e8
damping = 500.0
[[coupling]]
name = "motor"
node = "pinion-shaft:0"
side = "drive"
torsional_stiffness = 800.0
[[coupling]]
name = "brake"
node = "wheel-shaft:0"
side = "brake"
torsional_stiffness = 1600.0
[[excitation]]
node = "pinion-shaft:0"
component = "rz"
amplitude = 3.0
phase = 0.4
order = 20.0
[[excitation]]
node = "wheel-shaft:1"
component = "ux"
amplitude = 40.0
frequency_hz = 333.0
[operating]
speed_rpm = 1500.0
load_twist = 0.02
[analysis]
modes = 6
"#,
        common::gear_pair("excited-pair", 20.0, 0.003, 2e-3, 16e-3, 1e9)
    )
}

/// Every form of the right-hand side adds the same load, `Σ_k Vᵀe_k A_k cos(ω_k t + φ_k)`: the
/// structured `rhs`, the branch-held `rhs_on_branch` the integrator calls and the dense
/// `rhs_dense`; the static state does not see it. On a loaded gear pair (a mesh in contact, two
/// excitations) and on the shaft (two excitations, no mesh).
#[test]
fn every_right_hand_side_adds_the_excitation_and_the_static_state_ignores_it() {
    let pair = Model::from_toml_str(&gear_pair(), "excited-pair.toml").unwrap_or_else(|e| panic!("{e}"));
    let shaft = Model::from_toml_str(SHAFT, "shaft.toml").unwrap();
    let options = GearboxOptions { shaft_modes: None, housing_modes: None, cache: None };
    for model in [pair, shaft] {
        let (gearbox, state) = Gearbox::from_model(&model, &options).unwrap();
        let mut bare_model = model.clone();
        bare_model.excitations.clear();
        let (bare, bare_state) = Gearbox::from_model(&bare_model, &options).unwrap();
        assert_eq!(state.x, bare_state.x, "{}: the static state must not see the excitation", model.name);
        let m = gearbox.size();
        let branch: Vec<_> = gearbox
            .meshes
            .iter()
            .map(|mc| {
                (
                    gearvib_coupling::mesh::Contact::from(gearvib_coupling::mesh::MeshRegime::Normal),
                    mc.mesh.stiffness().pairs_at(0.0),
                )
            })
            .collect();
        for k in 0..7 {
            let t = 3.7e-4 * k as f64;
            let mut y = common::at_rest(&state.x);
            for i in 0..m {
                y[m + i] = 1e-4 * ((i * 5 + k) as f64).sin();
            }
            // The load the excitations must add.
            let mut load = vec![0.0; m];
            for e in &gearbox.excitations {
                let f = e.amplitude * (e.angular_frequency() * t + e.phase).cos();
                for (o, piece) in &e.row.pieces {
                    for (j, c) in piece.iter().enumerate() {
                        load[o + j] += c * f;
                    }
                }
            }
            let scale = load.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            assert!(scale > 0.0);
            type Rhs = fn(
                &Gearbox,
                f64,
                &[f64],
                &mut [f64],
                &[(gearvib_coupling::mesh::Contact, gearvib_coupling::mesh::PairSet)],
                &[bool],
            );
            let forms: [(&str, Rhs); 3] = [
                ("rhs", |g, t, y, dy, _, _| g.rhs(t, y, dy)),
                ("rhs_on_branch", |g, t, y, dy, b, l| g.rhs_on_branch(t, y, dy, b, l)),
                ("rhs_dense", |g, t, y, dy, _, _| g.rhs_dense(t, y, dy)),
            ];
            for (name, form) in forms {
                let (mut with, mut without) = (vec![0.0; 2 * m], vec![0.0; 2 * m]);
                // Every rolling element on the side of contact it is on at y.
                let mut loaded = Vec::new();
                for b in &gearbox.bearings {
                    let mut d = vec![0.0; b.bearing.contact_count()];
                    b.bearing.deflections(t, &b.relative_displacement(&y[..m]), &mut d);
                    loaded.extend(d.iter().map(|&d| d > 0.0));
                }
                form(&gearbox, t, &y, &mut with, &branch, &loaded);
                form(&bare, t, &y, &mut without, &branch, &loaded);
                assert_eq!(with[..m], without[..m]);
                // The rest of the right-hand side is identical (the same model without the
                // excitations), so the difference is the load up to the rounding of adding it
                // to the other terms: their size times a few ulp.
                let rest = without[m..].iter().fold(0.0f64, |a, b| a.max(b.abs()));
                for i in 0..m {
                    let added = with[m + i] - without[m + i];
                    assert!(
                        (added - load[i]).abs() <= 1e-13 * (scale + rest),
                        "{} {name}, t = {t}: component {i} adds {added:e}, the load is {:e}",
                        model.name,
                        load[i]
                    );
                }
            }
        }
    }
}
