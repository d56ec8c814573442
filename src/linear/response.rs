//! Steady-state frequency response of the drive's linear operator to its harmonic excitations,
//! speed by speed: `(K − ω²I + iω(D + ω₀G)) X = F` per excitation and harmonic, solved densely
//! in complex arithmetic (M = I in the condensed coordinates).
//!
//! Conventions: a quantity `q(t) = Re(q̂ e^{iωt})`, so its amplitude is |q̂| and its phase arg q̂
//! relative to cos ωt. The sources, each at its own frequency:
//! * the transmission error of every mesh, harmonic k: `Δ(t) = A_k sin(kΩ_m t + φ_k)`, so
//!   `Δ̂ = −i A_k e^{iφ_k}`; it enters the mesh force `F = k̄(c·x − Δ) + b(c·ẋ − Δ̇)` of the
//!   linear operator, so the generalised force is `F̂ = c (k̄ + iωb) Δ̂` (the sign of
//!   `Gearbox::rhs`: the mesh law pulls with −c F);
//! * the unbalances of one shaft together, at its speed |Ω| ([`UnbalanceLoad::complex_amplitudes`]);
//! * every `[[excitation]]` `A cos(ωt + φ)`: `F̂ = row·A e^{iφ}`.
//!
//! Derived per source: any DOF (a row r of V: `r·X`), the dynamic mesh force
//! `(k̄ + iωb)(c·X − Δ̂)` (Δ̂ only for the mesh's own transmission error) and the force of every
//! rolling bearing on its inner race, `−(K_B + iωB_B)(R_i − R_o)X`.
//!
//! [`UnbalanceLoad::complex_amplitudes`]: crate::condensed::excitation::UnbalanceLoad::complex_amplitudes

use super::LinearError;
use crate::condensed::gearbox::Gearbox;
use crate::condensed::CouplingRow;
use faer::{c64, Mat};
use std::f64::consts::PI;

/// What a harmonic source is.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SourceKind {
    /// Harmonic `harmonic` (1-based) of mesh `mesh`'s transmission error.
    TransmissionError { mesh: usize, harmonic: usize },
    /// The unbalances of shaft `shaft`.
    Unbalance { shaft: usize },
    /// `[[excitation]]` number `index`.
    Excitation { index: usize },
}

/// One harmonic source at one speed: its frequency and generalised force.
#[derive(Debug, Clone)]
pub struct Source {
    pub name: String,
    pub kind: SourceKind,
    /// ω, rad/s.
    pub omega: f64,
    /// F̂ in the condensed coordinates.
    pub force: Vec<c64>,
}

/// Every harmonic source of `gearbox` at its current speed (sources of zero amplitude left out).
pub fn sources(gearbox: &Gearbox) -> Vec<Source> {
    let m = gearbox.size();
    let mut out = Vec::new();
    let add_row = |f: &mut [c64], row: &CouplingRow, a: c64| {
        for (o, c) in &row.pieces {
            for (j, cj) in c.iter().enumerate() {
                f[o + j] += a * *cj;
            }
        }
    };
    for (k, mc) in gearbox.meshes.iter().enumerate() {
        let w_mesh = 2.0 * PI / mc.mesh.period();
        let (kbar, b) = (mc.mesh.mean_stiffness(), mc.mesh.law().damping());
        for (h, harmonic) in mc.mesh.transmission_error().harmonics().iter().enumerate() {
            if harmonic.amplitude == 0.0 {
                continue;
            }
            let omega = (h + 1) as f64 * w_mesh;
            let delta = te_amplitude(harmonic.amplitude, harmonic.phase);
            let mut f = vec![c64::new(0.0, 0.0); m];
            add_row(&mut f, &mc.row, c64::new(kbar, omega * b) * delta);
            out.push(Source {
                name: format!("TE {} h{}", mc.name, h + 1),
                kind: SourceKind::TransmissionError { mesh: k, harmonic: h + 1 },
                omega,
                force: f,
            });
        }
    }
    let mut shafts: Vec<usize> = gearbox.unbalances.iter().map(|u| u.shaft).collect();
    shafts.sort_unstable();
    shafts.dedup();
    for s in shafts {
        let mut f = vec![c64::new(0.0, 0.0); m];
        let mut omega = 0.0;
        let mut name = String::new();
        for u in gearbox.unbalances.iter().filter(|u| u.shaft == s) {
            let (fx, fy) = u.complex_amplitudes();
            add_row(&mut f, &u.row_x, c64::new(fx[0], fx[1]));
            add_row(&mut f, &u.row_y, c64::new(fy[0], fy[1]));
            omega = u.shaft_speed().abs();
            name = format!("unbalance {}", u.node.split(':').next().unwrap_or(""));
        }
        if omega > 0.0 && f.iter().any(|v| v.norm() > 0.0) {
            out.push(Source { name, kind: SourceKind::Unbalance { shaft: s }, omega, force: f });
        }
    }
    for (i, e) in gearbox.excitations.iter().enumerate() {
        if e.amplitude == 0.0 {
            continue;
        }
        let mut f = vec![c64::new(0.0, 0.0); m];
        add_row(&mut f, &e.row, c64::new(e.amplitude * e.phase.cos(), e.amplitude * e.phase.sin()));
        out.push(Source {
            name: format!("excitation {}", e.name),
            kind: SourceKind::Excitation { index: i },
            omega: e.angular_frequency(),
            force: f,
        });
    }
    out
}

