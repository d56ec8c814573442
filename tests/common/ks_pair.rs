//! The gear pair that *is* the Kahraman–Singh backlash oscillator (tests/kahraman_singh.rs
//! derives it; tests/analysis_gearbox.rs and tests/sweep_lyapunov.rs reuse it): spur 20/40
//! teeth, m = 3 mm, 20°, mesh frequency Ω̄ ω_n, TE amplitude F_a b / Ω̄², static mesh force
//! F_m k̄ b from the motor torque.

use std::f64::consts::PI;

/// Damping ratio and mean load of Kahraman & Singh's frequency-response study; the forcing
/// amplitude F_a is chosen per sweep.
pub const ZETA: f64 = 0.05;
pub const FM: f64 = 0.1;

/// Gear data (spur, 20/40 teeth, m = 3 mm, 20°): base radii r_b = ½ z m cos 20°.
pub const Z1: f64 = 20.0;
pub const MODULE: f64 = 0.003;
pub const J1: f64 = 2e-3;
pub const J2: f64 = 16e-3;
pub const K_MESH: f64 = 2e8;
pub const HALF_BACKLASH: f64 = 10e-6;
/// ω_t/ω_n of the motor and brake springs.
pub const SUPPORT_RATIO: f64 = 0.01;

/// The shafts' own torsional inertia ρ I_p L (steel, d = 20 mm, L = 20 mm), kg m²: the
/// consistent mass matrix gives exactly this for a rigid rotation.
pub fn shaft_inertia() -> f64 {
    7850.0 * PI * 0.02f64.powi(4) / 32.0 * 0.02
}

pub fn base_radius(teeth: f64) -> f64 {
    0.5 * teeth * MODULE * (20f64.to_radians()).cos()
}

/// m_e = 1 / (r₁²/J₁ + r₂²/J₂) of the two-inertia pair, kg.
pub fn equivalent_mass() -> f64 {
    let (j1, j2) = (J1 + shaft_inertia(), J2 + shaft_inertia());
    1.0 / (base_radius(Z1).powi(2) / j1 + base_radius(2.0 * Z1).powi(2) / j2)
}

pub fn natural_frequency() -> f64 {
    (K_MESH / equivalent_mass()).sqrt()
}

/// What the variants of the pair change.
#[derive(Debug, Clone, Copy, Default)]
pub struct Variant<'a> {
    /// The mesh's `damping_mode`; `None` leaves the key out (the default).
    pub damping_mode: Option<&'a str>,
    /// Damping ratio of the motor and brake springs; `None` leaves `torsional_damping` out
    /// (undamped, as in examples/kahraman-singh.toml).
    pub support_zeta: Option<f64>,
    /// Lines appended to `[analysis]` (e.g. tolerances).
    pub analysis: &'a str,
}

/// The model text of the pair at Ω̄ and F_a, and its driving speed in rpm.
pub fn text(omega_bar: f64, fa: f64, variant: Variant) -> (String, f64) {
    let (j1, j2) = (J1 + shaft_inertia(), J2 + shaft_inertia());
    let me = equivalent_mass();
    let wn = natural_frequency();
    let damping = 2.0 * ZETA * (K_MESH * me).sqrt();
    let te = fa * HALF_BACKLASH / (omega_bar * omega_bar);
    // Static mesh force F_m k̄ b from the motor torque k_t Δφ = F r_b1; the brake is stiffer by
    // the ratio so that the same Δφ balances.
    let kt1 = j1 * (SUPPORT_RATIO * wn).powi(2);
    let kt2 = kt1 * 2.0;
    let twist = FM * K_MESH * HALF_BACKLASH * base_radius(Z1) / kt1;
    let rpm = omega_bar * wn / (2.0 * PI) / Z1 * 60.0;
    let damping_mode = variant.damping_mode.map_or(String::new(), |m| format!("damping_mode = \"{m}\"\n"));
    let (ct1, ct2) = match variant.support_zeta {
        Some(z) => (
            format!("torsional_damping = {}\n", 2.0 * z * (kt1 * j1).sqrt()),
            format!("torsional_damping = {}\n", 2.0 * z * (kt2 * j2).sqrt()),
        ),
        None => (String::new(), String::new()),
    };
    let text = format!(
        r#"{}
[[mesh]]
name = "G"
driving = "pinion"
driven = "wheel"
backlash = {backlash}
mean_stiffness = {K_MESH}
damping = {damping}
{damping_mode}transmission_error = {{ amplitudes = [{te}] }}
[[coupling]]
name = "motor"
node = "pinion-shaft:0"
side = "drive"
torsional_stiffness = {kt1}
{ct1}[[coupling]]
name = "brake"
node = "wheel-shaft:0"
side = "brake"
torsional_stiffness = {kt2}
{ct2}[operating]
driving_shaft = "pinion-shaft"
speed_rpm = {rpm}
load_twist = {twist}
[analysis]
modes = 1
{analysis}"#,
        super::gear_pair("kahraman-singh-pair", Z1, MODULE, J1, J2, 1e9),
        backlash = 2.0 * HALF_BACKLASH,
        analysis = variant.analysis,
    );
    (text, rpm)
}
