//! The generic analysis layer on a gearbox (src/analysis/gearbox.rs): the Kahraman–Singh gear
//! pair with backlash (as in tests/kahraman_singh.rs) in a regime with tooth separation, where
//! the monodromy matrix from the variational equations with saltation must match finite
//! differences of the period map — with the gearbox's finite-difference Jacobian on the
//! current branch and its time-dependent switching functions (GD includes the transmission
//! error, so ∂h/∂t ≠ 0 in the saltation's denominator).

mod common;

use gearvib::analysis::{period_map, DMat, ForcedSystem, Propagator};
use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::model::Model;
use gearvib::simulate::GearboxSystem;
use gearvib_ode::Options;
use std::f64::consts::PI;

use common::ks_pair::{Variant, Z1};

/// The gear pair of tests/kahraman_singh.rs (tests/common/ks_pair.rs) at mesh frequency Ω̄ ω_n
/// and forcing F_a.
fn model(omega_bar: f64, fa: f64, damping_mode: &str) -> Model {
    model_with_supports(omega_bar, fa, damping_mode, 0.0)
}

/// With damping ratio `support_zeta` of the motor and brake springs (0: undamped).
fn model_with_supports(omega_bar: f64, fa: f64, damping_mode: &str, support_zeta: f64) -> Model {
    let variant = Variant { damping_mode: Some(damping_mode), support_zeta: Some(support_zeta), analysis: "" };
    let (text, _) = common::ks_pair::text(omega_bar, fa, variant);
    Model::from_toml_str(&text, "kahraman-singh.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// With the mesh damping acting only in contact the mesh force jumps by b·dGD/dt where the
/// teeth separate and the saltation matters; with the paper's damping acting always the force
/// is continuous there, f⁺ = f⁻, and the saltation must reduce to the identity.
#[test]
fn gearbox_monodromy_with_saltation_matches_finite_differences_through_tooth_separation() {
    check_monodromy("contact", true);
    check_monodromy("always", false);
}

fn check_monodromy(damping_mode: &str, jumps: bool) {
    let opts = GearboxOptions { shaft_modes: None, housing_modes: None, cache: None };
    // F_a = 0.15 near Ω̄ = 0.8: the large branch with tooth separation every mesh period.
    let (gearbox, _) = Gearbox::from_model(&model(0.8, 0.15, damping_mode), &opts).unwrap();
    let (t0, y0) = {
        let s = GearboxSystem::new(&gearbox, 0.0, &[0.0; 4]);
        s.start()
    };
    let mut sys = GearboxSystem::new(&gearbox, t0, &y0);
    let t = sys.period().unwrap();
    let o = Options::default().with_tol(1e-12, 1e-18);
    let (x0, _) = period_map(&mut sys, &o, t0, &y0, 150.0 * t, false).unwrap();
    let t1 = t0 + 150.0 * t;
    let n = x0.len();
    let duration = 2.0 * t;
    let mut prop = Propagator::new(&sys, n, o.clone()).unwrap();
    prop.start(&mut sys, t1, &x0, &DMat::identity(n).data).unwrap();
    prop.advance(&mut sys, t1 + duration).unwrap();
    let m = DMat { rows: n, cols: n, data: prop.tangent().to_vec() };
    println!("state {x0:?}, {:?}", prop.stats);
    assert!(prop.stats.switches >= 2, "the teeth must separate and close again: {:?}", prop.stats);
    let mut bare = Propagator::new(&sys, n, o.clone()).unwrap();
    bare.saltation = false;
    bare.start(&mut sys, t1, &x0, &DMat::identity(n).data).unwrap();
    bare.advance(&mut sys, t1 + duration).unwrap();
    let mb = DMat { rows: n, cols: n, data: bare.tangent().to_vec() };
    // Central differences with a step relative to each component's own scale (displacements
    // and velocities differ by ω_n ≈ 1e4).
    let fd = |rel: f64, sys: &mut GearboxSystem| -> DMat {
        let mut f = DMat::zeros(n, n);
        let half = n / 2;
        for j in 0..n {
            let block = if j < half { &x0[..half] } else { &x0[half..] };
            let h = rel * block.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let mut xp = x0.clone();
            let mut xm = x0.clone();
            xp[j] += h;
            xm[j] -= h;
            let (yp, _) = period_map(sys, &o, t1, &xp, duration, false).unwrap();
            let (ym, _) = period_map(sys, &o, t1, &xm, duration, false).unwrap();
            for i in 0..n {
                f.set(i, j, (yp[i] - ym[i]) / (2.0 * h));
            }
        }
        f
    };
    let f1 = fd(1e-5, &mut sys);
    let f2 = fd(1e-4, &mut sys);
    // Compare column by column in the norm of the column's block structure: entries map
    // displacements to velocities and back, so relative errors are per block of M.
    let half = n / 2;
    let block_err = |a: &DMat, b: &DMat| -> f64 {
        let mut worst = 0.0f64;
        for (ri, ci) in [(0..half, 0..half), (0..half, half..n), (half..n, 0..half), (half..n, half..n)] {
            let scale = ri
                .clone()
                .flat_map(|i| ci.clone().map(move |j| (i, j)))
                .fold(0.0f64, |s, (i, j)| s.max(b.get(i, j).abs()));
            for i in ri.clone() {
                for j in ci.clone() {
                    worst = worst.max((a.get(i, j) - b.get(i, j)).abs() / scale);
                }
            }
        }
        worst
    };
    println!(
        "damping {damping_mode}: FD steps agree to {:e}, M vs FD {:e}, without saltation {:e}",
        block_err(&f1, &f2),
        block_err(&m, &f1),
        block_err(&mb, &f1)
    );
    // The two FD steps agree to ~1e-7 (truncation and integration error both below that).
    assert!(block_err(&f1, &f2) < 1e-5);
    assert!(block_err(&m, &f1) < 1e-5, "{m:?} vs {f1:?}");
    if jumps {
        assert!(block_err(&mb, &f1) > 1e-2, "saltation should matter: {mb:?}");
    } else {
        assert!(block_err(&mb, &m) < 1e-6, "continuous force: S = I, {mb:?} vs {m:?}");
    }
}

/// The gearbox family puts each value into a fresh copy of the base drive: at a new speed
/// the excitation period is that of the new mesh frequency, the base stays as it was, and a
/// parameter that needs a new condensation is refused with a message saying so.
#[test]
fn gearbox_family_applies_the_parameter_to_a_fresh_copy() {
    use gearvib::analysis::gearbox::GearboxFamily;
    use gearvib::analysis::Family;
    use gearvib::sweep::parameter::Parameter;
    let opts = GearboxOptions { shaft_modes: None, housing_modes: None, cache: None };
    let (gearbox, _) = Gearbox::from_model(&model_with_supports(0.9, 0.15, "always", 0.1), &opts).unwrap();
    let base_period = gearbox.meshes[0].mesh.period();
    let rpm0 = gearbox.omega0.abs() * 60.0 / (2.0 * PI);
    // Mesh period = 60 / (rpm · z₁).
    assert!((base_period - 60.0 / (rpm0 * Z1)).abs() < 1e-12 * base_period);
    let mut fam = GearboxFamily::new(gearbox, Parameter::Rpm, 1.0).unwrap();
    for rpm in [0.8 * rpm0, 1.1 * rpm0, 0.8 * rpm0] {
        let t = fam.at(rpm).unwrap().period().unwrap();
        assert!((t - 60.0 / (rpm * Z1)).abs() < 1e-12 * t, "{t} at {rpm} rpm");
    }
    let (gearbox, _) = Gearbox::from_model(&model(0.9, 0.15, "always"), &opts).unwrap();
    let e = GearboxFamily::new(gearbox, Parameter::Key("mesh.G.backlash".into()), 1.0).err().unwrap();
    assert!(e.to_string().contains("new condensation"), "{e}");
}
