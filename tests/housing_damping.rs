//! Housing damping (issue 12, "Housing damping"): the housing's `damping` key in its retained
//! modes (modal ratios, Rayleigh) and the supports' dampers, checked on a small generated
//! housing alone (no couplings, so the coupled drive's modes are the housing's own and the
//! damping ratios from the complex eigenproblem of `LinearDrive` are the housing's) against
//! the closed forms, against `VᵀCV` formed here from the mode shapes, and against the
//! reduction cache (damping is not in its key, and never stale).

use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::housing::from_model::build_housing;
use gearvib::linear::LinearDrive;
use gearvib::modal::cache::{CacheOutcome, ModeCache};
use gearvib::model::Model;
use std::f64::consts::PI;
use std::path::PathBuf;

/// A cast-iron box of 0.2 × 0.18 × 0.16 m with 20 mm walls and 40 mm elements (≈ 1 000 DOF),
/// on the generator's four feet, 12 modes kept (395 Hz … 4.9 kHz); `extra` is appended to the
/// `[housing]` table (damping, supports).
fn housing_alone(extra: &str) -> Model {
    let text = format!(
        r#"
name = "housing-alone"

[[material]]
name = "iron"
density = 7200.0
youngs_modulus = 1.1e11
poisson_ratio = 0.26

[housing]
generated = {{ length = 0.16, width = 0.2, height = 0.18, wall_thickness = 0.02, element_size = 0.04, material = "iron" }}
modes = 12
{extra}
"#
    );
    Model::from_toml_str(&text, "<housing-alone>").unwrap_or_else(|e| panic!("{e}"))
}

fn condense(model: &Model) -> Gearbox {
    Gearbox::from_model(model, &GearboxOptions { shaft_modes: None, housing_modes: None, cache: None }).unwrap().0
}

/// ω_k (rad/s) and ζ_k of the damped modes, in ascending order of frequency.
fn damped(model: &Model) -> Vec<(f64, f64)> {
    let gearbox = condense(model);
    let drive = LinearDrive::new(model, &gearbox).unwrap();
    drive.damped_modes(0.0).unwrap().iter().map(|m| (2.0 * PI * m.frequency_hz, m.damping_ratio)).collect()
}

/// The undamped frequencies of the housing, rad/s (its retained modes: √λ_k).
fn undamped(model: &Model) -> Vec<f64> {
    let gearbox = condense(model);
    gearbox.linear.blocks[0].eigenvalues.iter().map(|l| l.sqrt()).collect()
}

/// Modal ratios: each uncoupled housing mode is a 1-DOF oscillator ẍ + 2ζω ẋ + ω² x, whose
/// root −ζω ± iω√(1 − ζ²) gives back exactly ζ and ω. The 24 × 24 state-space eigenproblem
/// is solved to round-off (~1e-14 relative); 1e-10 is far above that and far below any error
/// (a missing factor 2 or ω instead of ω² moves ζ by ≥ 50 %). The list form gives mode k its
/// own ratio and the last ratio to all further modes.
#[test]
fn modal_ratios_give_each_housing_mode_its_ratio() {
    let omega = undamped(&housing_alone(""));
    let modes = damped(&housing_alone("damping = { modal_ratio = 0.03 }"));
    assert_eq!(modes.len(), omega.len());
    for (k, ((w, zeta), w0)) in modes.iter().zip(&omega).enumerate() {
        assert!((zeta - 0.03).abs() < 1e-10, "mode {k}: ζ = {zeta}");
        assert!((w / w0 - 1.0).abs() < 1e-10, "mode {k}: |λ| = {w}, ω = {w0}");
    }
    let ratios = [0.01, 0.05, 0.002];
    let modes = damped(&housing_alone("damping = { modal_ratios = [0.01, 0.05, 0.002] }"));
    for (k, (_, zeta)) in modes.iter().enumerate() {
        let expected = ratios[k.min(2)];
        assert!((zeta / expected - 1.0).abs() < 1e-9, "mode {k}: ζ = {zeta}, expected {expected}");
    }
}

