//! Validation of the rolling-bearing load distribution against Stribeck and Harris & Kotzalas
//! (*Rolling Bearing Analysis*, radial load distribution integral J_r(ε)).
//!
//! For a radial load F_r along an element and the element deflections
//! `δ(ψ) = δ_r cos ψ − c_r`, the loaded zone is `|ψ| < ψ_l = arccos(c_r/δ_r)` and, in the
//! notation of Harris, `δ(ψ) = δ_max [1 − (1 − cos ψ)/(2ε)]` with `δ_max = δ_r − c_r` and
//! `ε = (1 − c_r/δ_r)/2`. In the limit of many elements the force balance is
//! `F_r = Z Q_max J_r(ε)` with `J_r(ε) = (1/2π) ∫_{−ψ_l}^{ψ_l} [1 − (1 − cos ψ)/(2ε)]^e cos ψ dψ`.
//! Zero clearance gives ε = 1/2 and `J_r(0.5) = 0.2288` for balls (e = 3/2), i.e.
//! `Q_max = 4.37 F_r/Z` (Stribeck's theoretical value; his design rule 5 F_r/Z allows for
//! clearance). For a finite Z the exact reference is the discrete sum over the elements, which
//! the tests compute independently (closed form for zero clearance, bisection with clearance).

use gearvib_coupling::{AxialLaw, RollingBearing, RollingBearingData, RollingElementKind};
use std::f64::consts::PI;

const K_C: f64 = 1.0e10;
const F_R: f64 = 5000.0;

fn bearing(elements: usize, kind: RollingElementKind, clearance: f64) -> RollingBearing {
    let data = RollingBearingData {
        elements,
        element_kind: kind,
        contact_stiffness: K_C,
        clearance,
        contact_angle: 0.0,
        pitch_diameter: 0.07,
        element_diameter: 0.011,
        damping_factor: 0.0,
        // Element 0 on the load line (the symmetric arrangement of the references).
        initial_angle: 0.0,
        axial: AxialLaw::OneSided,
    };
    RollingBearing::new(&data, 150.0, 0.0).unwrap()
}

/// Composite Simpson on [a, b] with n (even) panels.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut sum = f(a) + f(b);
    for k in 1..n {
        sum += f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0
}

/// Harris' J_r(ε) by quadrature over the loaded zone. The integrand behaves like
/// (ψ_l − |ψ|)^e at the zone's edge, so Simpson converges like h^{e+1}; 200 000 panels give
/// better than 1e-12 (checked against the closed form for ε = 0.5 below).
fn j_r(epsilon: f64, exponent: f64) -> f64 {
    let psi_l = (1.0 - 2.0 * epsilon).acos();
    let integrand = |psi: f64| {
        let base = 1.0 - (1.0 - psi.cos()) / (2.0 * epsilon);
        base.max(0.0).powf(exponent) * psi.cos()
    };
    simpson(integrand, -psi_l, psi_l, 200_000) / (2.0 * PI)
}

/// `F(δ_r) = Σ_j k_c ⟨δ_r cos ψ_j − c_r⟩^e cos ψ_j`: the radial force of the elements for a
/// radial displacement δ_r along element 0, independently of the crate.
fn discrete_radial_force(elements: usize, exponent: f64, clearance: f64, radial: f64) -> f64 {
    (0..elements)
        .map(|j| {
            let psi = 2.0 * PI * j as f64 / elements as f64;
            let d = radial * psi.cos() - clearance;
            if d > 0.0 {
                K_C * d.powf(exponent) * psi.cos()
            } else {
                0.0
            }
        })
        .sum()
}

