//! Energy conservation with backlash (issue "Dynamics", long runs: "for an undamped unforced
//! case with backlash the energy is conserved to 1e-6 relative over that run").
//!
//! The case: a spur gear pair (20/40 teeth) on two short shafts on linear bearings to the
//! ground, as in tests/kahraman_singh.rs, but with no damping anywhere (no shaft damping key,
//! mesh damping 0, linear bearings without damping), constant mesh stiffness, 20 µm backlash,
//! no transmission error and no torsional couplings (load_twist 0: no static load). Each shaft
//! keeps 4 modes (its rigid rotation, two lateral bearing modes and an axial one, up to
//! 1.55 kHz), so the gears' lateral motion takes part through the mesh row. The shafts turn at
//! 3000 rpm, so the gyroscopic term ω₀G is in the operator; it is skew and does no work.
//!
//! With M = I in condensed coordinates the motion ẍ = −K_s x − ω₀G ẋ − c F(GD), GD = c·x,
//! conserves
//!
//!   E = ½ẋᵀẋ + ½xᵀK_s x + V,   V = ½k̄ GD² (GD > 0) + ½k̄ (GD_b − c)² (GD_b ≥ c),
//!
//! with GD = c·x the front flanks' deformation and GD_b = c_b·x the back flanks' approach along
//! their own line of action (SPEC §5; −GD in pure torsion, so this is ½k̄ (GD + c)² there),
//! where K_s = K − k̄ c cᵀ is the operator's stiffness without the mesh (the gearbox holds the
//! mesh at k̄ in K and adds the law's remainder in the right-hand side), and dE/dt = −ω₀ẋᵀGẋ = 0.
//!
//! The gears start in the middle of the backlash (GD = −c/2, reached by turning the pinion's
//! rigid rotation alone, so the shafts are unstressed) with dGD/dt = 0.07 m/s along the mesh row
//! (ẋ₀ = v c/|c|², which also sets the gears moving laterally): they rattle — free flight,
//! impact on one flank, rebound, free flight, impact on the other — thousands of times.

mod common;

use faer::Mat;
use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::model::Model;
use gearvib::simulate::{simulate, SimulationOptions};
use std::f64::consts::PI;

const Z1: f64 = 20.0;
const MODULE: f64 = 0.003;
const J1: f64 = 2e-3;
const J2: f64 = 16e-3;
const K_MESH: f64 = 2e8;
const BACKLASH: f64 = 20e-6;
/// Bearing stiffness, N/m: lateral modes at 236 and 643 Hz, below the torsional 1.74 kHz.
const K_BEARING: f64 = 1e8;
/// Initial dGD/dt, m/s: a flight across the backlash takes c/v = 0.29 ms, about half a
/// torsional period, and an impact reaches v/ω_n ≈ 6 µm into the flank.
const RATE: f64 = 0.07;
/// Length of the run in periods of the gear pair's torsional natural frequency.
const PERIODS: f64 = 1e4;
/// The run is split into this many `simulate` calls, each continuing from the last final state,
/// to check E at intermediate points too.
const CHUNKS: usize = 10;