/// Rayleigh damping B = αM + βK is diagonal in the mass-normalised modes, α + βω_k², so each
/// mode has ζ_k = (α/ω_k + βω_k)/2. α = 60 1/s and β = 2e-6 s give ζ from 1.3 % (mode 1:
/// 1.2 % + 0.25 %) to 3.1 % (mode 12: 0.1 % + 3.1 %), both terms visible; the tolerance as
/// above, relative.
#[test]
fn rayleigh_damping_gives_each_housing_mode_its_proportional_ratio() {
    let (alpha, beta) = (60.0, 2e-6);
    let omega = undamped(&housing_alone(""));
    let modes = damped(&housing_alone(&format!("damping = {{ alpha = {alpha}, beta = {beta} }}")));
    for (k, ((_, zeta), w)) in modes.iter().zip(&omega).enumerate() {
        let expected = 0.5 * (alpha / w + beta * w);
        assert!((zeta / expected - 1.0).abs() < 1e-9, "mode {k}: ζ = {zeta}, (α/ω + βω)/2 = {expected}");
    }
    // Both terms matter: the lowest mode is mostly α, the highest mostly β.
    assert!(alpha / omega[0] > 2.0 * beta * omega[0] && beta * omega[11] > 2.0 * alpha / omega[11]);
}