/// Δ̂ of `A sin(ωt + φ)`: −i A e^{iφ}.
pub fn te_amplitude(amplitude: f64, phase: f64) -> c64 {
    c64::new(amplitude * phase.sin(), -amplitude * phase.cos())
}

/// X of `(K − ω²I + iω(D + ω₀G)) X = F` at the gearbox's current speed ω₀; `rpm` names the
/// speed in the error of a singular (undamped resonant) system.
pub fn solve(gearbox: &Gearbox, omega: f64, force: &[c64], rpm: f64) -> Result<Vec<c64>, LinearError> {
    let m = gearbox.size();
    let (k, d) = (&gearbox.stiffness, &gearbox.damping);
    let a = Mat::<c64>::from_fn(m, m, |i, j| {
        let diag = if i == j { omega * omega } else { 0.0 };
        c64::new(k[(i, j)] - diag, omega * d[(i, j)])
    });
    let rhs = Mat::<c64>::from_fn(m, 1, |i, _| force[i]);
    let x = faer::linalg::solvers::Solve::solve(&a.partial_piv_lu(), &rhs);
    let x: Vec<c64> = (0..m).map(|i| x[(i, 0)]).collect();
    if x.iter().any(|v| !(v.re.is_finite() && v.im.is_finite())) {
        return Err(LinearError::Singular { frequency_hz: omega / (2.0 * PI), rpm });
    }
    Ok(x)
}

/// The response to one source at one speed, and what is derived from it.
#[derive(Debug, Clone)]
pub struct HarmonicResponse {
    pub source: String,
    pub kind: SourceKind,
    pub frequency_hz: f64,
    /// X in the condensed coordinates.
    pub x: Vec<c64>,
    /// Dynamic force of every mesh, N (complex amplitude).
    pub mesh_forces: Vec<c64>,
    /// Force of every rolling bearing on its inner race, `[x, y, z]`, N.
    pub bearing_forces: Vec<[c64; 3]>,
}

/// `row·X`.
pub fn row_value(row: &CouplingRow, x: &[c64]) -> c64 {
    row.pieces
        .iter()
        .fold(c64::new(0.0, 0.0), |acc, (o, c)| c.iter().enumerate().fold(acc, |a, (j, cj)| a + x[o + j] * *cj))
}

/// The responses to every source of `gearbox` at its current speed (`rpm` names it in errors).
pub fn respond(gearbox: &Gearbox, rpm: f64) -> Result<Vec<HarmonicResponse>, LinearError> {
    sources(gearbox)
        .into_iter()
        .map(|s| {
            let x = solve(gearbox, s.omega, &s.force, rpm)?;
            let mesh_forces = gearbox
                .meshes
                .iter()
                .enumerate()
                .map(|(k, mc)| {
                    let mut gd = row_value(&mc.row, &x);
                    if let SourceKind::TransmissionError { mesh, harmonic } = s.kind {
                        if mesh == k {
                            let h = &mc.mesh.transmission_error().harmonics()[harmonic - 1];
                            gd -= te_amplitude(h.amplitude, h.phase);
                        }
                    }
                    c64::new(mc.mesh.mean_stiffness(), s.omega * mc.mesh.law().damping()) * gd
                })
                .collect();
            let bearing_forces = gearbox
                .bearings
                .iter()
                .map(|b| {
                    let endpoint_translation = |e: &crate::condensed::Endpoint| -> [c64; 3] {
                        std::array::from_fn(|c| {
                            (0..e.rows.ncols()).fold(c64::new(0.0, 0.0), |a, j| a + x[e.offset + j] * e.rows[(c, j)])
                        })
                    };
                    let mut du = endpoint_translation(&b.inner);
                    if let Some(o) = &b.outer {
                        let uo = endpoint_translation(o);
                        for c in 0..3 {
                            du[c] -= uo[c];
                        }
                    }
                    std::array::from_fn(|p| {
                        (0..3).fold(c64::new(0.0, 0.0), |a, q| {
                            a - c64::new(b.linear_stiffness[p][q], s.omega * b.linear_damping[p][q]) * du[q]
                        })
                    })
                })
                .collect();
            Ok(HarmonicResponse {
                source: s.name,
                kind: s.kind,
                frequency_hz: s.omega / (2.0 * PI),
                x,
                mesh_forces,
                bearing_forces,
            })
        })
        .collect()
}

/// The responses at each speed of `speeds_rpm` (driving shaft, rpm > 0, in the model's sense of
/// rotation), moving a copy of `gearbox` with [`Gearbox::set_driving_speed`].
pub fn frequency_response(gearbox: &Gearbox, speeds_rpm: &[f64]) -> Result<Vec<Vec<HarmonicResponse>>, LinearError> {
    let mut g = gearbox.clone();
    let sense = gearbox.omega0.signum();
    speeds_rpm
        .iter()
        .map(|&rpm| {
            if !(rpm.is_finite() && rpm > 0.0) {
                return Err(LinearError::Input(format!(
                    "the response needs speeds above 0 rpm, got {}",
                    crate::model::exact(rpm)
                )));
            }
            g.set_driving_speed(sense * rpm * 2.0 * PI / 60.0)?;
            respond(&g, rpm)
        })
        .collect()
}