fn model() -> Model {
    let text = format!(
        r#"{}
[[mesh]]
name = "G"
driving = "pinion"
driven = "wheel"
backlash = {BACKLASH}
mean_stiffness = {K_MESH}
damping = 0.0
[operating]
driving_shaft = "pinion-shaft"
speed_rpm = 3000.0
[analysis]
modes = 4
"#,
        common::gear_pair("undamped-rattling-pair", Z1, MODULE, J1, J2, K_BEARING),
    );
    Model::from_toml_str(&text, "undamped-rattling-pair.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// The condensed pair with what the energy needs.
struct Case {
    gearbox: Gearbox,
    /// The mesh row c (GD = c·x without transmission error), dense.
    c: Vec<f64>,
    /// K_s = K − k̄ c cᵀ.
    ks: Mat<f64>,
    /// Index in x of each shaft's rigid rotation.
    rigid: Vec<usize>,
}

impl Case {
    fn new() -> Self {
        let opts = GearboxOptions { shaft_modes: None, housing_modes: None, cache: None };
        let (gearbox, state) = Gearbox::from_model(&model(), &opts).unwrap();
        let m = gearbox.size();
        assert_eq!(m, 8, "4 modes per shaft");
        // No load: the static state is x = 0 (gears touching, GD = 0, no force).
        assert!(gearbox.static_load.iter().all(|&f| f == 0.0), "{:?}", gearbox.static_load);
        assert!(state.x.iter().all(|&x| x == 0.0), "{:?}", state.x);
        let mc = &gearbox.meshes[0];
        let mut c = vec![0.0; m];
        for (o, piece) in &mc.row.pieces {
            c[*o..*o + piece.len()].copy_from_slice(piece);
        }
        let k_bar = mc.mesh.mean_stiffness();
        let ks = Mat::from_fn(m, m, |i, j| gearbox.stiffness[(i, j)] - k_bar * c[i] * c[j]);
        let rigid: Vec<usize> = gearbox
            .linear
            .blocks
            .iter()
            .map(|b| {
                let r: Vec<usize> = (0..b.count()).filter(|&j| b.eigenvalues[j] == 0.0).collect();
                assert_eq!(r.len(), 1, "{}: one rigid-body mode (the rotation)", b.name);
                b.offset + r[0]
            })
            .collect();
        Case { gearbox, c, ks, rigid }
    }

    fn size(&self) -> usize {
        self.gearbox.size()
    }

    /// ω_n² = k̄/m_e of the gears as rigid bodies on rigid supports: the mesh row on the rigid
    /// rotations is r_b/√J (J the gear and its shaft), so Σ c_r² = 1/m_e.
    fn torsional_omega(&self) -> f64 {
        let k_bar = self.gearbox.meshes[0].mesh.mean_stiffness();
        (k_bar * self.rigid.iter().map(|&r| self.c[r] * self.c[r]).sum::<f64>()).sqrt()
    }

    fn energy(&self, y: &[f64]) -> f64 {
        let m = self.size();
        let (x, v) = y.split_at(m);
        let mut e = 0.5 * v.iter().map(|a| a * a).sum::<f64>();
        for i in 0..m {
            for j in 0..m {
                e += 0.5 * x[i] * self.ks[(i, j)] * x[j];
            }
        }
        let mc = &self.gearbox.meshes[0];
        let (k_bar, c) = (mc.mesh.mean_stiffness(), mc.mesh.law().backlash());
        // Front flanks along c, back flanks along their own row c_b (SPEC §5): each stores
        // ½k̄·(penetration)² while in contact.
        let (gd, gd_b) = (mc.row.value(x), mc.back_row.value(x));
        let front = if gd > 0.0 { 0.5 * k_bar * gd * gd } else { 0.0 };
        let back = if gd_b >= c { 0.5 * k_bar * (gd_b - c).powi(2) } else { 0.0 };
        e + front + back
    }

    /// Middle of the backlash, rattling at dGD/dt = RATE.
    fn initial_state(&self) -> Vec<f64> {
        let m = self.size();
        let mc = &self.gearbox.meshes[0];
        let mut y = vec![0.0; 2 * m];
        let pinion = self.rigid[0];
        y[pinion] = -0.5 * mc.mesh.law().backlash() / self.c[pinion];
        let cc: f64 = self.c.iter().map(|a| a * a).sum();
        for i in 0..m {
            y[m + i] = RATE * self.c[i] / cc;
        }
        let (gd, rate) = mc.gearing_deformation(0.0, &y, m);
        assert!((gd + 0.5 * BACKLASH).abs() < 1e-12 * BACKLASH && (rate - RATE).abs() < 1e-12 * RATE);
        y
    }
}

/// What one long run saw.
struct Run {
    /// max |E − E₀|/E₀ over the chunk ends.
    drift: f64,
    /// Located switches of GD = 0 and of GD = −c.
    switches: [usize; 2],
    /// Sampled GD range.
    gd: (f64, f64),
    steps: u64,
    seconds: f64,
}

fn run(case: &Case, rtol: f64, atol: f64) -> Run {
    let mut y = case.initial_state();
    let e0 = case.energy(&y);
    let t_end = PERIODS * 2.0 * PI / case.torsional_omega();
    // `simulate` starts every call at t = 0; harmless here, the system is autonomous (constant
    // stiffness, no transmission error).
    let options =
        SimulationOptions { t_end: t_end / CHUNKS as f64, rtol, atol, points_per_mesh_period: 4, ..Default::default() };
    let start = std::time::Instant::now();
    let mut r = Run { drift: 0.0, switches: [0; 2], gd: (f64::INFINITY, f64::NEG_INFINITY), steps: 0, seconds: 0.0 };
    for _ in 0..CHUNKS {
        let sim = simulate(&case.gearbox, &y, &options);
        assert!(sim.error.is_none(), "rtol {rtol:e}: {:?}", sim.error);
        y = sim.final_state;
        r.drift = r.drift.max(((case.energy(&y) - e0) / e0).abs());
        for &(_, _, f) in &sim.mesh_events {
            r.switches[f] += 1;
        }
        for &g in &sim.gearing_deformation[0] {
            r.gd = (r.gd.0.min(g), r.gd.1.max(g));
        }
        r.steps += sim.steps;
    }
    r.seconds = start.elapsed().as_secs_f64();
    eprintln!(
        "rtol {rtol:e}, atol {atol:e}: max |E − E₀|/E₀ = {:.3e} over {PERIODS} periods ({t_end:.3} s), \
         switches GD = 0: {}, GD = −c: {}, GD in [{:.3}, {:.3}] µm, {} steps, {:.2} s",
        r.drift,
        r.switches[0],
        r.switches[1],
        r.gd.0 * 1e6,
        r.gd.1 * 1e6,
        r.steps,
        r.seconds
    );
    r
}

/// The premises of the energy above: no static load, no damping (the operator's D + ω₀G is
/// skew), constant stiffness and no transmission error, and K − k̄ccᵀ is the shafts' own Λ
/// (the mesh is the only coupling), with zero on each rigid rotation.
#[test]
fn the_undamped_pair_is_conservative_and_its_stiffness_splits_into_shafts_and_mesh() {
    let case = Case::new();
    let m = case.size();
    let g = &case.gearbox;
    let mc = &g.meshes[0];
    assert_eq!(mc.mesh.law().damping(), 0.0);
    assert_eq!(mc.mesh.next_jump_after(0.0), f64::INFINITY, "constant mesh stiffness");
    for t in [0.0, 0.3e-3, 1.7e-3] {
        assert_eq!(mc.mesh.transmission_error().value_and_rate(t), (0.0, 0.0));
    }
    // D + ω₀G: the symmetric part is round-off of VᵀGV (measured 2e-30 against 1.1e3), the
    // skew part is the gyroscopic coupling of the tilts at 3000 rpm.
    let d = &g.damping;
    let (mut sym, mut skew) = (0.0f64, 0.0f64);
    for i in 0..m {
        for j in 0..m {
            sym = sym.max((d[(i, j)] + d[(j, i)]).abs());
            skew = skew.max((d[(i, j)] - d[(j, i)]).abs());
        }
    }
    eprintln!("D + ω₀G: symmetric part {sym:e}, skew part {skew:e}");
    assert!(skew > 0.0 && sym <= 1e-12 * skew, "symmetric {sym:e}, skew {skew:e}");
    // K_s = Λ: k̄ c cᵀ entries are up to k̄|c|² = 1.4e8, so round-off of 1e-15 of that.
    let scale = mc.mesh.mean_stiffness() * case.c.iter().map(|a| a * a).sum::<f64>();
    let lambda: Vec<f64> = g.linear.blocks.iter().flat_map(|b| b.eigenvalues.iter().copied()).collect();
    for i in 0..m {
        for j in 0..m {
            let expected = if i == j { lambda[i] } else { 0.0 };
            assert!((case.ks[(i, j)] - expected).abs() <= 1e-14 * scale, "K_s[{i},{j}] = {:e}", case.ks[(i, j)]);
        }
    }
    for &r in &case.rigid {
        assert_eq!(lambda[r], 0.0);
        assert!(case.c[r].abs() > 0.1, "the mesh turns each rigid rotation");
    }
    // The lateral modes take part in the mesh row.
    let lateral: f64 = (0..m).filter(|i| !case.rigid.contains(i)).map(|i| case.c[i] * case.c[i]).sum();
    assert!(lateral > 0.05, "lateral share of |c|²: {lateral}");
}

/// 10⁴ periods of the pair's torsional natural frequency f_n = ω_n/2π = 1.74 kHz (ω_n² = k̄/m_e,
/// see [`Case::torsional_omega`]; 5.76 s, about 5 periods per rattle cycle of flight, impact,
/// flight, impact), E checked at the end of each of 10 chunks.
///
/// Measured max |E − E₀|/E₀ (atol 1e-18, i.e. pure relative control: x ~ 1e-5 m·√kg,
/// ẋ ~ 0.1 m·√kg/s):
///
/// | rtol  | drift   | steps   | switches (GD = 0, GD = −c) |
/// |-------|---------|---------|----------------------------|
/// | 1e-8  | 1.2e-5  | 63 000  | 4614, 4542                 |
/// | 1e-9  | 1.4e-6  | 82 000  | 4740, 4750                 |
/// | 1e-10 | 9.9e-8  | 105 000 | 4454, 4480                 |
/// | 1e-11 | 7.1e-9  | 136 000 | 4280, 4258                 |
/// | 1e-12 | 7.5e-10 | 176 000 | 4062, 4052                 |
/// | 1e-13 | 1.6e-10 | 244 000 | 5144, 5090                 |
/// | 1e-14 | 1.1e-11 | 310 000 | 4556, 4502                 |
///
/// The drift is ≈ 1000 × rtol: DOP853's local error, accumulated over ~10⁵ steps (it is
/// proportional to the tolerance, so it is the integrator's, not the model's). The
/// requirement 1e-6 holds from rtol 1e-10 on. The test runs at rtol 1e-12 (0.3–0.6 s) and asserts
/// 1e-8: the trajectory is chaotic (the switch counts change with the tolerance), and over
/// perturbed runs (atol 1e-14 … 0, v = 0.05 … 0.1 m/s) the drift at rtol 1e-12 ranged
/// 2.6e-10 … 2.3e-9, so 1e-8 has a margin of 4. It is still tight: mesh damping of 0.01 N s/m
/// (ζ ≈ 3e-7) gives 9e-3, and integrating the same case without event location (the law
/// evaluated per stage, steps straddling the contact switches, at 2.5 times the cost) gives
/// 3e-8 … 6e-7 at rtol 1e-12 (atol 1e-16 … 0). The elastic force is continuous at both
/// switches, so E is insensitive to the switch timing at first order — a systematic late
/// location by δt changes E by ½k̄(v δt)² at an entry and takes it back at the exit;
/// tests/simulate.rs checks the located times themselves.
///
/// The run at rtol 1e-10 checks the requirement itself at a cheaper tolerance, and that the
/// drift falls with the tolerance (a damping or forcing term left in the model would give a
/// drift that does not).
#[test]
fn energy_is_conserved_while_the_gears_rattle_for_ten_thousand_periods() {
    let case = Case::new();
    let fine = run(&case, 1e-12, 1e-18);
    // About one rattle cycle per 5 periods: ≈ 2000 impacts on each flank, each a pair of
    // switches of its function (contact made, contact lost), 4000–5100 measured per function.
    for (f, &n) in fine.switches.iter().enumerate() {
        assert!(n > 2000, "switching function {f}: only {n} switches");
    }
    assert!(fine.gd.0 < -BACKLASH && fine.gd.1 > 0.0, "both flanks met: {:?}", fine.gd);
    assert!(fine.drift < 1e-8, "energy drift {:e} at rtol 1e-12", fine.drift);
    let coarse = run(&case, 1e-10, 1e-18);
    assert!(coarse.drift < 1e-6, "energy drift {:e} at rtol 1e-10", coarse.drift);
    assert!(coarse.drift > 10.0 * fine.drift, "drift {:e} at 1e-10, {:e} at 1e-12", coarse.drift, fine.drift);
}