/// A support dashpot c on one DOF d of a housing node: the housing block of the condensed
/// damping is c v vᵀ with v = (V_d1 … V_dm) the row of the mode shapes at d — formed here
/// from the block's mass-normalised shapes and the node table of the housing built on its own.
/// A dashpot adds no stiffness, so the modes are those without it (bit for bit: K and M are
/// the same matrices). Each mode's ζ is, to first order in c, c V_dk²/(2ω_k)
/// (Rayleigh quotient of the damping); with c = 50 N s/m the ratios are ≤ 2e-4 and the
/// second-order terms, of order ζ·2ω_k·ζ_jk/|ω_j − ω_k| relative to the first-order one, stay
/// below 1e-3 even for the closest pair (4.48/4.50 kHz; measured: 2.5e-5 at most); 1e-3
/// still catches a dashpot on the wrong DOF or node (V_dk changes by far more).
#[test]
fn a_support_dashpot_adds_its_projection_to_the_housing_damping() {
    let c = 50.0;
    let plain = housing_alone("");
    let model = housing_alone(&format!("[[housing.support]]\nnode = 5\ndamping = [0.0, {c}, 0.0, 0.0, 0.0, 0.0]\n"));
    let housing = build_housing(&model).unwrap().unwrap();
    let d = housing.nodes.iter().find(|n| n.id == 5).unwrap().dofs[1].unwrap();
    let (g0, g) = (condense(&plain), condense(&model));
    let block = &g.linear.blocks[0];
    assert_eq!(block.eigenvalues, g0.linear.blocks[0].eigenvalues, "a dashpot changes no mode");
    let m = block.count();
    let v: Vec<f64> = (0..m).map(|k| block.vectors[(d, k)]).collect();
    let scale = c * v.iter().map(|x| x * x).sum::<f64>();
    for i in 0..m {
        for j in 0..m {
            let expected = c * v[i] * v[j];
            // The projection VᵀCV of a one-entry C is that outer product up to round-off of
            // the sparse product (one non-zero per row: exact) and of faer's dense product.
            assert!(
                (g.linear.damping[(i, j)] - expected).abs() < 1e-12 * scale,
                "D[{i},{j}] = {}, c v_i v_j = {expected}",
                g.linear.damping[(i, j)]
            );
        }
    }
    let drive = LinearDrive::new(&model, &g).unwrap();
    let modes = drive.damped_modes(0.0).unwrap();
    let omega: Vec<f64> = block.eigenvalues.iter().map(|l| l.sqrt()).collect();
    let (mut strongest, mut worst) = (0.0f64, 0.0f64);
    for (k, mode) in modes.iter().enumerate() {
        let first_order = c * v[k] * v[k] / (2.0 * omega[k]);
        strongest = strongest.max(first_order);
        worst = worst.max((mode.damping_ratio - first_order).abs() / first_order.max(1e-300));
        assert!(
            (mode.damping_ratio - first_order).abs() <= 1e-3 * first_order + 1e-12,
            "mode {k}: ζ = {}, c V_dk²/(2ω_k) = {first_order}",
            mode.damping_ratio
        );
    }
    eprintln!("dashpot: largest ζ {strongest:e}, largest relative deviation from first order {worst:e}");
    assert!(strongest > 1e-6, "the dashpot damps some mode visibly ({strongest})");

    // The housing block is dense now (the dashpot couples the modes): the structured
    // right-hand side keeps it as a dense block and agrees with the assembled operator.
    let n = g.size();
    let y: Vec<f64> = (0..2 * n).map(|i| 1e-6 * ((i as f64) * 0.37).sin()).collect();
    let (mut fast, mut dense) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
    g.rhs(0.0, &y, &mut fast);
    g.rhs_dense(0.0, &y, &mut dense);
    let big = dense.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    for (i, (a, b)) in fast.iter().zip(&dense).enumerate() {
        // Sums of up to 12 terms in another order: round-off ~1e-15 of the largest term.
        assert!((a - b).abs() < 1e-12 * big, "dy[{i}]: {a} vs {b}");
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The reduced-basis cache is keyed by K, M and the solver settings: housing damping and the
/// supports' dampers change neither, so they reuse the cached modes, and since the cache holds
/// only modes (the damping is projected after every load), the damping applied is the
/// model's, never a cached one. A support *stiffness* changes K and so the key.
#[test]
fn damping_reuses_the_cached_basis_and_is_never_stale() {
    let cache = ModeCache::new(scratch("housing-damping-cache"));
    let reduce = |model: &Model| build_housing(model).unwrap().unwrap().reduce(12, Some(&cache)).unwrap().cache;
    let light = housing_alone("damping = { modal_ratio = 0.01 }");
    let heavy = housing_alone(
        "damping = { modal_ratio = 0.05 }\n[[housing.support]]\nnode = 5\ndamping = [0.0, 50.0, 0.0, 0.0, 0.0, 0.0]\n",
    );
    let stiffer = housing_alone("[[housing.support]]\nnode = 5\nstiffness = [0.0, 1e6, 0.0, 0.0, 0.0, 0.0]\n");
    assert_eq!(reduce(&light), CacheOutcome::Miss);
    assert_eq!(reduce(&heavy), CacheOutcome::Hit, "damping is not part of the key");
    assert_eq!(reduce(&stiffer), CacheOutcome::Miss, "a support stiffness changes K");
    let options = GearboxOptions { shaft_modes: None, housing_modes: None, cache: Some(cache.clone()) };
    let (cached, _) = Gearbox::from_model(&heavy, &options).unwrap();
    let fresh = condense(&heavy);
    assert_eq!(cached.linear.damping, fresh.linear.damping, "the cached basis gives the model's damping");
    // And the modal part is the 5 %, not the 1 % of the run that filled the cache: the
    // diagonal minus the dashpot's c v_k² is 2·0.05·ω_k.
    let block = &cached.linear.blocks[0];
    let housing = build_housing(&heavy).unwrap().unwrap();
    let d = housing.nodes.iter().find(|n| n.id == 5).unwrap().dofs[1].unwrap();
    for k in 0..block.count() {
        let modal = cached.linear.damping[(k, k)] - 50.0 * block.vectors[(d, k)].powi(2);
        let expected = 2.0 * 0.05 * block.eigenvalues[k].sqrt();
        assert!((modal / expected - 1.0).abs() < 1e-10, "mode {k}: {modal} vs {expected}");
    }
}

/// `gearvib modes` of the housing alone reports the ratio of a modal-damped housing.
#[test]
fn modes_reports_the_housing_damping_ratio() {
    let dir = scratch("housing-damping-modes");
    let path = dir.join("housing.toml");
    let text = housing_alone("damping = { modal_ratio = 0.02 }").to_toml_string();
    std::fs::write(&path, text).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gearvib"))
        .args([
            "modes",
            path.to_str().unwrap(),
            "--no-cache",
            "--count",
            "12",
            "--out",
            dir.join("out").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap()).unwrap();
    let modes = s["results"]["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 12);
    for m in modes {
        let zeta = m["damped"]["damping_ratio"].as_f64().unwrap();
        // As in the library test: the JSON carries every digit.
        assert!((zeta - 0.02).abs() < 1e-10, "{m}");
    }
}