/// δ_r with `F(δ_r) = F_r`, by bisection (F is increasing in δ_r).
fn discrete_radial_deflection(elements: usize, exponent: f64, clearance: f64) -> f64 {
    let (mut lo, mut hi) = (clearance.max(0.0), clearance.max(0.0) + 1e-3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if discrete_radial_force(elements, exponent, clearance, mid) < F_R {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn load_distribution_integral_for_zero_clearance_is_0_2288() {
    // Closed form: J_r(0.5) = (1/2π) ∫_{−π/2}^{π/2} cos^{5/2}ψ dψ = B(1/2, 7/4)/(2π)
    // = Γ(1/2)Γ(7/4)/(2π Γ(9/4)), with Γ(7/4) = 0.919062526848883, Γ(9/4) = 1.133003096319346.
    let closed = PI.sqrt() * 0.919_062_526_848_883 / (2.0 * PI * 1.133_003_096_319_346);
    let quadrature = j_r(0.5, 1.5);
    assert!((quadrature - closed).abs() < 1e-12, "{quadrature} vs {closed}");
    // Harris & Kotzalas tabulate J_r(0.5) = 0.2288 for point contact and 0.2453 for line
    // contact, the latter with their exponent 1.1; with 10/9 (SPEC §6) it is 0.2448.
    assert!((quadrature - 0.2288).abs() < 5e-5);
    assert!((j_r(0.5, 1.1) - 0.2453).abs() < 5e-5);
    assert!((j_r(0.5, 10.0 / 9.0) - 0.2448).abs() < 5e-5);
}

#[test]
fn zero_clearance_twenty_balls_match_the_discrete_stribeck_sum() {
    // With c_r = 0 every loaded element has δ_j = δ_r cos ψ_j, so
    // Q_max = F_r / Σ_{cos ψ_j > 0} cos^{5/2} ψ_j exactly.
    let z = 20;
    let b = bearing(z, RollingElementKind::Ball, 0.0);
    let eq = b.static_equilibrium(0.0, [F_R, 0.0, 0.0]).unwrap();
    let sum: f64 =
        (0..z).map(|j| (2.0 * PI * j as f64 / z as f64).cos()).filter(|&c| c > 1e-12).map(|c| c.powf(2.5)).sum();
    let q_max = F_R / sum;
    // Newton converges to 1e-13 of the load: 1e-10 relative is rounding headroom.
    assert!((eq.max_element_load - q_max).abs() < 1e-10 * q_max, "{} vs {q_max}", eq.max_element_load);
    // Elements 0..4 and 16..19 carry load (elements 5 and 15 sit at ψ = ±90°, δ = 0).
    let carrying = eq.element_loads.iter().filter(|&&q| q > 1e-9 * q_max).count();
    assert_eq!(carrying, 9);
    // Z Q_max / F_r = 4.3692 for Z = 20, close to the continuous 1/J_r(0.5) = 4.3701.
    let ratio = z as f64 * eq.max_element_load / F_R;
    assert!((ratio - 4.3692).abs() < 1e-4, "{ratio}");
    assert!((eq.deflection[0] - (q_max / K_C).powf(2.0 / 3.0)).abs() < 1e-12 * eq.deflection[0]);
    assert!(eq.deflection[1].abs() < 1e-12 * eq.deflection[0]);
}

#[test]
fn many_balls_approach_q_max_4_37_fr_over_z() {
    let z = 2001;
    let b = bearing(z, RollingElementKind::Ball, 0.0);
    let eq = b.static_equilibrium(0.0, [F_R, 0.0, 0.0]).unwrap();
    let expected = F_R / (z as f64 * j_r(0.5, 1.5));
    // The element sum is a trapezoidal rule of a periodic integrand with (π/2 − |ψ|)^{5/2}
    // edges: its error ~ (2π/Z)^{7/2} ≈ 1e-8 relative for Z = 2001.
    assert!((eq.max_element_load - expected).abs() < 1e-6 * expected);
    assert!((z as f64 * eq.max_element_load / F_R - 4.370).abs() < 1e-3);
}

#[test]
fn radial_clearance_loads_fewer_balls_harder_as_the_discrete_equilibrium_says() {
    let z = 20;
    let mut previous_q = 0.0;
    let mut previous_loaded = usize::MAX;
    for &clearance in &[0.0, 2e-6, 5e-6, 10e-6, 20e-6, 40e-6] {
        let b = bearing(z, RollingElementKind::Ball, clearance);
        let eq = b.static_equilibrium(0.0, [F_R, 0.0, 0.0]).unwrap();
        let radial = discrete_radial_deflection(z, 1.5, clearance);
        let q_max = K_C * (radial - clearance).powf(1.5);
        let loaded = (0..z).filter(|&j| radial * (2.0 * PI * j as f64 / z as f64).cos() - clearance > 1e-15).count();
        // Bisection to 2^-200 and Newton to 1e-13 of the load: both far below 1e-9.
        assert!((eq.deflection[0] - radial).abs() < 1e-9 * radial, "c_r {clearance}");
        assert!((eq.max_element_load - q_max).abs() < 1e-9 * q_max, "c_r {clearance}");
        if clearance > 0.0 {
            assert_eq!(eq.loaded_elements, loaded, "c_r {clearance}");
        }
        assert!(eq.max_element_load > previous_q && eq.loaded_elements <= previous_loaded);
        previous_q = eq.max_element_load;
        previous_loaded = eq.loaded_elements;
    }
    // The numbers for the report: 20 µm clearance under 5 kN gives Z Q_max/F_r = 5.397 (4.369
    // without clearance) on 7 instead of 9 balls (the discrete equilibrium above, to 1e-9).
    let eq = bearing(z, RollingElementKind::Ball, 20e-6).static_equilibrium(0.0, [F_R, 0.0, 0.0]).unwrap();
    let ratio = z as f64 * eq.max_element_load / F_R;
    assert!(
        (ratio - 5.397).abs() < 1e-3 && eq.loaded_elements == 7,
        "Z Q_max/F_r = {ratio}, {} loaded",
        eq.loaded_elements
    );
}

#[test]
fn with_clearance_many_balls_follow_harris_j_r_of_epsilon() {
    let z = 2001;
    let clearance = 5e-6;
    let b = bearing(z, RollingElementKind::Ball, clearance);
    let eq = b.static_equilibrium(0.0, [F_R, 0.0, 0.0]).unwrap();
    let epsilon = 0.5 * (1.0 - clearance / eq.deflection[0]);
    assert!(epsilon < 0.5);
    let expected = F_R / (z as f64 * j_r(epsilon, 1.5));
    // Same trapezoidal-rule argument as for zero clearance, edge behaviour (ψ_l − |ψ|)^{3/2}:
    // error ~ (2π/Z)^{5/2} ≈ 2e-7 relative.
    assert!((eq.max_element_load - expected).abs() < 2e-6 * expected, "{} vs {expected}", eq.max_element_load);
    // The loaded zone |ψ| < arccos(c_r/δ_r) holds the loaded elements.
    let psi_l = (clearance / eq.deflection[0]).acos();
    let zone = (z as f64 * psi_l / (2.0 * PI)).floor() as usize * 2 + 1;
    assert_eq!(eq.loaded_elements, zone);
}

#[test]
fn rollers_with_zero_clearance_match_line_contact_stribeck() {
    let z = 20;
    let e = 10.0 / 9.0;
    let b = bearing(z, RollingElementKind::Roller, 0.0);
    let eq = b.static_equilibrium(0.0, [F_R, 0.0, 0.0]).unwrap();
    let sum: f64 =
        (0..z).map(|j| (2.0 * PI * j as f64 / z as f64).cos()).filter(|&c| c > 1e-12).map(|c| c.powf(1.0 + e)).sum();
    assert!((eq.max_element_load - F_R / sum).abs() < 1e-10 * F_R / sum);
    // Continuous limit: Z Q_max/F_r = 1/J_r(0.5) = 4.085 for line contact with e = 10/9.
    let ratio = z as f64 * eq.max_element_load / F_R;
    assert!((ratio - 1.0 / j_r(0.5, e)).abs() < 0.02, "{ratio}");
}
